//! Backward triangular solves `L^T z = w`: with the factor's reciprocal
//! diagonal ([`backward_dinv_lanes`], the free block's), and plain
//! ([`solve_upper_in_place`], the Schur complement's).

use wide::f64x2;

use crate::kernels::lanes::{Lanes, Pairs};
use crate::kernels::reduce::dot;

/// Solves `L^T z = w` in place for the leading `f x f` block of `l`
/// (leading dimension `ld`), multiplying by `dinv[k] = 1 / l_kk`; entered
/// through [`dispatch!`](crate::kernels::lanes::dispatch) by
/// [`Factor`](crate::factor::Factor).
#[inline(always)]
pub(crate) fn backward_dinv_lanes<L: Lanes>(
    lanes: L,
    l: &[f64],
    dinv: &[f64],
    f: usize,
    ld: usize,
    w: &mut [f64],
) {
    // Two rows at a time, bottom up: the dot products of columns k - 1
    // and k with the finished part of `w` share its loads, then the
    // 2 x 2 diagonal block gives the two unknowns. The two unknowns of
    // the step before enter the dot products last: the vector part over
    // the older ones does not wait for them, so each step's dependency
    // chain is a few scalar operations, not a whole dot product.
    let (w, dinv) = (&mut w[..f], &dinv[..f]);
    let mut k = f;
    if k % 2 == 1 {
        k -= 1;
        w[k] *= dinv[k];
    }
    while k >= 2 {
        let (hi, lo) = (k - 1, k - 2);
        let (c0, c1) = (&l[lo * ld..lo * ld + f], &l[hi * ld..hi * ld + f]);
        let older = (k + 2).min(f);
        // By exact chunks of the three equally long vectors: no bounds
        // checks in the loop.
        let mut done = w[older..].chunks_exact(L::W);
        let (mut a, mut b) = (c0[older..].chunks_exact(L::W), c1[older..].chunks_exact(L::W));
        let mut s = [lanes.zero(); 2];
        let mut s2 = [f64x2::ZERO; 2];
        for ((t, a), b) in (&mut done).zip(&mut a).zip(&mut b) {
            backward_rows(lanes, t, a, b, &mut s);
        }
        let (mut t, mut a, mut b) = (done.remainder(), a.remainder(), b.remainder());
        if L::W > 2 && t.len() >= 2 {
            backward_rows(Pairs, t, a, b, &mut s2);
            (t, a, b) = (&t[2..], &a[2..], &b[2..]);
        }
        let mut d0 = lanes.sum(s[0]) + Pairs.sum(s2[0]);
        let mut d1 = lanes.sum(s[1]) + Pairs.sum(s2[1]);
        if let (Some(t), Some(a), Some(b)) = (t.first(), a.first(), b.first()) {
            d0 += a * t;
            d1 += b * t;
        }
        // Row k + 1 was found before row k in the step before.
        for r in (k..older).rev() {
            d0 += c0[r] * w[r];
            d1 += c1[r] * w[r];
        }
        let w_hi = (w[hi] - d1) * dinv[hi];
        w[hi] = w_hi;
        w[lo] = (w[lo] - d0 - c0[hi] * w_hi) * dinv[lo];
        k -= 2;
    }
}

/// `(s0, s1) += (c0[..W], c1[..W]) * w[..W]`, lane by lane.
#[inline(always)]
fn backward_rows<L: Lanes>(l: L, w: &[f64], c0: &[f64], c1: &[f64], s: &mut [L::V; 2]) {
    let t = l.load(w);
    s[0] = l.mul_add(l.load(c0), t, s[0]);
    s[1] = l.mul_add(l.load(c1), t, s[1]);
}

/// Solves `L^T z = w` in place.
#[inline]
pub(crate) fn solve_upper_in_place(l: &[f64], n: usize, ld: usize, w: &mut [f64]) {
    let w = &mut w[..n];
    for k in (0..n).rev() {
        let col = &l[k * ld + k..k * ld + n];
        let dot = dot(&col[1..], &w[k + 1..]);
        w[k] = (w[k] - dot) / col[0];
    }
}

/// The reference for [`backward_dinv_lanes`]: bottom up, each unknown its row of
/// `w` less the dot product of its column with the unknowns below, times
/// `dinv[k]`.
#[cfg(test)]
pub(crate) fn backward_dinv_scalar(l: &[f64], dinv: &[f64], f: usize, ld: usize, w: &mut [f64]) {
    for k in (0..f).rev() {
        let mut t = w[k];
        for i in k + 1..f {
            t -= l[k * ld + i] * w[i];
        }
        w[k] = t * dinv[k];
    }
}

#[cfg(test)]
mod tests {
    use alloc::vec::Vec;

    use super::*;
    use crate::kernels::testing::{close, each_lanes, factor_of};

    /// Odd and even sizes, so that the two-row steps meet both endings, and
    /// every mix of full registers, pair and last row in the dot products.
    const SIZES: [usize; 25] =
        [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 23, 24, 25, 31, 32, 33, 50];

    #[test]
    fn backward_matches_scalar() {
        fn check<L: Lanes>(lanes: L) {
            for f in SIZES {
                let ld = f + 3;
                let (l, dinv) = factor_of(f, ld, 80 + f as u64);
                let w: Vec<f64> = (0..f).map(|k| (k as f64 * 0.43).sin() - 0.2).collect();
                let mut want = w.clone();
                backward_dinv_scalar(&l, &dinv, f, ld, &mut want);
                let mut got = w.clone();
                backward_dinv_lanes(lanes, &l, &dinv, f, ld, &mut got);
                assert!(close(&got, &want, 1e-13), "f {f}: {got:?} vs {want:?}");
            }
        }
        each_lanes!(check);
    }

    #[test]
    fn plain_backward_matches_scalar() {
        for f in SIZES {
            let ld = f + 1;
            let (l, dinv) = factor_of(f, ld, 90 + f as u64);
            let w: Vec<f64> = (0..f).map(|k| 0.5 + (k as f64 * 0.7).cos()).collect();
            let mut want = w.clone();
            backward_dinv_scalar(&l, &dinv, f, ld, &mut want);
            let mut got = w.clone();
            solve_upper_in_place(&l, f, ld, &mut got);
            assert!(close(&got, &want, 1e-13), "f {f}");
        }
    }
}
