//! Cholesky factorisation `A = L L^T` of a dense block, in place, with
//! optional rows carried below it (see [`cholesky_mapped`]).

use crate::kernels::lanes::{Lanes, Pairs, dispatch};
use crate::kernels::{pieces, sqrt};
use crate::{QpError, Simd};

/// Cholesky factorisation `A = L L^T` of the leading `n x n` block of `a`
/// (column-major, leading dimension `ld`), in place.
///
/// Only the lower triangle is read; on success it holds `L`, and the strict
/// upper triangle is left untouched. The left-looking column variant is used
/// because it updates one contiguous column at a time from contiguous columns
/// of `L`, four at a time, which keeps the target column in L1.
///
/// # Errors
/// [`QpError::NotPositiveDefinite`] with the offending column if a pivot is
/// not positive, NaN, or below `n * eps * a_jj` (singular to working
/// precision). The first columns of `a` hold a partial factor in that case.
///
/// ```
/// let mut a = [4.0, 2.0, 2.0, 3.0]; // [[4, 2], [2, 3]]
/// cdpr_qp::cholesky_in_place(&mut a, 2, 2).unwrap();
/// assert_eq!(a[0], 2.0);
/// assert!((a[3] - 2f64.sqrt()).abs() < 1e-15);
/// ```
pub fn cholesky_in_place(a: &mut [f64], n: usize, ld: usize) -> Result<(), QpError> {
    cholesky_mapped(Simd::Auto, a, n, n, ld, |j| j, None)
}

/// [`cholesky_in_place`] of the leading `cols x cols` block, reporting pivot
/// failures through `index_of(column)`. Rows `cols .. rows` below it (a
/// lower trapezoid) are carried along: each becomes the forward solve
/// `L^{-1} b` of the row `b^T` it held, at the price of one more row per
/// column update instead of a separate solve whose steps wait on each other.
///
/// Left-looking, two target columns at a time, their rows in blocks of
/// four, two and one registers (then a pair and one last row): a block of
/// both columns stays in registers while every finished column streams past
/// it once, so each loaded register of `L` feeds two multiply-adds and each
/// broadcast up to four. The finished columns are walked by offset (no
/// per-column slicing, no division for a chunk count).
///
/// The pivots form a dependency chain, and at these sizes its latency, not
/// the flops, sets the time. So the two columns of a pair stay *unscaled*
/// (`w = l l_jj`) through the next pair's step, their terms taken as
/// `w_i w_k / p_j`: that step waits for the divisions `1 / p_j` only, while
/// the square roots and the scaling run beside it. And the pair's two
/// pivots come from its 2 x 2 block, as `p_b = det / p_a` with the block's
/// determinant `det = p_a b_11 - a_10^2`, so that `1 / p_a` and
/// `1 / p_b = p_a / det` run side by side instead of one after the other.
pub(crate) fn cholesky_mapped(
    simd: Simd,
    a: &mut [f64],
    rows: usize,
    cols: usize,
    ld: usize,
    index_of: impl Fn(usize) -> usize,
    dinv: Option<&mut [f64]>,
) -> Result<(), QpError> {
    dispatch!(simd, |l| cholesky_lanes(l, a, (rows, cols), ld, index_of, dinv))
}

#[inline(always)]
fn cholesky_lanes<L: Lanes>(
    l: L,
    a: &mut [f64],
    (rows, cols): (usize, usize),
    ld: usize,
    index_of: impl Fn(usize) -> usize,
    mut dinv: Option<&mut [f64]>,
) -> Result<(), QpError> {
    assert!(cols <= rows && ld >= rows && a.len() >= ld * cols.saturating_sub(1) + rows);
    // Each column's 1 / l_jj falls out of its scaling; keep it if asked.
    let mut keep = |j: usize, inv: f64| {
        if let Some(d) = dinv.as_deref_mut() {
            d[j] = inv;
        }
    };
    let w = L::W;
    // Scales the finished column k (from its diagonal down) by `s = 1 / p`.
    let scale =
        |a: &mut [f64], k: usize, s: f64| scale_column(l, &mut a[k * ld + k..k * ld + rows], s);
    // 1 / p of columns j - 2 and j - 1, which are still unscaled.
    let mut newest = (1.0, 1.0);
    let mut j = 0;
    while j < cols {
        let (done, rest) = a.split_at_mut(j * ld);
        let m = rows - j;
        if cols - j >= 2 {
            let (col_a, col_b) = rest.split_at_mut(ld);
            let (col_a, col_b) = (&mut col_a[j..rows], &mut col_b[j..rows]);
            let (diag_a, diag_b) = (col_a[0], col_b[1]);
            // Row j of column j + 1 is in the strict upper triangle: the
            // blocks update it along with the rest and it is put back.
            let upper = col_b[0];
            let at = (j, m, newest);
            let mut r = 0;
            while r + 4 * w <= m {
                update_block::<L, 4>(l, done, ld, at, r, col_a, col_b);
                r += 4 * w;
            }
            if r + 2 * w <= m {
                update_block::<L, 2>(l, done, ld, at, r, col_a, col_b);
                r += 2 * w;
            }
            if r + w <= m {
                update_block::<L, 1>(l, done, ld, at, r, col_a, col_b);
                r += w;
            }
            if w > 2 && r + 2 <= m {
                update_block::<Pairs, 1>(Pairs, done, ld, at, r, col_a, col_b);
                r += 2;
            }
            if r < m {
                // The last row, along row j + r of the finished columns.
                let [ta, tb] = row_terms::<2>(done, ld, (j, j + r), newest);
                col_a[r] -= ta;
                col_b[r] -= tb;
            }
            col_b[0] = upper;
            if j > 0 {
                // The previous pair has been read unscaled for the last time.
                keep(j - 2, scale(done, j - 2, newest.0));
                keep(j - 1, scale(done, j - 1, newest.1));
            }
            let p_a = check_pivot(col_a[0], cols, diag_a, || index_of(j))?;
            let (a10, b11) = (col_a[1], col_b[1]);
            let dp_a = 1.0 / p_a;
            let det = p_a * b11 - a10 * a10;
            let dp_b = p_a / det;
            let coef = a10 * dp_a;
            let col_b = &mut col_b[1..];
            for (tb, x) in col_b.iter_mut().zip(&col_a[1..]) {
                *tb -= coef * x;
            }
            // The pivot from the same det as its reciprocal, so that the two
            // agree to rounding.
            col_b[0] = check_pivot(det * dp_a, cols, diag_b, || index_of(j + 1))?;
            newest = (dp_a, dp_b);
            if j + 2 == cols {
                keep(j, scale_column(l, col_a, dp_a));
                keep(j + 1, scale_column(l, col_b, dp_b));
            }
            j += 2;
        } else {
            // The last column: its diagonal and the carried row below (at
            // most one: the rows are padded to an even count).
            let col = &mut rest[j..rows];
            let diag = col[0];
            for (i, c) in col.iter_mut().enumerate() {
                *c -= row_terms::<1>(done, ld, (j, j + i), newest)[0];
            }
            if j > 0 {
                keep(j - 2, scale(done, j - 2, newest.0));
                keep(j - 1, scale(done, j - 1, newest.1));
            }
            let dp = 1.0 / check_pivot(col[0], cols, diag, || index_of(j))?;
            keep(j, scale_column(l, col, dp));
            j += 1;
        }
    }
    Ok(())
}

/// `sum_k (l_k[j + c] s_k) l_k[rr]` for the target columns `j + c`, `c <
/// C`, over the `j` finished columns `l_k` of `done` (`s_k = 1`, but
/// `newest` for columns `j - 2` and `j - 1`, still unscaled): one row of
/// the column update, for the rows past the register blocks. In two chains
/// (even and odd columns), as its `j` dependent steps would outlast the
/// blocks.
#[inline(always)]
fn row_terms<const C: usize>(
    done: &[f64],
    ld: usize,
    (j, rr): (usize, usize),
    newest: (f64, f64),
) -> [f64; C] {
    let (mut even, mut odd) = ([0.0; C], [0.0; C]);
    if j == 0 {
        return even;
    }
    // j is even: the scaled columns come in whole pairs.
    let (before, last_two) = done.split_at((j - 2) * ld);
    for cols in pieces(before, 2 * ld) {
        let (c0, c1) = cols.split_at(ld);
        for c in 0..C {
            even[c] += c0[j + c] * c0[rr];
            odd[c] += c1[j + c] * c1[rr];
        }
    }
    let (c0, c1) = last_two.split_at(ld);
    for c in 0..C {
        even[c] += (c0[j + c] * newest.0) * c0[rr];
        odd[c] += (c1[j + c] * newest.1) * c1[rr];
    }
    core::array::from_fn(|c| even[c] + odd[c])
}

/// Rows `r .. r + P W` (relative to row `j`) of target columns `j`
/// (`col_a`) and `j + 1` (`col_b`), both sliced from row `j`, minus their
/// products with the `j` finished columns of `done`; `at = (j, rows - j,
/// newest)`, columns `j - 2` and `j - 1` being unscaled and their terms
/// multiplied by `newest`. The block of both columns stays in `2P`
/// registers while the finished columns stream past; each broadcast feeds
/// `P` multiply-adds.
#[inline(always)]
fn update_block<L: Lanes, const P: usize>(
    l: L,
    done: &[f64],
    ld: usize,
    at: (usize, usize, (f64, f64)),
    r: usize,
    col_a: &mut [f64],
    col_b: &mut [f64],
) {
    /// The terms of one finished column: its rows `j` and `j + 1` (the
    /// broadcasts, times `s`) and its rows of the block, `v`.
    #[inline(always)]
    fn term<L: Lanes, const P: usize>(
        l: L,
        (a, b, s): (f64, f64, f64),
        v: &[f64],
        ta: &mut [L::V; P],
        tb: &mut [L::V; P],
    ) {
        let w = L::W;
        let (la, lb) = (l.splat(a * s), l.splat(b * s));
        for q in 0..P {
            let vq = l.load(&v[q * w..q * w + w]);
            ta[q] = l.mul_sub_from(la, vq, ta[q]);
            tb[q] = l.mul_sub_from(lb, vq, tb[q]);
        }
    }
    let (j, m, newest) = at;
    let w = L::W;
    let (rows_a, rows_b) = (&mut col_a[r..r + P * w], &mut col_b[r..r + P * w]);
    let mut ta = [l.zero(); P];
    let mut tb = [l.zero(); P];
    for q in 0..P {
        ta[q] = l.load(&rows_a[q * w..]);
        tb[q] = l.load(&rows_b[q * w..]);
    }
    if j > 0 {
        // Rows j, j + 1 and the block's rows of every finished column: one
        // check here instead of one per column.
        let (lo, hi) = (j + r, j + r + P * w);
        assert!(hi <= ld && j + 1 < ld && j + m <= ld);
        // The unscaled pair last: the chains wait for it only at their ends.
        let (before, last_two) = done.split_at((j - 2) * ld);
        for col in pieces(before, ld) {
            term::<L, P>(l, (col[j], col[j + 1], 1.0), &col[lo..hi], &mut ta, &mut tb);
        }
        let (c0, c1) = last_two.split_at(ld);
        term::<L, P>(l, (c0[j], c0[j + 1], newest.0), &c0[lo..hi], &mut ta, &mut tb);
        term::<L, P>(l, (c1[j], c1[j + 1], newest.1), &c1[lo..hi], &mut ta, &mut tb);
    }
    for q in 0..P {
        l.store(ta[q], &mut rows_a[q * w..]);
        l.store(tb[q], &mut rows_b[q * w..]);
    }
}

/// Scales an updated column `col` (from its diagonal down; pivot `p =
/// col[0]`, already checked, and `dp = 1 / p`) into `L`; returns `1 / l_jj`.
#[inline(always)]
fn scale_column<L: Lanes>(l: L, col: &mut [f64], dp: f64) -> f64 {
    // 1 / sqrt(p) as sqrt(p) * (1 / p): the square root and the division
    // run in parallel instead of one after the other.
    let r = sqrt(col[0]);
    let inv = r * dp;
    col[0] = r;
    scale_in_place(l, &mut col[1..], inv);
    inv
}

/// `pivot` if it is admissible for a column whose original diagonal was
/// `diag` (positive, finite, above [`pivot_floor`]).
#[inline(always)]
pub(crate) fn check_pivot(
    pivot: f64,
    n: usize,
    diag: f64,
    index: impl Fn() -> usize,
) -> Result<f64, QpError> {
    if pivot.is_nan() || pivot <= pivot_floor(n, diag) || !pivot.is_finite() {
        return Err(QpError::NotPositiveDefinite { index: index(), pivot });
    }
    Ok(pivot)
}

/// Smallest admissible Cholesky pivot relative to the original diagonal.
///
/// A pivot `l_jj^2` below `n * eps * h_jj` means that `H` is singular to
/// working precision (kappa beyond about `1 / (n eps)`, i.e. 1e13 for n = 500),
/// and the factor would carry no correct digit.
#[inline(always)]
fn pivot_floor(n: usize, diag: f64) -> f64 {
    (n.max(1) as f64) * f64::EPSILON * diag
}

/// `s *= k`.
#[inline(always)]
fn scale_in_place<L: Lanes>(l: L, s: &mut [f64], k: f64) {
    let len = s.len();
    let mut i = 0;
    while i + L::W <= len {
        scale_rows(l, s, i, k);
        i += L::W;
    }
    if L::W > 2 && i + 2 <= len {
        scale_rows(Pairs, s, i, k);
        i += 2;
    }
    if i < len {
        s[i] *= k;
    }
}

/// `s[i..i + W] *= k`.
#[inline(always)]
fn scale_rows<L: Lanes>(l: L, s: &mut [f64], i: usize, k: f64) {
    l.store(l.mul(l.load(&s[i..]), l.splat(k)), &mut s[i..]);
}

/// The reference for [`cholesky_mapped`]: the textbook left-looking
/// Cholesky, one column at a time, each entry its dot product with the
/// finished columns, then scaled by `1 / l_jj`; the carried rows are
/// treated as more rows of the same elimination. Fails with the column of
/// the first inadmissible pivot, by the same floor.
#[cfg(test)]
pub(crate) fn cholesky_scalar(
    a: &mut [f64],
    (rows, cols): (usize, usize),
    ld: usize,
) -> Result<(), usize> {
    for j in 0..cols {
        let diag = a[j * ld + j];
        for i in j..rows {
            let mut t = a[j * ld + i];
            for k in 0..j {
                t -= a[k * ld + i] * a[k * ld + j];
            }
            a[j * ld + i] = t;
        }
        let pivot = a[j * ld + j];
        if pivot.is_nan() || pivot <= pivot_floor(cols, diag) || !pivot.is_finite() {
            return Err(j);
        }
        let r = sqrt(pivot);
        a[j * ld + j] = r;
        for i in j + 1..rows {
            a[j * ld + i] /= r;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use alloc::vec::Vec;

    use super::*;
    use crate::kernels::testing::{each_lanes, spd};

    #[test]
    fn rejects_indefinite() {
        let mut a = [1.0, 2.0, 2.0, 1.0];
        assert!(matches!(
            cholesky_in_place(&mut a, 2, 2),
            Err(QpError::NotPositiveDefinite { index: 1, .. })
        ));
        let mut a = [f64::NAN];
        assert!(cholesky_in_place(&mut a, 1, 1).is_err());
    }

    #[test]
    fn cholesky_reproduces_matrix() {
        // Up to 40, so that every mix of the row blocks of the kernel (four,
        // two, one registers, a pair, a last row) occurs for both widths,
        // with no, one and two carried rows below the square block.
        fn check<L: Lanes>(l: L) {
            for n in 1..=40 {
                for carried in 0..=2 {
                    let h = spd(n, 100 + n as u64);
                    let rows = n + carried;
                    let ld = rows + 3;
                    let b: Vec<f64> = (0..carried * n).map(|k| (k as f64 * 0.37).sin()).collect();
                    let mut a = alloc::vec![7.0; ld * n];
                    for j in 0..n {
                        a[j * ld..j * ld + n].copy_from_slice(&h[j * n..j * n + n]);
                        for r in 0..carried {
                            a[j * ld + n + r] = b[r * n + j];
                        }
                    }
                    let mut dinv = alloc::vec![0.0; n];
                    cholesky_lanes(l, &mut a, (rows, n), ld, |j| j, Some(&mut dinv)).unwrap();
                    for j in 0..n {
                        for i in 0..n {
                            if i < j {
                                // Strict upper triangle and padding rows untouched.
                                assert_eq!(a[j * ld + i], h[j * n + i]);
                                continue;
                            }
                            let llt: f64 = (0..=j).map(|k| a[k * ld + i] * a[k * ld + j]).sum();
                            assert!((llt - h[j * n + i]).abs() < 1e-12, "n {n} ({i},{j})");
                        }
                        assert!(a[j * ld + rows..j * ld + ld].iter().all(|&v| v == 7.0));
                        let inv = 1.0 / a[j * ld + j];
                        assert!((dinv[j] - inv).abs() <= 4.0 * f64::EPSILON * inv, "n {n} col {j}");
                    }
                    // Each carried row is the forward solve L w = b_r with the factor found.
                    for r in 0..carried {
                        let mut w = b[r * n..r * n + n].to_vec();
                        for k in 0..n {
                            w[k] /= a[k * ld + k];
                            for i in k + 1..n {
                                w[i] -= a[k * ld + i] * w[k];
                            }
                        }
                        for k in 0..n {
                            let got = a[k * ld + n + r];
                            assert!(
                                (got - w[k]).abs() < 1e-12 * (1.0 + w[k].abs()),
                                "n {n} row {r}"
                            );
                        }
                    }
                }
            }
        }
        each_lanes!(check);
    }

    #[test]
    fn cholesky_reports_the_failing_column() {
        // Indefinite at column 5 of 9 (and 5 + 1 for the second column of a
        // pair, the column the kernel leaves unscaled for the next step).
        fn check<L: Lanes>(l: L) {
            for bad in [5, 6, 8] {
                let n = 9;
                let mut h = spd(n, 42);
                h[bad * n + bad] = -1.0;
                let mut a = h.clone();
                let err = cholesky_lanes(l, &mut a, (n, n), n, |j| 100 + j, None).unwrap_err();
                assert!(
                    matches!(err, QpError::NotPositiveDefinite { index, .. } if index == 100 + bad),
                    "bad {bad}: {err:?}"
                );
            }
        }
        each_lanes!(check);
    }

    #[test]
    fn cholesky_matches_scalar() {
        // Every mix of the kernel's row blocks (four, two, one registers, a
        // pair, a last row) for both widths, odd and even column counts,
        // with no, one and two carried rows below the square block, and a
        // leading dimension past the rows.
        fn check<L: Lanes>(l: L) {
            for n in (1..=40).chain([47, 64, 65]) {
                for carried in 0..=2 {
                    let h = spd(n, 300 + n as u64);
                    let rows = n + carried;
                    let ld = rows + 1;
                    let mut a = alloc::vec![3.0; ld * n];
                    for j in 0..n {
                        a[j * ld..j * ld + n].copy_from_slice(&h[j * n..j * n + n]);
                        for r in 0..carried {
                            a[j * ld + n + r] = ((j * 7 + r) as f64 * 0.37).sin();
                        }
                    }
                    let mut want = a.clone();
                    cholesky_scalar(&mut want, (rows, n), ld).unwrap();
                    let mut dinv = alloc::vec![0.0; n];
                    cholesky_lanes(l, &mut a, (rows, n), ld, |j| j, Some(&mut dinv)).unwrap();
                    let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    for j in 0..n {
                        for i in 0..ld {
                            let (got, want) = (a[j * ld + i], want[j * ld + i]);
                            if i < j || i >= rows {
                                // Above the diagonal and past the rows: untouched.
                                assert_eq!(got.to_bits(), want.to_bits(), "n {n} ({i},{j})");
                            } else {
                                assert!(
                                    (got - want).abs() <= 1e-13 * scale,
                                    "n {n} carried {carried} ({i},{j}): {got} vs {want}"
                                );
                            }
                        }
                        let inv = 1.0 / want[j * ld + j];
                        assert!((dinv[j] - inv).abs() <= 1e-13 * inv, "n {n} col {j}");
                    }
                }
            }
        }
        each_lanes!(check);
    }

    #[test]
    fn cholesky_fails_where_scalar_fails() {
        // Indefinite (or NaN) at every column in turn, first and second of
        // a column pair alike.
        fn check<L: Lanes>(l: L) {
            for n in [1, 2, 3, 8, 9, 17] {
                for bad in 0..n {
                    for how in [-1.0, -1e-6, f64::NAN] {
                        let mut h = spd(n, 500 + n as u64);
                        // The pivot of column `bad` is its diagonal minus the
                        // squared row of L before it: a diagonal below that
                        // makes it negative.
                        let mut a = h.clone();
                        cholesky_scalar(&mut a, (n, n), n).unwrap();
                        let row: f64 = (0..bad).map(|k| a[k * n + bad] * a[k * n + bad]).sum();
                        h[bad * n + bad] = if how.is_nan() { how } else { row + how * (1.0 + row) };
                        let mut want = h.clone();
                        let want = cholesky_scalar(&mut want, (n, n), n).unwrap_err();
                        let mut got = h.clone();
                        let err = cholesky_lanes(l, &mut got, (n, n), n, |j| j, None).unwrap_err();
                        assert!(
                            matches!(err, QpError::NotPositiveDefinite { index, .. } if index == want),
                            "n {n} bad {bad} ({how}): {err:?}, scalar {want}"
                        );
                    }
                }
            }
        }
        each_lanes!(check);
    }
}
