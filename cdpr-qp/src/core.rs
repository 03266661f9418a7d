//! The primal active-set engine shared by [`BoxQp`](crate::BoxQp) (`p = 0`)
//! and [`EqualityQp`](crate::EqualityQp) (`p > 0`), and the paper's block
//! method, the primal-dual active set. See the crate documentation for the
//! algorithm and its rules.

use alloc::vec;
use alloc::vec::Vec;

use crate::factor::Factor;
use crate::kernels::backward::solve_upper_in_place;
use crate::kernels::cholesky::cholesky_mapped;
use crate::kernels::forward::solve_lower_in_place;
use crate::kernels::gemv::gemv;
use crate::kernels::kkt::{KktRows, kkt_measures};
use crate::kernels::mirror::copy_mirrored;
use crate::kernels::reduce::{dot, max_abs};
use crate::types::{BoundState, Kkt, Settings, Solution, Status, WarmStart};
use crate::{QpError, validate};

/// The [`QpSolver`](crate::QpSolver) methods that only forward to the
/// shared [`Core`] (field `core`), written once for every solver type.
macro_rules! forward_to_core {
    () => {
        fn update_h(&mut self, h: &[f64]) -> Result<(), QpError> {
            let n = self.core.n;
            self.core.load_h(h, n)
        }

        fn update_d(&mut self, d: &[f64]) -> Result<(), QpError> {
            let n = self.core.n;
            Core::load_vec("d", &mut self.core.d, d, n)
        }

        fn update_bounds(&mut self, lo: &[f64], hi: &[f64]) -> Result<(), QpError> {
            let n = self.core.n;
            self.core.load_bounds(lo, hi, n)
        }

        fn solution(&self) -> &Solution {
            &self.core.sol
        }

        fn settings(&self) -> &Settings {
            &self.core.settings
        }

        fn set_settings(&mut self, settings: Settings) {
            self.core.set_settings(settings);
        }
    };
}
pub(crate) use forward_to_core;

/// Per state, the sign a bound's multiplier must not have: `-1` at a lower
/// bound, `+1` at an upper one, and 0 where there is no sign to keep (free,
/// or fixed: either sign).
const WRONG_SIGN: [f64; 4] = {
    let mut t = [0.0; 4];
    t[BoundState::Lower as usize] = -1.0;
    t[BoundState::Upper as usize] = 1.0;
    t
};

/// Length of the working-set history used to detect cycling of the
/// primal-dual active set.
const HISTORY: usize = 32;

/// Sets `(x, state)` from the guesses `(state, x)` of each variable `i`,
/// made [`consistent`] with the bounds `lo`, `hi`.
#[inline(always)]
fn fill_consistent(
    (x, state): (&mut [f64], &mut [BoundState]),
    lo: &[f64],
    hi: &[f64],
    guess: impl Fn(usize) -> (BoundState, f64),
) {
    let n = x.len();
    let (state, lo, hi) = (&mut state[..n], &lo[..n], &hi[..n]);
    for i in 0..n {
        let (st, v) = guess(i);
        (state[i], x[i]) = consistent(st, v, lo[i], hi[i]);
    }
}

/// A warm start's `(state, x)` for a variable with bounds `l`, `u`, made
/// consistent with them: `l == u` is fixed, a state that names a missing
/// bound is dropped (a fixed one falls back to a bound that exists), `x`
/// goes on the bound an active variable holds, and a free one is clamped
/// into its bounds (from 0 if it is not finite).
#[inline(always)]
fn consistent(st: BoundState, x: f64, l: f64, u: f64) -> (BoundState, f64) {
    let st = match st {
        _ if l == u => BoundState::Fixed,
        BoundState::Fixed if l.is_finite() => BoundState::Lower,
        BoundState::Fixed if u.is_finite() => BoundState::Upper,
        BoundState::Lower if l.is_finite() => BoundState::Lower,
        BoundState::Upper if u.is_finite() => BoundState::Upper,
        _ => BoundState::Free,
    };
    let x = match st {
        BoundState::Lower | BoundState::Fixed => l,
        BoundState::Upper => u,
        BoundState::Free => {
            let v = if x.is_finite() { x } else { 0.0 };
            // Not f64::clamp: it pays for NaN rules that cannot apply here.
            if v < l {
                l
            } else if v > u {
                u
            } else {
                v
            }
        }
    };
    (st, x)
}

#[derive(Debug, Clone)]
pub(crate) struct Core {
    pub(crate) cap_n: usize,
    pub(crate) cap_p: usize,
    pub(crate) n: usize,
    pub(crate) p: usize,
    pub(crate) settings: Settings,
    /// `n x n`, column-major, leading dimension `n`: the caller's lower
    /// triangle, mirrored (the caller's strict upper triangle is never read).
    pub(crate) h: Vec<f64>,
    /// Row sums of `|H|`.
    habs: Vec<f64>,
    pub(crate) d: Vec<f64>,
    pub(crate) lo: Vec<f64>,
    pub(crate) hi: Vec<f64>,
    /// `p x n`, column-major, leading dimension `p`.
    pub(crate) a: Vec<f64>,
    pub(crate) b: Vec<f64>,
    pub(crate) factor: Factor,
    /// Whether `factor` belongs to the current `h`.
    pub(crate) factor_valid: bool,
    pub(crate) loaded: bool,
    pub(crate) x: Vec<f64>,
    /// Gradient `H x + d`, for `p > 0` (for `p = 0` it is `res`).
    g: Vec<f64>,
    /// Lagrangian gradient `g - A^T y` (tracked, see `exact`).
    res: Vec<f64>,
    /// Rounding-error scale of `res`.
    s: Vec<f64>,
    /// Whether `g`, `res`, `s`, `r` belong to the current `x` and `y`.
    pub(crate) fresh: bool,
    /// Step in factor order.
    step: Vec<f64>,
    /// Scratch: the step lengths of the ratio test (in factor order), the
    /// report's wrong-signed multipliers.
    scratch: Vec<f64>,
    pub(crate) state: Vec<BoundState>,
    lock: Vec<u32>,
    lock_gen: u32,
    // Equality part.
    pub(crate) y: Vec<f64>,
    r: Vec<f64>,
    rs: Vec<f64>,
    /// `L^{-1} A_F^T`, `f x p`, leading dimension `cap_n`.
    m: Vec<f64>,
    /// Schur complement `A_F H_FF^{-1} A_F^T` and its factor, leading dimension `cap_p`.
    schur: Vec<f64>,
    u: Vec<f64>,
    hist: [u64; HISTORY],
    pub(crate) sol: Solution,
}

impl Core {
    pub(crate) fn new(cap_n: usize, cap_p: usize, settings: Settings) -> Self {
        Self {
            cap_n,
            cap_p,
            n: 0,
            p: 0,
            settings,
            h: vec![0.0; cap_n * cap_n],
            habs: vec![0.0; cap_n],
            d: vec![0.0; cap_n],
            lo: vec![0.0; cap_n],
            hi: vec![0.0; cap_n],
            a: vec![0.0; cap_p * cap_n],
            b: vec![0.0; cap_p],
            factor: Factor::new(cap_n, settings.simd),
            factor_valid: false,
            loaded: false,
            x: vec![0.0; cap_n],
            g: vec![0.0; cap_n],
            res: vec![0.0; cap_n],
            s: vec![0.0; cap_n],
            fresh: false,
            step: vec![0.0; cap_n],
            scratch: vec![0.0; cap_n],
            state: vec![BoundState::Free; cap_n],
            lock: vec![0; cap_n],
            lock_gen: 1,
            y: vec![0.0; cap_p],
            r: vec![0.0; cap_p],
            rs: vec![0.0; cap_p],
            m: vec![0.0; cap_n * cap_p],
            schur: vec![0.0; cap_p * cap_p],
            u: vec![0.0; cap_n.max(cap_p)],
            hist: [0; HISTORY],
            sol: Solution::new(cap_n, cap_p),
        }
    }

    /// Replaces the settings; the factor follows their choice of kernels,
    /// and a factor from the other kernels is not reused.
    pub(crate) fn set_settings(&mut self, settings: Settings) {
        if settings.simd != self.settings.simd {
            self.factor_valid = false;
        }
        self.settings = settings;
        self.factor.set_simd(settings.simd);
    }

    // ---------------------------------------------------------------- data

    /// Copies the lower triangle of `H`, mirrored, and checks it (the
    /// caller's strict upper triangle is never read). The factor is kept when
    /// the lower triangle is bit-identical to the stored one: comparing is
    /// far cheaper than factoring.
    pub(crate) fn load_h(&mut self, h: &[f64], n: usize) -> Result<(), QpError> {
        validate::len("h", h.len(), n * n)?;
        let same = self.loaded
            && n == self.n
            && (0..n).all(|j| self.h[j * n + j..j * n + n] == h[j * n + j..j * n + n]);
        if same {
            return Ok(());
        }
        self.factor_valid = false;
        // Row sums of |H| for the tolerances; a NaN or inf makes one of them
        // non-finite, and the first such entry of the caller's lower triangle
        // is reported.
        copy_mirrored(self.settings.simd, &mut self.h, h, n, &mut self.habs);
        if !self.habs[..n].iter().all(|v| v.is_finite()) {
            for j in 0..n {
                let src = &h[j * n + j..j * n + n];
                if let Some(i) = src.iter().position(|v| !v.is_finite()) {
                    self.loaded = false;
                    return Err(QpError::NonFinite {
                        field: "h",
                        index: j * n + j + i,
                        value: src[i],
                        bound: false,
                    });
                }
            }
        }
        Ok(())
    }

    pub(crate) fn load_vec(
        field: &'static str,
        dst: &mut [f64],
        src: &[f64],
        n: usize,
    ) -> Result<(), QpError> {
        validate::len(field, src.len(), n)?;
        validate::finite(field, src)?;
        dst[..n].copy_from_slice(src);
        Ok(())
    }

    pub(crate) fn load_bounds(&mut self, lo: &[f64], hi: &[f64], n: usize) -> Result<(), QpError> {
        validate::len("lo", lo.len(), n)?;
        validate::len("hi", hi.len(), n)?;
        validate::bounds(lo, hi)?;
        self.lo[..n].copy_from_slice(lo);
        self.hi[..n].copy_from_slice(hi);
        Ok(())
    }

    /// Loads a whole problem. `p = b.len()`.
    pub(crate) fn load(
        &mut self,
        h: &[f64],
        d: &[f64],
        a: &[f64],
        b: &[f64],
        lo: &[f64],
        hi: &[f64],
    ) -> Result<(), QpError> {
        let n = d.len();
        let p = b.len();
        validate::capacity("n", n, self.cap_n)?;
        validate::capacity("p", p, self.cap_p)?;
        if p > 0 && p >= n {
            return Err(QpError::TooManyEqualities { p, n });
        }
        self.load_h(h, n)?;
        Self::load_vec("d", &mut self.d, d, n)?;
        self.load_bounds(lo, hi, n)?;
        validate::len("a", a.len(), p * n)?;
        validate::finite("a", a)?;
        validate::finite("b", b)?;
        self.a[..p * n].copy_from_slice(a);
        self.b[..p].copy_from_slice(b);
        if n != self.n {
            self.sol.valid = false;
            self.factor_valid = false;
        }
        self.n = n;
        self.p = p;
        self.loaded = true;
        Ok(())
    }

    fn tol_k(&self) -> f64 {
        self.settings.tol_factor * (self.n as f64 + 1.0) * f64::EPSILON
    }

    // ---------------------------------------------------------- warm start

    /// Sets `x` and `state` from a warm start, made consistent with the
    /// bounds (see [`consistent`]) on the way in.
    pub(crate) fn start(&mut self, warm: WarmStart<'_>) -> Result<(), QpError> {
        let n = self.n;
        self.fresh = false;
        let mut warm = warm;
        if matches!(warm, WarmStart::Previous) && !self.sol.valid {
            warm = WarmStart::Cold;
        }
        let (lo, hi) = (&self.lo[..n], &self.hi[..n]);
        let out = (&mut self.x[..n], &mut self.state[..n]);
        // A point alone starts with the bounds it lies on held.
        let on_bound = |i: usize, v: f64| {
            let v = v.clamp(lo[i], hi[i]);
            let st = if v == lo[i] {
                BoundState::Lower
            } else if v == hi[i] {
                BoundState::Upper
            } else {
                BoundState::Free
            };
            (st, v)
        };
        let sol = &self.sol;
        match warm {
            WarmStart::Cold => {
                let (h, d) = (&self.h, &self.d);
                fill_consistent(out, lo, hi, |i| {
                    let hii = h[i * n + i];
                    on_bound(i, if hii > 0.0 { -d[i] / hii } else { 0.0 })
                });
            }
            WarmStart::Previous => fill_consistent(out, lo, hi, |i| (sol.active[i], sol.x[i])),
            WarmStart::Primal(x0) => {
                validate::len("warm", x0.len(), n)?;
                fill_consistent(out, lo, hi, |i| {
                    on_bound(i, if x0[i].is_nan() { 0.0 } else { x0[i] })
                });
            }
            WarmStart::PrimalActive(x0, st) => {
                validate::len("warm", x0.len(), n)?;
                validate::len("warm", st.len(), n)?;
                fill_consistent(out, lo, hi, |i| (st[i], x0[i]));
            }
            WarmStart::Active(st) => {
                validate::len("warm", st.len(), n)?;
                let valid = sol.valid;
                fill_consistent(out, lo, hi, |i| (st[i], if valid { sol.x[i] } else { 0.0 }));
            }
        }
        Ok(())
    }

    /// Brings the factor to the current free set. The gradient is refreshed
    /// first, so that a refactorisation also forward-solves it on the way
    /// and the first step needs only the backward solve.
    pub(crate) fn sync_factor(&mut self) -> Result<(), QpError> {
        if !self.fresh {
            self.refresh();
        }
        let n = self.n;
        let g = if self.p == 0 { &self.res[..n] } else { &self.g[..n] };
        let state = &self.state;
        let is_free = |i| state[i] == BoundState::Free;
        let r = self.factor.sync(&self.h, self.n, is_free, self.factor_valid, Some(g));
        self.factor_valid = r.is_ok();
        r
    }

    // ------------------------------------------------------------ kernels

    /// Exact `g = H x + d`, `res = g - A^T y`, their error scales, and the
    /// equality residual `r = b - A x`.
    fn refresh(&mut self) {
        let (n, p) = (self.n, self.p);
        self.factor.forget_rhs();
        if p == 0 {
            // Then the Lagrangian gradient is the gradient: `res` serves as
            // both, and is read as the gradient where `p = 0`.
            gemv(self.settings.simd, &self.h, n, &self.x, &self.d, &mut self.res);
        } else {
            gemv(self.settings.simd, &self.h, n, &self.x, &self.d, &mut self.g);
            self.res[..n].copy_from_slice(&self.g[..n]);
        }
        self.scales();
        if p > 0 {
            let a = &self.a[..p * n];
            let (r, rs) = (&mut self.r[..p], &mut self.rs[..p]);
            for k in 0..p {
                r[k] = self.b[k];
                rs[k] = self.b[k].abs();
            }
            for j in 0..n {
                let col = &a[j * p..j * p + p];
                let xj = self.x[j];
                for ((rk, sk), akj) in r.iter_mut().zip(rs.iter_mut()).zip(col) {
                    *rk -= akj * xj;
                    *sk += (akj * xj).abs();
                }
                let mut aty = 0.0;
                let mut atys = 0.0;
                for (akj, yk) in col.iter().zip(&self.y[..p]) {
                    aty += akj * yk;
                    atys += (akj * yk).abs();
                }
                self.res[j] -= aty;
                self.s[j] += atys;
            }
        }
        self.fresh = true;
    }

    /// `s_i = (sum_j |h_ij|) max|x| + |d_i|` bounds `sum_j |h_ij x_j| + |d_i|`,
    /// hence the rounding error of `g_i`, at O(n) instead of O(n^2).
    fn scales(&mut self) {
        let n = self.n;
        let xmax = max_abs(&self.x[..n]);
        for ((s, ha), d) in self.s[..n].iter_mut().zip(&self.habs[..n]).zip(&self.d[..n]) {
            *s = ha * xmax + d.abs();
        }
    }

    fn is_stationary(&self) -> bool {
        let tk = self.tol_k();
        for &i in self.factor.order() {
            if self.res[i].abs() > tk * self.s[i] {
                return false;
            }
        }
        for k in 0..self.p {
            if self.r[k].abs() > tk * self.rs[k] {
                return false;
            }
        }
        true
    }

    /// Step to the minimiser on the current working set, in factor order.
    /// For `p = 0`: `step = -H_FF^{-1} res_F`. For `p > 0` the range-space
    /// (Schur complement) solution of
    /// `[H_FF -A_F^T; A_F 0] [step; y] = [-g_F; r]`, which also sets `y`.
    fn compute_step(&mut self) -> Result<(), QpError> {
        let f = self.factor.dim();
        let p = self.p;
        if p == 0 {
            // res = g here unless a step has shrunk it, which also changed
            // the factor and so used up the forward-solved gradient.
            let step = &mut self.step[..f];
            if self.factor.take_forward_rhs(step) {
                step.iter_mut().for_each(|t| *t = -*t);
                self.factor.solve_lt_in_place(step);
            } else {
                for (t, &i) in step.iter_mut().zip(self.factor.order()) {
                    *t = -self.res[i];
                }
                self.factor.solve_in_place(step);
            }
            self.fresh = false;
            return Ok(());
        }
        let (ldm, ldp) = (self.cap_n, self.cap_p);
        // u = L^{-1} g_F ; M = L^{-1} A_F^T
        if !self.factor.take_forward_rhs(&mut self.u[..f]) {
            for (k, &i) in self.factor.order().iter().enumerate() {
                self.u[k] = self.g[i];
            }
            self.factor.solve_l_in_place(&mut self.u[..f]);
        }
        for c in 0..p {
            let col = &mut self.m[c * ldm..c * ldm + f];
            for (k, &i) in self.factor.order().iter().enumerate() {
                col[k] = self.a[i * p + c];
            }
            self.factor.solve_l_in_place(col);
        }
        // S = M^T M (lower), rhs = r + M^T u into y
        for c in 0..p {
            let mc = &self.m[c * ldm..c * ldm + f];
            for r in c..p {
                let mr = &self.m[r * ldm..r * ldm + f];
                self.schur[c * ldp + r] = dot(mc, mr);
            }
            self.y[c] = self.r[c] + dot(mc, &self.u[..f]);
        }
        if let Err(QpError::NotPositiveDefinite { index, .. }) =
            cholesky_mapped(self.settings.simd, &mut self.schur, p, p, ldp, |k| k, None)
        {
            return Err(QpError::RankDeficient { row: index });
        }
        solve_lower_in_place(&self.schur, p, ldp, &mut self.y);
        solve_upper_in_place(&self.schur, p, ldp, &mut self.y);
        // step = L^{-T} (M y - u)
        let st = &mut self.step[..f];
        for (t, uk) in st.iter_mut().zip(&self.u[..f]) {
            *t = -uk;
        }
        for c in 0..p {
            let yc = self.y[c];
            for (t, mk) in st.iter_mut().zip(&self.m[c * ldm..c * ldm + f]) {
                *t += mk * yc;
            }
        }
        self.factor.solve_lt_in_place(st);
        self.fresh = false;
        Ok(())
    }

    /// Longest step in `[0, 1]` that keeps the free variables inside their
    /// bounds, and the first bound met. Ties go to the smallest variable index.
    ///
    /// First, without a division, whether any bound is met before the full
    /// step: `(b - x) / p < 1` exactly when `b - x < p` (`p > 0`; `>` for
    /// `p < 0`), as the division is correctly rounded. That is the usual
    /// answer, and then there is nothing to divide. Otherwise every step
    /// length, without branches, so that the divisions overlap instead of
    /// each one holding up a branch on its result; then the shortest and,
    /// among equals, the smallest index.
    ///
    /// Neither pass picks the bound the step heads for by the step's sign:
    /// that is a coin toss for the branch predictor (and the compiler
    /// turns a select between the two bounds back into a branch). Both
    /// bounds enter instead: the check tests each against its own sign,
    /// and the length is the larger of the two, since the other bound's is
    /// at most 0.
    fn ratio_test(&mut self) -> (f64, Option<(usize, usize, BoundState)>) {
        let n = self.n;
        let (x, lo, hi) = (&self.x[..n], &self.lo[..n], &self.hi[..n]);
        let f = self.factor.dim();
        let (order, step, t) = (self.factor.order(), &self.step[..f], &mut self.scratch[..f]);
        let mut short = false;
        for (&i, &pk) in order.iter().zip(step) {
            let (to_lo, to_hi) = (lo[i] - x[i], hi[i] - x[i]);
            short |= ((pk < 0.0) & (to_lo > pk)) | ((pk > 0.0) & (to_hi < pk));
        }
        if !short {
            return (1.0, None);
        }
        for ((tk, &i), &pk) in t.iter_mut().zip(order).zip(step) {
            let (len_lo, len_hi) = ((lo[i] - x[i]) / pk, (hi[i] - x[i]) / pk);
            // +inf if the bound the step heads for is missing.
            let len = if len_lo > len_hi { len_lo } else { len_hi };
            // A zero step never blocks; rounding may put x a hair outside
            // its bound, which reads as 0.
            let blocks = (pk < 0.0) | (pk > 0.0);
            *tk = if !blocks {
                f64::INFINITY
            } else if len > 0.0 {
                len
            } else {
                0.0
            };
        }
        let alpha = t.iter().fold(1.0, |a: f64, &v| if v < a { v } else { a });
        let mut block: Option<(usize, usize)> = None;
        if alpha < 1.0 {
            for (k, (&tk, &i)) in t.iter().zip(order).enumerate() {
                if tk == alpha && block.is_none_or(|(_, bi)| i < bi) {
                    block = Some((k, i));
                }
            }
        }
        let side = |k: usize| if step[k] < 0.0 { BoundState::Lower } else { BoundState::Upper };
        (alpha, block.map(|(k, i)| (k, i, side(k))))
    }

    /// Bound with the most negative signed multiplier beyond the rounding
    /// tolerance. Bounds added by a zero-length step since the last strict
    /// decrease are only chosen if nothing else is (anti-cycling).
    fn pick_drop(&self) -> Option<usize> {
        let tk = self.tol_k();
        let n = self.n;
        // Slices of length n: the loop carries no bounds check.
        let (state, res, s, lock) =
            (&self.state[..n], &self.res[..n], &self.s[..n], &self.lock[..n]);
        let mut best: Option<(usize, f64)> = None;
        let mut best_locked: Option<(usize, f64)> = None;
        for i in 0..n {
            // By table, not by a branch on the state: the states' pattern
            // is anything, while a wrong-signed multiplier is rare. A free
            // or fixed variable gets sigma = 0, which never qualifies (nor
            // would a NaN).
            let sigma = -(res[i] * WRONG_SIGN[state[i] as usize]);
            if sigma < -tk * s[i] {
                let slot = if lock[i] == self.lock_gen { &mut best_locked } else { &mut best };
                if slot.is_none_or(|(_, v)| sigma < v) {
                    *slot = Some((i, sigma));
                }
            }
        }
        best.or(best_locked).map(|(i, _)| i)
    }

    fn drop_bound(&mut self, j: usize) -> Result<(), QpError> {
        self.state[j] = BoundState::Free;
        self.factor.append(&self.h, self.n, j).inspect_err(|_| {
            self.factor_valid = false;
        })
    }

    // ---------------------------------------------------------- active set

    /// Primal active-set iterations from a feasible `x` consistent with
    /// `state` and a factor of the free block.
    pub(crate) fn active_set(
        &mut self,
        iters: &mut usize,
        budget: usize,
    ) -> Result<Status, QpError> {
        self.lock_gen = self.lock_gen.wrapping_add(1);
        // The gradient is exact here (refreshed before the factor was
        // brought up to date, or now), so the first step starts from it.
        let mut exact = true;
        if !self.fresh {
            self.refresh();
        }
        let mut refines = 0usize;
        loop {
            if exact && (refines > self.settings.max_refine || self.is_stationary()) {
                match self.pick_drop() {
                    None => return Ok(Status::Optimal),
                    Some(j) => {
                        self.drop_bound(j)?;
                        refines = 0;
                        continue;
                    }
                }
            }
            if *iters >= budget {
                return Ok(Status::MaxIterations);
            }
            *iters += 1;
            self.compute_step()?;
            let (alpha, block) = self.ratio_test();
            let n = self.n;
            let (x, lo, hi) = (&mut self.x[..n], &self.lo[..n], &self.hi[..n]);
            for (&i, &pk) in self.factor.order().iter().zip(&self.step) {
                // Not f64::clamp, which checks lo <= hi on every call.
                let v = x[i] + alpha * pk;
                x[i] = if v < lo[i] {
                    lo[i]
                } else if v > hi[i] {
                    hi[i]
                } else {
                    v
                };
            }
            if alpha > 0.0 {
                // Strict decrease: earlier zero-step additions may go again.
                self.lock_gen = self.lock_gen.wrapping_add(1);
            }
            match block {
                Some((k, i, side)) => {
                    self.x[i] = if side == BoundState::Lower { self.lo[i] } else { self.hi[i] };
                    self.state[i] = side;
                    if alpha == 0.0 {
                        self.lock[i] = self.lock_gen;
                    }
                    self.factor.delete(k);
                    refines = 0;
                    if self.p == 0 {
                        // g_F(x + alpha p) = (1 - alpha) g_F exactly, as
                        // H_FF p = -g_F; the bound part is refreshed at the
                        // next subspace minimiser.
                        let shrink = 1.0 - alpha;
                        for &f in self.factor.order() {
                            self.res[f] *= shrink;
                        }
                        exact = false;
                    } else {
                        self.refresh();
                        exact = true;
                    }
                }
                None => {
                    self.refresh();
                    exact = true;
                    refines += 1;
                }
            }
        }
    }

    // ------------------------------------------------ primal-dual active set

    fn state_hash(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for i in 0..self.n {
            let v = match self.state[i] {
                BoundState::Free => continue,
                BoundState::Lower => 1u64,
                BoundState::Upper => 2,
                BoundState::Fixed => 3,
            };
            h ^= (i as u64) << 2 | v;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        h
    }

    /// The paper's block method (appendix, eq. 12-13), the primal-dual
    /// active set. Returns `None` when it cycles (a working set repeats) or
    /// exhausts its budget, leaving `x` clamped into the bounds and `state`
    /// as the last working set.
    pub(crate) fn primal_dual_active_set(
        &mut self,
        iters: &mut usize,
    ) -> Result<Option<Status>, QpError> {
        let n = self.n;
        let tk = self.tol_k();
        for seen in 0..self.settings.pdas_max_iter {
            // The factor of this working set, with the gradient refreshed
            // first; then the free-block solve (eq. 12) with iterative
            // refinement.
            self.sync_factor()?;
            for _ in 0..=self.settings.max_refine {
                if self.is_stationary() {
                    break;
                }
                *iters += 1;
                self.compute_step()?;
                for (k, &i) in self.factor.order().iter().enumerate() {
                    self.x[i] += self.step[k];
                }
                self.refresh();
            }
            // Eq. 13: saturate every violator, release by gradient sign.
            let mut changes = 0;
            for i in 0..n {
                let (xi, l, u) = (self.x[i], self.lo[i], self.hi[i]);
                let xtol = tk * (1.0 + xi.abs());
                let new = match self.state[i] {
                    BoundState::Free if xi < l - xtol => BoundState::Lower,
                    BoundState::Free if xi > u + xtol => BoundState::Upper,
                    BoundState::Lower if self.res[i] < -tk * self.s[i] => BoundState::Free,
                    BoundState::Upper if self.res[i] > tk * self.s[i] => BoundState::Free,
                    s => s,
                };
                if new != self.state[i] {
                    changes += 1;
                    self.state[i] = new;
                    match new {
                        BoundState::Lower => self.x[i] = l,
                        BoundState::Upper => self.x[i] = u,
                        _ => {}
                    }
                }
            }
            self.fresh = false;
            if changes == 0 {
                for i in 0..n {
                    self.x[i] = self.x[i].clamp(self.lo[i], self.hi[i]);
                }
                return Ok(Some(Status::Optimal));
            }
            let hsh = self.state_hash();
            if self.hist[..seen.min(HISTORY)].contains(&hsh) {
                break;
            }
            self.hist[seen % HISTORY] = hsh;
        }
        for i in 0..n {
            self.x[i] = self.x[i].clamp(self.lo[i], self.hi[i]);
        }
        self.fresh = false;
        Ok(None)
    }

    // ------------------------------------------------------------- report

    /// Fills the solution and its KKT certificate from a fresh gradient.
    pub(crate) fn finish(&mut self, status: Status, iterations: usize, fell_back: bool) {
        let (n, p) = (self.n, self.p);
        if !self.fresh {
            self.refresh();
        }
        // The multipliers and their wrong-signed parts, then the measures
        // in registers. Per state: whether the bound is held.
        const HELD: [f64; 4] = {
            let mut t = [1.0; 4];
            t[BoundState::Free as usize] = 0.0;
            t
        };
        let (res, state) = (&self.res[..n], &self.state[..n]);
        let g = if p == 0 { res } else { &self.g[..n] };
        let (z, wrong) = (&mut self.sol.z[..n], &mut self.scratch[..n]);
        for i in 0..n {
            let st = state[i] as usize;
            // r or +0 (not -0).
            z[i] = res[i] * HELD[st] + 0.0;
            wrong[i] = z[i] * WRONG_SIGN[st];
        }
        let [stationarity, feasibility, complementarity, dual_sign, obj] = kkt_measures(
            self.settings.simd,
            KktRows {
                x: &self.x[..n],
                lo: &self.lo[..n],
                hi: &self.hi[..n],
                res,
                z,
                wrong,
                g,
                d: &self.d[..n],
            },
        );
        let mut kkt = Kkt { stationarity, feasibility, complementarity, dual_sign };
        for k in 0..p {
            kkt.feasibility = kkt.feasibility.max(self.r[k].abs());
        }
        self.sol.x[..n].copy_from_slice(&self.x[..n]);
        self.sol.y[..p].copy_from_slice(&self.y[..p]);
        self.sol.active[..n].copy_from_slice(&self.state[..n]);
        self.sol.n = n;
        self.sol.p = p;
        self.sol.status = status;
        self.sol.iterations = iterations;
        self.sol.fell_back = fell_back;
        self.sol.kkt = kkt;
        self.sol.objective = obj;
        self.sol.valid = status != Status::Infeasible;
    }

    /// Solves the loaded problem from the prepared start (box or equality).
    pub(crate) fn solve_prepared(
        &mut self,
        mut iters: usize,
        use_pdas: bool,
    ) -> Result<&Solution, QpError> {
        let budget = self.settings.iter_budget(self.n) + iters;
        let mut fell_back = false;
        if use_pdas {
            if let Some(st) = self.primal_dual_active_set(&mut iters)? {
                self.finish(st, iters, false);
                return Ok(&self.sol);
            }
            fell_back = true;
            self.sync_factor()?;
        }
        let st = self.active_set(&mut iters, budget)?;
        self.finish(st, iters, fell_back);
        Ok(&self.sol)
    }
}

#[cfg(test)]
mod tests {
    /// The ratio test's division-free check: `(b - x) / p < 1` exactly when
    /// `b - x < p` for `p > 0`, and when `b - x > p` for `p < 0` (the
    /// division is correctly rounded), over magnitudes from subnormal to
    /// huge and values a few ulps apart.
    #[test]
    fn step_shortening_needs_no_division() {
        let mut rng = cdpr_rng::Rng::new(0x2545_f491_4f6c_dd1d);
        let mut next = move || rng.next_u64();
        let mut checked = 0;
        for _ in 0..200_000 {
            let bits = next();
            let p = f64::from_bits(bits >> 2) * if bits & 1 == 0 { 1.0 } else { -1.0 };
            let room = match next() % 4 {
                // A few ulps from p, either side.
                0 => f64::from_bits(p.to_bits().wrapping_add(next() % 9).wrapping_sub(4)),
                1 => -p,
                2 => p * 0.5f64.powi((next() % 80) as i32),
                _ => f64::from_bits(next() >> 2) * if next() & 1 == 0 { 1.0 } else { -1.0 },
            };
            if !p.is_finite() || p == 0.0 || !room.is_finite() {
                continue;
            }
            let short = if p > 0.0 { room < p } else { room > p };
            assert_eq!(room / p < 1.0, short, "room {room:e} p {p:e}");
            checked += 1;
        }
        assert!(checked > 100_000);
    }
}
