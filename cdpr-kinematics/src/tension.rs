//! Tension distribution: tensions `tau` with `W tau + w = 0` and
//! `tau_min <= tau <= tau_max`, where `w` is the external wrench on the platform (gravity
//! included; [`GenericRobot::gravity_wrench`] by default) and `W` the wrench matrix
//! ([static equilibrium](https://github.com/cdpr-rs/cdpr/blob/main/docs/conventions.md#static-equilibrium)).
//!
//! A [`TensionDistribution`] is built once (it owns the QP solvers and buffers) and then
//! distributes wrenches without allocating. Every method returns a [`TdResult`]: the
//! tensions, whether they are feasible, the equilibrium residual `|W tau + w|_2` and a
//! [`TdStatus`]. The returned tensions are **always within the limits**: when a method's
//! own answer leaves them, it is clamped into the box (and the residual then shows the
//! wrench that is lost), [`TdResult::limit_violation`] tells by how much the method
//! missed and at which cable ([`TdResult::violating_cable`]), and
//! [`TdResult::raw_tensions`] keeps the method's own, unclamped answer.
//!
//! # Methods ([`TdMethod`])
//!
//! * **Closed form** (Pott, Bruckmann, Mikelsons, "Closed-form force distribution for
//!   parallel wire robots", Computational Kinematics 2009, Springer, pp. 25-34):
//!   `tau = tau_m - W^+ (w + W tau_m)`, `tau_m = (tau_min + tau_max) / 2`: the solution
//!   nearest the middle of the box. It may leave the limits, and then says so
//!   ([`TdStatus::LimitsViolated`]).
//! * **Improved closed form** (A. Pott, "An improved force distribution algorithm for
//!   over-constrained cable-driven parallel robots", Computational Kinematics 2013,
//!   Mechanisms and Machine Science 15, Springer 2014, pp. 139-146): while the closed
//!   form leaves the limits and more than n cables are free, the cable with the largest
//!   violation is fixed at the limit it violates, its force moves into the wrench, and
//!   the closed form is re-solved for the free cables. The first pass is the plain closed
//!   form, and the pass with the smallest violation is returned, so this method is never
//!   worse than the plain one at staying within the limits.
//! * **QP** (minimum-norm tension distributions as in T. Bruckmann, A. Pott, M. Hiller,
//!   "Calculating force distributions for redundantly actuated tendon-based Stewart
//!   platforms", Advances in Robot Kinematics 2006, Springer, pp. 403-412):
//!   `min (tau - tau_ref)^T D (tau - tau_ref)` subject to `W tau = -w` and the limits,
//!   solved exactly by [`cdpr_qp::EqualityQp`] (problem 2). `tau_ref` defaults to `tau_m`
//!   and `D` to the identity, so the QP answer equals the closed form whenever that lies
//!   within the limits. An empty feasible set comes with a Farkas certificate
//!   ([`TdResult::certificate`]), and the tensions are then the ones within the limits
//!   that come closest to equilibrium (`min |W tau + w|^2`, a box QP). With as many
//!   cables as degrees of freedom (m = n) the equalities alone fix the tensions: the
//!   square system `W tau = -w` is solved and the limits are checked (infeasible, with a
//!   certificate, when the solution leaves them). When the rows of W are dependent (a
//!   pose where no cable has a moment about some axis), the QP runs on an independent
//!   set of them, found by a scale-aware test (rows scaled to unit norm first); a
//!   dropped row the wrench does not satisfy proves infeasibility, with its certificate.
//! * **Puncture method** (the real-time method of the University of Duisburg-Essen: K.
//!   Mueller, C. Reichert, T. Bruckmann, "Analysis of a real-time capable cable force
//!   computation method", Cable-Driven Parallel Robots, Mechanisms and Machine Science
//!   32, Springer 2015, pp. 227-238; in the form implemented in WireX by A. Pott): the
//!   straight line from the minimum-norm solution `tau_0 = -W^+ w` to the improved
//!   closed-form solution lies in the solution space; the answer is the point where this
//!   line enters ("punctures") the box of limits coming from `tau_0` (or `tau_0` itself
//!   when that is feasible), the feasible point of the segment with the least norm. It
//!   needs a feasible improved closed form, and says infeasible otherwise.
//! * **Barycentric method** (L. Mikelsons, T. Bruckmann, M. Hiller, D. Schramm, "A
//!   real-time capable force calculation algorithm for redundant tendon-based parallel
//!   manipulators", ICRA 2008, pp. 3869-3874): for two degrees of redundancy (m = n + 2)
//!   the solution set is a convex polygon in the 2-D null space of W; the answer is its
//!   **area centroid** (not the mean of its vertices), computed by clipping the plane
//!   with the 2m limit half-planes (the exact limits; widened by the limit tolerance only
//!   when the set is empty without, a point or a segment lost to rounding) and the
//!   shoelace formula, to rounding level. Other redundancies give
//!   [`KinematicsError::Unsupported`].
//!
//! ```
//! use cdpr_kinematics::{KinematicModel, TdMethod, TensionDistribution, wrench_matrix};
//! use cdpr_model::{presets, Robot};
//! use nalgebra::SVector;
//!
//! let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
//! let x = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
//! let w = robot.gravity_wrench(&x);
//! let wm = wrench_matrix(&robot, KinematicModel::Point, &x).unwrap();
//! let mut td = TensionDistribution::<6, 8>::new(TdMethod::Qp).unwrap();
//! let r = td.distribute(&w, &wm, robot.tension_min(), robot.tension_max()).unwrap();
//! assert!(r.feasible && r.residual < 1e-6);
//! assert!(r.tensions.iter().all(|&t| (100.0..=400.0).contains(&t)));
//! ```

use alloc::vec::Vec;

use cdpr_model::{CableAllocator, CableVector, GenericRobot, WrenchMatrix};
use cdpr_qp::{BoxQp, EqualityQp, QpError, Status, WarmStart};
use nalgebra::allocator::Allocator;
use nalgebra::{
    ComplexField, Const, DMatrix, DefaultAllocator, Dim, Dyn, OMatrix, OVector, SVector, U1,
};

use crate::error::{KinematicsError, Result, check_finite, check_len};
use crate::ik::{KinematicModel, cable_geometry};
use crate::linalg::{Qr, frobenius_norm, norm, product_to};

/// A tension distribution method (see the module docs for each one's source).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TdMethod {
    /// Pott's closed form.
    ClosedForm,
    /// Pott's improved closed form.
    ImprovedClosedForm,
    /// Weighted least-distance QP (cdpr-qp problem 2).
    Qp,
    /// The puncture method.
    Puncture,
    /// The barycentric method of Mikelsons et al. (m = n + 2 only).
    Barycentric,
}

impl TdMethod {
    /// All methods, in the order of the module docs.
    pub const ALL: [TdMethod; 5] = [
        TdMethod::ClosedForm,
        TdMethod::ImprovedClosedForm,
        TdMethod::Qp,
        TdMethod::Puncture,
        TdMethod::Barycentric,
    ];

    /// The CLI name: `closed-form`, `improved-closed-form`, `qp`, `puncture`, `barycentric`.
    pub const fn name(self) -> &'static str {
        match self {
            TdMethod::ClosedForm => "closed-form",
            TdMethod::ImprovedClosedForm => "improved-closed-form",
            TdMethod::Qp => "qp",
            TdMethod::Puncture => "puncture",
            TdMethod::Barycentric => "barycentric",
        }
    }

    /// Parses a CLI name (case-insensitive).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name().eq_ignore_ascii_case(name))
    }

    /// Whether the method applies to n degrees of freedom and m cables.
    pub fn supports(self, n: usize, m: usize) -> bool {
        match self {
            TdMethod::Barycentric => m == n + 2,
            _ => m >= n,
        }
    }
}

impl core::fmt::Display for TdMethod {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// How a distribution ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TdStatus {
    /// Within the limits and in equilibrium (to the tolerances of [`TdSettings`]).
    Feasible,
    /// The method's answer left the limits (it was clamped). Feasible tensions may still
    /// exist: the closed forms and the puncture method are not exact.
    LimitsViolated,
    /// No feasible tensions exist: proven by a Farkas certificate (QP) or an empty
    /// solution polygon (barycentric).
    Infeasible,
    /// W is rank deficient: not every wrench can be produced at this pose.
    Singular,
    /// The QP ran out of iterations; its last iterate (feasible if flagged so) is returned.
    MaxIterations,
}

impl TdStatus {
    /// `"feasible"`, `"limits_violated"`, `"infeasible"`, `"singular"`, `"max_iterations"`.
    pub fn as_str(self) -> &'static str {
        match self {
            TdStatus::Feasible => "feasible",
            TdStatus::LimitsViolated => "limits_violated",
            TdStatus::Infeasible => "infeasible",
            TdStatus::Singular => "singular",
            TdStatus::MaxIterations => "max_iterations",
        }
    }
}

/// The answer of a tension distribution, for cables counted by the nalgebra dimension `M`
/// ([`TdResult<N, M>`] for a fixed m, [`DynTdResult<N>`] for one known at run time).
#[derive(Debug, Clone, PartialEq)]
pub struct GenericTdResult<const N: usize, M: Dim>
where
    DefaultAllocator: Allocator<M>,
{
    /// Tensions (N), always within `[tau_min, tau_max]`.
    pub tensions: CableVector<M>,
    /// Whether the tensions are within the limits and balance the wrench.
    pub feasible: bool,
    /// Equilibrium residual `|W tau + w|_2` of the returned tensions.
    pub residual: f64,
    /// How the method ended.
    pub status: TdStatus,
    /// The method that produced it.
    pub method: TdMethod,
    /// By how much the method's own answer left the limits before clamping (N; 0 when
    /// it stayed within).
    pub limit_violation: f64,
    /// The method's own answer before clamping ([`GenericTdResult::tensions`] are these
    /// clamped into the limits): the closed forms' tensions however far outside the
    /// limits they lie, with m = n the unique solution `W^-1 (-w)`; for the QP, the
    /// tensions it returns (its optimum, or when infeasible the ones in the limits that
    /// come closest to equilibrium).
    pub raw_tensions: CableVector<M>,
    /// The cable whose limit [`GenericTdResult::raw_tensions`] leaves by the most
    /// (`limit_violation`), or `None` when they are within the limits.
    pub violating_cable: Option<usize>,
    /// For [`TdStatus::Infeasible`] from the QP: a Farkas certificate `y` with
    /// `y^T (-w) > max { y^T W tau : tau_min <= tau <= tau_max }`.
    pub certificate: Option<SVector<f64, N>>,
    /// Passes (improved closed form), simplex and active-set iterations (QP), 1 otherwise.
    pub iterations: usize,
}

/// [`GenericTdResult`] of m cables fixed at compile time (arrays, `Copy`).
pub type TdResult<const N: usize, const M: usize> = GenericTdResult<N, Const<M>>;
/// [`GenericTdResult`] of a cable count known at run time.
pub type DynTdResult<const N: usize> = GenericTdResult<N, Dyn>;

impl<const N: usize, const M: usize> Copy for TdResult<N, M> {}

/// Tolerances and QP options of a [`GenericTensionDistribution`] ([`TdSettings<M>`] for
/// a fixed m, [`DynTdSettings`] for one known at run time). Build with
/// [`GenericTdSettings::default`] and the builder methods.
///
/// ```
/// use cdpr_kinematics::TdSettings;
/// use nalgebra::SVector;
/// let s = TdSettings::<8>::default().weights(SVector::repeat(2.0)).warm_start(false);
/// assert_eq!((s.reference, s.warm_start), (None, false));
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct GenericTdSettings<M: Dim>
where
    DefaultAllocator: Allocator<M>,
{
    /// Limit violations up to `limit_tolerance (1 + max |tau_max|)` count as within the
    /// limits (default 1e-9).
    pub limit_tolerance: f64,
    /// Equilibrium holds when `|W tau + w| <= residual_tolerance (1 + |w| + |W|_F |tau|)`
    /// (default 1e-9).
    pub residual_tolerance: f64,
    /// QP reference tensions `tau_ref` (default: the middle of the limits `tau_m`).
    pub reference: Option<CableVector<M>>,
    /// QP weights, the diagonal of `D` (positive; default: all ones).
    pub weights: Option<CableVector<M>>,
    /// Warm-start the QP from its previous solution (default true; the optimum is unique,
    /// so this changes only the work, not the answer).
    pub warm_start: bool,
}

/// [`GenericTdSettings`] of m cables fixed at compile time (arrays, `Copy`).
pub type TdSettings<const M: usize> = GenericTdSettings<Const<M>>;
/// [`GenericTdSettings`] of a cable count known at run time.
pub type DynTdSettings = GenericTdSettings<Dyn>;

impl<const M: usize> Copy for TdSettings<M> {}

impl<M: Dim> Default for GenericTdSettings<M>
where
    DefaultAllocator: Allocator<M>,
{
    fn default() -> Self {
        GenericTdSettings {
            limit_tolerance: 1e-9,
            residual_tolerance: 1e-9,
            reference: None,
            weights: None,
            warm_start: true,
        }
    }
}

impl<M: Dim> GenericTdSettings<M>
where
    DefaultAllocator: Allocator<M>,
{
    /// Sets [`GenericTdSettings::limit_tolerance`].
    pub fn limit_tolerance(mut self, tolerance: f64) -> Self {
        self.limit_tolerance = tolerance;
        self
    }
    /// Sets [`GenericTdSettings::residual_tolerance`].
    pub fn residual_tolerance(mut self, tolerance: f64) -> Self {
        self.residual_tolerance = tolerance;
        self
    }
    /// Sets the QP reference tensions [`GenericTdSettings::reference`] (N).
    pub fn reference(mut self, tensions: CableVector<M>) -> Self {
        self.reference = Some(tensions);
        self
    }
    /// Sets the QP weights [`GenericTdSettings::weights`].
    pub fn weights(mut self, weights: CableVector<M>) -> Self {
        self.weights = Some(weights);
        self
    }
    /// Sets [`GenericTdSettings::warm_start`].
    pub fn warm_start(mut self, warm_start: bool) -> Self {
        self.warm_start = warm_start;
        self
    }
}

/// A method's raw answer before clamping.
struct Raw<const N: usize, M: Dim>
where
    DefaultAllocator: Allocator<M>,
{
    tensions: CableVector<M>,
    /// The unclamped answer when it is not `tensions` (m = n out of the limits, where
    /// `tensions` are those of the box fallback).
    unclamped: Option<CableVector<M>>,
    status: Option<TdStatus>,
    certificate: Option<SVector<f64, N>>,
    iterations: usize,
}

impl<const N: usize, M: Dim> Raw<N, M>
where
    DefaultAllocator: Allocator<M>,
{
    fn new(tensions: CableVector<M>, iterations: usize) -> Self {
        Raw { tensions, unclamped: None, status: None, certificate: None, iterations }
    }
    fn with_status(tensions: CableVector<M>, status: TdStatus, iterations: usize) -> Self {
        Raw { tensions, unclamped: None, status: Some(status), certificate: None, iterations }
    }
}

/// Relative pivot under which W counts as rank deficient.
const RANK_TOLERANCE: f64 = 1e-10;

/// Singular value of the row-scaled W, relative to its largest, under which the QP method
/// counts a direction of its rows as dependent, once the QP has found them so. The
/// eigenvalues of the Gram matrix it is read from resolve about `1e-8` (their square root
/// of the rounding), so the cut sits above.
const DEPENDENT_ROWS: f64 = 1e-7;

/// A reusable tension distribution solver for n = `N` degrees of freedom and cables
/// counted by the nalgebra dimension `M`: [`TensionDistribution<N, M>`] for a fixed m,
/// [`DynTensionDistribution<N>`] for one known at run time. Construction allocates (QP
/// storage, polygon buffers); with a fixed m,
/// [`distribute`](GenericTensionDistribution::distribute) does not, except for the QP
/// method at a pose where W has lost rank (an n x n eigen-decomposition).
#[derive(Debug, Clone)]
pub struct GenericTensionDistribution<const N: usize, M: Dim>
where
    DefaultAllocator: Allocator<M>,
{
    method: TdMethod,
    cables: M,
    /// Tolerances and QP options.
    pub settings: GenericTdSettings<M>,
    qp: EqualityQp,
    box_qp: BoxQp,
    polygon: Vec<[f64; 2]>,
    clipped: Vec<[f64; 2]>,
    /// The independent equalities of a rank deficient W (n x m at most).
    reduced_rows: Vec<f64>,
    qp_solved: bool,
}

/// [`GenericTensionDistribution`] of m cables fixed at compile time: `distribute` does
/// not allocate.
pub type TensionDistribution<const N: usize, const M: usize> =
    GenericTensionDistribution<N, Const<M>>;
/// [`GenericTensionDistribution`] of a cable count given at construction
/// ([`GenericTensionDistribution::new_generic`] with `Dyn(m)`, or
/// [`GenericTensionDistribution::for_robot`]).
pub type DynTensionDistribution<const N: usize> = GenericTensionDistribution<N, Dyn>;

impl<const N: usize, const M: usize> TensionDistribution<N, M> {
    /// A solver for `method` with default settings. Fails with
    /// [`KinematicsError::Unsupported`] when the method does not apply to (N, M).
    pub fn new(method: TdMethod) -> Result<Self> {
        Self::new_generic(method, Const::<M>)
    }

    /// A solver for `method` with the given settings.
    pub fn with_settings(method: TdMethod, settings: TdSettings<M>) -> Result<Self> {
        Self::with_settings_generic(method, Const::<M>, settings)
    }
}

impl<const N: usize, M: Dim> GenericTensionDistribution<N, M>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    /// A solver for `method` and `cables` cables (`Const::<m>` or `Dyn(m)`) with default
    /// settings. Fails with [`KinematicsError::Unsupported`] when the method does not
    /// apply to n = N and that m.
    pub fn new_generic(method: TdMethod, cables: M) -> Result<Self> {
        Self::with_settings_generic(method, cables, GenericTdSettings::default())
    }

    /// A solver for `method` sized for `robot`'s cables, with default settings.
    pub fn for_robot(method: TdMethod, robot: &GenericRobot<N, M>) -> Result<Self> {
        Self::new_generic(method, robot.cable_dim())
    }

    /// A solver for `method` and `cables` cables with the given settings.
    pub fn with_settings_generic(
        method: TdMethod,
        cables: M,
        settings: GenericTdSettings<M>,
    ) -> Result<Self> {
        let m = cables.value();
        check_supported(method, N, m)?;
        // Clipping a square by 2m half-planes adds at most one vertex per half-plane.
        let capacity = 2 * m + 8;
        Ok(GenericTensionDistribution {
            method,
            cables,
            settings,
            qp: EqualityQp::new(m, N),
            box_qp: BoxQp::new(m),
            polygon: Vec::with_capacity(capacity),
            clipped: Vec::with_capacity(capacity),
            reduced_rows: Vec::with_capacity(N * m),
            qp_solved: false,
        })
    }

    /// The method.
    pub fn method(&self) -> TdMethod {
        self.method
    }

    /// The number of cables m the solver is sized for.
    pub fn cable_count(&self) -> usize {
        self.cables.value()
    }

    /// Switches the method (no allocation).
    pub fn set_method(&mut self, method: TdMethod) -> Result<()> {
        check_supported(method, N, self.cables.value())?;
        self.method = method;
        Ok(())
    }

    /// Tensions with `W tau + w = 0` within `[tau_min, tau_max]`, by the solver's method.
    ///
    /// Fails on bad input only (W or limits without one entry per cable of the solver,
    /// non-finite values, crossed or negative limits, bad QP weights); infeasibility is
    /// reported in the result.
    pub fn distribute(
        &mut self,
        w: &SVector<f64, N>,
        wrench_matrix: &WrenchMatrix<N, M>,
        tau_min: &CableVector<M>,
        tau_max: &CableVector<M>,
    ) -> Result<GenericTdResult<N, M>> {
        let m = self.cables.value();
        check_len("W", wrench_matrix.ncols(), m)?;
        check_len("tau_min", tau_min.len(), m)?;
        check_len("tau_max", tau_max.len(), m)?;
        check_finite("w", w.iter())?;
        check_finite("W", wrench_matrix.iter())?;
        check_tension_limits(tau_min.as_slice(), tau_max.as_slice())?;
        let raw = match self.method {
            TdMethod::ClosedForm => closed_form(w, wrench_matrix, tau_min, tau_max),
            TdMethod::ImprovedClosedForm => self.improved(w, wrench_matrix, tau_min, tau_max),
            TdMethod::Qp => self.qp(w, wrench_matrix, tau_min, tau_max)?,
            TdMethod::Puncture => self.puncture(w, wrench_matrix, tau_min, tau_max),
            TdMethod::Barycentric => self.barycentric(w, wrench_matrix, tau_min, tau_max),
        };
        Ok(self.finish(raw, w, wrench_matrix, tau_min, tau_max))
    }

    /// Distributes the external wrench `w` (the platform's gravity wrench when `None`) at
    /// pose `x`, with the model's W and the robot's tension limits.
    pub fn distribute_at_pose(
        &mut self,
        robot: &GenericRobot<N, M>,
        model: KinematicModel,
        x: &SVector<f64, N>,
        w: Option<&SVector<f64, N>>,
    ) -> Result<GenericTdResult<N, M>> {
        let wm = cable_geometry(robot, model, x)?.wrench_matrix(robot);
        let gravity;
        let w = match w {
            Some(w) => w,
            None => {
                gravity = robot.gravity_wrench(x);
                &gravity
            }
        };
        self.distribute(w, &wm, robot.tension_min(), robot.tension_max())
    }

    /// Clamps, measures and classifies a raw answer.
    fn finish(
        &self,
        raw: Raw<N, M>,
        w: &SVector<f64, N>,
        wm: &WrenchMatrix<N, M>,
        lo: &CableVector<M>,
        hi: &CableVector<M>,
    ) -> GenericTdResult<N, M> {
        let raw_tensions = raw.unclamped.unwrap_or_else(|| raw.tensions.clone());
        let (limit_violation, violating_cable) = worst_violation(&raw_tensions, lo, hi);
        let tensions =
            raw.tensions.zip_zip_map(lo, hi, |t, l, h| if t.is_nan() { l } else { t.clamp(l, h) });
        let residual = (wm * &tensions + w).norm();
        let limit_tol = self.settings.limit_tolerance * (1.0 + hi.amax());
        let residual_tol =
            self.settings.residual_tolerance * (1.0 + w.norm() + wm.norm() * norm(&tensions));
        let feasible = limit_violation <= limit_tol && residual <= residual_tol;
        let status = match raw.status {
            Some(s) => s,
            None if feasible => TdStatus::Feasible,
            None => TdStatus::LimitsViolated,
        };
        let feasible = feasible && matches!(status, TdStatus::Feasible | TdStatus::MaxIterations);
        GenericTdResult {
            tensions,
            feasible,
            residual,
            status,
            method: self.method,
            limit_violation,
            raw_tensions,
            violating_cable,
            certificate: raw.certificate,
            iterations: raw.iterations,
        }
    }

    /// Pott's improved closed form; returns the pass with the smallest violation.
    fn improved(
        &self,
        w: &SVector<f64, N>,
        wm: &WrenchMatrix<N, M>,
        lo: &CableVector<M>,
        hi: &CableVector<M>,
    ) -> Raw<N, M> {
        let tol = self.settings.limit_tolerance * (1.0 + hi.amax());
        improved_closed_form(w, wm, lo, hi, tol)
    }

    /// The QP method (problem 2), with the box least-squares fallback when infeasible.
    fn qp(
        &mut self,
        w: &SVector<f64, N>,
        wm: &WrenchMatrix<N, M>,
        lo: &CableVector<M>,
        hi: &CableVector<M>,
    ) -> Result<Raw<N, M>> {
        let m = self.cables;
        let weights = match &self.settings.weights {
            Some(weights) => weights.clone(),
            None => CableVector::from_element_generic(m, U1, 1.0),
        };
        check_len("weights", weights.len(), m.value())?;
        if let Some(&value) = weights.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return Err(KinematicsError::InvalidParameter {
                field: "weights",
                value,
                reason: "QP weights must be positive and finite",
            });
        }
        let reference = match &self.settings.reference {
            Some(reference) => reference.clone(),
            None => (lo + hi) * 0.5,
        };
        check_len("reference", reference.len(), m.value())?;
        check_finite("reference", reference.iter())?;
        if m.value() == N {
            return self.square(w, wm, lo, hi, &weights, &reference);
        }
        let h = OMatrix::<f64, M, M>::from_diagonal(&weights);
        let d = -weights.component_mul(&reference);
        let b = -w;
        let warm = if self.settings.warm_start && self.qp_solved {
            WarmStart::Previous
        } else {
            WarmStart::Cold
        };
        let solved = self.qp.solve(
            h.as_slice(),
            d.as_slice(),
            wm.as_slice(),
            b.as_slice(),
            lo.as_slice(),
            hi.as_slice(),
            warm,
        );
        let sol = match solved {
            Ok(sol) => sol,
            Err(QpError::RankDeficient { .. }) => {
                self.qp_solved = false;
                return self.qp_dependent_rows(w, wm, lo, hi, &h, &d, &weights, &reference);
            }
            Err(e) => return Err(e.into()),
        };
        self.qp_solved = true;
        let iterations = sol.iterations();
        let x = CableVector::<M>::from_column_slice_generic(m, U1, sol.x());
        match sol.status() {
            Status::Optimal => Ok(Raw::new(x, iterations)),
            Status::MaxIterations => Ok(Raw::with_status(x, TdStatus::MaxIterations, iterations)),
            Status::Infeasible => {
                let y = SVector::<f64, N>::from_column_slice(sol.eq_multipliers());
                self.qp_solved = false;
                let closest = self.closest_in_limits(w, wm, lo, hi, &weights, &reference)?;
                Ok(Raw {
                    tensions: closest,
                    unclamped: None,
                    status: Some(TdStatus::Infeasible),
                    certificate: Some(y),
                    iterations,
                })
            }
        }
    }

    /// The QP method when the rows of W are dependent (rank deficient W, as at a pose
    /// where no cable has a moment about some axis): the equalities are reduced to an
    /// independent set and the QP is solved on it. The rank test is scale-aware: each row
    /// of W is first scaled to unit norm (forces and moments about a small platform differ
    /// by orders of magnitude), and a direction `u` of the scaled rows whose singular value
    /// is below [`DEPENDENT_ROWS`] of the largest is dropped. The dropped equation
    /// `u^T W_s tau = u^T b_s` is then either met by every tension in the limits to within
    /// the residual tolerance, or `u` (scaled back) is a Farkas certificate: `y^T b`
    /// exceeds `max |y^T W tau|` over the box, no tensions exist. The kept equations are
    /// `Sigma_r^-1 U_r^T W_s tau = Sigma_r^-1 U_r^T b_s`, orthonormal rows.
    #[allow(clippy::too_many_arguments)]
    fn qp_dependent_rows(
        &mut self,
        w: &SVector<f64, N>,
        wm: &WrenchMatrix<N, M>,
        lo: &CableVector<M>,
        hi: &CableVector<M>,
        h: &OMatrix<f64, M, M>,
        d: &CableVector<M>,
        weights: &CableVector<M>,
        reference: &CableVector<M>,
    ) -> Result<Raw<N, M>> {
        let m = self.cables.value();
        let b = -w;
        let mut scale = SVector::<f64, N>::repeat(1.0);
        for r in 0..N {
            let row_norm = norm(&wm.row(r).transpose());
            if row_norm.is_finite() && row_norm > 0.0 {
                scale[r] = 1.0 / row_norm;
            }
        }
        let mut scaled = wm.clone();
        for r in 0..N {
            for c in 0..m {
                scaled[(r, c)] *= scale[r];
            }
        }
        let scaled_b = b.component_mul(&scale);
        // A dynamic n x n matrix: nalgebra's eigen-decomposition needs a dimension it can
        // subtract from, which a generic const is not. This allocates, on this rare path
        // only (a pose where W has lost rank).
        let gram = DMatrix::<f64>::from_fn(N, N, |i, j| {
            (0..m).map(|c| scaled[(i, c)] * scaled[(j, c)]).sum::<f64>()
        });
        let eigen = gram.symmetric_eigen();
        let largest = eigen.eigenvalues.max();
        let cut = DEPENDENT_ROWS * DEPENDENT_ROWS * largest;
        let bound = norm(hi);
        let tolerance = self.settings.residual_tolerance
            * (1.0 + norm(&scaled_b) + frobenius_norm(&scaled) * bound);
        let mut kept = [0usize; N];
        let mut rank = 0;
        for k in 0..N {
            let lambda = eigen.eigenvalues[k];
            let u = eigen.eigenvectors.column(k);
            if lambda > cut {
                kept[rank] = k;
                rank += 1;
                continue;
            }
            let along: f64 = (0..N).map(|r| u[r] * scaled_b[r]).sum();
            let sigma = ComplexField::sqrt(lambda.max(0.0));
            if along.abs() > tolerance + sigma * bound {
                let certificate =
                    SVector::<f64, N>::from_fn(|r, _| scale[r] * u[r]) * along.signum();
                let closest = self.closest_in_limits(w, wm, lo, hi, weights, reference)?;
                return Ok(Raw {
                    tensions: closest,
                    unclamped: None,
                    status: Some(TdStatus::Infeasible),
                    certificate: Some(certificate),
                    iterations: 0,
                });
            }
        }
        if rank == 0 {
            return Ok(Raw::with_status(clamp_mid(lo, hi), TdStatus::Singular, 0));
        }
        // Column-major rank x m rows, in the buffer sized at construction.
        self.reduced_rows.clear();
        self.reduced_rows.resize(rank * m, 0.0);
        let mut reduced_b = [0.0; N];
        for (i, &k) in kept[..rank].iter().enumerate() {
            let u = eigen.eigenvectors.column(k);
            let sigma = ComplexField::sqrt(eigen.eigenvalues[k]);
            for c in 0..m {
                let dot: f64 = (0..N).map(|r| u[r] * scaled[(r, c)]).sum();
                self.reduced_rows[c * rank + i] = dot / sigma;
            }
            reduced_b[i] = (0..N).map(|r| u[r] * scaled_b[r]).sum::<f64>() / sigma;
        }
        let sol = match self.qp.solve(
            h.as_slice(),
            d.as_slice(),
            &self.reduced_rows,
            &reduced_b[..rank],
            lo.as_slice(),
            hi.as_slice(),
            WarmStart::Cold,
        ) {
            Ok(sol) => sol,
            Err(QpError::RankDeficient { .. }) => {
                return Ok(Raw::with_status(clamp_mid(lo, hi), TdStatus::Singular, 0));
            }
            Err(e) => return Err(e.into()),
        };
        let iterations = sol.iterations();
        let x = CableVector::<M>::from_column_slice_generic(self.cables, U1, sol.x());
        match sol.status() {
            Status::Optimal => Ok(Raw::new(x, iterations)),
            Status::MaxIterations => Ok(Raw::with_status(x, TdStatus::MaxIterations, iterations)),
            Status::Infeasible => {
                // y = D U_r Sigma_r^-1 y_r: W^T y = A_r^T y_r and b^T y = b_r^T y_r.
                let mut y = SVector::<f64, N>::zeros();
                for (i, &k) in kept[..rank].iter().enumerate() {
                    let sigma = ComplexField::sqrt(eigen.eigenvalues[k]);
                    let u = eigen.eigenvectors.column(k);
                    y +=
                        SVector::<f64, N>::from_fn(|r, _| u[r]) * (sol.eq_multipliers()[i] / sigma);
                }
                let certificate = y.component_mul(&scale);
                let closest = self.closest_in_limits(w, wm, lo, hi, weights, reference)?;
                Ok(Raw {
                    tensions: closest,
                    unclamped: None,
                    status: Some(TdStatus::Infeasible),
                    certificate: Some(certificate),
                    iterations,
                })
            }
        }
    }

    /// The QP method when m = n: the equalities `W tau = -w` alone fix the tensions, so
    /// the square system is solved and the limits are checked. Outside them, the cable
    /// `i` that leaves them most proves infeasibility: `y` with `W^T y = e_i` (or `-e_i`
    /// below the minimum) has `y^T (-w) = tau_i`, beyond the largest `y^T W tau` in the
    /// limits, and the tensions are those of the box fallback.
    fn square(
        &mut self,
        w: &SVector<f64, N>,
        wm: &WrenchMatrix<N, M>,
        lo: &CableVector<M>,
        hi: &CableVector<M>,
        weights: &CableVector<M>,
        reference: &CableVector<M>,
    ) -> Result<Raw<N, M>> {
        let qr = match factor_transpose(wm, lo, hi) {
            Ok(qr) => qr,
            Err(singular) => return Ok(singular),
        };
        let tensions = -qr.solve_min_norm_transposed(w);
        let mut worst: Option<(usize, f64, f64)> = None;
        for i in 0..tensions.len() {
            let (amount, sign) = if tensions[i] < lo[i] {
                (lo[i] - tensions[i], -1.0)
            } else {
                (tensions[i] - hi[i], 1.0)
            };
            if worst.is_none_or(|(_, a, _)| amount > a) {
                worst = Some((i, amount, sign));
            }
        }
        let tol = self.settings.limit_tolerance * (1.0 + hi.amax());
        match worst {
            Some((i, amount, sign)) if amount > tol => {
                let mut e = CableVector::<M>::zeros_generic(self.cables, U1);
                e[i] = sign;
                let certificate = qr.solve_least_squares(&e);
                let closest = self.closest_in_limits(w, wm, lo, hi, weights, reference)?;
                Ok(Raw {
                    tensions: closest,
                    unclamped: Some(tensions),
                    status: Some(TdStatus::Infeasible),
                    certificate: Some(certificate),
                    iterations: 1,
                })
            }
            _ => Ok(Raw::new(tensions, 1)),
        }
    }

    /// `min 1/2 |W tau + w|^2 + mu/2 |tau - tau_ref|_D^2` within the limits (a box QP), the
    /// tensions that come closest to equilibrium; `mu` is tiny and only makes it strictly
    /// convex.
    fn closest_in_limits(
        &mut self,
        w: &SVector<f64, N>,
        wm: &WrenchMatrix<N, M>,
        lo: &CableVector<M>,
        hi: &CableVector<M>,
        weights: &CableVector<M>,
        reference: &CableVector<M>,
    ) -> Result<CableVector<M>> {
        let m = self.cables;
        let mut h = OMatrix::<f64, M, M>::zeros_generic(m, m);
        product_to(&wm.transpose(), wm, &mut h);
        h = (&h + h.transpose()) * 0.5;
        let mu = 1e-9 * (1.0 + h.diagonal().amax()) / weights.amax();
        for i in 0..self.cables.value() {
            h[(i, i)] += mu * weights[i];
        }
        let d = wm.transpose() * w - (weights.component_mul(reference)) * mu;
        let sol = self.box_qp.solve(
            h.as_slice(),
            d.as_slice(),
            lo.as_slice(),
            hi.as_slice(),
            WarmStart::Cold,
        )?;
        Ok(CableVector::from_column_slice_generic(self.cables, U1, sol.x()))
    }

    /// The puncture method.
    fn puncture(
        &self,
        w: &SVector<f64, N>,
        wm: &WrenchMatrix<N, M>,
        lo: &CableVector<M>,
        hi: &CableVector<M>,
    ) -> Raw<N, M> {
        let qr = match factor_transpose(wm, lo, hi) {
            Ok(qr) => qr,
            Err(singular) => return singular,
        };
        let tol = self.settings.limit_tolerance * (1.0 + hi.amax());
        let improved = improved_closed_form(w, wm, lo, hi, tol);
        if improved.status.is_some() || violation(&improved.tensions, lo, hi) > tol {
            return improved;
        }
        let minimum_norm = -qr.solve_min_norm_transposed(w);
        let direction = &improved.tensions - &minimum_norm;
        // The segment parameter where the line enters the box: the largest of the
        // per-cable entry parameters. s = 1 (the improved solution) is inside.
        let mut entry = f64::NEG_INFINITY;
        for i in 0..direction.len() {
            let di = direction[i];
            if di.abs() <= f64::EPSILON * (1.0 + improved.tensions[i].abs()) {
                continue;
            }
            let a = (lo[i] - minimum_norm[i]) / di;
            let b = (hi[i] - minimum_norm[i]) / di;
            entry = entry.max(a.min(b));
        }
        // The feasible point of the segment [tau_0, tau_icf] nearest tau_0: tau_0 is
        // orthogonal to the direction (range of W^T against null space of W), so this is
        // also the feasible point of the segment with the least norm.
        let s = if entry.is_finite() { entry.clamp(0.0, 1.0) } else { 1.0 };
        Raw::new(minimum_norm + direction * s, improved.iterations + 1)
    }

    /// The barycentric method: the area centroid of the solution polygon (m = n + 2).
    fn barycentric(
        &mut self,
        w: &SVector<f64, N>,
        wm: &WrenchMatrix<N, M>,
        lo: &CableVector<M>,
        hi: &CableVector<M>,
    ) -> Raw<N, M> {
        let qr = match factor_transpose(wm, lo, hi) {
            Ok(qr) => qr,
            Err(singular) => return singular,
        };
        let mid = (lo + hi) * 0.5;
        let particular = pott(&qr, w, wm, &mid);
        // Orthonormal basis of the null space of W: the last two columns of the full Q
        // of W^T. Null-space coordinates are then isometric to tension space, so the
        // centroid in the plane is the centroid of the tension polygon.
        let z0 = qr.q_column(N);
        let z1 = qr.q_column(N + 1);
        // Every feasible point is within |tau - tau_m| <= |hi - lo| / 2 of the middle.
        let half = 1.0 + norm(&(hi - lo)) + norm(&(&particular - &mid));
        // The exact limits first: a slack widens every edge and moves the centroid by
        // about as much (6e-6 N on HRPCable with the default tolerance). Only a set that
        // is empty without it (a point or a segment, lost to rounding) is clipped again
        // with the limit tolerance.
        let slack = self.settings.limit_tolerance * (1.0 + hi.amax());
        for widen in [0.0, slack] {
            self.polygon.clear();
            self.polygon.extend_from_slice(&[
                [-half, -half],
                [half, -half],
                [half, half],
                [-half, half],
            ]);
            for i in 0..particular.len() {
                let a = [z0[i], z1[i]];
                // a . lambda <= hi_i - p_i  and  -a . lambda <= p_i - lo_i
                clip(&mut self.polygon, &mut self.clipped, a, hi[i] - particular[i] + widen);
                clip(
                    &mut self.polygon,
                    &mut self.clipped,
                    [-a[0], -a[1]],
                    particular[i] - lo[i] + widen,
                );
                if self.polygon.is_empty() {
                    break;
                }
            }
            if !self.polygon.is_empty() {
                let c = area_centroid(&self.polygon);
                return Raw::new(particular + z0 * c[0] + z1 * c[1], 1);
            }
        }
        Raw::with_status(particular, TdStatus::Infeasible, 1)
    }
}

fn check_supported(method: TdMethod, n: usize, m: usize) -> Result<()> {
    if method.supports(n, m) {
        return Ok(());
    }
    let reason = match method {
        TdMethod::Barycentric => {
            "the barycentric method needs exactly two degrees of redundancy (m = n + 2)"
        }
        _ => "fewer cables than degrees of freedom",
    };
    Err(KinematicsError::Unsupported { method: method.name(), n, m, reason })
}

/// Checks tension limits cable by cable, in the order of the cables: the minimum finite
/// and non-negative, then the maximum, then `tension_min <= tension_max`. The check of
/// [`GenericTensionDistribution::distribute`], public so that a caller taking limits from
/// a user (the `cdpr td` command, the Python package) reports the same faults.
///
/// # Errors
/// [`KinematicsError::Dimension`] for lists of different lengths,
/// [`KinematicsError::InvalidTension`] for a NaN, infinite or negative limit,
/// [`KinematicsError::InvalidLimits`] for crossed limits; each names the first cable at
/// fault.
///
/// ```
/// use cdpr_kinematics::{KinematicsError, check_tension_limits};
/// assert!(check_tension_limits(&[10.0, 10.0], &[300.0, 300.0]).is_ok());
/// assert_eq!(
///     check_tension_limits(&[10.0, 400.0], &[300.0, 300.0]),
///     Err(KinematicsError::InvalidLimits { cable: 1, min: 400.0, max: 300.0 })
/// );
/// ```
pub fn check_tension_limits(tension_min: &[f64], tension_max: &[f64]) -> Result<()> {
    check_len("tension_max", tension_max.len(), tension_min.len())?;
    for (cable, (&min, &max)) in tension_min.iter().zip(tension_max).enumerate() {
        for (field, value) in [("tension_min", min), ("tension_max", max)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(KinematicsError::InvalidTension { field, cable, value });
            }
        }
        if min > max {
            return Err(KinematicsError::InvalidLimits { cable, min, max });
        }
    }
    Ok(())
}

/// The largest amount by which `tau` leaves `[lo, hi]` and the cable that does (0 and
/// `None` inside; infinite for NaN).
fn worst_violation<M: Dim>(
    tau: &CableVector<M>,
    lo: &CableVector<M>,
    hi: &CableVector<M>,
) -> (f64, Option<usize>)
where
    DefaultAllocator: Allocator<M>,
{
    let mut worst = (0.0_f64, None);
    for i in 0..tau.len() {
        let v = if tau[i].is_nan() { f64::INFINITY } else { (lo[i] - tau[i]).max(tau[i] - hi[i]) };
        if v > worst.0 {
            worst = (v, Some(i));
        }
    }
    worst
}

/// The external wrench `w` on the platform (`W tau + w = 0`) from `components`: 6 spatial
/// components `fx, fy, fz, mx, my, mz` (N, N m), projected on the robot's motion pattern,
/// or the pattern's own n (`fx, fy, mz` for planar robots, `fx, fy, fz` for translational
/// ones). How `cdpr td --wrench` and the Python package read a wrench.
///
/// # Errors
/// [`KinematicsError::NonFinite`] for a NaN or infinite component,
/// [`KinematicsError::WrenchComponents`] for a count other than 6 and n.
///
/// ```
/// use cdpr_kinematics::external_wrench;
/// use cdpr_model::{presets, DynRobot};
///
/// let planar = DynRobot::<3>::new(presets::planar4()).unwrap();
/// let w = external_wrench(&planar, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
/// assert_eq!(w.as_slice(), &[1.0, 2.0, 6.0]);
/// assert_eq!(external_wrench(&planar, &[1.0, 2.0, 6.0]).unwrap(), w);
/// assert!(external_wrench(&planar, &[1.0; 4]).is_err());
/// ```
pub fn external_wrench<const N: usize, M: Dim>(
    robot: &GenericRobot<N, M>,
    components: &[f64],
) -> Result<SVector<f64, N>>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    check_finite("wrench", components)?;
    match components.len() {
        6 => Ok(robot.project(&SVector::<f64, 6>::from_column_slice(components))),
        n if n == N => Ok(SVector::<f64, N>::from_column_slice(components)),
        got => Err(KinematicsError::WrenchComponents { n: N, got }),
    }
}

/// The largest amount by which `tau` leaves `[lo, hi]` (0 inside; infinite for NaN).
fn violation<M: Dim>(tau: &CableVector<M>, lo: &CableVector<M>, hi: &CableVector<M>) -> f64
where
    DefaultAllocator: Allocator<M>,
{
    let mut v = 0.0_f64;
    for i in 0..tau.len() {
        if tau[i].is_nan() {
            return f64::INFINITY;
        }
        v = v.max(lo[i] - tau[i]).max(tau[i] - hi[i]);
    }
    v
}

fn clamp_mid<M: Dim>(lo: &CableVector<M>, hi: &CableVector<M>) -> CableVector<M>
where
    DefaultAllocator: Allocator<M>,
{
    (lo + hi) * 0.5
}

/// Pott's closed form `tau_m - W^+ (w + W tau_m)`.
fn closed_form<const N: usize, M: Dim>(
    w: &SVector<f64, N>,
    wm: &WrenchMatrix<N, M>,
    lo: &CableVector<M>,
    hi: &CableVector<M>,
) -> Raw<N, M>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    match factor_transpose(wm, lo, hi) {
        Ok(qr) => Raw::new(pott(&qr, w, wm, &clamp_mid(lo, hi)), 1),
        Err(singular) => singular,
    }
}

/// The QR of `W^T`, or, when `W` has lost rank, the result every method gives
/// then: the middle of the box, flagged [`TdStatus::Singular`].
fn factor_transpose<const N: usize, M: Dim>(
    wm: &WrenchMatrix<N, M>,
    lo: &CableVector<M>,
    hi: &CableVector<M>,
) -> Result<Qr<M, Const<N>>, Raw<N, M>>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    let qr = Qr::<M, Const<N>>::new(wm.transpose());
    if qr.is_full_rank(RANK_TOLERANCE) {
        Ok(qr)
    } else {
        Err(Raw::with_status(clamp_mid(lo, hi), TdStatus::Singular, 1))
    }
}

/// `tau_m - W^+ (w + W tau_m)` with `W^T` already factored: the one place the closed form
/// is written, shared by the closed form, the improved closed form and the barycentric
/// method.
fn pott<const N: usize, M: Dim>(
    qr: &Qr<M, Const<N>>,
    w: &SVector<f64, N>,
    wm: &WrenchMatrix<N, M>,
    mid: &CableVector<M>,
) -> CableVector<M>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    mid - qr.solve_min_norm_transposed(&(w + wm * mid))
}

/// The improved closed form: fix the worst violator at its limit and re-solve while more
/// than n cables are free. Returns the pass with the smallest violation.
fn improved_closed_form<const N: usize, M: Dim>(
    w: &SVector<f64, N>,
    wm: &WrenchMatrix<N, M>,
    lo: &CableVector<M>,
    hi: &CableVector<M>,
    tol: f64,
) -> Raw<N, M>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    let mid = (lo + hi) * 0.5;
    let m = lo.shape_generic().0;
    let mut free = OVector::<bool, M>::from_element_generic(m, U1, true);
    let mut fixed_value = CableVector::<M>::zeros_generic(m, U1);
    let mut reduced = wm.clone();
    let mut wrench = *w;
    let mut best: Option<(CableVector<M>, f64)> = None;
    let mut passes = 0;
    let mut free_count = m.value();
    loop {
        let qr = Qr::<M, Const<N>>::new(reduced.transpose());
        if !qr.is_full_rank(RANK_TOLERANCE) {
            break;
        }
        passes += 1;
        let mut tau = pott(&qr, &wrench, &reduced, &mid);
        let mut worst = None;
        let mut worst_amount = 0.0;
        for i in 0..m.value() {
            if !free[i] {
                tau[i] = fixed_value[i];
                continue;
            }
            let (amount, limit) =
                if tau[i] < lo[i] { (lo[i] - tau[i], lo[i]) } else { (tau[i] - hi[i], hi[i]) };
            if amount > worst_amount {
                worst_amount = amount;
                worst = Some((i, limit));
            }
        }
        let v = violation(&tau, lo, hi);
        if best.as_ref().is_none_or(|(_, bv)| v < *bv) {
            best = Some((tau, v));
        }
        match worst {
            Some((i, limit)) if worst_amount > tol && free_count > N => {
                free[i] = false;
                free_count -= 1;
                fixed_value[i] = limit;
                wrench += wm.column(i) * limit;
                reduced.column_mut(i).fill(0.0);
            }
            _ => break,
        }
    }
    match best {
        Some((tau, _)) => Raw::new(tau, passes),
        None => Raw::with_status(clamp_mid(lo, hi), TdStatus::Singular, passes),
    }
}

/// Clips the convex polygon to `a . p <= c` (Sutherland-Hodgman), through `scratch`.
fn clip(polygon: &mut Vec<[f64; 2]>, scratch: &mut Vec<[f64; 2]>, a: [f64; 2], c: f64) {
    scratch.clear();
    let n = polygon.len();
    for k in 0..n {
        let p = polygon[k];
        let q = polygon[(k + 1) % n];
        let dp = a[0] * p[0] + a[1] * p[1] - c;
        let dq = a[0] * q[0] + a[1] * q[1] - c;
        if dp <= 0.0 {
            scratch.push(p);
        }
        if (dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0) {
            let s = dp / (dp - dq);
            scratch.push([p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])]);
        }
    }
    core::mem::swap(polygon, scratch);
}

/// The area centroid of a convex polygon (shoelace); the vertex mean when it is
/// degenerate (a segment or a point).
fn area_centroid(polygon: &[[f64; 2]]) -> [f64; 2] {
    let n = polygon.len();
    let origin = polygon[0];
    let mut area2 = 0.0;
    let mut cx = 0.0;
    let mut cy = 0.0;
    let mut extent = 0.0_f64;
    for k in 0..n {
        // Relative to the first vertex, for accuracy far from the origin.
        let p = [polygon[k][0] - origin[0], polygon[k][1] - origin[1]];
        let q = [polygon[(k + 1) % n][0] - origin[0], polygon[(k + 1) % n][1] - origin[1]];
        let cross = p[0] * q[1] - q[0] * p[1];
        area2 += cross;
        cx += (p[0] + q[0]) * cross;
        cy += (p[1] + q[1]) * cross;
        extent = extent.max(p[0].abs()).max(p[1].abs());
    }
    if area2.abs() <= 1e-12 * extent * extent || extent == 0.0 {
        let mut mean = [0.0, 0.0];
        for v in polygon {
            mean[0] += v[0] / n as f64;
            mean[1] += v[1] / n as f64;
        }
        return mean;
    }
    [origin[0] + cx / (3.0 * area2), origin[1] + cy / (3.0 * area2)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centroid_of_a_unit_square_and_a_triangle() {
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert_eq!(area_centroid(&square), [0.5, 0.5]);
        // Right triangle: centroid at a third of the legs. Many vertices near one
        // corner would pull the vertex mean away; the area centroid does not move.
        let tri = [[0.0, 0.0], [3.0, 0.0], [2.999, 0.0005], [2.998, 0.001], [0.0, 3.0]];
        let c = area_centroid(&tri);
        assert!((c[0] - 1.0).abs() < 2e-3 && (c[1] - 1.0).abs() < 2e-3, "{c:?}");
    }

    #[test]
    fn clipping_a_square_by_a_diagonal() {
        let mut poly = alloc::vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let mut scratch = Vec::new();
        clip(&mut poly, &mut scratch, [1.0, 1.0], 1.0);
        let c = area_centroid(&poly);
        assert_eq!(poly.len(), 3);
        assert!((c[0] - 1.0 / 3.0).abs() < 1e-12 && (c[1] - 1.0 / 3.0).abs() < 1e-12);
    }
}
