//! Exact, allocation-free dense QP solvers for real-time control.
//!
//! `cdpr-qp` is the optimisation engine under the MPC and the tension
//! distribution of `cdpr`, and knows nothing about robots. It solves
//!
//! 1. box QPs, `min 1/2 x^T H x + d^T x` s.t. `lo <= x <= hi` ([`BoxQp`]);
//! 2. box QPs with equalities `A x = b` ([`EqualityQp`]);
//! 3. feasibility of `{A x = b, lo <= x <= hi}`, with a point or a Farkas
//!    certificate ([`Feasibility`]);
//!
//! with `H` dense symmetric positive definite, column-major (pass an
//! nalgebra matrix with `.as_slice()`). Only the lower triangle of `H` is
//! read, as in LAPACK; [`check_symmetric`] validates a matrix from outside. A solver is built once for a capacity;
//! [`BoxQp::solve`], [`QpSolver::resolve`] and the `update_*` methods then
//! never allocate, and a problem may be smaller than the capacity.
//!
//! ```
//! use cdpr_qp::{BoxQp, QpSolver, Status, WarmStart};
//!
//! // H = [[4, 1], [1, 2]], d = (-8, -3), 0 <= x <= 1.5
//! let h = [4.0, 1.0, 1.0, 2.0];
//! let mut qp = BoxQp::new(8);
//! let sol = qp.solve(&h, &[-8.0, -3.0], &[0.0; 2], &[1.5; 2], WarmStart::Cold)?;
//! assert_eq!(sol.status(), Status::Optimal);
//! assert_eq!(sol.x()[0], 1.5); // held at its upper bound
//! assert!((sol.x()[1] - 0.75).abs() < 1e-15);
//! assert!(sol.kkt().stationarity < 1e-14);
//!
//! // Next control period: new linear term, warm start from the last active set.
//! qp.update_d(&[-4.0, -3.0])?;
//! let sol = qp.resolve(WarmStart::Previous)?;
//! assert!(sol.active().iter().all(|s| !s.is_active()));
//! # Ok::<(), cdpr_qp::QpError>(())
//! ```
//!
//! # The default method: primal active set
//!
//! The iterate `x` is always feasible. The *working set* holds the
//! variables fixed at a bound; the others are *free* and `L L^T = H_FF` is
//! kept for them. Each iteration computes the step to the minimiser with the
//! working set fixed, `p_F = -H_FF^{-1} g_F`, and moves along it until the
//! first blocking bound, which then enters the working set (one bound per
//! iteration). At a minimiser of the working set, the multipliers `z_i = g_i`
//! of the held bounds are priced and the bound with the most negative signed
//! multiplier leaves (one bound per iteration). The factor is *updated* when a
//! variable enters (new last row, O(f^2)) or leaves (row/column delete plus a
//! rank-one update, O((f-k)^2)); it is only recomputed when the solve starts
//! from a set differing from the factored one in more than a quarter of the
//! variables, or when `H` changed (detected by comparing with the stored copy,
//! so an unchanged `H` reuses the factor across solves).
//!
//! * **Tie rules.** Blocking bounds at the same step length: the smallest
//!   variable index enters. Equal multipliers: the smallest index leaves.
//! * **Zero tests.** A residual or multiplier is zero when it is below
//!   `c (n + 1) eps s_i` with `s_i = (sum_j |h_ij|) max_j |x_j| + |d_i|`
//!   (plus `|A^T||y|`), a bound on `sum_j |h_ij x_j| + |d_i|` and so on
//!   the rounding error of that very quantity (the row sums of `|H|` are
//!   computed once per `H`)
//!   ([`Settings::tol_factor`], `c = 4`). There is no other tolerance: the
//!   active set is decided by signs, not by a convergence threshold.
//! * **Finite termination and anti-cycling.** `H` is positive definite, so
//!   each working set has one minimiser, and the objective strictly decreases
//!   between two minimisers unless every step between them has length zero.
//!   A zero step only happens when a free variable sits on a bound (a tie);
//!   that bound is then added and *locked*: locked bounds are not dropped
//!   until a step of positive length is taken (unless nothing else can be
//!   dropped). With Dantzig pricing the same bound then leaves again and the
//!   locked set only grows, so no working set repeats. [`Settings::max_iter`]
//!   bounds the work in any case and returns the best (feasible) iterate
//!   with [`Status::MaxIterations`].
//! * **Ill-conditioning.** The Cholesky factorisation is backward stable;
//!   the gradient is recomputed from the original `H` at each working-set
//!   minimiser, and the step is repeated from it (iterative refinement,
//!   [`Settings::max_refine`]) until the stationarity residual is at the
//!   rounding level. No regularisation is added. Pivots below `n eps h_jj`
//!   are reported as [`QpError::NotPositiveDefinite`]: beyond `kappa ~ 1e13`
//!   the factor has no correct digit. Tests cover `kappa = 1e12`.
//! * **Warm starts** ([`WarmStart`]): from the previous solution, a point, or
//!   a working set. In an MPC the active set changes little between periods,
//!   so a solve is usually one factorisation of `H_FF` and one to three
//!   triangular solves, plus two products with `H`: the gradient for the
//!   first step, and the gradient at the working-set minimiser that
//!   certifies it and prices the bounds. The first gradient is formed
//!   before the factorisation. A small free block (up to 32 variables)
//!   carries it as an extra row, which hands the first step its forward
//!   solve `L^{-1} g_F`: at that size a separate forward solve costs more
//!   than the extra row, as its steps wait on each other. Loading `H`
//!   copies its lower triangle mirrored, so that the products run down
//!   whole columns.
//!
//! # Kernels
//!
//! The dense kernels (Cholesky, triangular solves, products with `H`) are
//! written once over a SIMD register width chosen at run time: four lanes
//! with fused multiply-adds on x86-64 CPUs with AVX2 and FMA, through
//! `pulp`'s safe feature dispatch, and two lanes (`wide`: SSE2, NEON)
//! everywhere else. A baseline x86-64 build therefore uses AVX2 where the
//! CPU has it. The two paths differ only in rounding.
//!
//! [`Settings::simd`] set to [`Simd::Portable`] forces the two-lane path on
//! any CPU, so that tests and benchmarks can run and compare both paths on
//! a machine with AVX2 (one solver per path, side by side in one test
//! binary; the "(portable)" rows of the benchmarks). It is a setting of each
//! solver rather than a process-wide switch because the test harness runs
//! tests on parallel threads of one process: a global flag set by one test
//! would move the solves of every other test running at that moment to the
//! other path, and a binary could compare the paths only by running its
//! tests one at a time. It costs nothing measurable on the hot path: each
//! kernel call tests one byte of the settings, a branch that always goes
//! the same way, before the CPU check it already makes (a cached atomic
//! load). [`cholesky_in_place`], which takes no settings, always runs the
//! widest path.
//!
//! At MPC sizes (tens of variables) a solve waits on dependency chains
//! more than on arithmetic, so the kernels order their work to keep those
//! chains short: the backward solve adds the unknowns found last at the end
//! of its dot products, the Cholesky takes both pivots of a column pair
//! from its 2 x 2 block and scales columns beside the next pivots, the
//! ratio test computes every step length before it compares any, and the
//! KKT report, a solve's last work, takes its maxima in registers. Their
//! loops walk exact chunks, so that they carry no bounds checks.
//!
//! Nor do the loops over the variables branch on what the data happens to
//! be: pricing reads a bound's sign from a table by its state, the ratio
//! test compares against both bounds instead of picking one by the step's
//! sign, and the free set is listed without a branch per variable. Such
//! branches follow no pattern a predictor could learn (the working set is
//! anything), and at these sizes their mispredictions cost more than the
//! work around them.
//!
//! # The paper's method: primal-dual active set ([`Method::PrimalDualActiveSet`])
//!
//! The block method of the paper's appendix (Santos, Chemori, Gouttefarde,
//! ICRA 2020, eq. 12-13): solve the free block, saturate *every* violated
//! bound and release *every* bound whose gradient has the wrong sign at
//! once, repeat. That is the primal-dual active set strategy of
//! Hintermüller, Ito and Kunisch (SIAM J. Optim. 13(3), 2002), studied for
//! box constraints by Kunisch and Rendl (SIAM J. Optim. 14(1), 2003): the
//! next working set holds the free variables that violate a bound and the
//! held ones whose multiplier has the right sign, all decided from the same
//! iterate, which makes it a semismooth Newton method on the
//! complementarity conditions. It is fast when `H` is close to an M-matrix,
//! but it can cycle otherwise: on the 3 x 3 example of
//! `tests/problems/pdas.rs` (`H = B^T B + 0.01 I`, kappa = 8.5e2, mixed-sign
//! off-diagonals) it cycles through `{} -> {x0} -> {x0, x1, x2} -> {x2} -> {x0}`. A
//! repeated working set (or [`Settings::pdas_max_iter`]) is detected, and
//! the solve falls back to the active-set method from the last iterate
//! clamped into the bounds, with [`Solution::fell_back`] set.
//!
//! # Equalities
//!
//! See [`EqualityQp`]: phase 1 is the [`Feasibility`] simplex, phase 2 the
//! same active-set loop with a range-space (Schur complement) KKT step.
//!
//! # `no_std`
//!
//! The crate is `no_std` with `alloc`; allocation happens only in the
//! constructors. Disable the default `std` feature to build without `std`.
#![no_std]
#![forbid(unsafe_code)]

extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

mod boxqp;
mod core;
mod equality;
mod error;
mod factor;
mod feasibility;
mod kernels;
mod types;
mod validate;

pub use boxqp::BoxQp;
pub use equality::EqualityQp;
pub use error::QpError;
pub use feasibility::{Certificate, Feasibility, FeasibilityResult};
pub use kernels::cholesky_in_place;
pub use types::{BoundState, Kkt, Method, Settings, Simd, Solution, Status, WarmStart};
pub use validate::check_symmetric;

/// Common interface of the QP solvers: change data in place, re-solve.
///
/// The `update_*` methods copy into storage sized at construction and never
/// allocate; they keep the dimensions of the last loaded problem.
pub trait QpSolver {
    /// Solves the loaded problem again from `warm`.
    ///
    /// # Errors
    /// [`QpError::NotPositiveDefinite`] (and [`QpError::RankDeficient`] for
    /// equalities) when the factorisation fails; a warm-start slice of the
    /// wrong length.
    fn resolve(&mut self, warm: WarmStart<'_>) -> Result<&Solution, QpError>;
    /// Replaces `H` (`n x n`, column-major, lower triangle read). The
    /// factor is kept if the lower triangle is bit-identical to the stored one.
    ///
    /// # Errors
    /// Dimension or non-finite errors.
    fn update_h(&mut self, h: &[f64]) -> Result<(), QpError>;
    /// Replaces `d`.
    ///
    /// # Errors
    /// Dimension or non-finite errors.
    fn update_d(&mut self, d: &[f64]) -> Result<(), QpError>;
    /// Replaces the bounds.
    ///
    /// # Errors
    /// Dimension, NaN or crossed-bound errors.
    fn update_bounds(&mut self, lo: &[f64], hi: &[f64]) -> Result<(), QpError>;
    /// The last solution.
    fn solution(&self) -> &Solution;
    /// Current settings.
    fn settings(&self) -> &Settings;
    /// Replaces the settings (takes effect at the next solve).
    fn set_settings(&mut self, settings: Settings);
}
