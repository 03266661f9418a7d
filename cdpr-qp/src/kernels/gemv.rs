//! The product with `H`, `y = d + H x`.

use crate::Simd;
use crate::kernels::lanes::{Lanes, Pairs, dispatch};
use crate::kernels::pieces;

/// `y = d + H x` for a full (mirrored) column-major `n x n` `H`.
///
/// Rows in blocks of six, four, two and one registers (then a pair and a
/// last row), each block held in registers while the columns stream past;
/// even and odd columns go to separate accumulators, so that consecutive
/// multiply-adds do not wait on each other. Six registers (twelve
/// accumulators) still leave room for the two broadcasts, and the fewer
/// blocks, the fewer times each entry of `x` is broadcast.
pub(crate) fn gemv(simd: Simd, h: &[f64], n: usize, x: &[f64], d: &[f64], y: &mut [f64]) {
    dispatch!(simd, |l| gemv_lanes(l, h, n, x, d, y))
}

#[inline(always)]
pub(crate) fn gemv_lanes<L: Lanes>(l: L, h: &[f64], n: usize, x: &[f64], d: &[f64], y: &mut [f64]) {
    let (h, x, d, y) = (&h[..n * n], &x[..n], &d[..n], &mut y[..n]);
    let w = L::W;
    let mut r = 0;
    while r + 6 * w <= n {
        gemv_block::<L, 6>(l, (h, n, x, d), y, r);
        r += 6 * w;
    }
    if r + 4 * w <= n {
        gemv_block::<L, 4>(l, (h, n, x, d), y, r);
        r += 4 * w;
    }
    if r + 2 * w <= n {
        gemv_block::<L, 2>(l, (h, n, x, d), y, r);
        r += 2 * w;
    }
    if r + w <= n {
        gemv_block::<L, 1>(l, (h, n, x, d), y, r);
        r += w;
    }
    if w > 2 && r + 2 <= n {
        gemv_block::<Pairs, 1>(Pairs, (h, n, x, d), y, r);
        r += 2;
    }
    if r < n {
        let mut t = d[r];
        let mut off = r;
        for &xj in x {
            t += h[off] * xj;
            off += n;
        }
        y[r] = t;
    }
}

/// Rows `r .. r + P W` of [`gemv`]; `problem = (h, n, x, d)`.
#[inline(always)]
fn gemv_block<L: Lanes, const P: usize>(
    l: L,
    problem: (&[f64], usize, &[f64], &[f64]),
    y: &mut [f64],
    r: usize,
) {
    /// Adds column `col` (the block's rows) times `xj` into `acc`.
    #[inline(always)]
    fn column<L: Lanes, const P: usize>(l: L, col: &[f64], xj: f64, acc: &mut [L::V; P]) {
        let xv = l.splat(xj);
        for q in 0..P {
            acc[q] = l.mul_add(l.load(&col[q * L::W..]), xv, acc[q]);
        }
    }
    let (h, n, x, d) = problem;
    let w = L::W;
    let rows = P * w;
    let mut even = [l.zero(); P];
    let mut odd = [l.zero(); P];
    for q in 0..P {
        even[q] = l.load(&d[r + q * w..]);
    }
    // Whole columns (pairs of them) by exact chunks, and the block's rows
    // checked once here: the loop then carries no bounds check.
    assert!(r + rows <= n && h.len() >= n * n && x.len() >= n);
    let mut pairs = pieces(&h[..n * n], 2 * n).zip(x[..n].chunks_exact(2));
    for (cols, xs) in &mut pairs {
        let (c0, c1) = cols.split_at(n);
        column::<L, P>(l, &c0[r..r + rows], xs[0], &mut even);
        column::<L, P>(l, &c1[r..r + rows], xs[1], &mut odd);
    }
    if n % 2 == 1 {
        column::<L, P>(l, &h[(n - 1) * n + r..(n - 1) * n + r + rows], x[n - 1], &mut even);
    }
    for q in 0..P {
        l.store(l.add(even[q], odd[q]), &mut y[r + q * w..]);
    }
}

/// The reference for [`gemv`]: each row's dot product with `x`, in column
/// order, added to `d`.
#[cfg(test)]
pub(crate) fn gemv_scalar(h: &[f64], n: usize, x: &[f64], d: &[f64], y: &mut [f64]) {
    for i in 0..n {
        let mut t = 0.0;
        for j in 0..n {
            t += h[j * n + i] * x[j];
        }
        y[i] = d[i] + t;
    }
}

#[cfg(test)]
mod tests {
    use alloc::vec::Vec;

    use super::*;
    use crate::kernels::testing::{each_lanes, uniform};

    #[test]
    fn gemv_matches_scalar() {
        // Every mix of the row blocks (six, four, two, one registers, a
        // pair, a last row) for both widths, odd and even column counts. A
        // matrix that is not symmetric, so that rows and columns cannot be
        // confused.
        fn check<L: Lanes>(l: L) {
            for n in (0..=40).chain([47, 48, 49, 63, 64, 97]) {
                let mut rnd = uniform(7 * n as u64 + 1);
                let h: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
                let x: Vec<f64> = (0..n).map(|_| 4.0 * rnd()).collect();
                let d: Vec<f64> = (0..n).map(|_| rnd()).collect();
                let mut want = alloc::vec![f64::NAN; n];
                gemv_scalar(&h, n, &x, &d, &mut want);
                let mut y = alloc::vec![f64::NAN; n];
                gemv_lanes(l, &h, n, &x, &d, &mut y);
                for i in 0..n {
                    // The rounding of either order is below eps times this.
                    let scale: f64 =
                        d[i].abs() + (0..n).map(|j| (h[j * n + i] * x[j]).abs()).sum::<f64>();
                    let err = (y[i] - want[i]).abs();
                    assert!(err <= 4.0 * (n + 1) as f64 * f64::EPSILON * scale, "n {n} row {i}");
                }
            }
        }
        each_lanes!(check);
    }
}
