//! Forward triangular solves `L w = v`: with the factor's reciprocal
//! diagonal ([`forward_dinv`], the free block's), and plain
//! ([`solve_lower_in_place`], the Schur complement's).

use crate::Simd;
use crate::kernels::lanes::{Lanes, Pairs, dispatch};

/// Solves `L w = v` in place for the leading `f x f` block of `l`
/// (leading dimension `ld`), multiplying by `dinv[k] = 1 / l_kk`.
pub(crate) fn forward_dinv(
    simd: Simd,
    l: &[f64],
    dinv: &[f64],
    f: usize,
    ld: usize,
    v: &mut [f64],
) {
    dispatch!(simd, |lanes| forward_dinv_lanes(lanes, l, dinv, f, ld, v))
}

#[inline(always)]
pub(crate) fn forward_dinv_lanes<L: Lanes>(
    lanes: L,
    l: &[f64],
    dinv: &[f64],
    f: usize,
    ld: usize,
    v: &mut [f64],
) {
    // Two columns at a time: their two unknowns come from the 2 x 2
    // diagonal block, then one pass updates the rest of `v` with both, each
    // loaded register of `v` taking two multiply-adds per lane.
    let (v, dinv) = (&mut v[..f], &dinv[..f]);
    let mut k = 0;
    while k + 2 <= f {
        let (c0, c1) = (&l[k * ld..k * ld + f], &l[(k + 1) * ld..(k + 1) * ld + f]);
        let w0 = v[k] * dinv[k];
        let w1 = (v[k + 1] - w0 * c0[k + 1]) * dinv[k + 1];
        v[k] = w0;
        v[k + 1] = w1;
        let below = k + 2;
        // By exact chunks of the three equally long vectors: no bounds
        // checks in the loop.
        let mut rows = v[below..].chunks_exact_mut(L::W);
        let (mut a, mut b) = (c0[below..].chunks_exact(L::W), c1[below..].chunks_exact(L::W));
        for ((r, a), b) in (&mut rows).zip(&mut a).zip(&mut b) {
            forward_rows(lanes, r, a, b, w0, w1);
        }
        let (mut r, mut a, mut b) = (rows.into_remainder(), a.remainder(), b.remainder());
        if L::W > 2 && r.len() >= 2 {
            forward_rows(Pairs, r, a, b, w0, w1);
            (r, a, b) = (&mut r[2..], &a[2..], &b[2..]);
        }
        if let (Some(r), Some(a), Some(b)) = (r.first_mut(), a.first(), b.first()) {
            *r -= w0 * a + w1 * b;
        }
        k += 2;
    }
    if k < f {
        v[k] *= dinv[k];
    }
}

/// `rows[..W] -= w0 c0[..W] + w1 c1[..W]`.
#[inline(always)]
fn forward_rows<L: Lanes>(l: L, rows: &mut [f64], c0: &[f64], c1: &[f64], w0: f64, w1: f64) {
    let t = l.load(rows);
    let t = l.mul_sub_from(l.splat(w0), l.load(c0), t);
    let t = l.mul_sub_from(l.splat(w1), l.load(c1), t);
    l.store(t, rows);
}

/// Solves `L w = v` in place (`v` becomes `w`), `L` lower triangular `n x n`.
#[inline]
pub(crate) fn solve_lower_in_place(l: &[f64], n: usize, ld: usize, v: &mut [f64]) {
    let v = &mut v[..n];
    for k in 0..n {
        let col = &l[k * ld + k..k * ld + n];
        let wk = v[k] / col[0];
        v[k] = wk;
        for (t, lk) in v[k + 1..].iter_mut().zip(&col[1..]) {
            *t -= wk * lk;
        }
    }
}

/// The reference for [`forward_dinv`]: column by column, each unknown
/// `w_k = v_k / l_kk` (times `dinv[k]`) taken off the rows below it.
#[cfg(test)]
pub(crate) fn forward_dinv_scalar(l: &[f64], dinv: &[f64], f: usize, ld: usize, v: &mut [f64]) {
    for k in 0..f {
        v[k] *= dinv[k];
        for i in k + 1..f {
            v[i] -= l[k * ld + i] * v[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use alloc::vec::Vec;

    use super::*;
    use crate::kernels::testing::{close, each_lanes, factor_of};

    /// Odd and even sizes, so that the two-column passes meet both endings,
    /// and every mix of full registers, pair and last row below them.
    const SIZES: [usize; 25] =
        [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 23, 24, 25, 31, 32, 33, 50];

    #[test]
    fn forward_matches_scalar() {
        fn check<L: Lanes>(lanes: L) {
            for f in SIZES {
                let ld = f + 3;
                let (l, dinv) = factor_of(f, ld, 40 + f as u64);
                let v: Vec<f64> = (0..f).map(|k| (k as f64 * 0.61).cos()).collect();
                let mut want = v.clone();
                forward_dinv_scalar(&l, &dinv, f, ld, &mut want);
                let mut got = v.clone();
                forward_dinv_lanes(lanes, &l, &dinv, f, ld, &mut got);
                assert!(close(&got, &want, 1e-13), "f {f}: {got:?} vs {want:?}");
            }
        }
        each_lanes!(check);
    }

    #[test]
    fn plain_forward_matches_scalar() {
        for f in SIZES {
            let ld = f + 1;
            let (l, dinv) = factor_of(f, ld, 60 + f as u64);
            let v: Vec<f64> = (0..f).map(|k| 1.0 - (k as f64 * 0.3).sin()).collect();
            let mut want = v.clone();
            forward_dinv_scalar(&l, &dinv, f, ld, &mut want);
            let mut got = v.clone();
            solve_lower_in_place(&l, f, ld, &mut got);
            assert!(close(&got, &want, 1e-13), "f {f}");
        }
    }
}
