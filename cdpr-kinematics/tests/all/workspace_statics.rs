//! Wrench feasibility, wrench closure and the static metrics against closed forms and
//! independent algorithms.
#![cfg(feature = "std")]

use crate::common::Rng;
use crate::workspace_support::{
    axis_point_mass, interval_method, null_vector, planar_four_cable, suspended_four_cable,
};
use cdpr_kinematics::workspace::{
    Criteria, MetricSelection, RequiredWrench, StaticsSolver, WorkspaceAnalyzer, capacity_margin,
    condition_number,
};
use cdpr_model::{Robot, presets};
use nalgebra::{DMatrix, DVector, SVector, Vector3};

const G: f64 = 9.81;

/// At the centre of the six-axis point mass, `W = [e1, -e1, e2, -e2, e3, -e3]`: a wrench
/// `f` is produced iff `|f_k| <= hi - lo` for each k, the AWS is the cube of half width
/// `hi - lo`, so the capacity margin is `min_k (hi - lo - |f_k|)`, and the tension margin
/// is `hi - lo - max_k |f_k|`.
#[test]
fn point_mass_at_the_centre_matches_the_closed_form() {
    let (lo, hi) = (10.0, 100.0);
    for mass in [5.0, 9.0, 9.5, 12.0] {
        let robot = Robot::<3, 6>::new(axis_point_mass(2.0, mass, lo, hi)).unwrap();
        let analyzer =
            WorkspaceAnalyzer::new(robot, Criteria::static_equilibrium(), MetricSelection::all())
                .unwrap();
        let r = analyzer.evaluate_pose(&SVector::<f64, 3>::zeros()).unwrap();
        let expected = mass * G <= hi - lo;
        assert_eq!(r.wrench_feasible, Some(expected), "mass {mass}");
        assert_eq!(r.inside, expected);
        let margin = hi - lo - mass * G;
        assert!(
            (r.capacity_margin.unwrap() - margin).abs() < 1e-9,
            "{:?} vs {margin}",
            r.capacity_margin
        );
        match r.tension_margin {
            Some(t) => assert!(expected && (t - margin).abs() < 1e-5, "{t} vs {margin}"),
            None => assert!(!expected),
        }
        assert!((r.condition_number.unwrap() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn wrench_box_vertices_at_the_centre_match_the_closed_form() {
    let (lo, hi) = (10.0, 100.0);
    let robot = Robot::<3, 6>::new(axis_point_mass(2.0, 1.0, lo, hi)).unwrap();
    // Box [-c, c]^3 (gravity not included): feasible iff c <= hi - lo = 90.
    for (c, expected) in [(89.0, true), (90.5, false)] {
        let wrench = RequiredWrench::Box { lo: SVector::repeat(-c), hi: SVector::repeat(c) };
        let metrics = MetricSelection { capacity_margin: true, ..Default::default() };
        let analyzer =
            WorkspaceAnalyzer::new(robot.clone(), Criteria::wrench_feasible(wrench), metrics)
                .unwrap();
        let r = analyzer.evaluate_pose(&SVector::zeros()).unwrap();
        assert_eq!(r.wrench_feasible, Some(expected), "c = {c}");
        assert!((r.capacity_margin.unwrap() - (90.0 - c)).abs() < 1e-9);
    }
    // Gravity plus a box in z only: |m g + c| <= 90 with m g = 9.81.
    for (c, expected) in [(80.0, true), (80.5, false)] {
        let wrench = RequiredWrench::GravityPlusBox {
            lo: SVector::<f64, 3>::new(0.0, 0.0, -c),
            hi: SVector::<f64, 3>::new(0.0, 0.0, c),
        };
        let analyzer = WorkspaceAnalyzer::new(
            robot.clone(),
            Criteria::wrench_feasible(wrench),
            MetricSelection::default(),
        )
        .unwrap();
        assert_eq!(analyzer.evaluate_pose(&SVector::zeros()).unwrap().inside, expected, "c = {c}");
    }
}

#[test]
fn box_vertices_cover_every_corner_once() {
    let g = SVector::<f64, 6>::new(0.0, 0.0, -5.0, 0.0, 0.0, 0.0);
    let lo = SVector::<f64, 6>::new(-1.0, -2.0, -3.0, 0.0, -1.0, -1.0);
    let hi = SVector::<f64, 6>::new(1.0, 2.0, 3.0, 0.0, 1.0, 1.0);
    let mut out = Vec::new();
    RequiredWrench::GravityPlusBox { lo, hi }.vertices(&g, &mut out);
    assert_eq!(out.len(), 32); // one flat axis
    for v in &out {
        for k in 0..6 {
            let e = v[k] - g[k];
            assert!(e == lo[k] || e == hi[k]);
        }
    }
    let mut sorted: Vec<Vec<u64>> =
        out.iter().map(|v| v.iter().map(|x| x.to_bits()).collect()).collect();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), 32);
}

/// HRPCable (docs/hrpcable.md#static-check): at (0, 0, 1) with R = I the weight is balanced within
/// [100, 400] N; with [100, 260] N it is at 1.0 m, and not above about 1.3 m.
#[test]
fn hrpcable_heights_match_the_static_check() {
    let pose = |z: f64| SVector::<f64, 6>::new(0.0, 0.0, z, 0.0, 0.0, 0.0);
    let analyzer = |lo: f64, hi: f64| {
        let mut m = presets::hrpcable();
        m.set_tension_limits(lo, hi);
        WorkspaceAnalyzer::new(
            Robot::<6, 8>::new(m).unwrap(),
            Criteria::static_equilibrium(),
            MetricSelection::default(),
        )
        .unwrap()
    };
    let nominal = analyzer(100.0, 400.0);
    assert!(nominal.evaluate_pose(&pose(1.0)).unwrap().inside);
    let reduced = analyzer(100.0, 260.0);
    assert!(reduced.evaluate_pose(&pose(1.0)).unwrap().inside);
    for z in [1.4, 1.5, 1.8, 2.2] {
        assert!(
            !reduced.evaluate_pose(&pose(z)).unwrap().inside,
            "z = {z} should be infeasible at 260 N"
        );
    }
    // The top of the feasible vertical segment above 1.0 m, to 1 cm.
    let mut top = 1.0;
    while reduced.evaluate_pose(&pose(top + 0.01)).unwrap().inside {
        top += 0.01;
    }
    assert!((1.2..=1.35).contains(&top), "top of the reduced-limit workspace at {top} m");
    // At the nominal limits the segment reaches higher.
    assert!(nominal.evaluate_pose(&pose(top + 0.1)).unwrap().inside);
}

/// The capacity margin (hyperplane shifting) and the simplex (problem 3) are independent
/// algorithms: margin >= 0 iff feasible, wherever the margin is not at the boundary.
#[test]
fn capacity_margin_sign_agrees_with_feasibility_on_hrpcable() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let mut solver = StaticsSolver::<6, 8>::new();
    let mut rng = Rng::new(7);
    let (mut inside, mut outside) = (0, 0);
    for _ in 0..400 {
        let x = SVector::<f64, 6>::new(
            rng.range(-3.0, 3.0),
            rng.range(-1.2, 1.2),
            rng.range(0.2, 2.6),
            rng.range(-0.1, 0.1),
            rng.range(-0.1, 0.1),
            rng.range(-0.1, 0.1),
        );
        let w = robot.wrench_matrix(&x);
        let g = robot.gravity_wrench(&x);
        let margin = capacity_margin(&w, robot.tension_min(), robot.tension_max(), &[g]);
        let feasible = solver.balances(&w, &g, robot.tension_min(), robot.tension_max()).unwrap();
        if margin.abs() > 1e-6 {
            assert_eq!(feasible, margin > 0.0, "pose {x:?}: margin {margin}");
        }
        if feasible {
            // The point returned balances the weight within the limits.
            let tau = *solver.last_tensions();
            assert!((w * tau + g).norm() < 1e-8 * (1.0 + g.norm()));
            assert!(tau.iter().all(|&t| (100.0..=400.0).contains(&t)));
            inside += 1;
        } else {
            outside += 1;
        }
    }
    assert!(inside > 20 && outside > 20, "{inside} inside, {outside} outside");
}

/// For m = n + 1 the tensions form a line `tau_p + lambda h`: feasibility is an interval
/// test and wrench closure is "h has all entries of one sign", both computed here with
/// cofactors, independently of the simplex.
fn check_one_redundancy<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    poses: &[SVector<f64, N>],
) -> (usize, usize) {
    let mut solver = StaticsSolver::<N, M>::new();
    let (mut agree_in, mut agree_out) = (0, 0);
    let (lo, hi) = (robot.tension_min()[0], robot.tension_max()[0]);
    for x in poses {
        let w = robot.wrench_matrix(x);
        let g = robot.gravity_wrench(x);
        let wd = DMatrix::from_column_slice(N, M, w.as_slice());
        let f = -DVector::from_column_slice(g.as_slice());
        let Some((l0, l1)) = interval_method(&wd, &f, lo, hi) else { continue };
        let feasible = solver.balances(&w, &g, robot.tension_min(), robot.tension_max()).unwrap();
        if (l1 - l0).abs() > 1e-6 {
            assert_eq!(feasible, l0 <= l1, "pose {x:?}: interval [{l0}, {l1}]");
            if feasible {
                agree_in += 1;
            } else {
                agree_out += 1;
            }
        }
        let h = null_vector(&wd);
        let scale = h.amax();
        let closure_expected = condition_number(&w) < 1e8
            && (h.iter().all(|&v| v > 1e-9 * scale) || h.iter().all(|&v| v < -1e-9 * scale));
        if h.iter().all(|v| v.abs() > 1e-6 * scale) {
            assert_eq!(
                solver.wrench_closure(&w).unwrap(),
                closure_expected,
                "pose {x:?}: h = {h:?}"
            );
        }
    }
    (agree_in, agree_out)
}

#[test]
fn planar_robot_matches_the_interval_method() {
    let robot = Robot::<3, 4>::new(planar_four_cable(2.0, 1.0, 60.0)).unwrap();
    let mut rng = Rng::new(11);
    let poses: Vec<SVector<f64, 3>> = (0..600)
        .map(|_| {
            SVector::<f64, 3>::new(rng.range(-0.9, 0.9), rng.range(-0.9, 0.9), rng.range(-0.6, 0.6))
        })
        .collect();
    let (a, b) = check_one_redundancy(&robot, &poses);
    assert!(a > 30 && b > 30, "{a} feasible, {b} infeasible");
}

#[test]
fn suspended_robot_matches_the_interval_method() {
    let robot = Robot::<3, 4>::new(suspended_four_cable(10.0, 1.0, 100.0)).unwrap();
    let mut rng = Rng::new(5);
    let poses: Vec<SVector<f64, 3>> = (0..600)
        .map(|_| {
            SVector::<f64, 3>::new(rng.range(-2.5, 2.5), rng.range(-2.5, 2.5), rng.range(0.0, 2.9))
        })
        .collect();
    let (a, b) = check_one_redundancy(&robot, &poses);
    assert!(a > 30 && b > 30, "{a} feasible, {b} infeasible");
    // All cables pull upwards: a suspended robot is never in wrench closure.
    let mut solver = StaticsSolver::<3, 4>::new();
    for x in &poses {
        assert!(!solver.wrench_closure(&robot.wrench_matrix(x)).unwrap());
    }
}

#[test]
fn hrpcable_is_in_wrench_closure_at_the_centre_and_not_outside_its_frame() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let analyzer =
        WorkspaceAnalyzer::new(robot, Criteria::wrench_closure(), MetricSelection::default())
            .unwrap();
    let r = analyzer.evaluate_pose(&SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0)).unwrap();
    assert_eq!(r.wrench_closure, Some(true));
    // Beyond the drawing points (x > 4.2 m) every cable pulls towards -x: no closure.
    let r = analyzer.evaluate_pose(&SVector::<f64, 6>::new(5.0, 0.0, 1.0, 0.0, 0.0, 0.0)).unwrap();
    assert_eq!(r.wrench_closure, Some(false));
}

#[test]
fn condition_number_matches_singular_values_of_a_known_matrix() {
    // Off the centre of the six-axis point mass, compare with the eigenvalues of W W^T.
    let robot = Robot::<3, 6>::new(axis_point_mass(2.0, 1.0, 1.0, 10.0)).unwrap();
    let w = robot.wrench_matrix(&SVector::<f64, 3>::new(0.3, -0.4, 0.5));
    let eig = (w * w.transpose()).symmetric_eigenvalues();
    let expected = (eig.max() / eig.min()).sqrt();
    assert!((condition_number(&w) - expected).abs() < 1e-9 * expected);
    // In the anchors' plane all cables of the suspended robot are horizontal: rank 2,
    // an infinite (or huge) condition number, and a margin <= 0 for the weight.
    let flat = Robot::<3, 4>::new(suspended_four_cable(1.0, 1.0, 10.0)).unwrap();
    let x = SVector::<f64, 3>::new(0.3, 0.2, 3.0);
    let w = flat.wrench_matrix(&x);
    assert!(condition_number(&w) > 1e12);
    let g = flat.gravity_wrench(&x);
    assert!(capacity_margin(&w, flat.tension_min(), flat.tension_max(), &[g]) <= 1e-9);
    assert!(
        capacity_margin(&w, flat.tension_min(), flat.tension_max(), &[Vector3::zeros()]) <= 1e-9
    );
}

/// The per-pose membership test allocates nothing once its evaluator exists (the grid's
/// cost is the solver, not the allocator).
#[test]
fn pose_tests_do_not_allocate() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let analyzer = WorkspaceAnalyzer::new(
        robot.clone(),
        Criteria::static_equilibrium(),
        MetricSelection::default(),
    )
    .unwrap();
    let mut ev = analyzer.evaluator();
    let mut solver = StaticsSolver::<6, 8>::new();
    let poses: Vec<SVector<f64, 6>> = (0..50)
        .map(|k| {
            SVector::<f64, 6>::new(
                -3.0 + 0.12 * k as f64,
                0.2,
                0.3 + 0.04 * k as f64,
                0.0,
                0.05,
                0.0,
            )
        })
        .collect();
    ev.evaluate(&poses[0]).unwrap();
    let mut inside = 0;
    let info = allocation_counter::measure(|| {
        for x in &poses {
            inside += ev.evaluate(x).unwrap().inside as usize;
            let w = robot.wrench_matrix(x);
            inside += solver
                .balances(&w, &robot.gravity_wrench(x), robot.tension_min(), robot.tension_max())
                .unwrap() as usize;
            inside += capacity_margin(
                &w,
                robot.tension_min(),
                robot.tension_max(),
                &[robot.gravity_wrench(x)],
            )
            .is_finite() as usize;
        }
    });
    assert_eq!(info.count_total, 0);
    assert!(inside > 0);
}
