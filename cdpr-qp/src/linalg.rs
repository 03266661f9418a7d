//! Dense kernels: Cholesky factorisation, its row/column add and delete
//! updates, triangular solves and matrix-vector products.
//!
//! Storage is column-major with an explicit leading dimension `ld`, as in
//! LAPACK and nalgebra. Every inner loop runs down a contiguous column, with
//! rows as the lanes of explicit SIMD registers ([`Lanes`]: four with FMA
//! where the CPU has AVX2, else SSE2 / NEON pairs, chosen at run time by
//! [`dispatch!`]). Explicit, because at these sizes the auto-vectoriser tends
//! to pair *columns* instead and pay for transposes. A loop over rows takes
//! full registers, then (four-lane case) one pair, then one last row.
//! Nothing here allocates.

use wide::f64x2;

use crate::QpError;
use crate::lanes::{Lanes, Pairs, dispatch};

/// Marker for "not in the factor".
pub(crate) const NONE: usize = usize::MAX;

/// Square root that works without `std`, through the `sqrtpd` intrinsic.
///
/// Not `libm::sqrt`: on x86 that is a legacy-SSE `sqrtsd` in inline
/// assembly, which the compiler can neither schedule nor encode as VEX, and
/// in a build with AVX enabled every call then pays an SSE/AVX transition
/// (measured: the whole solve ran 2-3 times slower).
#[inline(always)]
pub(crate) fn sqrt(x: f64) -> f64 {
    f64x2::splat(x).sqrt().to_array()[0]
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
    cholesky_mapped(a, n, n, ld, |j| j, None)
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
    a: &mut [f64],
    rows: usize,
    cols: usize,
    ld: usize,
    index_of: impl Fn(usize) -> usize,
    dinv: Option<&mut [f64]>,
) -> Result<(), QpError> {
    dispatch!(|l| cholesky_lanes(l, a, (rows, cols), ld, index_of, dinv))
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

/// The consecutive `len`-long pieces of `a` (columns, or pairs of them),
/// each known to be exactly `len` long: unlike `chunks_exact`, no division
/// for the count up front, and unlike `chunks`, no bounds check on the
/// pieces' entries below `len`.
#[inline(always)]
fn pieces(a: &[f64], len: usize) -> impl Iterator<Item = &[f64]> {
    let mut rest = a;
    core::iter::from_fn(move || {
        let (piece, tail) = rest.split_at_checked(len)?;
        rest = tail;
        Some(piece)
    })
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
fn check_pivot(pivot: f64, n: usize, diag: f64, index: impl Fn() -> usize) -> Result<f64, QpError> {
    if pivot.is_nan() || pivot <= pivot_floor(n, diag) || !pivot.is_finite() {
        return Err(QpError::NotPositiveDefinite { index: index(), pivot });
    }
    Ok(pivot)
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

/// `max_i |v_i|` (0 for an empty `v`; `v` must hold no NaN), over four
/// partial maxima: one chain of `maxsd` would wait on each step.
#[inline(always)]
pub(crate) fn max_abs(v: &[f64]) -> f64 {
    let mut m = [0.0f64; 4];
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            let a = c[k].abs();
            m[k] = if a > m[k] { a } else { m[k] };
        }
    }
    let mut t = if m[0] > m[1] { m[0] } else { m[1] };
    let u = if m[2] > m[3] { m[2] } else { m[3] };
    t = if u > t { u } else { t };
    for &x in chunks.remainder() {
        let a = x.abs();
        t = if a > t { a } else { t };
    }
    t
}

/// Dot product with four partial sums (breaks the add dependency chain).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        s[0] += x[0] * y[0];
        s[1] += x[1] * y[1];
        s[2] += x[2] * y[2];
        s[3] += x[3] * y[3];
    }
    let mut t = (s[0] + s[2]) + (s[1] + s[3]);
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        t += x * y;
    }
    t
}

/// The rows of a KKT report, all of one length: the point `x` in its
/// bounds `lo`, `hi`, the Lagrangian gradient `res`, the bound multipliers
/// `z` (0 for free variables), `wrong` (each `z` times the sign it must
/// not have: `-1` for a lower bound, `+1` for an upper one, else 0), and
/// `g`, `d` for the objective `x^T (g + d) / 2`.
pub(crate) struct KktRows<'a> {
    pub(crate) x: &'a [f64],
    pub(crate) lo: &'a [f64],
    pub(crate) hi: &'a [f64],
    pub(crate) res: &'a [f64],
    pub(crate) z: &'a [f64],
    pub(crate) wrong: &'a [f64],
    pub(crate) g: &'a [f64],
    pub(crate) d: &'a [f64],
}

/// `[stationarity, feasibility, complementarity, dual sign, objective]`
/// over `rows`: the largest `|res - z|`, bound violation, `z` times the
/// distance to the bound its sign points at (infinite for a multiplier on a
/// missing bound) and `wrong`, each at least 0, and the objective.
///
/// The last work of a solve, so its chains of maxima set the time of the
/// solve's end; in registers they are `W` times shorter. The last `n mod
/// W` entries go in one more register padded with zeros, which change no
/// measure.
pub(crate) fn kkt_measures(rows: KktRows<'_>) -> [f64; 5] {
    dispatch!(|l| kkt_measures_lanes(l, rows))
}

#[inline(always)]
fn kkt_measures_lanes<L: Lanes>(l: L, rows: KktRows<'_>) -> [f64; 5] {
    /// Adds `W` entries, `[x, lo, hi, res, z, wrong, g, d]`, to `acc`.
    #[inline(always)]
    fn add<L: Lanes>(l: L, v: [L::V; 8], acc: &mut [L::V; 5]) {
        let [x, lo, hi, res, z, wrong, g, d] = v;
        acc[0] = l.max(acc[0], l.abs(l.sub(res, z)));
        acc[1] = l.max(acc[1], l.max(l.sub(lo, x), l.sub(x, hi)));
        // The product is only taken where the multiplier points at that
        // bound: a missing bound then reads inf, never 0 * inf.
        let neg_z = l.sub(l.zero(), z);
        let to_lo = l.where_positive(z, l.mul(z, l.sub(x, lo)));
        let to_hi = l.where_positive(neg_z, l.mul(neg_z, l.sub(hi, x)));
        acc[2] = l.max(acc[2], l.add(to_lo, to_hi));
        acc[3] = l.max(acc[3], wrong);
        acc[4] = l.mul_add(l.mul(x, l.splat(0.5)), l.add(g, d), acc[4]);
    }
    let w = L::W;
    let KktRows { x, lo, hi, res, z, wrong, g, d } = rows;
    let inputs = [x, lo, hi, res, z, wrong, g, d];
    let n = x.len();
    assert!(inputs.iter().all(|v| v.len() == n) && w <= 4);
    let mut acc = [l.zero(); 5];
    let full = n - n % w;
    let mut i = 0;
    while i < full {
        add(l, inputs.map(|v| l.load(&v[i..i + w])), &mut acc);
        i += w;
    }
    if full < n {
        let padded = inputs.map(|v| {
            let mut t = [0.0; 4];
            t[..n - full].copy_from_slice(&v[full..]);
            l.load(&t[..w])
        });
        add(l, padded, &mut acc);
    }
    let mut lanes = [[0.0; 4]; 5];
    for (out, a) in lanes.iter_mut().zip(acc) {
        l.store(a, &mut out[..w]);
    }
    let max_of = |m: usize| lanes[m][..w].iter().fold(0.0f64, |t, &v| if v > t { v } else { t });
    [max_of(0), max_of(1), max_of(2), max_of(3), lanes[4][..w].iter().sum()]
}

/// Copies the lower triangle of the column-major `n x n` `src` into `dst`,
/// mirrored into `dst`'s strict upper triangle (the caller's strict upper
/// triangle is never read), and sets `sums` to the row sums of `|H|`. The
/// products with `H` then run down whole contiguous columns.
///
/// By `W x W` blocks: each block below the diagonal is loaded once and
/// stored twice, as it is and transposed in registers, and its absolute
/// values are summed on the way; the last `n mod W` rows and columns go
/// element by element. A small `H` goes one block row at a time: the
/// transposes are then stored down contiguous columns, and the row's sums
/// stay in a register. A large one goes one block column at a time, so
/// that `src` is read in order: by rows, a cache line of a column would
/// be read in parts too far apart to stay in the cache.
pub(crate) fn copy_mirrored(dst: &mut [f64], src: &[f64], n: usize, sums: &mut [f64]) {
    dispatch!(|l| copy_mirrored_lanes(l, dst, src, n, sums))
}

/// Largest `n` copied by block rows: `H` (32 KiB) then fits in the L1
/// cache of current x86-64 and Arm cores.
const MIRROR_BY_ROWS: usize = 64;

#[inline(always)]
fn copy_mirrored_lanes<L: Lanes>(l: L, dst: &mut [f64], src: &[f64], n: usize, sums: &mut [f64]) {
    /// `sum_c |column c|` of a block (its rows' sums), as two chains.
    #[inline(always)]
    fn abs_sum<L: Lanes>(l: L, b: L::Block) -> L::V {
        let (mut s0, mut s1) = (l.abs(l.column(b, 0)), l.abs(l.column(b, 1)));
        let mut c = 2;
        while c + 1 < L::W {
            s0 = l.add(s0, l.abs(l.column(b, c)));
            s1 = l.add(s1, l.abs(l.column(b, c + 1)));
            c += 2;
        }
        l.add(s0, s1)
    }
    /// Block (ib, jb) below the diagonal, copied and mirrored to (jb, ib):
    /// the sums of `|H|` it adds to rows ib.. and to rows jb...
    #[inline(always)]
    fn below<L: Lanes>(
        l: L,
        (dst, src, n): (&mut [f64], &[f64], usize),
        ib: usize,
        jb: usize,
    ) -> (L::V, L::V) {
        let at = jb * n + ib;
        let cols = l.load_block(&src[at..], n);
        let rows = l.transpose(cols);
        l.store_block(cols, &mut dst[at..], n);
        l.store_block(rows, &mut dst[ib * n + jb..], n);
        (abs_sum(l, cols), abs_sum(l, rows))
    }
    /// Diagonal block jb, made symmetric from its lower triangle: its rows'
    /// sums of `|H|`.
    #[inline(always)]
    fn diagonal<L: Lanes>(l: L, (dst, src, n): (&mut [f64], &[f64], usize), jb: usize) -> L::V {
        let at = jb * n + jb;
        let cols = l.load_block(&src[at..], n);
        let diag = l.symmetric_from_lower(cols, l.transpose(cols));
        l.store_block(diag, &mut dst[at..], n);
        abs_sum(l, diag)
    }
    let (dst, src, sums) = (&mut dst[..n * n], &src[..n * n], &mut sums[..n]);
    let w = L::W;
    let full = n - n % w;
    let add_to = |sums: &mut [f64], i: usize, v: L::V| {
        let s = &mut sums[i..i + w];
        l.store(l.add(l.load(s), v), s);
    };
    if n <= MIRROR_BY_ROWS {
        let mut ib = 0;
        while ib < full {
            let mut row_sums = l.zero();
            let mut jb = 0;
            while jb < ib {
                let (to_i, to_j) = below(l, (&mut *dst, src, n), ib, jb);
                row_sums = l.add(row_sums, to_i);
                // Rows jb.. were summed up to their diagonal in an earlier row.
                add_to(sums, jb, to_j);
                jb += w;
            }
            let to_i = diagonal(l, (&mut *dst, src, n), ib);
            // The first terms of these rows' sums.
            l.store(l.add(row_sums, to_i), &mut sums[ib..ib + w]);
            ib += w;
        }
    } else {
        sums.fill(0.0);
        let mut jb = 0;
        while jb < full {
            let mut col_sums = diagonal(l, (&mut *dst, src, n), jb);
            let mut ib = jb + w;
            while ib < full {
                let (to_i, to_j) = below(l, (&mut *dst, src, n), ib, jb);
                add_to(sums, ib, to_i);
                col_sums = l.add(col_sums, to_j);
                ib += w;
            }
            add_to(sums, jb, col_sums);
            jb += w;
        }
    }
    sums[full..].fill(0.0);
    for c in 0..n {
        for r in full.max(c)..n {
            let v = src[c * n + r];
            dst[c * n + r] = v;
            dst[r * n + c] = v;
            sums[r] += v.abs();
            if r != c {
                sums[c] += v.abs();
            }
        }
    }
}

/// `y = d + H x` for a full (mirrored) column-major `n x n` `H`.
///
/// Rows in blocks of six, four, two and one registers (then a pair and a
/// last row), each block held in registers while the columns stream past;
/// even and odd columns go to separate accumulators, so that consecutive
/// multiply-adds do not wait on each other. Six registers (twelve
/// accumulators) still leave room for the two broadcasts, and the fewer
/// blocks, the fewer times each entry of `x` is broadcast.
pub(crate) fn gemv(h: &[f64], n: usize, x: &[f64], d: &[f64], y: &mut [f64]) {
    dispatch!(|l| gemv_lanes(l, h, n, x, d, y))
}

#[inline(always)]
fn gemv_lanes<L: Lanes>(l: L, h: &[f64], n: usize, x: &[f64], d: &[f64], y: &mut [f64]) {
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

/// `H_ij` of a symmetric matrix stored as its lower triangle.
#[inline(always)]
pub(crate) fn sym(h: &[f64], n: usize, i: usize, j: usize) -> f64 {
    if i >= j { h[j * n + i] } else { h[i * n + j] }
}

/// [`solve_lower_in_place`] multiplying by `dinv[k] = 1 / l_kk`.
fn forward_dinv(l: &[f64], dinv: &[f64], f: usize, ld: usize, v: &mut [f64]) {
    dispatch!(|lanes| forward_dinv_lanes(lanes, l, dinv, f, ld, v))
}

#[inline(always)]
fn forward_dinv_lanes<L: Lanes>(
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

/// `(s0, s1) += (c0[..W], c1[..W]) * w[..W]`, lane by lane.
#[inline(always)]
fn backward_rows<L: Lanes>(l: L, w: &[f64], c0: &[f64], c1: &[f64], s: &mut [L::V; 2]) {
    let t = l.load(w);
    s[0] = l.mul_add(l.load(c0), t, s[0]);
    s[1] = l.mul_add(l.load(c1), t, s[1]);
}

/// Largest free block whose refactorisation carries the gradient along.
///
/// The forward solve this replaces is a chain of dependent steps; the
/// carried rows add about `f^2 / 2` multiply-adds to the factorisation.
/// That is free while the factorisation waits on its own pivots (small
/// blocks) and a cost once it is limited by throughput: without a limit,
/// the 96-variable MPC sequence of the README ran slower. 32 is a round
/// number in between, not a finely tuned one.
const CARRY_MAX: usize = 32;

/// A Cholesky factor `L L^T = H_FF` of the free block, with the ordered list
/// of the variables it covers.
///
/// Variables enter at the end (a new last row and column, O(f^2)) and leave
/// from anywhere (row/column delete plus a rank-one update of the trailing
/// block, O((f - k)^2)). Both updates are the same for every method in the
/// crate; this is the only place they are implemented.
#[derive(Debug, Clone)]
pub(crate) struct Factor {
    /// Column-major lower triangle, leading dimension `ld = cap + 4`: row
    /// `dim` holds the forward-solved gradient of a refactorisation, and
    /// row `dim + 1` pads the rows to an even count (see [`CARRY_MAX`]).
    /// Four rows, not two, keep every column at the vector alignment it
    /// has with `ld = cap`, so that no more loads cross cache lines.
    l: alloc::vec::Vec<f64>,
    ld: usize,
    /// Whether row `dim` of `l` holds `L^{-1} g_F` for the gradient passed to
    /// the last refactorisation (see [`Factor::take_forward_rhs`]).
    rhs_ready: bool,
    /// `order[k]` is the variable in row/column `k`.
    order: alloc::vec::Vec<usize>,
    /// `pos[i]` is the row of variable `i`, or [`NONE`].
    pos: alloc::vec::Vec<usize>,
    dim: usize,
    /// Scratch vector of length `cap`.
    tmp: alloc::vec::Vec<f64>,
    /// `1 / l_kk`: the triangular solves multiply instead of dividing, which
    /// takes a division latency off their dependency chain.
    dinv: alloc::vec::Vec<f64>,
}

impl Factor {
    pub(crate) fn new(cap: usize) -> Self {
        Self {
            l: alloc::vec![0.0; (cap + 4) * cap],
            ld: cap + 4,
            rhs_ready: false,
            order: alloc::vec![NONE; cap],
            pos: alloc::vec![NONE; cap],
            dim: 0,
            tmp: alloc::vec![0.0; cap],
            dinv: alloc::vec![0.0; cap],
        }
    }

    #[inline]
    pub(crate) fn dim(&self) -> usize {
        self.dim
    }

    #[inline]
    pub(crate) fn order(&self) -> &[usize] {
        &self.order[..self.dim]
    }

    /// Forgets the factor (all variables out). The whole capacity is reset,
    /// so no stale position survives a change of problem size.
    pub(crate) fn clear(&mut self) {
        self.dim = 0;
        self.rhs_ready = false;
        self.pos.fill(NONE);
    }

    /// Factors `H_FF` from scratch for the variables `i < n` with
    /// `is_free(i)`, in ascending order. `h` is the lower triangle of `H`,
    /// column-major, leading dimension `n`. With a gradient `g` (length `n`)
    /// and at most [`CARRY_MAX`] free variables, `L^{-1} g_F` is formed on
    /// the way as an extra row of the factor, for
    /// [`Factor::take_forward_rhs`].
    pub(crate) fn refactor(
        &mut self,
        h: &[f64],
        n: usize,
        is_free: impl Fn(usize) -> bool,
        g: Option<&[f64]>,
    ) -> Result<(), QpError> {
        self.clear();
        // Listed without a branch on each variable: the free set has no
        // pattern a predictor could learn.
        let mut f = 0;
        for i in 0..n {
            let free = is_free(i);
            self.order[f] = i;
            self.pos[i] = if free { f } else { NONE };
            f += free as usize;
        }
        self.dim = f;
        let ld = self.ld;
        // The order is ascending, so H_FF's lower triangle is in H's lower
        // triangle. Two columns at a time, which share the row indices.
        let order = &self.order[..f];
        let column = |c: usize| &h[order[c] * n..order[c] * n + n];
        let mut c = 0;
        while c + 2 <= f {
            let (h0, h1) = (column(c), column(c + 1));
            let (l0, l1) = self.l[c * ld..(c + 1) * ld + f].split_at_mut(ld);
            l0[c] = h0[order[c]];
            for ((t0, t1), &o) in
                l0[c + 1..f].iter_mut().zip(&mut l1[c + 1..f]).zip(&order[c + 1..])
            {
                *t0 = h0[o];
                *t1 = h1[o];
            }
            c += 2;
        }
        if c < f {
            self.l[c * ld + c] = column(c)[order[c]];
        }
        let rows = match g {
            Some(g) if f > 0 && f <= CARRY_MAX => {
                // An even row count keeps the kernel's row blocks whole: an
                // odd last row would be a scalar pass over every column.
                let rows = (f + 2) & !1;
                for c in 0..f {
                    self.l[c * ld + f] = g[self.order[c]];
                    if rows > f + 1 {
                        self.l[c * ld + f + 1] = 0.0;
                    }
                }
                rows
            }
            _ => f,
        };
        let order = &self.order;
        let res = cholesky_mapped(&mut self.l, rows, f, ld, |k| order[k], Some(&mut self.dinv));
        match res {
            Ok(()) => self.rhs_ready = rows > f,
            Err(_) => self.clear(),
        }
        res
    }

    /// Copies `L^{-1} g_F` from the last refactorisation into `w` (length
    /// `dim`) and returns `true`, once, if neither the factor nor the
    /// gradient has changed since; otherwise returns `false`.
    pub(crate) fn take_forward_rhs(&mut self, w: &mut [f64]) -> bool {
        if !core::mem::take(&mut self.rhs_ready) {
            return false;
        }
        let (f, ld) = (self.dim, self.ld);
        for (k, t) in w[..f].iter_mut().enumerate() {
            *t = self.l[k * ld + f];
        }
        true
    }

    /// Marks the forward-solved gradient as stale (the gradient changed).
    #[inline]
    pub(crate) fn forget_rhs(&mut self) {
        self.rhs_ready = false;
    }

    /// Adds variable `j` as the last row/column: `L w = H_Fj`,
    /// `l_jj = sqrt(h_jj - w^T w)`.
    pub(crate) fn append(&mut self, h: &[f64], n: usize, j: usize) -> Result<(), QpError> {
        self.rhs_ready = false;
        let (f, ld) = (self.dim, self.ld);
        for k in 0..f {
            self.tmp[k] = sym(h, n, self.order[k], j);
        }
        forward_dinv(&self.l, &self.dinv, f, ld, &mut self.tmp);
        let w = &self.tmp[..f];
        let hjj = h[j * n + j];
        let pivot = check_pivot(hjj - dot(w, w), f + 1, hjj, || j)?;
        for k in 0..f {
            self.l[k * ld + f] = w[k];
        }
        let r = sqrt(pivot);
        self.l[f * ld + f] = r;
        self.dinv[f] = 1.0 / r;
        self.order[f] = j;
        self.pos[j] = f;
        self.dim = f + 1;
        Ok(())
    }

    /// Removes the variable in row/column `k`.
    ///
    /// Deleting row `k` of `L` leaves `[l_k | L33]` below it, a lower
    /// trapezoid; restoring a triangle is the rank-one update
    /// `L33' L33'^T = L33 L33^T + l_k l_k^T`, done with Givens rotations
    /// (an update, never a downdate, so the factor stays positive definite).
    pub(crate) fn delete(&mut self, k: usize) {
        self.rhs_ready = false;
        let (f, ld) = (self.dim, self.ld);
        debug_assert!(k < f);
        let m = f - k - 1;
        // Save the part of column k below the diagonal.
        self.tmp[..m].copy_from_slice(&self.l[k * ld + k + 1..k * ld + f]);
        // Columns before k lose row k.
        for c in 0..k {
            self.l.copy_within(c * ld + k + 1..c * ld + f, c * ld + k);
        }
        // Columns after k move one left and one up, rotated with `x` on the
        // way. Each rotation takes its cosine and sine from `1 / r =
        // sqrt(t) / t` (the root and the division side by side) and updates
        // both vectors from their old values, so that one column's chain to
        // the next is short.
        let x = &mut self.tmp[..m];
        for i in 0..m {
            let (c_new, c_old) = (k + i, k + i + 1);
            let (left, right) = self.l.split_at_mut(c_old * ld);
            let col = &mut left[c_new * ld + c_new..c_new * ld + k + m];
            let old = &right[c_old..c_old + m - i];
            let (lii, xi) = (old[0], x[i]);
            let t = lii * lii + xi * xi;
            let r = sqrt(t);
            let inv_r = r * (1.0 / t);
            let (c, s) = (lii * inv_r, xi * inv_r);
            col[0] = r;
            for ((lji, &a), xj) in col[1..].iter_mut().zip(&old[1..]).zip(x[i + 1..].iter_mut()) {
                let b = *xj;
                *lji = c * a + s * b;
                *xj = c * b - s * a;
            }
        }
        let var = self.order[k];
        self.pos[var] = NONE;
        for r in k..f - 1 {
            let v = self.order[r + 1];
            self.order[r] = v;
            self.pos[v] = r;
        }
        self.dim = f - 1;
        self.refresh_dinv(k);
    }

    /// Recomputes `dinv[k..dim]` from the diagonal of `L`.
    fn refresh_dinv(&mut self, from: usize) {
        let ld = self.ld;
        for k in from..self.dim {
            self.dinv[k] = 1.0 / self.l[k * ld + k];
        }
    }

    /// `L w = v` in place with the stored reciprocal diagonal.
    #[inline]
    fn forward(&self, v: &mut [f64]) {
        forward_dinv(&self.l, &self.dinv, self.dim, self.ld, v);
    }

    /// `L^T z = w` in place with the stored reciprocal diagonal.
    #[inline]
    fn backward(&self, w: &mut [f64]) {
        dispatch!(|lanes| self.backward_lanes(lanes, w))
    }

    #[inline(always)]
    fn backward_lanes<L: Lanes>(&self, lanes: L, w: &mut [f64]) {
        // Two rows at a time, bottom up: the dot products of columns k - 1
        // and k with the finished part of `w` share its loads, then the
        // 2 x 2 diagonal block gives the two unknowns. The two unknowns of
        // the step before enter the dot products last: the vector part over
        // the older ones does not wait for them, so each step's dependency
        // chain is a few scalar operations, not a whole dot product.
        let (f, ld) = (self.dim, self.ld);
        let (w, dinv, l) = (&mut w[..f], &self.dinv[..f], &self.l);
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

    /// Solves `H_FF z = v` in place (`v` in factor order, length `dim`).
    #[inline]
    pub(crate) fn solve_in_place(&self, v: &mut [f64]) {
        self.forward(v);
        self.backward(v);
    }

    /// Solves `L w = v` in place.
    #[inline]
    pub(crate) fn solve_l_in_place(&self, v: &mut [f64]) {
        self.forward(v);
    }

    /// Solves `L^T z = w` in place.
    #[inline]
    pub(crate) fn solve_lt_in_place(&self, v: &mut [f64]) {
        self.backward(v);
    }

    /// Brings the factor to the free set `is_free` with the fewest updates,
    /// or refactors when more than a quarter of the variables change (then a
    /// fresh factorisation is cheaper than that many O(f^2) updates), with
    /// the gradient `g` carried along as in [`Factor::refactor`].
    pub(crate) fn sync(
        &mut self,
        h: &[f64],
        n: usize,
        is_free: impl Fn(usize) -> bool,
        valid: bool,
        g: Option<&[f64]>,
    ) -> Result<(), QpError> {
        if valid {
            let mut changes = 0;
            let mut target = 0;
            for i in 0..n {
                let f = is_free(i);
                target += f as usize;
                changes += (f != (self.pos[i] != NONE)) as usize;
            }
            if changes == 0 {
                return Ok(());
            }
            if 4 * changes <= target.max(self.dim) {
                // Delete from the back so that earlier positions stay put.
                let mut k = self.dim;
                while k > 0 {
                    k -= 1;
                    if !is_free(self.order[k]) {
                        self.delete(k);
                    }
                }
                for i in 0..n {
                    if is_free(i)
                        && self.pos[i] == NONE
                        && let Err(e) = self.append(h, n, i)
                    {
                        self.clear();
                        return Err(e);
                    }
                }
                return Ok(());
            }
        }
        self.refactor(h, n, is_free, g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec::Vec;

    /// Runs the generic check `$check` with every [`Lanes`] this CPU has:
    /// the portable pairs always (the only path off x86-64 or without AVX2),
    /// and the AVX2 quads where present, so both kernels are tested on any
    /// machine that can run them.
    macro_rules! each_lanes {
        ($check:ident) => {{
            $check(Pairs);
            #[cfg(target_arch = "x86_64")]
            if let Some(v3) = pulp::x86::V3::try_new() {
                $check(crate::lanes::Quads(v3));
            }
        }};
    }

    fn spd(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
        };
        let m: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
        let mut h = alloc::vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let mut t = 0.0;
                for k in 0..n {
                    t += m[k * n + i] * m[k * n + j];
                }
                h[j * n + i] = t + if i == j { 0.5 } else { 0.0 };
            }
        }
        h
    }

    fn check_factor(f: &Factor, h: &[f64], n: usize) {
        let d = f.dim();
        for r in 0..d {
            for c in 0..=r {
                let mut t = 0.0;
                for k in 0..=c {
                    t += f.l[k * f.ld + r] * f.l[k * f.ld + c];
                }
                let want = sym(h, n, f.order[r], f.order[c]);
                assert!((t - want).abs() < 1e-10, "({r},{c}) {t} vs {want}");
            }
        }
    }

    #[test]
    fn updates_match_refactorisation() {
        let n = 9;
        let h = spd(n, 3);
        let mut f = Factor::new(n);
        f.refactor(&h, n, |i| [0, 2, 3, 5, 8].contains(&i), None).unwrap();
        check_factor(&f, &h, n);
        f.delete(1);
        check_factor(&f, &h, n);
        f.append(&h, n, 7).unwrap();
        f.append(&h, n, 1).unwrap();
        check_factor(&f, &h, n);
        f.delete(0);
        f.delete(f.dim() - 1);
        check_factor(&f, &h, n);
        f.sync(&h, n, |i| i % 2 == 0, true, None).unwrap();
        check_factor(&f, &h, n);
        assert_eq!(f.dim(), 5);
    }

    #[test]
    fn carried_gradient_is_handed_out_once_and_only_while_valid() {
        for n in [9, CARRY_MAX + 4] {
            let h = spd(n, 11);
            let g: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).cos()).collect();
            let is_free = |i: usize| i % 4 != 1;
            let mut f = Factor::new(n);
            f.refactor(&h, n, is_free, Some(&g)).unwrap();
            let dim = f.dim();
            let mut w = alloc::vec![0.0; dim];
            let carried = f.take_forward_rhs(&mut w);
            // Carried only up to CARRY_MAX free variables.
            assert_eq!(carried, dim <= CARRY_MAX, "n {n}");
            if carried {
                let mut want: Vec<f64> = f.order().iter().map(|&i| g[i]).collect();
                f.forward(&mut want);
                for k in 0..dim {
                    assert!(
                        (w[k] - want[k]).abs() < 1e-12 * (1.0 + want[k].abs()),
                        "n {n} row {k}"
                    );
                }
            }
            // Once only, and never after the factor or the gradient changed.
            assert!(!f.take_forward_rhs(&mut w));
            f.refactor(&h, n, is_free, Some(&g)).unwrap();
            f.forget_rhs();
            assert!(!f.take_forward_rhs(&mut w));
            for change in 0..2 {
                f.refactor(&h, n, is_free, Some(&g)).unwrap();
                if change == 0 {
                    f.delete(0);
                } else {
                    f.append(&h, n, 1).unwrap();
                }
                assert!(!f.take_forward_rhs(&mut w), "n {n} change {change}");
            }
        }
    }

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
    fn kkt_measures_match_naive() {
        fn check<L: Lanes>(l: L) {
            let mut seed = 0x9e37_79b9_7f4a_7c15u64;
            let mut rnd = move || {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((seed >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
            };
            for n in 0..=13 {
                // Bounds sometimes missing, points inside, on and (by
                // rounding) just outside them, multipliers of both signs
                // and zero, some pointing at a missing bound.
                let mut rows: [Vec<f64>; 8] = core::array::from_fn(|_| Vec::new());
                for i in 0..n {
                    let lo = if i % 5 == 3 { f64::NEG_INFINITY } else { rnd() };
                    let hi = if i % 4 == 2 { f64::INFINITY } else { lo.max(-1.0) + 1.0 + rnd() };
                    let x = match i % 3 {
                        0 if lo.is_finite() => lo - 1e-12 * (i as f64),
                        1 if hi.is_finite() => hi,
                        _ => 0.25 * rnd(),
                    };
                    let z = if i % 7 == 0 { 0.0 } else { rnd() };
                    let wrong = if i % 2 == 0 { -z } else { z };
                    for (row, v) in rows.iter_mut().zip([x, lo, hi, rnd(), z, wrong, rnd(), rnd()])
                    {
                        row.push(v);
                    }
                }
                let [x, lo, hi, res, z, wrong, g, d] = &rows;
                let got = kkt_measures_lanes(l, KktRows { x, lo, hi, res, z, wrong, g, d });
                let mut want = [0.0f64; 5];
                for i in 0..n {
                    want[0] = want[0].max((res[i] - z[i]).abs());
                    want[1] = want[1].max(lo[i] - x[i]).max(x[i] - hi[i]);
                    let comp = if z[i] > 0.0 {
                        z[i] * (x[i] - lo[i])
                    } else if z[i] < 0.0 {
                        -z[i] * (hi[i] - x[i])
                    } else {
                        0.0
                    };
                    want[2] = want[2].max(comp);
                    want[3] = want[3].max(wrong[i]);
                    want[4] += 0.5 * x[i] * (g[i] + d[i]);
                }
                assert_eq!(got[..4], want[..4], "n {n}");
                assert!((got[4] - want[4]).abs() <= 1e-14 * (1.0 + want[4].abs()), "n {n}");
                if (0..n).any(|i| z[i] > 0.0 && lo[i] == f64::NEG_INFINITY) {
                    assert_eq!(got[2], f64::INFINITY, "n {n}: multiplier on a missing bound");
                }
            }
        }
        each_lanes!(check);
    }

    #[test]
    fn mirrored_product_matches_naive() {
        fn check<L: Lanes>(l: L) {
            // Both traversals of the mirrored copy: up to MIRROR_BY_ROWS and past it.
            for n in (1..=14).chain([23, 24, 25, 64, 65, 71]) {
                let full = spd(n, 7 * n as u64);
                // Lower triangle only; the strict upper one holds garbage.
                let mut h = full.clone();
                for j in 0..n {
                    for i in 0..j {
                        h[j * n + i] = f64::NAN;
                    }
                }
                let mut m = alloc::vec![f64::NAN; n * n];
                let mut sums = alloc::vec![f64::NAN; n];
                copy_mirrored_lanes(l, &mut m, &h, n, &mut sums);
                assert_eq!(m, full, "n {n}: mirrored copy");
                let x: Vec<f64> = (0..n).map(|i| 1.0 - 0.25 * i as f64).collect();
                let d: Vec<f64> = (0..n).map(|i| -(i as f64)).collect();
                let mut y = alloc::vec![f64::NAN; n];
                gemv_lanes(l, &m, n, &x, &d, &mut y);
                for i in 0..n {
                    let row = |j: usize| full[j * n + i];
                    let want: f64 = d[i] + (0..n).map(|j| row(j) * x[j]).sum::<f64>();
                    let want_abs: f64 = (0..n).map(|j| row(j).abs()).sum();
                    assert!((y[i] - want).abs() <= 1e-12 * (1.0 + want.abs()), "n {n} i {i}");
                    assert!((sums[i] - want_abs).abs() <= 1e-13 * want_abs, "n {n} i {i}");
                }
            }
        }
        each_lanes!(check);
    }

    #[test]
    fn solves_match_product() {
        // Odd and even factor sizes, so that the two-column passes of the
        // triangular solves meet both endings, and every mix of full
        // registers, pair and last row.
        fn check<L: Lanes>(l: L) {
            for n in [2, 3, 4, 5, 7, 11, 16, 25, 30] {
                let h = spd(n, 7 + n as u64);
                let mut f = Factor::new(n);
                f.refactor(&h, n, |i| i % 3 != 1, None).unwrap();
                if f.dim() > 2 {
                    f.delete(1);
                }
                f.append(&h, n, 1).unwrap();
                let m = f.dim();
                let b: Vec<f64> = (0..m).map(|k| (k as f64).sin()).collect();
                let mut z = b.clone();
                forward_dinv_lanes(l, &f.l, &f.dinv, m, f.ld, &mut z);
                f.backward_lanes(l, &mut z);
                for r in 0..m {
                    let hz: f64 = (0..m).map(|c| sym(&h, n, f.order[r], f.order[c]) * z[c]).sum();
                    assert!((hz - b[r]).abs() < 1e-9, "n {n} row {r}: {hz} vs {}", b[r]);
                }
            }
        }
        each_lanes!(check);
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
}
