//! Problem 1 (box QP): property tests against independent oracles and the
//! degenerate cases.

use crate::common::*;
use cdpr_qp::{BoundState, BoxQp, Method, QpError, QpSolver, Settings, Status, WarmStart};
use proptest::prelude::*;

const INF: f64 = f64::INFINITY;

fn random_bounds(n: usize, rng: &mut TestRng) -> (Vec<f64>, Vec<f64>) {
    let mut lo = Vec::with_capacity(n);
    let mut hi = Vec::with_capacity(n);
    for _ in 0..n {
        let c = rng.range(-1.0, 1.0);
        let w = rng.range(0.1, 2.0);
        let kind = rng.next_u64() % 10;
        let (l, h) = match kind {
            0 => (-INF, c + w),
            1 => (c - w, INF),
            2 => (-INF, INF),
            3 => (c, c),
            _ => (c - w, c + w),
        };
        lo.push(l);
        hi.push(h);
    }
    (lo, hi)
}

fn random_problem(n: usize, kappa: f64, seed: u64) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut rng = TestRng::new(seed);
    let h = spd_with_kappa(n, kappa, &mut rng);
    // Scale d with H so that the unconstrained minimiser is O(1).
    let x0: Vec<f64> = (0..n).map(|_| rng.range(-3.0, 3.0)).collect();
    let d: Vec<f64> = matvec(&h, n, &x0).iter().map(|v| -v).collect();
    let (lo, hi) = random_bounds(n, &mut rng);
    (h, d, lo, hi)
}

fn solve_cold(h: &[f64], d: &[f64], lo: &[f64], hi: &[f64]) -> (Vec<f64>, cdpr_qp::Solution) {
    let mut qp = BoxQp::new(d.len());
    let sol = qp.solve(h, d, lo, hi, WarmStart::Cold).unwrap().clone();
    (sol.x().to_vec(), sol)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// KKT holds at rounding-level tolerance, for kappa up to 1e12.
    #[test]
    fn kkt_random_spd(n in 1usize..40, logk in 0.0f64..12.0, seed in any::<u64>()) {
        let (h, d, lo, hi) = random_problem(n, 10f64.powf(logk), seed);
        let (x, sol) = solve_cold(&h, &d, &lo, &hi);
        prop_assert_eq!(sol.status(), Status::Optimal);
        let v = kkt_violation(&h, &d, &[], &[], &lo, &hi, &x, &[]);
        prop_assert!(v < 1e-10, "relative KKT violation {v:e}");
        prop_assert!(sol.kkt().dual_sign == 0.0 || sol.kkt().dual_sign < 1e-9);
        prop_assert!(sol.kkt().feasibility == 0.0);
    }

    /// The reported certificate is what an independent computation from the
    /// returned point, multipliers and working set gives (the measures on
    /// the bounds exactly, the gradient's to its rounding).
    #[test]
    fn certificate_matches_recomputation(n in 1usize..30, logk in 0.0f64..8.0, seed in any::<u64>()) {
        let (h, d, lo, hi) = random_problem(n, 10f64.powf(logk), seed);
        let (x, sol) = solve_cold(&h, &d, &lo, &hi);
        let (z, active) = (sol.multipliers(), sol.active());
        let hx = matvec(&h, n, &x);
        let mut want = cdpr_qp::Kkt::default();
        let (mut scale, mut obj) = (0.0f64, 0.0);
        for i in 0..n {
            let g = hx[i] + d[i];
            scale = scale.max((0..n).map(|j| (h[j * n + i] * x[j]).abs()).sum::<f64>() + d[i].abs());
            want.stationarity = want.stationarity.max((g - z[i]).abs());
            want.feasibility = want.feasibility.max(lo[i] - x[i]).max(x[i] - hi[i]);
            let comp = if z[i] > 0.0 {
                z[i] * (x[i] - lo[i])
            } else if z[i] < 0.0 {
                -z[i] * (hi[i] - x[i])
            } else {
                0.0
            };
            want.complementarity = want.complementarity.max(comp);
            let wrong = match active[i] {
                BoundState::Lower => -z[i],
                BoundState::Upper => z[i],
                _ => 0.0,
            };
            want.dual_sign = want.dual_sign.max(wrong);
            obj += 0.5 * x[i] * hx[i] + d[i] * x[i];
        }
        let got = sol.kkt();
        let tol = 1e-12 * (1.0 + scale);
        prop_assert!((got.stationarity - want.stationarity).abs() <= tol, "{got:?} vs {want:?}");
        prop_assert_eq!(got.feasibility, want.feasibility);
        prop_assert_eq!(got.complementarity, want.complementarity);
        prop_assert_eq!(got.dual_sign, want.dual_sign);
        let fx = sol.objective();
        prop_assert!((fx - obj).abs() <= tol * (1.0 + x.iter().fold(0.0f64, |m, v| m.max(v.abs()))));
    }

    /// CDPR-shaped MPC Hessians, kappa 1e2 .. 1e10, bounds [100, 400].
    #[test]
    fn kkt_cdpr_hessians(horizon in 1usize..6, logk in 2.0f64..10.0, seed in any::<u64>()) {
        let mut rng = TestRng::new(seed);
        let (h, d, lo, hi) = cdpr_problem(horizon, 10f64.powf(logk), &mut rng);
        let (x, sol) = solve_cold(&h, &d, &lo, &hi);
        prop_assert_eq!(sol.status(), Status::Optimal);
        let v = kkt_violation(&h, &d, &[], &[], &lo, &hi, &x, &[]);
        prop_assert!(v < 1e-10, "relative KKT violation {v:e}");
        // No random feasible point is better.
        let fx = objective(&h, &d, &x);
        for _ in 0..200 {
            let z: Vec<f64> = (0..d.len()).map(|_| rng.range(100.0, 400.0)).collect();
            prop_assert!(fx <= objective(&h, &d, &z) + 1e-9 * fx.abs());
        }
    }

    /// The objective is no higher than at random feasible points, including
    /// points near the solution.
    #[test]
    fn objective_beats_random_points(n in 1usize..20, logk in 0.0f64..8.0, seed in any::<u64>()) {
        let (h, d, lo, hi) = random_problem(n, 10f64.powf(logk), seed);
        let (x, _) = solve_cold(&h, &d, &lo, &hi);
        let fx = objective(&h, &d, &x);
        let mut rng = TestRng::new(seed.wrapping_add(1));
        for k in 0..300 {
            let z: Vec<f64> = (0..n)
                .map(|i| {
                    let (l, u) = (lo[i].max(x[i] - 3.0), hi[i].min(x[i] + 3.0));
                    if k % 2 == 0 { rng.range(l, u) } else { (x[i] + rng.range(-1e-3, 1e-3)).clamp(lo[i], hi[i]) }
                })
                .collect();
            let fz = objective(&h, &d, &z);
            prop_assert!(fx <= fz + 1e-12 * (1.0 + fx.abs()), "f(x) = {fx} > f(z) = {fz}");
        }
    }

    /// For n <= 8, agreement with brute-force enumeration of all 3^n working sets.
    #[test]
    fn brute_force_agrees(n in 1usize..=8, logk in 0.0f64..6.0, seed in any::<u64>()) {
        let (h, d, lo, hi) = random_problem(n, 10f64.powf(logk), seed);
        let (x, _) = solve_cold(&h, &d, &lo, &hi);
        let xb = brute_force(&h, &d, &[], &[], &lo, &hi).unwrap();
        let err = max_abs_diff(&x, &xb);
        prop_assert!(err < 1e-8 * 10f64.powf(logk).max(1.0), "max |x - x_bf| = {err:e}");
    }

    /// Warm starts (previous solution after a perturbation of d, a primal
    /// point, an active set) give the cold-start solution.
    #[test]
    fn warm_equals_cold(horizon in 1usize..5, logk in 2.0f64..8.0, seed in any::<u64>()) {
        let mut rng = TestRng::new(seed);
        let (h, d, lo, hi) = cdpr_problem(horizon, 10f64.powf(logk), &mut rng);
        let n = d.len();
        let mut qp = BoxQp::new(n);
        qp.solve(&h, &d, &lo, &hi, WarmStart::Cold).unwrap();
        let prev_active = qp.solution().active().to_vec();
        let d2: Vec<f64> = d.iter().map(|v| v * (1.0 + 0.05 * rng.range(-1.0, 1.0))).collect();
        qp.update_d(&d2).unwrap();
        let warm = qp.resolve(WarmStart::Previous).unwrap().x().to_vec();
        let cold = solve_cold(&h, &d2, &lo, &hi).0;
        let tol = 1e-12 * 10f64.powf(logk) * 400.0;
        prop_assert!(max_abs_diff(&warm, &cold) < tol, "{:e}", max_abs_diff(&warm, &cold));
        let from_active = qp.resolve(WarmStart::Active(&prev_active)).unwrap().x().to_vec();
        prop_assert!(max_abs_diff(&from_active, &cold) < tol);
        let mid = vec![250.0; n];
        let from_point = qp.resolve(WarmStart::Primal(&mid)).unwrap().x().to_vec();
        prop_assert!(max_abs_diff(&from_point, &cold) < tol);
    }

    /// A warm start with any states and values (states naming a missing
    /// bound, `Fixed` on a variable that is not fixed, `Lower`/`Upper`
    /// where `lo == hi`, values outside the bounds, NaN and infinities) is
    /// repaired and gives the cold-start solution, with a consistent final
    /// working set.
    #[test]
    fn arbitrary_warm_starts_are_repaired(n in 1usize..25, seed in any::<u64>()) {
        let (h, d, lo, hi) = random_problem(n, 1e4, seed);
        let mut rng = TestRng::new(seed ^ 0x5eed);
        let states = [BoundState::Free, BoundState::Lower, BoundState::Upper, BoundState::Fixed];
        let st: Vec<BoundState> = (0..n).map(|_| states[(rng.next_u64() % 4) as usize]).collect();
        let x0: Vec<f64> = (0..n)
            .map(|_| match rng.next_u64() % 6 {
                0 => f64::NAN,
                1 => INF,
                2 => -INF,
                _ => rng.range(-5.0, 5.0),
            })
            .collect();
        let cold = solve_cold(&h, &d, &lo, &hi).0;
        let mut qp = BoxQp::new(n);
        for warm in [WarmStart::PrimalActive(&x0, &st), WarmStart::Active(&st), WarmStart::Primal(&x0)] {
            let sol = qp.solve(&h, &d, &lo, &hi, warm).unwrap();
            prop_assert_eq!(sol.status(), Status::Optimal);
            prop_assert!(max_abs_diff(sol.x(), &cold) < 1e-8, "{:e}", max_abs_diff(sol.x(), &cold));
            for i in 0..n {
                let (x, a) = (sol.x()[i], sol.active()[i]);
                prop_assert!(lo[i] <= x && x <= hi[i]);
                match a {
                    BoundState::Fixed => prop_assert!(lo[i] == hi[i]),
                    BoundState::Lower => prop_assert!(x == lo[i] && lo[i] < hi[i]),
                    BoundState::Upper => prop_assert!(x == hi[i] && lo[i] < hi[i]),
                    BoundState::Free => prop_assert!(lo[i] < hi[i]),
                }
            }
        }
    }

    /// Re-solving after update_h (a different H) matches a fresh solver.
    #[test]
    fn update_h_matches_fresh(n in 2usize..30, seed in any::<u64>()) {
        let (h, d, lo, hi) = random_problem(n, 1e4, seed);
        let (h2, _, _, _) = random_problem(n, 1e3, seed ^ 0xabc);
        let mut qp = BoxQp::new(n + 5);
        qp.solve(&h, &d, &lo, &hi, WarmStart::Cold).unwrap();
        qp.update_h(&h2).unwrap();
        let x = qp.resolve(WarmStart::Previous).unwrap().x().to_vec();
        let fresh = solve_cold(&h2, &d, &lo, &hi).0;
        prop_assert!(max_abs_diff(&x, &fresh) < 1e-9);
    }
}

#[test]
fn all_bounds_active() {
    // Unconstrained minimiser far below every lower bound.
    let mut rng = TestRng::new(7);
    let n = 6;
    let h = spd_with_kappa(n, 10.0, &mut rng);
    let d = vec![100.0; n];
    let (lo, hi) = (vec![1.0; n], vec![2.0; n]);
    let (x, sol) = solve_cold(&h, &d, &lo, &hi);
    assert_eq!(x, lo);
    assert!(sol.active().iter().all(|s| *s == BoundState::Lower));
    assert!(sol.multipliers().iter().all(|z| *z > 0.0));
}

#[test]
fn no_bound_active() {
    let mut rng = TestRng::new(8);
    let n = 10;
    let h = spd_with_kappa(n, 1e3, &mut rng);
    let x0: Vec<f64> = (0..n).map(|i| i as f64 * 0.1).collect();
    let d: Vec<f64> = matvec(&h, n, &x0).iter().map(|v| -v).collect();
    let (x, sol) = solve_cold(&h, &d, &vec![-10.0; n], &vec![10.0; n]);
    assert!(max_abs_diff(&x, &x0) < 1e-12);
    assert_eq!(sol.active_indices().count(), 0);
}

#[test]
fn fixed_variables() {
    let mut rng = TestRng::new(9);
    let n = 5;
    let h = spd_with_kappa(n, 100.0, &mut rng);
    let d = vec![1.0, -1.0, 2.0, -2.0, 0.5];
    let lo = vec![0.3, -1.0, -1.0, 0.7, -1.0];
    let hi = vec![0.3, 1.0, 1.0, 0.7, 1.0];
    let (x, sol) = solve_cold(&h, &d, &lo, &hi);
    assert_eq!(x[0], 0.3);
    assert_eq!(x[3], 0.7);
    assert_eq!(sol.active()[0], BoundState::Fixed);
    let xb = brute_force(&h, &d, &[], &[], &lo, &hi).unwrap();
    assert!(max_abs_diff(&x, &xb) < 1e-10);
}

#[test]
fn empty_problem() {
    // n = 0 (a solver of capacity 0, and one of capacity 3 given no variables): an
    // optimal empty answer, with the other methods and a warm re-solve too.
    for (capacity, method) in
        [(0, Method::ActiveSet), (3, Method::ActiveSet), (0, Method::PrimalDualActiveSet)]
    {
        let mut qp = BoxQp::with_settings(capacity, Settings::default().method(method));
        let sol = qp.solve(&[], &[], &[], &[], WarmStart::Cold).unwrap();
        assert_eq!(sol.status(), Status::Optimal);
        assert!(sol.x().is_empty());
        assert_eq!(qp.resolve(WarmStart::Previous).unwrap().status(), Status::Optimal);
    }
}

#[test]
fn infinite_bounds_and_n_equals_one() {
    let (x, sol) = solve_cold(&[2.0], &[-4.0], &[-INF], &[INF]);
    assert_eq!(x, vec![2.0]);
    assert_eq!(sol.status(), Status::Optimal);
    let (x, _) = solve_cold(&[2.0], &[-4.0], &[-INF], &[1.5]);
    assert_eq!(x, vec![1.5]);
    let (x, _) = solve_cold(&[2.0], &[4.0], &[-1.0], &[INF]);
    assert_eq!(x, vec![-1.0]);
}

#[test]
fn duplicate_columns() {
    // H = B^T B + eps I with two identical columns of B: nearly singular pair.
    let b = [1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 0.0, 1.0, -1.0]; // 3 x 3, columns 0 and 1 equal
    let n = 3;
    let mut h = atb(&b, &b, 3, n, n);
    for i in 0..n {
        h[i * n + i] += 1e-6;
    }
    let d = vec![-1.0, -1.0, 0.5];
    let (lo, hi) = (vec![0.0; n], vec![0.2, 10.0, 10.0]);
    let (x, _) = solve_cold(&h, &d, &lo, &hi);
    let xb = brute_force(&h, &d, &[], &[], &lo, &hi).unwrap();
    assert!(max_abs_diff(&x, &xb) < 1e-6, "{x:?} vs {xb:?}");
    assert!(kkt_violation(&h, &d, &[], &[], &lo, &hi, &x, &[]) < 1e-10);
}

#[test]
fn unbounded_direction_stopped_by_bounds() {
    // Nearly flat direction (1, -1) with kappa 1e12; the box stops it.
    let eps = 1e-12;
    let h = [1.0 + eps, 1.0 - eps, 1.0 - eps, 1.0 + eps];
    let d = [-1.0, 1.0];
    let (lo, hi) = ([-5.0, -5.0], [5.0, 5.0]);
    let (x, sol) = solve_cold(&h, &d, &lo, &hi);
    assert_eq!(sol.status(), Status::Optimal);
    assert_eq!(x, vec![5.0, -5.0]);
    assert!(kkt_violation(&h, &d, &[], &[], &lo, &hi, &x, &[]) < 1e-12);
}

#[test]
fn typed_errors() {
    let mut qp = BoxQp::new(2);
    let e = qp.solve(&[1.0, 0.0, 0.0], &[0.0, 0.0], &[0.0; 2], &[1.0; 2], WarmStart::Cold);
    assert!(matches!(e, Err(QpError::Dimension { field: "h", expected: 4, got: 3 })));
    let e =
        qp.solve(&[1.0, 0.0, 0.0, 1.0], &[0.0, f64::NAN], &[0.0; 2], &[1.0; 2], WarmStart::Cold);
    assert!(matches!(e, Err(QpError::NonFinite { field: "d", index: 1, .. })));
    let e = qp.solve(&[1.0, 0.0, 0.0, 1.0], &[0.0; 2], &[0.0, 2.0], &[1.0; 2], WarmStart::Cold);
    assert!(matches!(e, Err(QpError::CrossedBounds { index: 1, .. })));
    let e = qp.solve(&[1.0, 0.0, 0.0, 1.0], &[0.0; 2], &[INF, 0.0], &[INF; 2], WarmStart::Cold);
    assert!(matches!(e, Err(QpError::NonFinite { field: "lo", index: 0, .. })));
    let e = qp.solve(&[1.0, 2.0, 2.0, 1.0], &[-1.0; 2], &[-INF; 2], &[INF; 2], WarmStart::Cold);
    assert!(matches!(e, Err(QpError::NotPositiveDefinite { .. })), "{e:?}");
    // Only the lower triangle is read: the upper one may hold anything.
    let a = qp
        .solve(&[2.0, 0.5, f64::NAN, 1.0], &[-1.0; 2], &[-INF; 2], &[INF; 2], WarmStart::Cold)
        .unwrap()
        .x()
        .to_vec();
    let b = qp
        .solve(&[2.0, 0.5, 0.5, 1.0], &[-1.0; 2], &[-INF; 2], &[INF; 2], WarmStart::Cold)
        .unwrap()
        .x()
        .to_vec();
    assert_eq!(a, b);
    assert!(matches!(
        cdpr_qp::check_symmetric(&[1.0, 0.5, 0.0, 1.0], 2),
        Err(QpError::NotSymmetric { row: 1, col: 0, .. })
    ));
    let e = qp.solve(&[1.0; 9], &[0.0; 3], &[0.0; 3], &[1.0; 3], WarmStart::Cold);
    assert!(matches!(e, Err(QpError::Capacity { what: "n", got: 3, capacity: 2 })));
    // The message names the field.
    let msg =
        QpError::NonFinite { field: "d", index: 1, value: f64::NAN, bound: false }.to_string();
    assert!(msg.contains("d[1]"), "{msg}");
}

#[test]
fn max_iterations_keeps_x_feasible() {
    let mut rng = TestRng::new(11);
    let (h, d, lo, hi) = cdpr_problem(4, 1e6, &mut rng);
    let mut qp = BoxQp::with_settings(d.len(), Settings::default().max_iter(2));
    let sol = qp.solve(&h, &d, &lo, &hi, WarmStart::Cold).unwrap();
    assert_eq!(sol.status(), Status::MaxIterations);
    assert!(sol.x().iter().all(|&v| (100.0..=400.0).contains(&v)));
    assert_eq!(sol.kkt().feasibility, 0.0);
    // A full solve does better.
    let full = solve_cold(&h, &d, &lo, &hi).1;
    assert!(full.objective() <= sol.objective());
}

#[test]
fn smaller_problem_than_capacity_and_factor_reuse() {
    let mut rng = TestRng::new(12);
    let (h, d, lo, hi) = cdpr_problem(2, 1e6, &mut rng);
    let mut qp = BoxQp::new(40);
    let a = qp.solve(&h, &d, &lo, &hi, WarmStart::Cold).unwrap().x().to_vec();
    // Same H again (factor kept), different d, then back.
    let d2: Vec<f64> = d.iter().map(|v| v * 0.9).collect();
    qp.solve(&h, &d2, &lo, &hi, WarmStart::Previous).unwrap();
    let b = qp.solve(&h, &d, &lo, &hi, WarmStart::Previous).unwrap().x().to_vec();
    assert!(max_abs_diff(&a, &b) < 1e-9);
}

#[test]
fn clarabel_oracle_box() {
    for seed in 0..30u64 {
        let n = 2 + (seed as usize % 25);
        let (h, d, lo, hi) = random_problem(n, 1e3, seed);
        let (x, _) = solve_cold(&h, &d, &lo, &hi);
        let xc = clarabel_solve(&h, &d, &[], &[], &lo, &hi);
        let err = max_abs_diff(&x, &xc);
        assert!(err < 1e-6, "seed {seed}: max |x - x_clarabel| = {err:e}");
    }
    for seed in 0..10u64 {
        let mut rng = TestRng::new(seed);
        let (h, d, lo, hi) = cdpr_problem(3, 1e3, &mut rng);
        let (x, _) = solve_cold(&h, &d, &lo, &hi);
        let xc = clarabel_solve(&h, &d, &[], &[], &lo, &hi);
        let err = max_abs_diff(&x, &xc);
        // Clarabel stops at its gap tolerance, which on these Hessians is
        // worth about 1e-4 N; the exact solution must be at least as good.
        let xcc: Vec<f64> = xc.iter().map(|v| v.clamp(100.0, 400.0)).collect();
        assert!(
            objective(&h, &d, &x) <= objective(&h, &d, &xcc) + 1e-12 * objective(&h, &d, &x).abs()
        );
        assert!(err < 1e-3, "cdpr seed {seed}: max |x - x_clarabel| = {err:e} N");
    }
}
