//! The Cholesky factor of the free block and its updates: a variable
//! enters (a new last row and column) or leaves (a row and column deleted,
//! the triangle restored by Givens rotations), or the block is factored
//! anew.

use crate::kernels::backward::backward_dinv_lanes;
use crate::kernels::cholesky::{check_pivot, cholesky_mapped};
use crate::kernels::forward::forward_dinv;
use crate::kernels::gather::gather_free_block;
use crate::kernels::lanes::dispatch;
use crate::kernels::reduce::dot;
use crate::kernels::{sqrt, sym};
use crate::{QpError, Simd};

/// Marker for "not in the factor".
pub(crate) const NONE: usize = usize::MAX;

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
    /// The kernels' register width.
    simd: Simd,
}

impl Factor {
    pub(crate) fn new(cap: usize, simd: Simd) -> Self {
        Self {
            l: alloc::vec![0.0; (cap + 4) * cap],
            ld: cap + 4,
            rhs_ready: false,
            order: alloc::vec![NONE; cap],
            pos: alloc::vec![NONE; cap],
            dim: 0,
            tmp: alloc::vec![0.0; cap],
            dinv: alloc::vec![0.0; cap],
            simd,
        }
    }

    /// Runs the kernels at this width from now on.
    pub(crate) fn set_simd(&mut self, simd: Simd) {
        self.simd = simd;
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
        // triangle.
        gather_free_block(&mut self.l, ld, h, n, &self.order[..f]);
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
        let res = cholesky_mapped(
            self.simd,
            &mut self.l,
            rows,
            f,
            ld,
            |k| order[k],
            Some(&mut self.dinv),
        );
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
        forward_dinv(self.simd, &self.l, &self.dinv, f, ld, &mut self.tmp);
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
        forward_dinv(self.simd, &self.l, &self.dinv, self.dim, self.ld, v);
    }

    /// `L^T z = w` in place with the stored reciprocal diagonal.
    #[inline]
    fn backward(&self, w: &mut [f64]) {
        // Dispatched here, the closure capturing only `self` and `w`: through
        // a dispatching function taking the factor's fields one by one, the
        // same kernel left a whole solve 3 % slower at n = 24 (the versions
        // alternating in one process).
        dispatch!(self.simd, |lanes| {
            backward_dinv_lanes(lanes, &self.l, &self.dinv, self.dim, self.ld, w)
        })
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
    use alloc::vec::Vec;

    use super::*;
    use crate::kernels::backward::backward_dinv_lanes;
    use crate::kernels::forward::forward_dinv_lanes;
    use crate::kernels::lanes::Lanes;
    use crate::kernels::testing::{each_lanes, spd};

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
        let mut f = Factor::new(n, Simd::Auto);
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
            let mut f = Factor::new(n, Simd::Auto);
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
    fn solves_match_product() {
        // Odd and even factor sizes, so that the two-column passes of the
        // triangular solves meet both endings, and every mix of full
        // registers, pair and last row.
        fn check<L: Lanes>(l: L) {
            for n in [2, 3, 4, 5, 7, 11, 16, 25, 30] {
                let h = spd(n, 7 + n as u64);
                let mut f = Factor::new(n, Simd::Auto);
                f.refactor(&h, n, |i| i % 3 != 1, None).unwrap();
                if f.dim() > 2 {
                    f.delete(1);
                }
                f.append(&h, n, 1).unwrap();
                let m = f.dim();
                let b: Vec<f64> = (0..m).map(|k| (k as f64).sin()).collect();
                let mut z = b.clone();
                forward_dinv_lanes(l, &f.l, &f.dinv, m, f.ld, &mut z);
                backward_dinv_lanes(l, &f.l, &f.dinv, m, f.ld, &mut z);
                for r in 0..m {
                    let hz: f64 = (0..m).map(|c| sym(&h, n, f.order[r], f.order[c]) * z[c]).sum();
                    assert!((hz - b[r]).abs() < 1e-9, "n {n} row {r}: {hz} vs {}", b[r]);
                }
            }
        }
        each_lanes!(check);
    }
}
