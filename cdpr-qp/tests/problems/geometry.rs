//! The tension-distribution QP on cable-robot geometry: random frames and platforms
//! from 1 cm to 2 m, rows of `W` scaled apart, symmetric poses (degenerate vertices of
//! phase 1) and as many cables as degrees of freedom. Every answer is checked against
//! independent truth: the KKT conditions evaluated here, Clarabel's solution, the
//! tensions the right-hand side was built from (m = n), and for an infeasible status
//! the Farkas certificate recomputed here.

use crate::common::*;
use cdpr_qp::{EqualityQp, QpSolver, Status, WarmStart};
use proptest::prelude::*;

/// `W` (6 x m, column-major) of cables from `anchors` to the platform `attachments`
/// with the platform at `position` and R = I: column `[u; b x u]`, `u` the unit vector
/// from the attachment point to the anchor.
fn wrench_matrix(anchors: &[[f64; 3]], attachments: &[[f64; 3]], position: [f64; 3]) -> Vec<f64> {
    let mut w = Vec::with_capacity(6 * anchors.len());
    for (a, b) in anchors.iter().zip(attachments) {
        let l = [a[0] - position[0] - b[0], a[1] - position[1] - b[1], a[2] - position[2] - b[2]];
        let len = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
        let u = [l[0] / len, l[1] / len, l[2] / len];
        w.extend_from_slice(&u);
        w.extend_from_slice(&[
            b[1] * u[2] - b[2] * u[1],
            b[2] * u[0] - b[0] * u[2],
            b[0] * u[1] - b[1] * u[0],
        ]);
    }
    w
}

/// The crossed box robot of the facade's `own_robot_size` example: a frame of half
/// width `half` and height `height`, two drawing points at each corner (`sixteen`; one
/// otherwise), each cable crossing to the platform corner across; platform half extent
/// `s`.
fn crossed_box(half: f64, height: f64, s: f64, sixteen: bool) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let off = 0.125 * half;
    let (mut anchors, mut attachments) = (Vec::new(), Vec::new());
    for (z, side) in [(height, 1.0), (0.0, -1.0)] {
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            anchors.push([sx * (half - off), sy * half, z]);
            attachments.push([sx * s, -sy * s, side * s]);
            if sixteen {
                anchors.push([sx * half, sy * (half - off), z]);
                attachments.push([-sx * s, sy * s, side * s]);
            }
        }
    }
    (anchors, attachments)
}

/// `W t` for column-major `W` (p x n).
fn times(w: &[f64], p: usize, t: &[f64]) -> Vec<f64> {
    let mut b = vec![0.0; p];
    for (j, tj) in t.iter().enumerate() {
        for k in 0..p {
            b[k] += w[j * p + k] * tj;
        }
    }
    b
}

/// Scales row k of `W` (and `b`) by `scale[k]`: the same feasible set and optimum.
fn scale_rows(w: &mut [f64], b: &mut [f64], scale: &[f64]) {
    let p = b.len();
    for (j, col) in w.chunks_mut(p).enumerate() {
        let _ = j;
        for (v, s) in col.iter_mut().zip(scale) {
            *v *= s;
        }
    }
    for (v, s) in b.iter_mut().zip(scale) {
        *v *= s;
    }
}

/// Solves `min 1/2 |tau - mid|^2` s.t. `W tau = b`, `lo <= tau <= hi` and checks the
/// answer: optimal, KKT to rounding (sufficient for this convex problem), no worse
/// than Clarabel's answer, and the same again from a warm start.
/// Returns the tensions.
fn solve_and_check(w: &[f64], b: &[f64], lo: f64, hi: f64, what: &str) -> Vec<f64> {
    let (p, n) = (b.len(), w.len() / b.len());
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        h[i * n + i] = 1.0;
    }
    let d = vec![-(lo + hi) / 2.0; n];
    let (lo, hi) = (vec![lo; n], vec![hi; n]);
    let mut qp = EqualityQp::new(n, p);
    let sol = qp.solve(&h, &d, w, b, &lo, &hi, WarmStart::Cold);
    let sol = sol.unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_eq!(sol.status(), Status::Optimal, "{what}");
    let x = sol.x().to_vec();
    let v = kkt_violation(&h, &d, w, b, &lo, &hi, &x, sol.eq_multipliers());
    assert!(v < 1e-9, "{what}: KKT {v:e}");
    // Clarabel, an interior-point method, is a second opinion: where its answer is
    // feasible (it can lose digits on rows scaled 1e6 apart), ours is no worse.
    let xc = clarabel_solve(&h, &d, w, b, &lo, &hi);
    let xc: Vec<f64> = xc.iter().zip(&lo).zip(&hi).map(|((v, l), u)| v.clamp(*l, *u)).collect();
    let residual =
        max_abs_diff(&times(w, p, &xc), b) / (1.0 + b.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    if residual < 1e-9 {
        let (ours, theirs) = (objective(&h, &d, &x), objective(&h, &d, &xc));
        assert!(
            ours <= theirs + 1e-7 * (1.0 + theirs.abs()),
            "{what}: objective {ours} vs Clarabel {theirs}"
        );
    }
    // A warm start from that answer ends at the same tensions.
    let warm = qp.resolve(WarmStart::Previous).unwrap().x().to_vec();
    assert!(max_abs_diff(&warm, &x) < 1e-9 * hi[0], "{what}: warm");
    x
}

#[test]
fn symmetric_poses_of_crossed_robots_are_solved() {
    // The cases of issue 16: the 16-cable cube at the centre of its 4 m frame, and the
    // 8-cable robot with a 12 cm platform there. Phase 1 ends on a degenerate vertex
    // (a basic tension at its bound); its step is rounding noise that used to block
    // and leave A_F rank deficient ("row 4 is dependent").
    for (s, sixteen) in [(0.25, true), (0.06, false), (0.25, false), (0.01, false), (1.0, true)] {
        let (anchors, attachments) = crossed_box(2.0, 3.0, s, sixteen);
        let w = wrench_matrix(&anchors, &attachments, [0.0, 0.0, 1.2]);
        let b = [0.0, 0.0, 15.0 * 9.81, 0.0, 0.0, 0.0];
        let what = format!("crossed box, platform {s} m, {} cables", anchors.len());
        let tau = solve_and_check(&w, &b, 50.0, 800.0, &what);
        let r = times(&w, 6, &tau);
        assert!(max_abs_diff(&r, &b) < 1e-10, "{what}: residual");
    }
}

#[test]
fn square_systems_are_solved_exactly() {
    // m = n = 6: the only tensions are W^-1 b.
    let (anchors, attachments) = crossed_box(2.0, 3.0, 0.2, false);
    let (anchors, attachments) = (&anchors[1..7], &attachments[1..7]);
    let w = wrench_matrix(anchors, attachments, [0.1, -0.2, 1.4]);
    let t = [300.0, 420.0, 510.0, 260.0, 380.0, 610.0];
    let b = times(&w, 6, &t);
    let tau = solve_and_check(&w, &b, 50.0, 800.0, "m = n");
    assert!(max_abs_diff(&tau, &t) < 1e-9, "{tau:?}");
    // Out of the limits: infeasible, with a certificate checked here.
    let mut qp = EqualityQp::new(6, 6);
    let h: Vec<f64> = (0..36).map(|k| if k % 7 == 0 { 1.0 } else { 0.0 }).collect();
    let sol = qp.solve(&h, &[0.0; 6], &w, &b, &[50.0; 6], &[500.0; 6], WarmStart::Cold).unwrap();
    assert_eq!(sol.status(), Status::Infeasible);
    let y = sol.eq_multipliers();
    let ytb: f64 = y.iter().zip(&b).map(|(u, v)| u * v).sum();
    let sup: f64 = (0..6)
        .map(|j| {
            let c: f64 = (0..6).map(|k| w[j * 6 + k] * y[k]).sum();
            if c > 0.0 { c * 500.0 } else { c * 50.0 }
        })
        .sum();
    assert!(ytb > sup + 1e-6, "y^T b = {ytb} vs sup = {sup}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Random frames (half widths 1 to 3 m), platforms from 1 cm to 2 m, 6 to 12 cables,
    /// rows of W scaled by up to 1e3 either way, with a wrench that tensions within the
    /// limits produce: always optimal, and the optimum of Clarabel.
    #[test]
    fn random_geometries_and_row_scales(
        seed in any::<u64>(),
        log_size in -2.0f64..0.3,
        m in 6usize..=12,
        symmetric in any::<bool>(),
    ) {
        let mut rng = TestRng::new(seed);
        let size = 10f64.powf(log_size);
        let half = rng.range(1.0, 3.0).max(1.5 * size);
        let height = rng.range(2.0, 4.0).max(3.0 * size);
        let (mut anchors, mut attachments) = crossed_box(half, height, size, m > 8);
        if !symmetric {
            for a in &mut anchors {
                for v in a.iter_mut() {
                    *v += rng.range(-0.1, 0.1) * half;
                }
            }
            for b in &mut attachments {
                for v in b.iter_mut() {
                    *v *= rng.range(0.5, 1.0);
                }
            }
        }
        anchors.truncate(m);
        attachments.truncate(m);
        let position = if symmetric {
            [0.0, 0.0, height / 2.0]
        } else {
            [rng.range(-0.2, 0.2) * half, rng.range(-0.2, 0.2) * half, height * rng.range(0.35, 0.65)]
        };
        let mut w = wrench_matrix(&anchors, &attachments, position);
        let (lo, hi) = (rng.range(1.0, 100.0), rng.range(500.0, 2000.0));
        // All tensions equal at a symmetric pose (the degenerate case), random otherwise.
        let level = rng.range(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo));
        let t: Vec<f64> = (0..m)
            .map(|_| if symmetric { level } else { rng.range(lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo)) })
            .collect();
        let mut b = times(&w, 6, &t);
        let scale: Vec<f64> = (0..6).map(|_| 10f64.powf(rng.range(-3.0, 3.0))).collect();
        scale_rows(&mut w, &mut b, &scale);
        let what = format!("{m} cables, platform {size:.3} m, symmetric {symmetric}");
        let tau = solve_and_check(&w, &b, lo, hi, &what);
        if m == 6 {
            prop_assert!(max_abs_diff(&tau, &t) < 1e-6 * hi, "{what}: {tau:?} vs {t:?}");
        }
    }
}

#[test]
fn warm_start_on_a_dependent_working_set_is_repaired() {
    // x0 + x1 + x2 = 1 with the warm point (1, 0, 0) holding all three bounds: no free
    // column at all (A_F has rank 0 < p = 1). The solve frees bounds until A_F has rank
    // p and goes on to the optimum (1/3, 1/3, 1/3) of min 1/2 |x|^2.
    let h = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let mut qp = EqualityQp::new(3, 1);
    qp.set_problem(&h, &[0.0; 3], &[1.0; 3], &[1.0], &[0.0; 3], &[1.0; 3]).unwrap();
    let states =
        [cdpr_qp::BoundState::Upper, cdpr_qp::BoundState::Lower, cdpr_qp::BoundState::Lower];
    let sol = qp.resolve(WarmStart::PrimalActive(&[1.0, 0.0, 0.0], &states)).unwrap();
    assert_eq!(sol.status(), Status::Optimal);
    assert!(max_abs_diff(sol.x(), &[1.0 / 3.0; 3]) < 1e-15, "{:?}", sol.x());
}
