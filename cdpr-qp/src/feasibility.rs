//! Problem 3: is `{A x = b, lo <= x <= hi}` non-empty?
//!
//! A bounded-variable phase-1 simplex. Structural variables start non-basic
//! at a finite bound (or at 0 when both bounds are infinite), one artificial
//! per row absorbs the residual, and the sum of artificials is minimised.
//! The basis inverse is a dense `p x p` matrix updated by one eta step per
//! pivot (O(p^2)) and re-inverted every [`REINVERT`] pivots, so a pivot costs
//! O(n p + p^2) and nothing is allocated.
//!
//! * Pricing is Dantzig's (largest reduced cost). After `p + 5` consecutive
//!   degenerate pivots the solve switches to Bland's rule (smallest index
//!   enters, smallest index leaves among ties), which cannot cycle; that is
//!   the anti-cycling guarantee.
//! * An artificial that leaves the basis never re-enters: it is fixed at 0,
//!   which excludes no feasible point.
//! * At a phase-1 optimum with positive objective the simplex multipliers
//!   `y = B^{-T} c_B` are a Farkas certificate: every structural reduced cost
//!   has the sign that makes the current `x` maximise `y^T A x` over the box,
//!   so `y^T b - sup_box y^T A x` equals the (positive) sum of artificials.

use alloc::vec;
use alloc::vec::Vec;

use crate::QpError;
use crate::factor::NONE;
use crate::kernels::reduce::dot;
use crate::validate;

/// Pivots between two re-inversions of the basis matrix.
const REINVERT: usize = 64;

/// Outcome of [`Feasibility::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FeasibilityResult<'a> {
    /// A point with `A x = b` (to rounding) and `lo <= x <= hi` (exactly).
    Feasible(&'a [f64]),
    /// The set is empty.
    Infeasible(Certificate<'a>),
}

/// Farkas certificate of infeasibility: `y^T b - sup { y^T A x : lo <= x <= hi } = gap > 0`.
///
/// Any `x` in the box then has `y^T (A x - b) <= -gap`, so `A x = b` fails.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Certificate<'a> {
    /// Row multipliers, one per equality.
    pub y: &'a [f64],
    /// The separation `y^T b - sup_box y^T A x`.
    pub gap: f64,
}

/// Feasibility checker for `{A x = b, lo <= x <= hi}`, built once for a
/// capacity and reused without allocating.
///
/// `A` is `p x n`, column-major (leading dimension `p`).
///
/// ```
/// use cdpr_qp::{Feasibility, FeasibilityResult};
/// let mut f = Feasibility::new(3, 1);
/// // x0 + x1 + x2 = 2 with 0 <= x <= 1: feasible.
/// let r = f.check(&[1.0, 1.0, 1.0], &[2.0], &[0.0; 3], &[1.0; 3]).unwrap();
/// assert!(matches!(r, FeasibilityResult::Feasible(_)));
/// // ... = 4: infeasible.
/// let r = f.check(&[1.0, 1.0, 1.0], &[4.0], &[0.0; 3], &[1.0; 3]).unwrap();
/// let FeasibilityResult::Infeasible(c) = r else { panic!() };
/// assert!(c.gap > 0.0);
/// ```
#[derive(Debug, Clone)]
pub struct Feasibility {
    pub(crate) ph: Phase1,
    feas_tol: f64,
}

impl Feasibility {
    /// A checker for up to `cap_n` variables and `cap_p` equalities.
    pub fn new(cap_n: usize, cap_p: usize) -> Self {
        Self { ph: Phase1::new(cap_n, cap_p), feas_tol: crate::Settings::default().feas_tol }
    }

    /// Sets the relative phase-1 tolerance (see [`Settings::feas_tol`](crate::Settings::feas_tol)).
    pub fn set_tolerance(&mut self, feas_tol: f64) {
        self.feas_tol = feas_tol;
    }

    /// Number of simplex pivots of the last check.
    pub fn pivots(&self) -> usize {
        self.ph.pivots
    }

    /// Decides feasibility. `n = lo.len()`, `p = b.len()`, `a.len() = p n`.
    ///
    /// # Errors
    /// Dimension, capacity and non-finite-value errors, and crossed bounds.
    pub fn check(
        &mut self,
        a: &[f64],
        b: &[f64],
        lo: &[f64],
        hi: &[f64],
    ) -> Result<FeasibilityResult<'_>, QpError> {
        let n = lo.len();
        let p = b.len();
        validate::capacity("n", n, self.ph.cap_n)?;
        validate::capacity("p", p, self.ph.cap_p)?;
        validate::len("hi", hi.len(), n)?;
        validate::len("a", a.len(), p * n)?;
        validate::finite("a", a)?;
        validate::finite("b", b)?;
        validate::bounds(lo, hi)?;
        let feasible = self.ph.run(a, b, lo, hi, self.feas_tol);
        Ok(if feasible {
            FeasibilityResult::Feasible(&self.ph.x[..n])
        } else {
            let gap = self.ph.certificate_gap(a, b, lo, hi);
            FeasibilityResult::Infeasible(Certificate { y: &self.ph.y[..p], gap })
        })
    }
}

/// Phase-1 simplex state (shared with [`EqualityQp`](crate::EqualityQp)).
#[derive(Debug, Clone)]
pub(crate) struct Phase1 {
    pub(crate) cap_n: usize,
    pub(crate) cap_p: usize,
    n: usize,
    p: usize,
    /// Basis inverse, column-major, leading dimension `cap_p`.
    binv: Vec<f64>,
    /// Scratch copy of the basis matrix for re-inversion.
    bmat: Vec<f64>,
    /// `basis[r]`: variable id (`< n` structural, `n + k` artificial k).
    pub(crate) basis: Vec<usize>,
    /// Basic values.
    xb: Vec<f64>,
    /// Structural values.
    pub(crate) x: Vec<f64>,
    /// Signs of the artificial columns.
    sigma: Vec<f64>,
    /// Basis position of each structural variable, or `NONE`.
    pub(crate) pos: Vec<usize>,
    pub(crate) y: Vec<f64>,
    alpha: Vec<f64>,
    work: Vec<f64>,
    pub(crate) pivots: usize,
}

impl Phase1 {
    pub(crate) fn new(cap_n: usize, cap_p: usize) -> Self {
        Self {
            cap_n,
            cap_p,
            n: 0,
            p: 0,
            binv: vec![0.0; cap_p * cap_p],
            bmat: vec![0.0; cap_p * cap_p],
            basis: vec![NONE; cap_p],
            xb: vec![0.0; cap_p],
            x: vec![0.0; cap_n],
            sigma: vec![1.0; cap_p],
            pos: vec![NONE; cap_n],
            y: vec![0.0; cap_p],
            alpha: vec![0.0; cap_p],
            work: vec![0.0; cap_p],
            pivots: 0,
        }
    }

    fn bounds_of(&self, v: usize, lo: &[f64], hi: &[f64]) -> (f64, f64) {
        if v < self.n { (lo[v], hi[v]) } else { (0.0, f64::INFINITY) }
    }

    /// `alpha = B^{-1} column(v)`.
    fn ftran(&mut self, a: &[f64], v: usize) {
        let (p, ld) = (self.p, self.cap_p);
        let alpha = &mut self.alpha[..p];
        alpha.fill(0.0);
        if v < self.n {
            let col = &a[v * p..v * p + p];
            for c in 0..p {
                let acj = col[c];
                if acj != 0.0 {
                    for (t, bi) in alpha.iter_mut().zip(&self.binv[c * ld..c * ld + p]) {
                        *t += bi * acj;
                    }
                }
            }
        } else {
            let k = v - self.n;
            let s = self.sigma[k];
            for (t, bi) in alpha.iter_mut().zip(&self.binv[k * ld..k * ld + p]) {
                *t = bi * s;
            }
        }
    }

    /// `y = B^{-T} c_B` with cost 1 on artificials.
    fn btran(&mut self) {
        let (p, ld, n) = (self.p, self.cap_p, self.n);
        for c in 0..p {
            let col = &self.binv[c * ld..c * ld + p];
            let mut s = 0.0;
            for (r, bi) in col.iter().enumerate() {
                if self.basis[r] >= n {
                    s += bi;
                }
            }
            self.y[c] = s;
        }
    }

    /// Replaces basic position `r` by variable `v` (with `alpha = B^{-1} a_v`).
    fn pivot(&mut self, r: usize, v: usize, value: f64) {
        let (p, ld, n) = (self.p, self.cap_p, self.n);
        let old = self.basis[r];
        if old < n {
            self.pos[old] = NONE;
        }
        self.basis[r] = v;
        if v < n {
            self.pos[v] = r;
        }
        self.xb[r] = value;
        let inv = 1.0 / self.alpha[r];
        for c in 0..p {
            let col = &mut self.binv[c * ld..c * ld + p];
            let t = col[r] * inv;
            for (i, bi) in col.iter_mut().enumerate() {
                *bi -= self.alpha[i] * t;
            }
            col[r] = t;
        }
        self.pivots += 1;
    }

    /// Recomputes `B^{-1}` by Gauss-Jordan with partial pivoting and the
    /// basic values from scratch, removing the drift of the eta updates.
    fn reinvert(&mut self, a: &[f64], b: &[f64]) {
        let (p, ld, n) = (self.p, self.cap_p, self.n);
        for r in 0..p {
            let v = self.basis[r];
            let col = &mut self.bmat[r * ld..r * ld + p];
            if v < n {
                col.copy_from_slice(&a[v * p..v * p + p]);
            } else {
                col.fill(0.0);
                col[v - n] = self.sigma[v - n];
            }
        }
        for c in 0..p {
            let col = &mut self.binv[c * ld..c * ld + p];
            col.fill(0.0);
            col[c] = 1.0;
        }
        // Row-reduce [B | I] to [I | B^{-1}]; columns of B are basis positions.
        for k in 0..p {
            let mut piv = k;
            let mut best = 0.0;
            for i in k..p {
                let v = self.bmat[k * ld + i].abs();
                if v > best {
                    best = v;
                    piv = i;
                }
            }
            if best == 0.0 {
                // Cannot happen for a basis built by ratio tests; keep the
                // eta-updated inverse rather than produce NaN.
                return;
            }
            if piv != k {
                for c in 0..p {
                    self.bmat.swap(c * ld + k, c * ld + piv);
                    self.binv.swap(c * ld + k, c * ld + piv);
                }
            }
            let inv = 1.0 / self.bmat[k * ld + k];
            for c in 0..p {
                self.bmat[c * ld + k] *= inv;
                self.binv[c * ld + k] *= inv;
            }
            for i in 0..p {
                if i == k {
                    continue;
                }
                let f = self.bmat[k * ld + i];
                if f != 0.0 {
                    for c in 0..p {
                        self.bmat[c * ld + i] -= f * self.bmat[c * ld + k];
                        self.binv[c * ld + i] -= f * self.binv[c * ld + k];
                    }
                }
            }
        }
        // Rows of the reduced system are rows of B^{-1} ordered by basis
        // position, which is what `binv` now holds.
        // x_B = B^{-1} (b - A_N x_N)
        let w = &mut self.work[..p];
        w.copy_from_slice(&b[..p]);
        for j in 0..n {
            if self.pos[j] == NONE && self.x[j] != 0.0 {
                let xj = self.x[j];
                for (t, aij) in w.iter_mut().zip(&a[j * p..j * p + p]) {
                    *t -= aij * xj;
                }
            }
        }
        let xb = &mut self.xb[..p];
        xb.fill(0.0);
        for c in 0..p {
            let wc = w[c];
            for (t, bi) in xb.iter_mut().zip(&self.binv[c * ld..c * ld + p]) {
                *t += bi * wc;
            }
        }
    }

    /// Runs phase 1. Returns whether the set is feasible; `x` then holds a
    /// feasible point, otherwise `y` holds the certificate.
    pub(crate) fn run(
        &mut self,
        a: &[f64],
        b: &[f64],
        lo: &[f64],
        hi: &[f64],
        feas_tol: f64,
    ) -> bool {
        let n = lo.len();
        let p = b.len();
        self.n = n;
        self.p = p;
        self.pivots = 0;
        for j in 0..n {
            self.x[j] = if lo[j].is_finite() {
                lo[j]
            } else if hi[j].is_finite() {
                hi[j]
            } else {
                0.0
            };
            self.pos[j] = NONE;
        }
        let ld = self.cap_p;
        {
            let w = &mut self.work[..p];
            w.copy_from_slice(b);
            for j in 0..n {
                let xj = self.x[j];
                if xj != 0.0 {
                    for (t, aij) in w.iter_mut().zip(&a[j * p..j * p + p]) {
                        *t -= aij * xj;
                    }
                }
            }
        }
        for k in 0..p {
            let r = self.work[k];
            let s = if r >= 0.0 { 1.0 } else { -1.0 };
            self.sigma[k] = s;
            self.basis[k] = n + k;
            self.xb[k] = r.abs();
            let col = &mut self.binv[k * ld..k * ld + p];
            col.fill(0.0);
            col[k] = s;
        }
        let max_pivots = 50 * (n + p) + 100;
        let mut bland = false;
        let mut stall = 0usize;
        let mut since_reinvert = 0usize;
        while self.pivots < max_pivots {
            // Nothing left to minimise once every artificial has left.
            if self.basis[..p].iter().all(|&v| v < n) {
                break;
            }
            self.btran();
            let ynorm = self.y[..p].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let mut enter = NONE;
            let mut dir = 0.0;
            let mut best = 0.0;
            for j in 0..n {
                if self.pos[j] != NONE || lo[j] == hi[j] {
                    continue;
                }
                let col = &a[j * p..j * p + p];
                let dj = -dot(col, &self.y[..p]);
                let anorm = col.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let tol = 1e-11 * (1.0 + ynorm * anorm);
                let d = if dj < -tol && self.x[j] < hi[j] {
                    1.0
                } else if dj > tol && self.x[j] > lo[j] {
                    -1.0
                } else {
                    continue;
                };
                if dj.abs() > best {
                    best = dj.abs();
                    enter = j;
                    dir = d;
                    if bland {
                        break;
                    }
                }
            }
            if enter == NONE {
                break;
            }
            let j = enter;
            self.ftran(a, j);
            let mut t_best =
                if lo[j].is_finite() && hi[j].is_finite() { hi[j] - lo[j] } else { f64::INFINITY };
            let mut leave = NONE;
            let mut leave_to = 0.0;
            let amax = self.alpha[..p].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let piv_tol = 1e-11 * amax.max(1e-300);
            for r in 0..p {
                let delta = dir * self.alpha[r];
                let v = self.basis[r];
                let (lv, hv) = self.bounds_of(v, lo, hi);
                let (t, to) = if delta > piv_tol && lv.is_finite() {
                    (((self.xb[r] - lv) / delta).max(0.0), lv)
                } else if delta < -piv_tol && hv.is_finite() {
                    (((hv - self.xb[r]) / -delta).max(0.0), hv)
                } else {
                    continue;
                };
                let tie = (t - t_best).abs() <= 1e-12 * (1.0 + t_best.abs());
                let better = if leave == NONE {
                    t < t_best || (tie && t_best.is_finite())
                } else if tie {
                    if bland {
                        v < self.basis[leave]
                    } else {
                        self.alpha[r].abs() > self.alpha[leave].abs()
                    }
                } else {
                    t < t_best
                };
                if better {
                    t_best = t;
                    leave = r;
                    leave_to = to;
                }
            }
            if !t_best.is_finite() {
                // Unbounded ray in a problem bounded below by 0: only
                // possible through rounding. Stop with the current basis.
                break;
            }
            let t = t_best;
            if t == 0.0 {
                stall += 1;
                if stall > p + 5 {
                    bland = true;
                }
            } else {
                stall = 0;
            }
            for r in 0..p {
                self.xb[r] -= dir * t * self.alpha[r];
            }
            if leave == NONE {
                // Bound flip: the entering variable crosses its whole range.
                self.x[j] = if dir > 0.0 { hi[j] } else { lo[j] };
                self.pivots += 1;
                continue;
            }
            let old = self.basis[leave];
            if old < n {
                self.x[old] = leave_to;
            }
            let value = self.x[j] + dir * t;
            self.pivot(leave, j, value);
            since_reinvert += 1;
            if since_reinvert >= REINVERT {
                since_reinvert = 0;
                self.sync_x();
                self.reinvert(a, b);
            }
        }
        self.sync_x();
        self.reinvert(a, b);
        self.sync_x_clamped(lo, hi);
        self.btran();
        // Row scales at the final point.
        let mut feasible = true;
        for r in 0..p {
            let v = self.basis[r];
            if v >= n {
                let k = v - n;
                let mut scale = b[k].abs();
                for j in 0..n {
                    scale += (a[j * p + k] * self.x[j]).abs();
                }
                if self.xb[r] > feas_tol * scale.max(f64::MIN_POSITIVE) {
                    feasible = false;
                }
            }
        }
        feasible
    }

    /// Copies basic structural values into `x`.
    fn sync_x(&mut self) {
        for r in 0..self.p {
            let v = self.basis[r];
            if v < self.n {
                self.x[v] = self.xb[r];
            }
        }
    }

    fn sync_x_clamped(&mut self, lo: &[f64], hi: &[f64]) {
        for r in 0..self.p {
            let v = self.basis[r];
            if v < self.n {
                self.x[v] = self.xb[r].clamp(lo[v], hi[v]);
            }
        }
    }

    /// Pivots basic artificials (at zero) out of the basis so that the basic
    /// structurals form a nonsingular `A_B`. Returns the row of an equality
    /// that depends on the others if one cannot be pivoted out.
    pub(crate) fn drive_out_artificials(
        &mut self,
        a: &[f64],
        lo: &[f64],
        hi: &[f64],
    ) -> Result<(), usize> {
        let (n, p, ld) = (self.n, self.p, self.cap_p);
        for r in 0..p {
            let v = self.basis[r];
            if v < n {
                continue;
            }
            let mut best = 0.0;
            let mut enter = NONE;
            for j in 0..n {
                if self.pos[j] != NONE || lo[j] == hi[j] {
                    continue;
                }
                // Row r of B^{-1} against the column, relative to the magnitudes
                // summed: invariant under the scaling of rows (moments against
                // forces) and of columns, unlike a test against max |a_j|.
                let col = &a[j * p..j * p + p];
                let (mut s, mut size) = (0.0, 0.0);
                for c in 0..p {
                    let t = self.binv[c * ld + r] * col[c];
                    s += t;
                    size += t.abs();
                }
                let s = if size > 0.0 { s.abs() / size } else { 0.0 };
                if s > best {
                    best = s;
                    enter = j;
                }
            }
            if enter == NONE || best <= crate::core::RANK_TOLERANCE {
                return Err(v - n);
            }
            self.ftran(a, enter);
            let value = self.x[enter];
            self.pivot(r, enter, value);
        }
        Ok(())
    }

    /// `y^T b - sup_box y^T A x`, with reduced costs below rounding level
    /// treated as zero so that infinite bounds do not swamp the sum.
    pub(crate) fn certificate_gap(&self, a: &[f64], b: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
        let (n, p) = (self.n, self.p);
        let y = &self.y[..p];
        let ynorm = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut sup = 0.0;
        for j in 0..n {
            let col = &a[j * p..j * p + p];
            let c = dot(col, y);
            let anorm = col.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if c.abs() <= 1e-11 * (1.0 + ynorm * anorm) {
                continue;
            }
            sup += if c > 0.0 { c * hi[j] } else { c * lo[j] };
        }
        dot(y, b) - sup
    }
}
