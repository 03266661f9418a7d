//! The mirrored copy of `H`, with the row sums of `|H|`.

use crate::Simd;
use crate::kernels::lanes::{Lanes, dispatch};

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
pub(crate) fn copy_mirrored(simd: Simd, dst: &mut [f64], src: &[f64], n: usize, sums: &mut [f64]) {
    dispatch!(simd, |l| copy_mirrored_lanes(l, dst, src, n, sums))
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

/// The reference for [`copy_mirrored`]: entry by entry, the lower triangle
/// to both triangles, then each row's sum of `|H|` in column order.
#[cfg(test)]
pub(crate) fn copy_mirrored_scalar(dst: &mut [f64], src: &[f64], n: usize, sums: &mut [f64]) {
    for c in 0..n {
        for r in c..n {
            dst[c * n + r] = src[c * n + r];
            dst[r * n + c] = src[c * n + r];
        }
    }
    for i in 0..n {
        sums[i] = (0..n).map(|j| dst[j * n + i].abs()).sum();
    }
}

#[cfg(test)]
mod tests {
    use alloc::vec::Vec;

    use super::*;
    use crate::kernels::gemv::gemv_lanes;
    use crate::kernels::testing::{each_lanes, spd, uniform};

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
    fn mirror_matches_scalar() {
        // Both traversals (by block rows up to MIRROR_BY_ROWS, by block
        // columns past it), each with every remainder of rows and columns
        // past the last whole block, on a lower triangle of mixed signs.
        fn check<L: Lanes>(l: L) {
            let sizes = (0..=17).chain([31, 32, 33, 62, 63, 64, 65, 66, 67, 68, 99]);
            for n in sizes {
                let mut rnd = uniform(11 * n as u64 + 5);
                let mut h: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
                for j in 0..n {
                    for i in 0..j {
                        h[j * n + i] = f64::NAN;
                    }
                }
                let (mut want, mut want_sums) = (alloc::vec![0.0; n * n], alloc::vec![0.0; n]);
                copy_mirrored_scalar(&mut want, &h, n, &mut want_sums);
                let (mut got, mut sums) = (alloc::vec![f64::NAN; n * n], alloc::vec![f64::NAN; n]);
                copy_mirrored_lanes(l, &mut got, &h, n, &mut sums);
                assert_eq!(got, want, "n {n}: the copy is exact");
                for i in 0..n {
                    let tol = 2.0 * n as f64 * f64::EPSILON * want_sums[i];
                    assert!((sums[i] - want_sums[i]).abs() <= tol, "n {n} row {i}");
                }
            }
        }
        each_lanes!(check);
    }
}
