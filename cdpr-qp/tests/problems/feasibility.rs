//! Problem 3 (feasibility): points and certificates checked independently.

use crate::common::*;
use cdpr_qp::{Feasibility, FeasibilityResult};
use proptest::prelude::*;

fn check_point(a: &[f64], b: &[f64], lo: &[f64], hi: &[f64], x: &[f64]) {
    let (n, p) = (lo.len(), b.len());
    for i in 0..n {
        assert!(x[i] >= lo[i] && x[i] <= hi[i]);
    }
    for k in 0..p {
        let r: f64 = b[k] - (0..n).map(|j| a[j * p + k] * x[j]).sum::<f64>();
        let s: f64 = b[k].abs() + (0..n).map(|j| (a[j * p + k] * x[j]).abs()).sum::<f64>();
        assert!(r.abs() <= 1e-9 * s.max(1.0), "row {k}: residual {r:e}");
    }
}

fn check_certificate(a: &[f64], b: &[f64], lo: &[f64], hi: &[f64], y: &[f64]) {
    let (n, p) = (lo.len(), b.len());
    let mut sup = 0.0;
    for j in 0..n {
        let c: f64 = (0..p).map(|k| a[j * p + k] * y[k]).sum();
        if c.abs() < 1e-12 {
            continue;
        }
        sup += if c > 0.0 { c * hi[j] } else { c * lo[j] };
    }
    let ytb: f64 = y.iter().zip(b).map(|(u, v)| u * v).sum();
    assert!(ytb > sup, "certificate does not separate: y^T b = {ytb}, sup = {sup}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Random wrench-like systems: b from a point in a (possibly shifted)
    /// box, so both outcomes occur; the answer is verified either way.
    #[test]
    fn point_or_certificate(n in 1usize..12, p in 1usize..8, seed in any::<u64>(), shift in 0.0f64..2.0) {
        let mut rng = TestRng::new(seed);
        let a: Vec<f64> = (0..p * n).map(|_| rng.range(-1.0, 1.0)).collect();
        let t: Vec<f64> = (0..n).map(|_| rng.range(0.0, 1.0) + shift).collect();
        let mut b = vec![0.0; p];
        for j in 0..n { for k in 0..p { b[k] += a[j * p + k] * t[j]; } }
        let (lo, hi) = (vec![0.0; n], vec![1.0; n]);
        let mut f = Feasibility::new(n, p);
        match f.check(&a, &b, &lo, &hi).unwrap() {
            FeasibilityResult::Feasible(x) => check_point(&a, &b, &lo, &hi, x),
            FeasibilityResult::Infeasible(c) => {
                prop_assert!(c.gap > 0.0);
                check_certificate(&a, &b, &lo, &hi, c.y);
                // Shift 0 means t itself is a feasible point: never infeasible.
                prop_assert!(shift > 0.0 || t.iter().any(|v| *v > 1.0));
            }
        }
    }

    /// Feasible by construction (point inside the box) with infinite bounds mixed in.
    #[test]
    fn feasible_by_construction(n in 2usize..15, seed in any::<u64>()) {
        let mut rng = TestRng::new(seed);
        let p = 1 + (rng.next_u64() as usize) % (n - 1);
        let a: Vec<f64> = (0..p * n).map(|_| rng.normal()).collect();
        let t: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        let mut b = vec![0.0; p];
        for j in 0..n { for k in 0..p { b[k] += a[j * p + k] * t[j]; } }
        let lo: Vec<f64> = (0..n).map(|j| if j % 4 == 0 { f64::NEG_INFINITY } else { -1.0 }).collect();
        let hi: Vec<f64> = (0..n).map(|j| if j % 3 == 0 { f64::INFINITY } else { 1.0 }).collect();
        let mut f = Feasibility::new(n, p);
        match f.check(&a, &b, &lo, &hi).unwrap() {
            FeasibilityResult::Feasible(x) => check_point(&a, &b, &lo, &hi, x),
            FeasibilityResult::Infeasible(_) => prop_assert!(false, "feasible set reported empty"),
        }
    }
}

#[test]
fn degenerate_and_dependent_rows() {
    // Duplicate rows (consistent): feasible.
    let a = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]; // 2 x 3, rows equal
    let mut f = Feasibility::new(3, 2);
    let r = f.check(&a, &[1.0, 1.0], &[0.0; 3], &[1.0; 3]).unwrap();
    assert!(matches!(r, FeasibilityResult::Feasible(_)));
    // Duplicate rows (inconsistent): infeasible with certificate.
    let r = f.check(&a, &[1.0, 2.0], &[0.0; 3], &[1.0; 3]).unwrap();
    let FeasibilityResult::Infeasible(c) = r else { panic!("expected infeasible") };
    check_certificate(&a, &[1.0, 2.0], &[0.0; 3], &[1.0; 3], c.y);
    // Touching: the only feasible point is a vertex.
    let r = f.check(&a, &[3.0, 3.0], &[0.0; 3], &[1.0; 3]).unwrap();
    let FeasibilityResult::Feasible(x) = r else { panic!("expected feasible") };
    assert_eq!(x, &[1.0, 1.0, 1.0]);
    // Fixed variables.
    let r = f.check(&[1.0, 1.0, 1.0], &[1.5], &[0.5, 0.0, 0.0], &[0.5, 1.0, 0.0]).unwrap();
    let FeasibilityResult::Feasible(x) = r else { panic!() };
    assert_eq!(x, &[0.5, 1.0, 0.0]);
}
