//! Tension distribution: equilibrium when feasible, the closed form against its formula
//! (SVD pseudo-inverse), KKT optimality of the QP, improved versus plain closed form,
//! agreement of the QP with cdpr-qp's feasibility problem, the barycentric centroid against
//! a brute-force vertex enumeration, the puncture point, the HRPCable static check of
//! docs/hrpcable.md#static-check, and the planar and suspended robots through the same code.

use crate::common::{Rng, hrp_pose, planar4_in_code, suspended_pose, suspended8};
use cdpr_kinematics::{
    KinematicModel, KinematicsError, TdMethod, TdResult, TdSettings, TdStatus, TensionDistribution,
    wrench_matrix,
};
use cdpr_model::{Robot, presets};
use cdpr_qp::{Feasibility, FeasibilityResult};
use nalgebra::{SMatrix, SVector};

type W68 = SMatrix<f64, 6, 8>;

fn violation<const M: usize>(
    tau: &SVector<f64, M>,
    lo: &SVector<f64, M>,
    hi: &SVector<f64, M>,
) -> f64 {
    (0..M).map(|i| (lo[i] - tau[i]).max(tau[i] - hi[i]).max(0.0)).fold(0.0, f64::max)
}

/// A random HRPCable case: pose, gravity plus a random disturbance, limits from a range of
/// widths so that both feasible and infeasible cases occur.
fn hrp_case(
    robot: &Robot<6, 8>,
    rng: &mut Rng,
) -> (SVector<f64, 6>, W68, SVector<f64, 8>, SVector<f64, 8>) {
    let x = hrp_pose(rng);
    let wm = wrench_matrix(robot, KinematicModel::Point, &x).unwrap();
    let mut w = robot.gravity_wrench(&x);
    for k in 0..6 {
        w[k] += rng.range(-60.0, 60.0) * if k < 3 { 1.0 } else { 0.3 };
    }
    let lo = SVector::<f64, 8>::repeat(rng.range(20.0, 120.0));
    let hi = lo + SVector::<f64, 8>::repeat(rng.range(60.0, 400.0));
    (w, wm, lo, hi)
}

fn check_result<const N: usize, const M: usize>(
    r: &TdResult<N, M>,
    w: &SVector<f64, N>,
    wm: &SMatrix<f64, N, M>,
    lo: &SVector<f64, M>,
    hi: &SVector<f64, M>,
) {
    // Always within the limits, and the residual is what it says.
    assert!(
        r.tensions.iter().zip(lo.iter().zip(hi.iter())).all(|(t, (l, h))| l <= t && t <= h),
        "{r:?}"
    );
    assert!((r.residual - (wm * r.tensions + w).norm()).abs() <= 1e-9 * (1.0 + r.residual));
    // Feasible means feasible tensions: with the optimum (Feasible) or a QP iterate that
    // ran out of iterations (MaxIterations).
    if r.status == TdStatus::Feasible {
        assert!(r.feasible);
    }
    if r.feasible {
        assert!(matches!(r.status, TdStatus::Feasible | TdStatus::MaxIterations), "{r:?}");
    }
    if r.feasible {
        assert!(r.residual < 1e-7 * (1.0 + w.norm() + wm.norm() * r.tensions.norm()), "{r:?}");
        assert!(r.limit_violation < 1e-6);
    }
}

#[test]
fn every_method_is_in_equilibrium_when_it_says_feasible() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let mut rng = Rng::new(31);
    let mut solvers: Vec<_> =
        TdMethod::ALL.iter().map(|&m| TensionDistribution::<6, 8>::new(m).unwrap()).collect();
    let mut feasible = [0usize; 5];
    for _ in 0..300 {
        let (w, wm, lo, hi) = hrp_case(&robot, &mut rng);
        for (k, td) in solvers.iter_mut().enumerate() {
            let r = td.distribute(&w, &wm, &lo, &hi).unwrap();
            check_result(&r, &w, &wm, &lo, &hi);
            feasible[k] += r.feasible as usize;
        }
    }
    // The sample has both outcomes for every method.
    assert!(feasible.iter().all(|&f| f > 20 && f < 280), "{feasible:?}");
    // QP is exact: at least as often feasible as any other method.
    assert!(feasible.iter().all(|&f| f <= feasible[2]), "{feasible:?}");
}

#[test]
fn closed_form_matches_its_formula() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let mut rng = Rng::new(32);
    let mut td = TensionDistribution::<6, 8>::new(TdMethod::ClosedForm).unwrap();
    let (mut inside, mut outside) = (0, 0);
    for _ in 0..100 {
        let (w, wm, lo, hi) = hrp_case(&robot, &mut rng);
        let mid = (lo + hi) * 0.5;
        let pinv = wm.pseudo_inverse(1e-12).unwrap();
        let formula = mid - pinv * (w + wm * mid);
        let r = td.distribute(&w, &wm, &lo, &hi).unwrap();
        let clamped = formula.zip_zip_map(&lo, &hi, |t, l, h| t.clamp(l, h));
        assert!((r.tensions - clamped).amax() < 1e-9, "{} vs {}", r.tensions, clamped);
        assert!((r.limit_violation - violation(&formula, &lo, &hi)).abs() < 1e-9);
        // The unclamped answer is the formula itself, outside the limits or not.
        assert!((r.raw_tensions - formula).amax() < 1e-9, "{} vs {}", r.raw_tensions, formula);
        if violation(&formula, &lo, &hi) == 0.0 {
            inside += 1;
            assert!(r.feasible);
        } else {
            outside += 1;
            assert!(!r.feasible && r.status == TdStatus::LimitsViolated);
        }
    }
    assert!(inside > 10 && outside > 10, "{inside} / {outside}");
}

/// Checks the KKT conditions of `min 1/2 (tau - ref)^T D (tau - ref)`, `W tau = -w`,
/// `lo <= tau <= hi` at `tau`, from scratch: the equality multipliers from the free
/// cables by least squares, then the signs of the bound multipliers.
fn assert_kkt(
    tau: &SVector<f64, 8>,
    reference: &SVector<f64, 8>,
    d: &SVector<f64, 8>,
    wm: &W68,
    w: &SVector<f64, 6>,
    lo: &SVector<f64, 8>,
    hi: &SVector<f64, 8>,
) {
    let tol = 1e-7 * (1.0 + hi.amax());
    assert!((wm * tau + w).amax() < 1e-8 * (1.0 + w.norm()));
    let grad = d.component_mul(&(tau - reference));
    let free: Vec<usize> =
        (0..8).filter(|&i| tau[i] > lo[i] + tol && tau[i] < hi[i] - tol).collect();
    // grad_F = W_F^T y.
    let a = nalgebra::DMatrix::from_fn(free.len(), 6, |r, c| wm[(c, free[r])]);
    let g = nalgebra::DVector::from_fn(free.len(), |r, _| grad[free[r]]);
    let y = if free.is_empty() {
        nalgebra::DVector::zeros(6)
    } else {
        a.clone().svd(true, true).solve(&g, 1e-12).unwrap()
    };
    if !free.is_empty() {
        assert!(
            (a * &y - g).amax() < 1e-6 * (1.0 + grad.amax()),
            "stationarity on the free cables"
        );
    }
    let y6 = SVector::<f64, 6>::from_column_slice(y.as_slice());
    let z = grad - wm.transpose() * y6;
    for i in 0..8 {
        if tau[i] <= lo[i] + tol {
            assert!(
                z[i] >= -1e-6 * (1.0 + grad.amax()),
                "cable {i} at its lower bound has z = {}",
                z[i]
            );
        } else if tau[i] >= hi[i] - tol {
            assert!(
                z[i] <= 1e-6 * (1.0 + grad.amax()),
                "cable {i} at its upper bound has z = {}",
                z[i]
            );
        }
    }
}

#[test]
fn qp_is_optimal_and_equals_the_closed_form_inside_the_limits() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let mut rng = Rng::new(33);
    let mut qp = TensionDistribution::<6, 8>::new(TdMethod::Qp).unwrap();
    let mut cf = TensionDistribution::<6, 8>::new(TdMethod::ClosedForm).unwrap();
    let weights = SVector::<f64, 8>::from_fn(|i, _| 0.5 + 0.25 * i as f64);
    let mut weighted = TensionDistribution::<6, 8>::with_settings(
        TdMethod::Qp,
        TdSettings::default().weights(weights).reference(SVector::repeat(150.0)),
    )
    .unwrap();
    let (mut optimal, mut with_active) = (0, 0);
    for _ in 0..150 {
        let (w, wm, lo, hi) = hrp_case(&robot, &mut rng);
        let r = qp.distribute(&w, &wm, &lo, &hi).unwrap();
        let c = cf.distribute(&w, &wm, &lo, &hi).unwrap();
        if c.feasible {
            assert!(
                r.feasible && (r.tensions - c.tensions).amax() < 1e-8,
                "QP = closed form inside the limits"
            );
        }
        if r.feasible {
            optimal += 1;
            let mid = (lo + hi) * 0.5;
            assert_kkt(&r.tensions, &mid, &SVector::repeat(1.0), &wm, &w, &lo, &hi);
            with_active += (!c.feasible) as usize;
            let rw = weighted.distribute(&w, &wm, &lo, &hi).unwrap();
            assert!(rw.feasible);
            assert_kkt(&rw.tensions, &SVector::repeat(150.0), &weights, &wm, &w, &lo, &hi);
        } else {
            assert_eq!(r.status, TdStatus::Infeasible);
        }
    }
    assert!(optimal > 20 && with_active > 5, "{optimal} optimal, {with_active} with active bounds");
}

#[test]
fn qp_feasibility_agrees_with_problem_3_and_certificates_separate() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let mut rng = Rng::new(34);
    let mut qp = TensionDistribution::<6, 8>::new(TdMethod::Qp).unwrap();
    let mut feas = Feasibility::new(8, 6);
    let (mut yes, mut no) = (0, 0);
    for _ in 0..300 {
        let (w, wm, lo, hi) = hrp_case(&robot, &mut rng);
        let r = qp.distribute(&w, &wm, &lo, &hi).unwrap();
        let b = -w;
        let p3 = feas.check(wm.as_slice(), b.as_slice(), lo.as_slice(), hi.as_slice()).unwrap();
        let p3_feasible = matches!(p3, FeasibilityResult::Feasible(_));
        assert_eq!(r.feasible, p3_feasible, "{r:?}");
        if r.feasible {
            yes += 1;
        } else {
            no += 1;
            // The Farkas certificate: y^T (-w) > max over the box of y^T W tau.
            let y = r.certificate.expect("an infeasible QP has a certificate");
            let c = wm.transpose() * y;
            let sup: f64 = (0..8).map(|i| (c[i] * lo[i]).max(c[i] * hi[i])).sum();
            assert!(y.dot(&b) > sup, "{} <= {sup}", y.dot(&b));
            // The tensions are the ones closest to equilibrium within the limits: no
            // vertex-free direction improves the residual (checked against the closed
            // form clamped, a feasible-box point).
            let mut cf = TensionDistribution::<6, 8>::new(TdMethod::ClosedForm).unwrap();
            let c = cf.distribute(&w, &wm, &lo, &hi).unwrap();
            assert!(r.residual <= c.residual + 1e-9);
        }
    }
    assert!(yes > 30 && no > 30, "{yes} / {no}");
}

#[test]
fn improved_closed_form_is_never_worse_than_the_plain_one() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let mut rng = Rng::new(35);
    let mut plain = TensionDistribution::<6, 8>::new(TdMethod::ClosedForm).unwrap();
    let mut improved = TensionDistribution::<6, 8>::new(TdMethod::ImprovedClosedForm).unwrap();
    let mut rescued = 0;
    for _ in 0..400 {
        let (w, wm, lo, hi) = hrp_case(&robot, &mut rng);
        let p = plain.distribute(&w, &wm, &lo, &hi).unwrap();
        let i = improved.distribute(&w, &wm, &lo, &hi).unwrap();
        assert!(
            i.limit_violation <= p.limit_violation + 1e-9,
            "{} > {}",
            i.limit_violation,
            p.limit_violation
        );
        if p.feasible {
            assert!(i.feasible);
            assert!((i.tensions - p.tensions).amax() < 1e-12);
        }
        rescued += (i.feasible && !p.feasible) as usize;
    }
    assert!(rescued > 10, "the improved closed form rescued only {rescued} cases");
}

/// The solution polygon of an m = n + 2 robot by brute force: every choice of two cables
/// at a bound, the other n solved from W, kept when within the limits. Returns the area
/// centroid in tension space, computed in a Gram-Schmidt basis of the polygon's plane.
fn brute_force_centroid(
    wm: &W68,
    w: &SVector<f64, 6>,
    lo: &SVector<f64, 8>,
    hi: &SVector<f64, 8>,
) -> Option<(SVector<f64, 8>, SVector<f64, 8>)> {
    let mut vertices: Vec<SVector<f64, 8>> = Vec::new();
    for i in 0..8 {
        for j in (i + 1)..8 {
            for (bi, bj) in [(lo[i], lo[j]), (lo[i], hi[j]), (hi[i], lo[j]), (hi[i], hi[j])] {
                let rest: Vec<usize> = (0..8).filter(|&k| k != i && k != j).collect();
                let a = SMatrix::<f64, 6, 6>::from_fn(|r, c| wm[(r, rest[c])]);
                let rhs = -w - wm.column(i) * bi - wm.column(j) * bj;
                let Some(sol) = a.lu().solve(&rhs) else { continue };
                let mut tau = SVector::<f64, 8>::zeros();
                tau[i] = bi;
                tau[j] = bj;
                for (k, &c) in rest.iter().enumerate() {
                    tau[c] = sol[k];
                }
                if violation(&tau, lo, hi) < 1e-9
                    && !vertices.iter().any(|v| (v - tau).norm() < 1e-7)
                {
                    vertices.push(tau);
                }
            }
        }
    }
    if vertices.len() < 3 {
        return None;
    }
    let mean = vertices.iter().sum::<SVector<f64, 8>>() / vertices.len() as f64;
    let e0 = (vertices[0] - mean).normalize();
    let e1 = vertices
        .iter()
        .map(|v| v - mean - e0 * e0.dot(&(v - mean)))
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap()
        .normalize();
    let mut pts: Vec<(f64, f64)> =
        vertices.iter().map(|v| (e0.dot(&(v - mean)), e1.dot(&(v - mean)))).collect();
    pts.sort_by(|a, b| a.1.atan2(a.0).total_cmp(&b.1.atan2(b.0)));
    let (mut area2, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for k in 0..pts.len() {
        let (p, q) = (pts[k], pts[(k + 1) % pts.len()]);
        let cross = p.0 * q.1 - q.0 * p.1;
        area2 += cross;
        cx += (p.0 + q.0) * cross;
        cy += (p.1 + q.1) * cross;
    }
    Some((mean + e0 * (cx / (3.0 * area2)) + e1 * (cy / (3.0 * area2)), mean))
}

#[test]
fn barycentric_is_the_area_centroid_of_the_solution_polygon() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let mut rng = Rng::new(36);
    let mut td = TensionDistribution::<6, 8>::new(TdMethod::Barycentric).unwrap();
    let (mut checked, mut centroid_differs_from_mean) = (0, 0);
    for _ in 0..150 {
        let (w, wm, lo, hi) = hrp_case(&robot, &mut rng);
        let r = td.distribute(&w, &wm, &lo, &hi).unwrap();
        match brute_force_centroid(&wm, &w, &lo, &hi) {
            Some((centroid, vertex_mean)) => {
                assert!(r.feasible, "{r:?}");
                assert!((r.tensions - centroid).amax() < 2e-11, "{} vs {}", r.tensions, centroid);
                checked += 1;
                centroid_differs_from_mean += ((centroid - vertex_mean).amax() > 1e-3) as usize;
            }
            None => assert!(!r.feasible || r.limit_violation < 1e-6),
        }
        if !r.feasible {
            assert_eq!(r.status, TdStatus::Infeasible);
        }
    }
    assert!(
        checked > 20 && centroid_differs_from_mean > 10,
        "{checked} / {centroid_differs_from_mean}"
    );
    // Unsupported redundancies are a clear error.
    let err = TensionDistribution::<3, 4>::new(TdMethod::Barycentric).unwrap_err();
    assert!(
        matches!(err, KinematicsError::Unsupported { method: "barycentric", n: 3, m: 4, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("m = n + 2"));
    assert!(TensionDistribution::<6, 7>::new(TdMethod::Barycentric).is_err());
}

#[test]
fn puncture_point_lies_on_the_segment_and_on_the_boundary() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let mut rng = Rng::new(37);
    let mut td = TensionDistribution::<6, 8>::new(TdMethod::Puncture).unwrap();
    let mut icf = TensionDistribution::<6, 8>::new(TdMethod::ImprovedClosedForm).unwrap();
    let mut on_boundary = 0;
    for _ in 0..200 {
        let (w, wm, lo, hi) = hrp_case(&robot, &mut rng);
        let r = td.distribute(&w, &wm, &lo, &hi).unwrap();
        let i = icf.distribute(&w, &wm, &lo, &hi).unwrap();
        assert_eq!(r.feasible, i.feasible);
        if !r.feasible {
            continue;
        }
        let f0 = -(wm.pseudo_inverse(1e-12).unwrap() * w);
        let d = i.tensions - f0;
        let s = (r.tensions - f0).dot(&d) / d.norm_squared();
        assert!((r.tensions - (f0 + d * s)).amax() < 1e-7, "not on the line");
        assert!((-1e-9..=1.0 + 1e-9).contains(&s));
        assert!(r.tensions.norm() <= i.tensions.norm() + 1e-9);
        // Entering the box: at s the first cable reaches a limit (unless f0 is inside).
        let tol = 1e-7 * hi.amax();
        let at_limit = (0..8)
            .any(|k| (r.tensions[k] - lo[k]).abs() < tol || (r.tensions[k] - hi[k]).abs() < tol);
        if s > 1e-9 {
            assert!(at_limit);
            on_boundary += 1;
            // Just before s, the line is outside the box.
            let before = f0 + d * (s - 1e-4);
            assert!(violation(&before, &lo, &hi) > 0.0);
        }
    }
    assert!(on_boundary > 20, "{on_boundary}");
}

/// The smallest `t` for which `W tau + w = 0` has a solution with `100 <= tau <= t`, by
/// bisection on cdpr-qp's feasibility problem.
fn min_max_tension(
    feas: &mut Feasibility,
    wm: &W68,
    w: &SVector<f64, 6>,
    tau_min: f64,
    hi0: f64,
    hi1: f64,
) -> f64 {
    let lo = SVector::<f64, 8>::repeat(tau_min);
    let b = -w;
    let (mut a, mut c) = (hi0, hi1);
    for _ in 0..60 {
        let mid = 0.5 * (a + c);
        let hi = SVector::<f64, 8>::repeat(mid);
        let ok = matches!(
            feas.check(wm.as_slice(), b.as_slice(), lo.as_slice(), hi.as_slice()).unwrap(),
            FeasibilityResult::Feasible(_)
        );
        if ok {
            c = mid;
        } else {
            a = mid;
        }
    }
    c
}

#[test]
fn hrpcable_static_check() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let mut feas = Feasibility::new(8, 6);
    let at = |z: f64| SVector::<f64, 6>::new(0.0, 0.0, z, 0.0, 0.0, 0.0);
    let x = at(1.0);
    let wm = wrench_matrix(&robot, KinematicModel::Point, &x).unwrap();
    let w = robot.gravity_wrench(&x);
    let t = min_max_tension(&mut feas, &wm, &w, 100.0, 100.0, 400.0);
    println!("HRPCable at (0, 0, 1): min over feasible tensions of the max tension = {t:.2} N");
    assert!((180.0..=200.0).contains(&t), "{t}");
    // The QP agrees on both sides of it.
    let mut qp = TensionDistribution::<6, 8>::new(TdMethod::Qp).unwrap();
    let lo = SVector::<f64, 8>::repeat(100.0);
    assert!(qp.distribute(&w, &wm, &lo, &SVector::repeat(t + 0.01)).unwrap().feasible);
    let r = qp.distribute(&w, &wm, &lo, &SVector::repeat(t - 0.01)).unwrap();
    assert_eq!(r.status, TdStatus::Infeasible);
    // With [100, 260] N only heights up to about 1.2-1.3 m are feasible on the axis.
    let feasible_at = |z: f64, feas: &mut Feasibility| {
        let x = at(z);
        let wm = wrench_matrix(&robot, KinematicModel::Point, &x).unwrap();
        min_max_tension(feas, &wm, &robot.gravity_wrench(&x), 100.0, 100.0, 2000.0) <= 260.0
    };
    let (mut a, mut b) = (1.0, 2.5);
    assert!(feasible_at(a, &mut feas) && !feasible_at(b, &mut feas));
    for _ in 0..40 {
        let mid = 0.5 * (a + b);
        if feasible_at(mid, &mut feas) {
            a = mid;
        } else {
            b = mid;
        }
    }
    println!("HRPCable with [100, 260] N: feasible on the axis up to z = {a:.3} m");
    assert!((1.1..=1.4).contains(&a), "{a}");
}

#[test]
fn planar_and_suspended_robots_go_through_the_same_code() {
    let mut rng = Rng::new(38);
    // Planar (n = 3, m = 4): built in code, with gravity in the plane.
    let planar = Robot::<3, 4>::new(planar4_in_code()).unwrap();
    let preset = Robot::<3, 4>::new(presets::planar4()).unwrap();
    for method in
        [TdMethod::ClosedForm, TdMethod::ImprovedClosedForm, TdMethod::Qp, TdMethod::Puncture]
    {
        let mut td = TensionDistribution::<3, 4>::new(method).unwrap();
        for robot in [&planar, &preset] {
            let mut any_feasible = false;
            for _ in 0..20 {
                let x = SVector::<f64, 3>::new(
                    rng.range(-0.4, 0.4),
                    rng.range(-0.4, 0.4),
                    rng.range(-0.2, 0.2),
                );
                let r = td.distribute_at_pose(robot, KinematicModel::Point, &x, None).unwrap();
                let wm = wrench_matrix(robot, KinematicModel::Point, &x).unwrap();
                check_result(
                    &r,
                    &robot.gravity_wrench(&x),
                    &wm,
                    robot.tension_min(),
                    robot.tension_max(),
                );
                any_feasible |= r.feasible;
            }
            assert!(any_feasible, "{method} on {}", robot.model().name);
        }
    }
    // Suspended (n = 6, m = 8): the fixture built in code, every method.
    let suspended = Robot::<6, 8>::new(suspended8()).unwrap();
    for method in TdMethod::ALL {
        let mut td = TensionDistribution::<6, 8>::new(method).unwrap();
        let mut feasible = 0;
        for _ in 0..20 {
            let x = suspended_pose(&mut rng);
            let r = td.distribute_at_pose(&suspended, KinematicModel::Point, &x, None).unwrap();
            let wm = wrench_matrix(&suspended, KinematicModel::Point, &x).unwrap();
            check_result(
                &r,
                &suspended.gravity_wrench(&x),
                &wm,
                suspended.tension_min(),
                suspended.tension_max(),
            );
            feasible += r.feasible as usize;
        }
        assert!(feasible > 0, "{method} on the suspended fixture");
    }
}

#[test]
#[ignore = "needs CDPR_MODEL_CORPUS"]
fn wirex_suspended_hrpcables_qp() {
    let robot = Robot::<6, 8>::new(crate::common::wirex_hrpcables()).unwrap();
    let x = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let mut qp = TensionDistribution::<6, 8>::new(TdMethod::Qp).unwrap();
    let r = qp.distribute_at_pose(&robot, KinematicModel::Point, &x, None).unwrap();
    let wm = wrench_matrix(&robot, KinematicModel::Point, &x).unwrap();
    check_result(&r, &robot.gravity_wrench(&x), &wm, robot.tension_min(), robot.tension_max());
}

#[test]
fn bad_input_is_an_error() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let x = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let wm = wrench_matrix(&robot, KinematicModel::Point, &x).unwrap();
    let w = robot.gravity_wrench(&x);
    let mut td = TensionDistribution::<6, 8>::new(TdMethod::Qp).unwrap();
    let lo = SVector::<f64, 8>::repeat(100.0);
    let mut hi = SVector::<f64, 8>::repeat(400.0);
    hi[3] = 50.0;
    assert_eq!(
        td.distribute(&w, &wm, &lo, &hi).unwrap_err(),
        KinematicsError::InvalidLimits { cable: 3, min: 100.0, max: 50.0 }
    );
    let mut bad = w;
    bad[1] = f64::NAN;
    assert!(matches!(
        td.distribute(&bad, &wm, &lo, &SVector::repeat(400.0)).unwrap_err(),
        KinematicsError::NonFinite { field: "w", index: 1, .. }
    ));
    let mut td = TensionDistribution::<6, 8>::with_settings(
        TdMethod::Qp,
        TdSettings::default().weights(SVector::repeat(-1.0)),
    )
    .unwrap();
    assert!(matches!(
        td.distribute(&w, &wm, &lo, &SVector::repeat(400.0)).unwrap_err(),
        KinematicsError::InvalidParameter { field: "weights", .. }
    ));
    // A rank-deficient W is an answer, not an error: singular for the closed forms; the QP
    // (issue 16) drops the dependent row, which gravity (no moment about z) satisfies,
    // and finds the tensions of the other five rows.
    let mut flat = wm;
    flat.row_mut(5).fill(0.0);
    assert_eq!(w[5], 0.0);
    for method in TdMethod::ALL {
        let mut td = TensionDistribution::<6, 8>::new(method).unwrap();
        let r = td.distribute(&w, &flat, &lo, &SVector::repeat(400.0)).unwrap();
        if method == TdMethod::Qp {
            assert_eq!(r.status, TdStatus::Feasible, "{r:?}");
            assert!(r.feasible && r.residual < 1e-9, "{r:?}");
        } else {
            assert_eq!(r.status, TdStatus::Singular, "{method}");
            assert!(!r.feasible);
        }
    }
}

/// m = n: every method but the barycentric one gives the solution of the square system
/// `W tau = -w` (here from nalgebra's LU, another factorisation), with a fixed and with a
/// run-time cable count alike; the QP says infeasible with a valid certificate when the
/// solution leaves the limits; the barycentric method is refused naming the size.
fn check_square<const N: usize>(model: cdpr_model::RobotModel, x: SVector<f64, N>) {
    use cdpr_kinematics::DynTensionDistribution;
    use cdpr_model::DynRobot;
    use nalgebra::{DMatrix, DVector, Dyn};

    let robot = Robot::<N, N>::new(model.clone()).unwrap();
    let dynamic = DynRobot::<N>::new(model).unwrap();
    let wm = wrench_matrix(&robot, KinematicModel::Point, &x).unwrap();
    let wd = wrench_matrix(&dynamic, KinematicModel::Point, &x).unwrap();
    assert_eq!(wm.as_slice(), wd.as_slice());
    let w = robot.gravity_wrench(&x);
    let truth = DMatrix::from_column_slice(N, N, wm.as_slice())
        .lu()
        .solve(&DVector::from_column_slice((-w).as_slice()))
        .unwrap();
    assert!(truth.iter().all(|t| (2.0..=900.0).contains(t)), "a pose well inside: {truth}");
    let (lo, hi) = (robot.tension_min(), robot.tension_max());
    let (lo_d, hi_d) = (dynamic.tension_min(), dynamic.tension_max());
    for method in TdMethod::ALL {
        if method == TdMethod::Barycentric {
            let err = TensionDistribution::<N, N>::new(method).unwrap_err();
            assert!(matches!(err, KinematicsError::Unsupported { n, m, .. } if n == N && m == N));
            assert!(err.to_string().contains(&format!("n = {N}, m = {N}")), "{err}");
            assert!(DynTensionDistribution::<N>::new_generic(method, Dyn(N)).is_err());
            continue;
        }
        let mut td = TensionDistribution::<N, N>::new(method).unwrap();
        let r = td.distribute(&w, &wm, lo, hi).unwrap();
        assert!(r.feasible && r.status == TdStatus::Feasible, "{method}: {:?}", r.status);
        for i in 0..N {
            assert!((r.tensions[i] - truth[i]).abs() <= 1e-9 * truth.amax(), "{method} cable {i}");
        }
        let mut tdd = DynTensionDistribution::<N>::for_robot(method, &dynamic).unwrap();
        let rd = tdd.distribute(&w, &wd, lo_d, hi_d).unwrap();
        assert_eq!(rd.tensions.as_slice(), r.tensions.as_slice(), "{method}");
        assert_eq!((rd.status, rd.residual), (r.status, r.residual), "{method}");

        // Limits that exclude the solution: the most loaded cable may carry 1 N less.
        let hi_low = SVector::<f64, N>::repeat(truth.max() - 1.0);
        let r = td.distribute(&w, &wm, lo, &hi_low).unwrap();
        assert!(!r.feasible, "{method}");
        assert!(violation(&r.tensions, lo, &hi_low) == 0.0, "{method}: clamped into the limits");
        // The report: the unclamped solution, the cable that leaves its limits, by 1 N.
        let heaviest = truth.argmax().0;
        assert_eq!(r.violating_cable, Some(heaviest), "{method}");
        assert!(
            (r.limit_violation - 1.0).abs() < 1e-9 * truth.amax(),
            "{method}: {}",
            r.limit_violation
        );
        for i in 0..N {
            assert!(
                (r.raw_tensions[i] - truth[i]).abs() <= 1e-9 * truth.amax(),
                "{method} raw {i}"
            );
        }
        if method == TdMethod::Qp {
            assert_eq!(r.status, TdStatus::Infeasible);
            // y^T (-w) > max { y^T W tau : lo <= tau <= hi }, evaluated here.
            let y = r.certificate.expect("a certificate");
            let c = wm.transpose() * y;
            let sup: f64 = (0..N).map(|i| (c[i] * lo[i]).max(c[i] * hi_low[i])).sum();
            assert!(y.dot(&-w) > sup + 1e-9 * (1.0 + sup.abs()), "{} <= {sup}", y.dot(&-w));
        }
        let rd = tdd.distribute(&w, &wd, lo_d, &DVector::from_column_slice(hi_low.as_slice()));
        let rd = rd.unwrap();
        assert_eq!(rd.tensions.as_slice(), r.tensions.as_slice(), "{method}");
        assert_eq!(rd.certificate, r.certificate, "{method}");
    }
}

#[test]
fn square_robots_get_the_solution_of_the_square_system() {
    check_square::<6>(
        crate::common::octahedron6(),
        SVector::<f64, 6>::new(0.05, -0.03, 1.5, 0.02, -0.01, 0.03),
    );
    check_square::<3>(crate::common::tripod3(), SVector::<f64, 3>::new(0.1, -0.05, 1.0));
}

/// The limit check names the first cable at fault, minimum before maximum before their
/// order, and `distribute` refuses what it refuses.
#[test]
fn tension_limits_are_checked_cable_by_cable() {
    use cdpr_kinematics::check_tension_limits;
    assert_eq!(check_tension_limits(&[0.0, 5.0], &[0.0, 5.0]), Ok(()));
    let cases: [(&[f64], &[f64], KinematicsError); 5] = [
        (
            &[10.0, -1.0],
            &[300.0, f64::NAN],
            KinematicsError::InvalidTension { field: "tension_min", cable: 1, value: -1.0 },
        ),
        (
            &[10.0, 10.0],
            &[300.0, f64::INFINITY],
            KinematicsError::InvalidTension {
                field: "tension_max",
                cable: 1,
                value: f64::INFINITY,
            },
        ),
        (
            &[20.0, 10.0],
            &[10.0, -5.0],
            KinematicsError::InvalidLimits { cable: 0, min: 20.0, max: 10.0 },
        ),
        (
            &[10.0, 10.0],
            &[300.0, -5.0],
            KinematicsError::InvalidTension { field: "tension_max", cable: 1, value: -5.0 },
        ),
        (
            &[10.0],
            &[300.0, 300.0],
            KinematicsError::Dimension { field: "tension_max", expected: 1, got: 2 },
        ),
    ];
    for (lo, hi, want) in cases {
        assert_eq!(check_tension_limits(lo, hi), Err(want), "{lo:?} {hi:?}");
    }
    let message = KinematicsError::InvalidTension { field: "tension_min", cable: 2, value: -1.0 };
    assert_eq!(
        message.to_string(),
        "`tension_min[2]` = -1 must be a finite non-negative tension (N)"
    );
}

/// A wrench of 6 spatial components is projected on the motion pattern (the rows of the
/// pattern's coordinates: fx, fy, mz for a planar robot), the pattern's own n are taken as
/// they are, and any other count is refused naming both counts.
#[test]
fn external_wrench_takes_six_components_or_n() {
    use cdpr_kinematics::external_wrench;
    let spatial = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let w = [1.0, -2.0, 3.0, -4.0, 5.0, -6.0];
    assert_eq!(external_wrench(&spatial, &w).unwrap().as_slice(), &w);
    let planar = Robot::<3, 4>::new(presets::planar4()).unwrap();
    assert_eq!(external_wrench(&planar, &w).unwrap().as_slice(), &[1.0, -2.0, -6.0]);
    assert_eq!(external_wrench(&planar, &[1.0, 2.0, 3.0]).unwrap().as_slice(), &[1.0, 2.0, 3.0]);
    assert_eq!(
        external_wrench(&planar, &[1.0; 4]),
        Err(KinematicsError::WrenchComponents { n: 3, got: 4 })
    );
    assert!(matches!(
        external_wrench(&spatial, &[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]),
        Err(KinematicsError::NonFinite { field: "wrench", index: 1, .. })
    ));
}

/// A 1 m cube frame, 8 crossed cables, a 5 cm, 0.3 kg platform (issue 16): at the centre no
/// cable has a moment about y, so W has rank 5 (its moment-y row is zero) while the forces
/// and the other moments, 20 times smaller than the forces, are all there.
fn small_platform() -> (Robot<6, 8>, SVector<f64, 6>) {
    use cdpr_model::{Cable, CableProperties, MotionPattern, Platform, RobotModel, Winch};
    use nalgebra::{Matrix3, Vector3};
    let mut cables = Vec::new();
    for (z, side) in [(1.0, 1.0), (0.0, -1.0)] {
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let anchor = Vector3::new(sx * 0.5, sy * 0.5, z);
            let attachment = Vector3::new(sx * 0.025, -sy * 0.025, side * 0.025);
            cables.push(Cable::new(anchor, attachment, 5.0, 100.0));
        }
    }
    let inertia = 0.3 * 0.05 * 0.05 / 6.0;
    let model = RobotModel {
        name: "small platform".into(),
        motion_pattern: MotionPattern::Spatial,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform {
            mass: 0.3,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::repeat(inertia)),
            shape: None,
        },
        gravity: Vector3::new(0.0, 0.0, -9.81),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    };
    (Robot::new(model).unwrap(), SVector::<f64, 6>::new(0.0, 0.0, 0.5, 0.0, 0.0, 0.0))
}

/// The oracle for the small platform: the QP on the five nonzero rows of W as they are,
/// straight to cdpr-qp (no scaling, no reduction).
fn five_row_qp(
    wm: &W68,
    w: &SVector<f64, 6>,
    lo: &SVector<f64, 8>,
    hi: &SVector<f64, 8>,
) -> SVector<f64, 8> {
    let rows = [0usize, 1, 2, 3, 5];
    let a: Vec<f64> = (0..8).flat_map(|c| rows.iter().map(move |&r| wm[(r, c)])).collect();
    let b: Vec<f64> = rows.iter().map(|&r| -w[r]).collect();
    let mid = (lo + hi) * 0.5;
    let h = SMatrix::<f64, 8, 8>::identity();
    let d = -mid;
    let mut qp = cdpr_qp::EqualityQp::new(8, 5);
    let sol = qp
        .solve(
            h.as_slice(),
            d.as_slice(),
            &a,
            &b,
            lo.as_slice(),
            hi.as_slice(),
            cdpr_qp::WarmStart::Cold,
        )
        .unwrap();
    assert_eq!(sol.status(), cdpr_qp::Status::Optimal);
    SVector::from_column_slice(sol.x())
}

/// Issue 16: the QP method found "singular" on the small platform, although W's rank
/// deficiency there is harmless (gravity has no moment about y). It now removes the
/// dependent row and finds the tensions, checked against the pseudo-inverse closed form
/// (an SVD, when the middle solution is within the limits) and against the QP on the five
/// independent rows (when limits bind).
#[test]
fn the_qp_finds_the_tensions_when_w_has_dependent_rows() {
    let (robot, x) = small_platform();
    let wm = wrench_matrix(&robot, KinematicModel::Point, &x).unwrap();
    assert!((0..8).all(|c| wm[(4, c)].abs() < 1e-15), "no moment about y: {wm}");
    let sv = wm.singular_values();
    assert!(sv.min() < 1e-15 * sv.max(), "rank 5: {sv}");
    let mut td = TensionDistribution::<6, 8>::new(TdMethod::Qp).unwrap();

    // Gravity, limits 5..100 N: the middle solution tau_m - W^+ (w + W tau_m) holds.
    let g = robot.gravity_wrench(&x);
    let (lo, hi) = (*robot.tension_min(), *robot.tension_max());
    let r = td.distribute(&g, &wm, &lo, &hi).unwrap();
    assert_eq!(r.status, TdStatus::Feasible, "{r:?}");
    let mid = (lo + hi) * 0.5;
    let pinv = wm.pseudo_inverse(1e-12).unwrap();
    let closed = mid - pinv * (g + wm * mid);
    assert!(violation(&closed, &lo, &hi) == 0.0);
    assert!((r.tensions - closed).amax() < 1e-9, "{} against {closed}", r.tensions);
    assert!(r.residual < 1e-12, "{}", r.residual);

    // A push along x and a twist about z with tight limits: some tensions at a limit.
    let w = g + SVector::<f64, 6>::new(4.0, -1.0, 0.0, 0.02, 0.0, 0.05);
    let (lo, hi) = (SVector::repeat(2.0), SVector::repeat(6.0));
    let r = td.distribute(&w, &wm, &lo, &hi).unwrap();
    assert_eq!(r.status, TdStatus::Feasible, "{r:?}");
    let oracle = five_row_qp(&wm, &w, &lo, &hi);
    assert!((0..8).any(|i| oracle[i] == lo[i] || oracle[i] == hi[i]), "a limit binds: {oracle}");
    assert!((r.tensions - oracle).amax() < 1e-9, "{} against {oracle}", r.tensions);

    // The same problem with the moment rows scaled by 1e-4 (moments in N m against forces
    // in N about a platform in decimetres): the same tensions.
    let scaled_rows =
        SMatrix::<f64, 6, 6>::from_diagonal(&SVector::from([1.0, 1.0, 1.0, 1e-4, 1e-4, 1e-4]));
    let r = td.distribute(&(scaled_rows * w), &(scaled_rows * wm), &lo, &hi).unwrap();
    assert_eq!(r.status, TdStatus::Feasible, "{r:?}");
    assert!((r.tensions - oracle).amax() < 1e-9, "{} against {oracle}", r.tensions);
}

/// A moment about y, which no cable of the small platform can make: infeasible, and the
/// certificate proves it (`y^T (-w)` beyond the largest `y^T W tau` over the box,
/// computed here cable by cable).
#[test]
fn a_wrench_outside_the_range_of_w_is_infeasible_with_a_certificate() {
    let (robot, x) = small_platform();
    let wm = wrench_matrix(&robot, KinematicModel::Point, &x).unwrap();
    let (lo, hi) = (*robot.tension_min(), *robot.tension_max());
    let w = robot.gravity_wrench(&x) + SVector::<f64, 6>::new(0.0, 0.0, 0.0, 0.0, 0.1, 0.0);
    let mut td = TensionDistribution::<6, 8>::new(TdMethod::Qp).unwrap();
    let r = td.distribute(&w, &wm, &lo, &hi).unwrap();
    assert_eq!(r.status, TdStatus::Infeasible, "{r:?}");
    assert!(!r.feasible);
    let y = r.certificate.expect("a Farkas certificate");
    let c = wm.transpose() * y;
    let best: f64 = (0..8).map(|i| (c[i] * lo[i]).max(c[i] * hi[i])).sum();
    assert!(y.dot(&(-w)) > best + 1e-6 * y.norm(), "{} <= {best}", y.dot(&(-w)));
}
