//! Problem 2 (box QP with equalities), including the tension-distribution
//! shape `W tau + w = 0`, `tau in [t_min, t_max]`.

use crate::common::*;
use cdpr_qp::{EqualityQp, QpError, QpSolver, Status, WarmStart};
use proptest::prelude::*;

/// A random wrench matrix (6 x 8) and a wrench that some tension in
/// `[100, 400]` (or not, when `infeasible`) produces.
/// `(h, d, a, b, lo, hi)`.
type Problem = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn tension_problem(seed: u64, kappa: f64) -> Problem {
    let mut rng = TestRng::new(seed);
    let (n, p) = (8, 6);
    let a: Vec<f64> = (0..p * n).map(|_| rng.range(-1.0, 1.0)).collect();
    let t: Vec<f64> = (0..n).map(|_| rng.range(120.0, 380.0)).collect();
    let mut b = vec![0.0; p];
    for j in 0..n {
        for k in 0..p {
            b[k] += a[j * p + k] * t[j];
        }
    }
    let h = spd_with_kappa(n, kappa, &mut rng);
    // Minimise distance to 250 N in the H metric: d = -H 250.
    let d: Vec<f64> = matvec(&h, n, &vec![250.0; n]).iter().map(|v| -v).collect();
    (h, d, a, b, vec![100.0; n], vec![400.0; n])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn tension_distribution_matches_brute_force(seed in any::<u64>(), logk in 0.0f64..6.0) {
        let (h, d, a, b, lo, hi) = tension_problem(seed, 10f64.powf(logk));
        let mut qp = EqualityQp::new(8, 6);
        let sol = qp.solve(&h, &d, &a, &b, &lo, &hi, WarmStart::Cold).unwrap();
        prop_assert_eq!(sol.status(), Status::Optimal);
        let v = kkt_violation(&h, &d, &a, &b, &lo, &hi, sol.x(), sol.eq_multipliers());
        prop_assert!(v < 1e-9, "KKT {v:e}");
        let xb = brute_force(&h, &d, &a, &b, &lo, &hi).unwrap();
        let err = max_abs_diff(sol.x(), &xb);
        prop_assert!(err < 1e-7 * 10f64.powf(logk).max(1.0), "max |x - x_bf| = {err:e} N");
    }

    #[test]
    fn random_equality_kkt_and_clarabel(n in 3usize..30, seed in any::<u64>()) {
        let mut rng = TestRng::new(seed);
        let p = 1 + (rng.next_u64() as usize) % (n / 2).max(1);
        let h = spd_with_kappa(n, 1e3, &mut rng);
        let d: Vec<f64> = (0..n).map(|_| rng.range(-5.0, 5.0)).collect();
        let a: Vec<f64> = (0..p * n).map(|_| rng.normal()).collect();
        let x0: Vec<f64> = (0..n).map(|_| rng.range(-0.5, 0.5)).collect();
        let mut b = vec![0.0; p];
        for j in 0..n { for k in 0..p { b[k] += a[j * p + k] * x0[j]; } }
        let (lo, hi) = (vec![-1.0; n], vec![1.0; n]);
        let mut qp = EqualityQp::new(n, p);
        let sol = qp.solve(&h, &d, &a, &b, &lo, &hi, WarmStart::Cold).unwrap();
        prop_assert_eq!(sol.status(), Status::Optimal);
        let v = kkt_violation(&h, &d, &a, &b, &lo, &hi, sol.x(), sol.eq_multipliers());
        prop_assert!(v < 1e-9, "KKT {v:e}");
        let xc = clarabel_solve(&h, &d, &a, &b, &lo, &hi);
        prop_assert!(max_abs_diff(sol.x(), &xc) < 1e-5, "{:e}", max_abs_diff(sol.x(), &xc));
        // Warm re-solve after a change of d gives the cold answer.
        let x_first = sol.x().to_vec();
        let d2: Vec<f64> = d.iter().map(|v| v + 0.1).collect();
        qp.update_d(&d2).unwrap();
        let warm = qp.resolve(WarmStart::Previous).unwrap().x().to_vec();
        let mut cold = EqualityQp::new(n, p);
        let c = cold.solve(&h, &d2, &a, &b, &lo, &hi, WarmStart::Cold).unwrap().x().to_vec();
        prop_assert!(max_abs_diff(&warm, &c) < 1e-9);
        let _ = x_first;
    }
}

#[test]
fn infeasible_tension_is_a_status() {
    let (h, d, a, mut b, lo, hi) = tension_problem(3, 10.0);
    for v in &mut b {
        *v *= 100.0;
    }
    let mut qp = EqualityQp::new(8, 6);
    let sol = qp.solve(&h, &d, &a, &b, &lo, &hi, WarmStart::Cold).unwrap();
    assert_eq!(sol.status(), Status::Infeasible);
    // Check the certificate independently: y^T b > sup_box y^T A x.
    let y = sol.eq_multipliers();
    let mut sup = 0.0;
    for j in 0..8 {
        let c: f64 = (0..6).map(|k| a[j * 6 + k] * y[k]).sum();
        sup += if c > 0.0 { c * hi[j] } else { c * lo[j] };
    }
    let ytb: f64 = y.iter().zip(&b).map(|(u, v)| u * v).sum();
    assert!(ytb > sup + 1e-6, "y^T b = {ytb} vs sup = {sup}");
    assert!(brute_force(&h, &d, &a, &b, &lo, &hi).is_none());
}

#[test]
fn equality_errors() {
    let mut qp = EqualityQp::new(3, 4);
    let h = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let e = qp.solve(&h, &[0.0; 3], &[1.0; 12], &[1.0; 4], &[0.0; 3], &[1.0; 3], WarmStart::Cold);
    assert!(matches!(e, Err(QpError::TooManyEqualities { p: 4, n: 3 })));
    let e = qp.solve(&h, &[0.0; 3], &[1.0; 5], &[1.0; 2], &[0.0; 3], &[1.0; 3], WarmStart::Cold);
    assert!(matches!(e, Err(QpError::Dimension { field: "a", expected: 6, got: 5 })));
    // Two identical rows: rank deficient.
    let e = qp.solve(&h, &[0.0; 3], &[1.0; 6], &[1.0; 2], &[0.0; 3], &[1.0; 3], WarmStart::Cold);
    assert!(matches!(e, Err(QpError::RankDeficient { .. })), "{e:?}");
}

#[test]
fn equality_with_fixed_and_free_variables() {
    let n = 5;
    let mut rng = TestRng::new(5);
    let h = spd_with_kappa(n, 50.0, &mut rng);
    let d = vec![1.0, -2.0, 0.5, 0.0, 3.0];
    let a = vec![1.0, 0.0, 1.0, 1.0, 1.0, -1.0, 1.0, 2.0, 1.0, 0.0]; // 2 x 5
    let b = vec![1.0, 0.5];
    let inf = f64::INFINITY;
    let lo = vec![0.2, -inf, -1.0, -inf, 0.0];
    let hi = vec![0.2, inf, 1.0, 2.0, 0.3];
    let mut qp = EqualityQp::new(n, 2);
    let sol = qp.solve(&h, &d, &a, &b, &lo, &hi, WarmStart::Cold).unwrap();
    assert_eq!(sol.status(), Status::Optimal);
    assert_eq!(sol.x()[0], 0.2);
    let xb = brute_force(&h, &d, &a, &b, &lo, &hi).unwrap();
    assert!(max_abs_diff(sol.x(), &xb) < 1e-10, "{:?} vs {xb:?}", sol.x());
}
