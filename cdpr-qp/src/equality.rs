//! Problem 2: box QP with linear equalities `A x = b`.
//!
//! Primal range-space active-set method. Phase 1 is the feasibility simplex
//! of [`Feasibility`](crate::Feasibility): it returns a feasible vertex, whose
//! basic columns make `A_F` nonsingular, or a Farkas certificate. Phase 2 is
//! the same active-set loop as [`BoxQp`](crate::BoxQp), with the step taken
//! from the KKT system of the free block through the Schur complement
//! `S = A_F H_FF^{-1} A_F^T` (`p x p`), built from the same updated Cholesky
//! factor of `H_FF`.
//!
//! Why range-space: the tension distribution has `p = 6` equalities and
//! `n = 8` variables, so `S` is tiny and costs O(p f^2) to form, while the
//! factor of `H_FF` (the expensive part) is shared, update for update, with
//! the box solver. A null-space method would need a second factorisation
//! (of `Z^T H Z`) whose updates change with every bound, and Goldfarb-Idnani
//! would need the factor of the whole `H` even when most variables sit at a
//! bound.
//!
//! In exact arithmetic adding a blocking bound never makes `A_F` rank
//! deficient (the step that hits it has a nonzero component there). In
//! floating point it can, where the exact step component is zero and only its
//! rounding noise hits the bound: at the degenerate vertices that symmetric
//! poses of cable robots give phase 1, or with rows of `A` of very different
//! scales. Three rules keep the working set independent and the answer exact:
//! at a vertex (`f = p`) the step is computed as the pure residual correction
//! `A_F^{-1} r` and never blocks; a step component within the rounding error
//! of the iterate and of the step does not block; and a working set that has
//! lost rank anyway (a warm start, say) gets a bound released, the one whose
//! column restores the missing direction, by a test relative to the
//! magnitudes it sums (so that no scaling of rows or columns changes it).
//! Only when no bound can restore the rank are the rows of `A` dependent, and
//! that is [`QpError::RankDeficient`]. With `p = n` the equalities fix the
//! point: phase 1 finds it (or proves it outside the bounds) and phase 2
//! confirms it.

use crate::core::Core;
use crate::factor::NONE;
use crate::feasibility::Phase1;
use crate::types::{BoundState, Settings, Solution, Status, WarmStart};
use crate::{QpError, QpSolver};

/// Dense QP with bounds and linear equalities:
/// `min 1/2 x^T H x + d^T x` s.t. `A x = b`, `lo <= x <= hi`.
///
/// `A` is `p x n` column-major (leading dimension `p`), `p = b.len() <= n`.
///
/// ```
/// use cdpr_qp::{EqualityQp, QpSolver, Status, WarmStart};
/// let mut qp = EqualityQp::new(3, 1);
/// // min 1/2 |x|^2  s.t. x0 + x1 + x2 = 3, x0 <= 0.5
/// let h = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
/// let sol = qp
///     .solve(&h, &[0.0; 3], &[1.0; 3], &[3.0], &[f64::NEG_INFINITY; 3], &[0.5, f64::INFINITY, f64::INFINITY], WarmStart::Cold)
///     .unwrap();
/// assert_eq!(sol.status(), Status::Optimal);
/// assert!((sol.x()[1] - 1.25).abs() < 1e-14);
/// ```
#[derive(Debug, Clone)]
pub struct EqualityQp {
    core: Core,
    ph: Phase1,
}

impl EqualityQp {
    /// A solver for up to `cap_n` variables and `cap_p` equalities.
    pub fn new(cap_n: usize, cap_p: usize) -> Self {
        Self::with_settings(cap_n, cap_p, Settings::default())
    }

    /// As [`EqualityQp::new`] with settings.
    pub fn with_settings(cap_n: usize, cap_p: usize, settings: Settings) -> Self {
        Self { core: Core::new(cap_n, cap_p, settings), ph: Phase1::new(cap_n, cap_p) }
    }

    /// Loads a problem without solving it.
    ///
    /// # Errors
    /// Capacity, dimension, non-finite, crossed-bound errors
    /// and [`QpError::TooManyEqualities`].
    pub fn set_problem(
        &mut self,
        h: &[f64],
        d: &[f64],
        a: &[f64],
        b: &[f64],
        lo: &[f64],
        hi: &[f64],
    ) -> Result<(), QpError> {
        self.core.load(h, d, a, b, lo, hi)
    }

    /// Loads and solves a problem. Infeasibility is a [`Status`], not an error.
    ///
    /// # Errors
    /// As [`EqualityQp::set_problem`], plus [`QpError::NotPositiveDefinite`]
    /// and [`QpError::RankDeficient`].
    pub fn solve(
        &mut self,
        h: &[f64],
        d: &[f64],
        a: &[f64],
        b: &[f64],
        lo: &[f64],
        hi: &[f64],
        warm: WarmStart<'_>,
    ) -> Result<&Solution, QpError> {
        self.set_problem(h, d, a, b, lo, hi)?;
        self.resolve(warm)
    }

    /// Replaces `A` and `b` (same `p`).
    ///
    /// # Errors
    /// Dimension and non-finite errors.
    pub fn update_equalities(&mut self, a: &[f64], b: &[f64]) -> Result<(), QpError> {
        let (n, p) = (self.core.n, self.core.p);
        crate::validate::len("b", b.len(), p)?;
        Core::load_vec("a", &mut self.core.a, a, p * n)?;
        Core::load_vec("b", &mut self.core.b, b, p)
    }

    /// Whether the warm start point satisfies `A x = b` to the phase-1 tolerance.
    fn warm_is_feasible(&self) -> bool {
        let c = &self.core;
        let (n, p) = (c.n, c.p);
        for k in 0..p {
            let mut r = c.b[k];
            let mut s = c.b[k].abs();
            for j in 0..n {
                let t = c.a[j * p + k] * c.x[j];
                r -= t;
                s += t.abs();
            }
            if r.abs() > c.settings.feas_tol * s.max(f64::MIN_POSITIVE) {
                return false;
            }
        }
        true
    }

    fn phase1(&mut self) -> Result<&Solution, QpError> {
        let c = &mut self.core;
        let (n, p) = (c.n, c.p);
        let (a, b, lo, hi) = (&c.a[..p * n], &c.b[..p], &c.lo[..n], &c.hi[..n]);
        let feasible = self.ph.run(a, b, lo, hi, c.settings.feas_tol);
        c.x[..n].copy_from_slice(&self.ph.x[..n]);
        c.fresh = false;
        if !feasible {
            c.y[..p].copy_from_slice(&self.ph.y[..p]);
            for i in 0..n {
                c.state[i] = if lo[i] == hi[i] { BoundState::Fixed } else { BoundState::Free };
            }
            let pivots = self.ph.pivots;
            c.finish(Status::Infeasible, pivots, false);
            return Ok(&c.sol);
        }
        if let Err(row) = self.ph.drive_out_artificials(a, lo, hi) {
            return Err(QpError::RankDeficient { row });
        }
        for i in 0..n {
            let xi = c.x[i];
            c.state[i] = if lo[i] == hi[i] {
                BoundState::Fixed
            } else if self.ph.pos[i] != NONE {
                BoundState::Free
            } else if xi == lo[i] {
                BoundState::Lower
            } else if xi == hi[i] {
                BoundState::Upper
            } else {
                BoundState::Free
            };
        }
        c.y[..p].fill(0.0);
        c.sync_factor()?;
        let pivots = self.ph.pivots;
        c.solve_prepared(pivots, false)
    }
}

impl QpSolver for EqualityQp {
    fn resolve(&mut self, warm: WarmStart<'_>) -> Result<&Solution, QpError> {
        if self.core.p == 0 {
            let c = &mut self.core;
            c.start(warm)?;
            c.sync_factor()?;
            return c.solve_prepared(0, false);
        }
        if !matches!(warm, WarmStart::Cold) {
            self.core.start(warm)?;
            if self.warm_is_feasible() {
                // A warm working set whose A_F is rank deficient is not an
                // error of the problem: phase 1 then finds a proper start.
                let warm_run = self
                    .core
                    .sync_factor()
                    .and_then(|()| self.core.solve_prepared(0, false).map(|_| ()));
                match warm_run {
                    Ok(()) => return Ok(&self.core.sol),
                    Err(QpError::RankDeficient { .. }) => {}
                    Err(e) => return Err(e),
                }
            }
        }
        self.phase1()
    }

    crate::core::forward_to_core!();
}
