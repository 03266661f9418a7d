//! Settings, warm starts and the solution report shared by the solvers.

use alloc::vec;
use alloc::vec::Vec;

/// Which algorithm [`BoxQp`](crate::BoxQp) runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Primal active-set method with Cholesky updates (the default): one
    /// bound enters or leaves per iteration, finite termination.
    #[default]
    ActiveSet,
    /// The paper's block method (Santos, Chemori, Gouttefarde, ICRA 2020,
    /// appendix, eq. 12-13), the primal-dual active set strategy
    /// (Hintermüller, Ito, Kunisch 2002; Kunisch, Rendl 2003): free-block
    /// solve, then saturate every violated bound and release every bound
    /// whose gradient has the wrong sign, all at once. It can cycle; when it
    /// does the solver falls back to [`Method::ActiveSet`] and sets
    /// [`Solution::fell_back`]. Only meaningful for box QPs: the equality
    /// solver always uses the active-set method.
    PrimalDualActiveSet,
}

/// The register width of the dense kernels (see the crate docs,
/// "Kernels").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
#[non_exhaustive]
pub enum Simd {
    /// The widest this CPU has (the default): four lanes with fused
    /// multiply-adds on x86-64 with AVX2 and FMA, two lanes elsewhere.
    #[default]
    Auto,
    /// Two lanes (SSE2 on x86-64, NEON on aarch64) on any CPU: the path of
    /// every CPU without AVX2, forced, so that tests and benchmarks can run
    /// and compare it on a machine that has AVX2. Results differ from
    /// [`Simd::Auto`] on such a machine by rounding only.
    Portable,
}

/// Solver settings. Build with [`Settings::default`] and the builder methods.
///
/// ```
/// use cdpr_qp::{Method, Settings};
/// let s = Settings::default().method(Method::PrimalDualActiveSet).max_iter(200);
/// assert_eq!(s.max_iter, Some(200));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Settings {
    /// Algorithm for box QPs.
    pub method: Method,
    /// Maximum number of iterations (linear solves with the free block,
    /// refinement steps included). `None` (the default): `10 n + 100`.
    pub max_iter: Option<usize>,
    /// Maximum iterative-refinement steps per working set (default 3).
    pub max_refine: usize,
    /// Tolerance factor `c`: a residual or multiplier counts as zero when it
    /// is below `c (n + 1) eps s_i`, where `s_i = sum_j |h_ij x_j| + |d_i|`
    /// (plus `|A^T| |y|`) bounds the rounding error of that very quantity.
    /// Default 4.
    pub tol_factor: f64,
    /// Iteration budget of [`Method::PrimalDualActiveSet`] before it is
    /// declared cycling (default 50). A repeated working set is detected
    /// earlier.
    pub pdas_max_iter: usize,
    /// Relative tolerance on the phase-1 infeasibility (sum of artificial
    /// variables over the row scales) under which `A x = b` counts as
    /// satisfied. Default `1e-9`.
    pub feas_tol: f64,
    /// Register width of the dense kernels (default [`Simd::Auto`]).
    pub simd: Simd,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            method: Method::ActiveSet,
            max_iter: None,
            max_refine: 3,
            tol_factor: 4.0,
            pdas_max_iter: 50,
            feas_tol: 1e-9,
            simd: Simd::Auto,
        }
    }
}

impl Settings {
    /// Sets [`Settings::method`].
    pub fn method(mut self, m: Method) -> Self {
        self.method = m;
        self
    }
    /// Sets [`Settings::max_iter`] to `k`.
    pub fn max_iter(mut self, k: usize) -> Self {
        self.max_iter = Some(k);
        self
    }
    /// Sets [`Settings::max_refine`].
    pub fn max_refine(mut self, k: usize) -> Self {
        self.max_refine = k;
        self
    }
    /// Sets [`Settings::tol_factor`].
    pub fn tol_factor(mut self, c: f64) -> Self {
        self.tol_factor = c;
        self
    }
    /// Sets [`Settings::pdas_max_iter`].
    pub fn pdas_max_iter(mut self, k: usize) -> Self {
        self.pdas_max_iter = k;
        self
    }
    /// Sets [`Settings::feas_tol`].
    pub fn feas_tol(mut self, t: f64) -> Self {
        self.feas_tol = t;
        self
    }
    /// Sets [`Settings::simd`].
    pub fn simd(mut self, simd: Simd) -> Self {
        self.simd = simd;
        self
    }
    pub(crate) fn iter_budget(&self, n: usize) -> usize {
        self.max_iter.unwrap_or(10 * n + 100)
    }
}

/// Where a variable sits in the working set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub enum BoundState {
    /// Strictly between its bounds (or at one without it being imposed).
    #[default]
    Free,
    /// Held at `lo`.
    Lower,
    /// Held at `hi`.
    Upper,
    /// `lo == hi`: always held.
    Fixed,
}

impl BoundState {
    /// Whether the variable is held at a bound.
    pub fn is_active(self) -> bool {
        self != BoundState::Free
    }
}

/// How to start a solve.
#[derive(Debug, Clone, Copy, Default)]
pub enum WarmStart<'a> {
    /// No prior information: start from the bound-clamped diagonal Newton
    /// point `clamp(-d_i / h_ii)`.
    #[default]
    Cold,
    /// Start from this solver's previous solution and working set (the MPC
    /// path). Falls back to [`WarmStart::Cold`] if there is none of that size.
    Previous,
    /// Start from this point (clamped into the bounds); variables exactly at
    /// a bound start active.
    Primal(&'a [f64]),
    /// Start from this working set; free variables start from the previous
    /// solution clamped into the bounds. Inconsistent states (e.g. `Lower`
    /// on an infinite bound) are corrected.
    Active(&'a [BoundState]),
    /// Start from this point and this working set together (what an MPC
    /// builds by shifting the previous solution one step along the horizon).
    /// Variables held by the working set are put on their bound; the others
    /// take the point's value clamped into the bounds.
    PrimalActive(&'a [f64], &'a [BoundState]),
}

/// Outcome of a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Status {
    /// KKT conditions hold to the rounding-level tolerances.
    #[default]
    Optimal,
    /// The iteration budget ran out; `x` is the best (last, feasible) iterate.
    MaxIterations,
    /// `{A x = b, lo <= x <= hi}` is empty; [`Solution::eq_multipliers`] then
    /// holds a Farkas certificate.
    Infeasible,
}

impl Status {
    /// `"optimal"`, `"max_iterations"` or `"infeasible"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Optimal => "optimal",
            Status::MaxIterations => "max_iterations",
            Status::Infeasible => "infeasible",
        }
    }
}

/// KKT certificate of the returned point, all in absolute units and
/// infinity norms. With `z` the bound multipliers and `y` the equality
/// multipliers, stationarity is `H x + d - A^T y - z = 0`, `z_i >= 0` at a
/// lower bound and `z_i <= 0` at an upper bound.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kkt {
    /// `|| H x + d - A^T y - z ||_inf`.
    pub stationarity: f64,
    /// Largest bound violation or `|A x - b|` entry.
    pub feasibility: f64,
    /// `max_i max(z_i, 0) (x_i - lo_i) + max(-z_i, 0) (hi_i - x_i)`.
    pub complementarity: f64,
    /// Largest wrong-signed multiplier magnitude (0 when all signs are right).
    pub dual_sign: f64,
}

/// The result of a solve. Slices have the problem's length `n` (or `p`).
#[derive(Debug, Clone)]
pub struct Solution {
    pub(crate) x: Vec<f64>,
    pub(crate) z: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) active: Vec<BoundState>,
    pub(crate) n: usize,
    pub(crate) p: usize,
    pub(crate) status: Status,
    pub(crate) iterations: usize,
    pub(crate) fell_back: bool,
    pub(crate) kkt: Kkt,
    pub(crate) objective: f64,
    pub(crate) valid: bool,
}

impl Solution {
    pub(crate) fn new(cap_n: usize, cap_p: usize) -> Self {
        Self {
            x: vec![0.0; cap_n],
            z: vec![0.0; cap_n],
            y: vec![0.0; cap_p],
            active: vec![BoundState::Free; cap_n],
            n: 0,
            p: 0,
            status: Status::Optimal,
            iterations: 0,
            fell_back: false,
            kkt: Kkt::default(),
            objective: 0.0,
            valid: false,
        }
    }
    /// The minimiser (or best iterate).
    pub fn x(&self) -> &[f64] {
        &self.x[..self.n]
    }
    /// Bound multipliers `z` (zero for free variables; see [`Kkt`] for signs).
    pub fn multipliers(&self) -> &[f64] {
        &self.z[..self.n]
    }
    /// Equality multipliers `y`, or the Farkas certificate when
    /// [`Status::Infeasible`] (then `y^T b > sup { y^T A x : lo <= x <= hi }`).
    pub fn eq_multipliers(&self) -> &[f64] {
        &self.y[..self.p]
    }
    /// Final working set, one state per variable.
    pub fn active(&self) -> &[BoundState] {
        &self.active[..self.n]
    }
    /// Indices of the variables held at a bound, ascending.
    pub fn active_indices(&self) -> impl Iterator<Item = usize> + '_ {
        self.active().iter().enumerate().filter(|(_, s)| s.is_active()).map(|(i, _)| i)
    }
    /// Outcome.
    pub fn status(&self) -> Status {
        self.status
    }
    /// Iterations: linear solves with the free block (refinement steps and,
    /// for equalities, phase-1 pivots included).
    pub fn iterations(&self) -> usize {
        self.iterations
    }
    /// Whether [`Method::PrimalDualActiveSet`] cycled and the active-set
    /// method finished.
    pub fn fell_back(&self) -> bool {
        self.fell_back
    }
    /// KKT certificate.
    pub fn kkt(&self) -> &Kkt {
        &self.kkt
    }
    /// `1/2 x^T H x + d^T x`.
    pub fn objective(&self) -> f64 {
        self.objective
    }
}

#[cfg(test)]
mod tests {
    use super::Settings;

    #[test]
    fn iteration_budget_is_the_default_only_when_unset() {
        assert_eq!(Settings::default().iter_budget(24), 340);
        assert_eq!(Settings::default().max_iter(7).iter_budget(24), 7);
        // Zero is a budget of its own, not a stand-in for the default.
        assert_eq!(Settings::default().max_iter(0).iter_budget(24), 0);
    }
}
