//! The paper's block method (appendix, eq. 12-13), the primal-dual active
//! set: same solution wherever it converges, and a documented example where
//! it cycles and falls back.

use crate::common::*;
use cdpr_qp::{BoundState, BoxQp, Method, Settings, Status, WarmStart};
use proptest::prelude::*;

/// The cycling example. `H = B^T B + 0.01 I` for an integer 3 x 3 `B`
/// (`kappa(H)` = 8.5e2, see `kappa_of_example`), `d = (-1, -2, 3)`,
/// `x >= 0`, started with every variable free. The block iteration visits
/// the working sets `{} -> {x0} -> {x0, x1, x2} -> {x2} -> {x0} -> ...`
/// forever: `paper_iteration_cycles` replays it independently of the crate.
/// `H` is not an M-matrix (mixed-sign off-diagonals) and is far from
/// diagonally dominant, which is what the block method needs to converge.
const H: [f64; 9] = [18.01, 13.0, -13.0, 13.0, 10.01, -11.0, -13.0, -11.0, 14.01];
const D: [f64; 3] = [-1.0, -2.0, 3.0];

/// Independent replay of eq. 12-13 with Gaussian elimination: returns the
/// sequence of working sets (bitmask of variables held at 0).
fn replay(h: &[f64], d: &[f64], max: usize) -> Vec<u32> {
    let n = d.len();
    let mut active = 0u32;
    let mut seen = vec![active];
    for _ in 0..max {
        let free: Vec<usize> = (0..n).filter(|i| active & (1 << i) == 0).collect();
        let f = free.len();
        let mut m = vec![0.0; f * f];
        let mut r = vec![0.0; f];
        for (a, &i) in free.iter().enumerate() {
            for (b, &j) in free.iter().enumerate() {
                m[b * f + a] = h[j * n + i];
            }
            r[a] = -d[i];
        }
        let xf = gauss_solve(m, r, f).unwrap();
        let mut x = vec![0.0; n];
        for (a, &i) in free.iter().enumerate() {
            x[i] = xf[a];
        }
        let g: Vec<f64> = matvec(h, n, &x).iter().zip(d).map(|(a, b)| a + b).collect();
        let mut next = 0u32;
        for i in 0..n {
            let held = active & (1 << i) != 0;
            // Saturate violators; keep a held bound only if its gradient is >= 0.
            if (!held && x[i] < 0.0) || (held && g[i] >= 0.0) {
                next |= 1 << i;
            }
        }
        if next == active {
            return seen;
        }
        active = next;
        seen.push(active);
        if seen[..seen.len() - 1].contains(&active) {
            return seen;
        }
    }
    seen
}

#[test]
fn paper_iteration_cycles() {
    let seq = replay(&H, &D, 50);
    let last = *seq.last().unwrap();
    assert!(seq[..seq.len() - 1].contains(&last), "no cycle: {seq:?}");
    eprintln!("working sets (bitmask of held bounds): {seq:?}");
}

#[test]
fn kappa_of_example() {
    let lmax = power_iteration(&H, 3);
    let mut inv = vec![0.0; 9];
    for c in 0..3 {
        let mut e = vec![0.0; 3];
        e[c] = 1.0;
        let col = gauss_solve(H.to_vec(), e, 3).unwrap();
        inv[c * 3..c * 3 + 3].copy_from_slice(&col);
    }
    let kappa = lmax * power_iteration(&inv, 3);
    eprintln!("kappa(H) = {kappa:e}");
    assert!(kappa > 5e2 && kappa < 2e3);
}

#[test]
fn paper_falls_back_and_is_right() {
    let lo = [0.0; 3];
    let hi = [f64::INFINITY; 3];
    let mut qp = BoxQp::with_settings(3, Settings::default().method(Method::PrimalDualActiveSet));
    let sol = qp.solve(&H, &D, &lo, &hi, WarmStart::Active(&[BoundState::Free; 3])).unwrap();
    assert!(sol.fell_back(), "expected the cycling fallback");
    assert_eq!(sol.status(), Status::Optimal);
    let xb = brute_force(&H, &D, &[], &[], &lo, &hi).unwrap();
    assert!(max_abs_diff(sol.x(), &xb) < 1e-12, "{:?} vs {xb:?}", sol.x());
    // The default method on the same problem never needs a fallback.
    let mut qp = BoxQp::new(3);
    let sol = qp.solve(&H, &D, &lo, &hi, WarmStart::Active(&[BoundState::Free; 3])).unwrap();
    assert!(!sol.fell_back());
    assert!(max_abs_diff(sol.x(), &xb) < 1e-12);
}

#[test]
fn paper_converges_on_m_matrix() {
    // Diagonally dominant with non-positive off-diagonals: the block method
    // is monotone there and must not fall back.
    let n = 20;
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        h[i * n + i] = 4.0;
        if i + 1 < n {
            h[(i + 1) * n + i] = -1.0;
            h[i * n + i + 1] = -1.0;
        }
    }
    let d: Vec<f64> = (0..n).map(|i| if i % 3 == 0 { 5.0 } else { -3.0 }).collect();
    let (lo, hi) = (vec![0.0; n], vec![1.0; n]);
    let mut qp = BoxQp::with_settings(n, Settings::default().method(Method::PrimalDualActiveSet));
    let sol = qp.solve(&h, &d, &lo, &hi, WarmStart::Cold).unwrap();
    assert!(!sol.fell_back());
    let x = sol.x().to_vec();
    let mut qp = BoxQp::new(n);
    let x2 = qp.solve(&h, &d, &lo, &hi, WarmStart::Cold).unwrap().x().to_vec();
    assert!(max_abs_diff(&x, &x2) < 1e-12);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Same solution as the default method, whether or not it fell back.
    #[test]
    fn paper_matches_active_set(horizon in 1usize..5, logk in 2.0f64..10.0, seed in any::<u64>()) {
        let mut rng = TestRng::new(seed);
        let (h, d, lo, hi) = cdpr_problem(horizon, 10f64.powf(logk), &mut rng);
        let n = d.len();
        let mut a = BoxQp::new(n);
        let xa = a.solve(&h, &d, &lo, &hi, WarmStart::Cold).unwrap().x().to_vec();
        let mut p = BoxQp::with_settings(n, Settings::default().method(Method::PrimalDualActiveSet));
        let sp = p.solve(&h, &d, &lo, &hi, WarmStart::Cold).unwrap();
        prop_assert_eq!(sp.status(), Status::Optimal);
        let tol = 1e-13 * 10f64.powf(logk) * 400.0;
        prop_assert!(max_abs_diff(sp.x(), &xa) < tol.max(1e-9), "{:e} (fell back: {})", max_abs_diff(sp.x(), &xa), sp.fell_back());
        prop_assert!(kkt_violation(&h, &d, &[], &[], &lo, &hi, sp.x(), &[]) < 1e-10);
    }
}
