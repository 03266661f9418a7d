//! Forward kinematics from measured cable lengths or motor angles (paper ref. \[35\],
//! [docs](https://github.com/cdpr-rs/cdpr/blob/main/docs/kinematics-and-qp.md#forward-kinematics)), and twist estimation from cable velocities.
//!
//! [`ForwardKinematics::solve`] runs Gauss-Newton on the length residual
//! `r(x) = l_meas - l(x)` with the Jacobian `J = -W^T T(psi)`: each step solves
//! `J delta = r` in the least-squares sense by Householder QR (`R delta = Q^T r`). A step
//! that does not reduce `|r|` (or a rank-deficient J, e.g. at an Euler singularity) hands
//! over to a damped Levenberg-Marquardt step `(J^T J + lambda D) delta = J^T r`, with
//! `D = diag(J^T J)`, whose damping grows tenfold until the residual decreases and shrinks
//! again after each success. With a fixed-size robot a solve allocates nothing.
//!
//! With exact lengths the residual goes to rounding level ([`FkStatus::Converged`]). With
//! inconsistent (noisy) lengths the iteration stops at the least-squares pose when the
//! step becomes negligible ([`FkStatus::Stationary`], also counted as converged; the
//! residual tells how consistent the lengths were).
//!
//! [`WinchCalibration`] maps motor angles to lengths with the winch model
//! `l = l_ref - (r_d / N_g) (q - q_ref)` ([the winch convention](https://github.com/cdpr-rs/cdpr/blob/main/docs/conventions.md#winch)).

use cdpr_model::pattern::MotionPattern;
use cdpr_model::pose::wrap_angle;
use cdpr_model::{CableAllocator, CableVector, GenericRobot};
use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, Dim, Dyn, OMatrix, SMatrix, SVector};

use crate::diff::jacobian_from;
use crate::error::{KinematicsError, Result, check_finite, check_len};
use crate::ik::{GenericCableGeometry, KinematicModel, cable_geometry};
use crate::linalg::{Qr, frobenius_norm, norm, norm_squared, product_to};

/// Stopping rules and damping of [`ForwardKinematics`]. Build with
/// [`FkSettings::default`] and the builder methods.
///
/// ```
/// use cdpr_kinematics::FkSettings;
/// let s = FkSettings::default().max_iterations(20).step_tolerance(1e-9);
/// assert_eq!((s.max_iterations, s.residual_tolerance), (20, 1e-9));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct FkSettings {
    /// Maximum number of accepted or rejected steps (default 50).
    pub max_iterations: usize,
    /// Converged when `|l_meas - l(x)|_2` is at most this (m, default 1e-9: a nanometre,
    /// three orders below encoder resolution; with HRPCable the pose is then within a few
    /// nm and 1e-8 rad).
    pub residual_tolerance: f64,
    /// Stationary when a step is shorter than `step_tolerance (1 + |x|)` (default 1e-12).
    pub step_tolerance: f64,
    /// First Levenberg-Marquardt damping, relative to `diag(J^T J)` (default 1e-3).
    pub initial_damping: f64,
    /// Give up ([`FkStatus::Stalled`]) when the damping exceeds this (default 1e10).
    pub max_damping: f64,
}

impl Default for FkSettings {
    fn default() -> Self {
        FkSettings {
            max_iterations: 50,
            residual_tolerance: 1e-9,
            step_tolerance: 1e-12,
            initial_damping: 1e-3,
            max_damping: 1e10,
        }
    }
}

impl FkSettings {
    /// Sets [`FkSettings::max_iterations`].
    pub fn max_iterations(mut self, iterations: usize) -> Self {
        self.max_iterations = iterations;
        self
    }
    /// Sets [`FkSettings::residual_tolerance`] (m).
    pub fn residual_tolerance(mut self, tolerance: f64) -> Self {
        self.residual_tolerance = tolerance;
        self
    }
    /// Sets [`FkSettings::step_tolerance`].
    pub fn step_tolerance(mut self, tolerance: f64) -> Self {
        self.step_tolerance = tolerance;
        self
    }
    /// Sets [`FkSettings::initial_damping`].
    pub fn initial_damping(mut self, damping: f64) -> Self {
        self.initial_damping = damping;
        self
    }
    /// Sets [`FkSettings::max_damping`].
    pub fn max_damping(mut self, damping: f64) -> Self {
        self.max_damping = damping;
        self
    }
}

/// How a forward-kinematics solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FkStatus {
    /// The residual is below [`FkSettings::residual_tolerance`].
    Converged,
    /// The step became negligible: a least-squares pose of inconsistent lengths.
    Stationary,
    /// [`FkSettings::max_iterations`] ran out.
    MaxIterations,
    /// No damping reduced the residual further (a local minimum or a singular pose).
    Stalled,
}

impl FkStatus {
    /// Whether the pose is a solution (exact or least-squares).
    pub fn is_converged(self) -> bool {
        matches!(self, FkStatus::Converged | FkStatus::Stationary)
    }

    /// `"converged"`, `"stationary"`, `"max_iterations"` or `"stalled"`.
    pub fn as_str(self) -> &'static str {
        match self {
            FkStatus::Converged => "converged",
            FkStatus::Stationary => "stationary",
            FkStatus::MaxIterations => "max_iterations",
            FkStatus::Stalled => "stalled",
        }
    }
}

/// The result of a forward-kinematics solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkSolution<const N: usize> {
    /// The pose (angles wrapped to `(-pi, pi]`).
    pub pose: SVector<f64, N>,
    /// Number of steps taken (Gauss-Newton and Levenberg-Marquardt trials).
    pub iterations: usize,
    /// Number of those that were Levenberg-Marquardt steps.
    pub damped_steps: usize,
    /// `|l_meas - l(pose)|_2` (m).
    pub residual: f64,
    /// How the solve ended.
    pub status: FkStatus,
}

impl<const N: usize> FkSolution<N> {
    /// Whether the pose is a solution ([`FkStatus::is_converged`]) with a finite
    /// residual.
    pub fn converged(&self) -> bool {
        self.status.is_converged()
            && self.residual.is_finite()
            && self.pose.iter().all(|v| v.is_finite())
    }
}

/// Forward kinematics solver. Cheap to copy; holds only the settings and the model.
///
/// ```
/// use cdpr_kinematics::{ForwardKinematics, KinematicModel, cable_lengths};
/// use cdpr_model::{presets, Robot};
/// use nalgebra::SVector;
///
/// let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
/// let truth = SVector::<f64, 6>::new(0.1, -0.2, 1.1, 0.02, -0.01, 0.03);
/// let lengths = cable_lengths(&robot, KinematicModel::Point, &truth).unwrap();
/// let guess = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
/// let fk = ForwardKinematics::new(KinematicModel::Point);
/// let sol = fk.solve(&robot, &lengths, &guess).unwrap();
/// assert!(sol.converged() && (sol.pose - truth).amax() < 1e-7);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForwardKinematics {
    /// Stopping rules and damping.
    pub settings: FkSettings,
    /// The cable model whose lengths are measured.
    pub model: KinematicModel,
}

/// Relative pivot under which the Gauss-Newton Jacobian counts as rank deficient.
const RANK_TOLERANCE: f64 = 1e-10;

/// Relative decrease of `|r|^2` under which a pose counts as a least-squares solution.
const STATIONARY_DECREASE: f64 = 1e-10;

/// The Levenberg-Marquardt step `(J^T J + lambda diag(J^T J)) delta = J^T r`.
fn damped_step<const N: usize, M: Dim>(
    j: &OMatrix<f64, M, Const<N>>,
    jtr: &SVector<f64, N>,
    damping: f64,
) -> Option<SVector<f64, N>>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    let mut a = SMatrix::<f64, N, N>::zeros();
    product_to(&j.transpose(), j, &mut a);
    // A zero column (a coordinate the lengths do not see) still gets some damping.
    let floor = 1e-12 * (1.0 + a.diagonal().amax());
    for k in 0..N {
        a[(k, k)] += damping * a[(k, k)].max(floor);
    }
    a.cholesky().map(|c| c.solve(jtr))
}

impl ForwardKinematics {
    /// A solver with default settings.
    pub fn new(model: KinematicModel) -> Self {
        ForwardKinematics { settings: FkSettings::default(), model }
    }

    /// A solver with the given settings.
    pub fn with_settings(model: KinematicModel, settings: FkSettings) -> Self {
        ForwardKinematics { settings, model }
    }

    /// The pose whose cable lengths best match `lengths`, starting from `guess`.
    ///
    /// Fails only on bad input (a length vector without one entry per cable, non-finite
    /// or negative lengths, a non-finite guess, or an invalid geometry at the guess
    /// itself); non-convergence is reported in the status.
    pub fn solve<const N: usize, M: Dim>(
        &self,
        robot: &GenericRobot<N, M>,
        lengths: &CableVector<M>,
        guess: &SVector<f64, N>,
    ) -> Result<FkSolution<N>>
    where
        DefaultAllocator: CableAllocator<N, M>,
    {
        check_len("lengths", lengths.len(), robot.cable_count())?;
        check_finite("lengths", lengths.iter())?;
        if let Some((cable, &value)) = lengths.iter().enumerate().find(|(_, l)| **l < 0.0) {
            return Err(KinematicsError::NegativeLength { cable, value });
        }
        check_finite("guess", guess.iter())?;
        let s = &self.settings;
        let mut x = *guess;
        let mut geometry = cable_geometry(robot, self.model, &x)?;
        let mut r = lengths - &geometry.lengths;
        let mut cost = norm(&r);
        // The Jacobian of the current iterate, computed when a step needs it.
        let mut jacobian: Option<OMatrix<f64, M, Const<N>>> = None;
        // 0 means plain Gauss-Newton; a positive value is the Levenberg-Marquardt damping.
        let mut damping = 0.0_f64;
        let mut iterations = 0;
        let mut damped_steps = 0;
        let status = loop {
            // Lengths far beyond the robot (1e308 m) overflow the residual norm: no step
            // can reduce an infinite cost, and an infinite cost is never a solution.
            if !cost.is_finite() {
                break FkStatus::Stalled;
            }
            if cost <= s.residual_tolerance {
                break FkStatus::Converged;
            }
            if iterations >= s.max_iterations {
                break FkStatus::MaxIterations;
            }
            iterations += 1;
            let j = jacobian.get_or_insert_with(|| jacobian_from(robot, &geometry, &x));
            let tiny_step = s.step_tolerance * (1.0 + x.norm());
            let delta = if damping == 0.0 {
                let qr = Qr::<M, Const<N>>::new(j.clone());
                if qr.is_full_rank(RANK_TOLERANCE) {
                    let delta = qr.solve_least_squares(&r);
                    if delta.norm() <= tiny_step {
                        break FkStatus::Stationary;
                    }
                    Some(delta)
                } else {
                    None
                }
            } else {
                damped_steps += 1;
                let jtr = j.transpose() * &r;
                if jtr.norm() <= STATIONARY_DECREASE * cost * frobenius_norm(j) {
                    break FkStatus::Stationary;
                }
                damped_step(j, &jtr, damping)
            };
            match delta.and_then(|d| self.try_step(robot, lengths, &x, &d, cost)) {
                Some((x_new, geometry_new, r_new, cost_new)) => {
                    x = x_new;
                    geometry = geometry_new;
                    r = r_new;
                    cost = cost_new;
                    jacobian = None;
                    // After a success, relax the damping; below its floor, plain
                    // Gauss-Newton takes over again.
                    damping /= 10.0;
                    if damping < s.initial_damping {
                        damping = 0.0;
                    }
                }
                None => {
                    // A rejected Gauss-Newton step that predicts a negligible decrease
                    // (|r|^2 - |r - J delta|^2, zero when r is orthogonal to the range of
                    // J) means the pose is a least-squares solution to rounding.
                    if damping == 0.0
                        && let Some(d) = delta
                        && cost * cost - norm_squared(&(&r - &*j * d))
                            <= STATIONARY_DECREASE * cost * cost
                    {
                        break FkStatus::Stationary;
                    }
                    damping = if damping == 0.0 { s.initial_damping } else { damping * 10.0 };
                    if damping > s.max_damping {
                        break FkStatus::Stalled;
                    }
                }
            }
        };
        wrap_pose(robot.motion_pattern(), &mut x);
        Ok(FkSolution { pose: x, iterations, damped_steps, residual: cost, status })
    }

    /// `x + delta` if it reduces the residual norm below `cost`.
    #[allow(clippy::type_complexity)]
    fn try_step<const N: usize, M: Dim>(
        &self,
        robot: &GenericRobot<N, M>,
        lengths: &CableVector<M>,
        x: &SVector<f64, N>,
        delta: &SVector<f64, N>,
        cost: f64,
    ) -> Option<(SVector<f64, N>, GenericCableGeometry<M>, CableVector<M>, f64)>
    where
        DefaultAllocator: CableAllocator<N, M>,
    {
        let x_new = x + delta;
        // An iterate where the geometry is invalid (e.g. too close to a pulley) is a
        // failed step: the damping grows and the step shrinks.
        let geometry = cable_geometry(robot, self.model, &x_new).ok()?;
        let r = lengths - &geometry.lengths;
        let c = norm(&r);
        (c < cost).then_some((x_new, geometry, r, c))
    }

    /// The pose whose cable lengths best match `lengths` when no guess is known: the
    /// solve from each of [`default_fk_starts`] in turn, stopping at the first that
    /// converges, else the start with the smallest residual (`cdpr fk` without
    /// `--guess`, `Robot.fk` in Python).
    ///
    /// Fails as [`solve`](Self::solve) does, with the first start's error, when no start
    /// could be solved from.
    ///
    /// ```
    /// use cdpr_kinematics::{ForwardKinematics, KinematicModel, cable_lengths};
    /// use cdpr_model::{presets, Robot};
    /// use nalgebra::SVector;
    ///
    /// let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    /// let truth = SVector::<f64, 6>::new(-1.0, 0.5, 1.4, 0.05, 0.0, -0.1);
    /// let lengths = cable_lengths(&robot, KinematicModel::Point, &truth).unwrap();
    /// let fk = ForwardKinematics::new(KinematicModel::Point);
    /// let sol = fk.solve_from_default_starts(&robot, &lengths).unwrap();
    /// assert!(sol.converged() && (sol.pose - truth).amax() < 1e-7);
    /// ```
    pub fn solve_from_default_starts<const N: usize, M: Dim>(
        &self,
        robot: &GenericRobot<N, M>,
        lengths: &CableVector<M>,
    ) -> Result<FkSolution<N>>
    where
        DefaultAllocator: CableAllocator<N, M>,
    {
        let [first, rest @ ..] = default_fk_starts(robot);
        let mut best = self.solve(robot, lengths, &first);
        for start in rest {
            if matches!(&best, Ok(sol) if sol.converged()) {
                break;
            }
            // A later start replaces the best one only if it ranks strictly higher:
            // converged first, then the smaller residual; a later error is not reported.
            match (self.solve(robot, lengths, &start), &best) {
                (Ok(sol), Ok(held))
                    if (sol.converged(), -sol.residual) > (held.converged(), -held.residual) =>
                {
                    best = Ok(sol);
                }
                (Ok(sol), Err(_)) => best = Ok(sol),
                _ => {}
            }
        }
        best
    }

    /// Forward kinematics from motor angles `q` through the winch model.
    pub fn solve_from_motor_angles<const N: usize, M: Dim>(
        &self,
        robot: &GenericRobot<N, M>,
        winch: &GenericWinchCalibration<M>,
        motor_angles: &CableVector<M>,
        guess: &SVector<f64, N>,
    ) -> Result<FkSolution<N>>
    where
        DefaultAllocator: CableAllocator<N, M>,
    {
        check_len("motor_angles", motor_angles.len(), robot.cable_count())?;
        check_len("winch", winch.length_ref.len(), robot.cable_count())?;
        check_finite("motor_angles", motor_angles.iter())?;
        self.solve(robot, &winch.lengths(motor_angles), guess)
    }
}

/// The start poses of [`ForwardKinematics::solve_from_default_starts`]: the centroid of the
/// drawing points with zero rotation, then 1 m below and 1 m above it. When the drawing
/// points are all at one height (a suspended robot, whose platform hangs below them) the
/// order is below, above, centroid. Planar robots start at the centroid's `(x, y)` with
/// `theta = 0`, three times.
pub fn default_fk_starts<const N: usize, M: Dim>(robot: &GenericRobot<N, M>) -> [SVector<f64, N>; 3]
where
    DefaultAllocator: CableAllocator<N, M>,
{
    let anchors = robot.anchors();
    let centroid = anchors.iter().sum::<nalgebra::Vector3<f64>>() / robot.cable_count() as f64;
    let (zmin, zmax) = anchors
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.z), b.max(p.z)));
    let planar = robot.motion_pattern() == MotionPattern::Planar;
    let at = |dz: f64| {
        let mut x = SVector::<f64, N>::zeros();
        x[0] = centroid.x;
        x[1] = centroid.y;
        if !planar {
            x[2] = centroid.z + dz;
        }
        x
    };
    if !planar && zmax - zmin < 1e-6 {
        [at(-1.0), at(1.0), at(0.0)]
    } else {
        [at(0.0), at(-1.0), at(1.0)]
    }
}

/// Wraps the angular coordinates of a pose vector to `(-pi, pi]`.
fn wrap_pose<const N: usize>(pattern: MotionPattern, x: &mut SVector<f64, N>) {
    match pattern {
        MotionPattern::Spatial => {
            for k in 3..N {
                x[k] = wrap_angle(x[k]);
            }
        }
        MotionPattern::Planar => x[2] = wrap_angle(x[2]),
        MotionPattern::Translational => {}
    }
}

/// The twist `t` that best explains the cable velocities `ldot` at pose `x`:
/// the least-squares solution of `-W^T t = ldot` (QR).
///
/// Fails with [`KinematicsError::RankDeficient`] when W is rank deficient (a singular
/// pose, where the twist is not observable from the cables).
pub fn estimate_twist<const N: usize, M: Dim>(
    robot: &GenericRobot<N, M>,
    model: KinematicModel,
    x: &SVector<f64, N>,
    cable_velocities: &CableVector<M>,
) -> Result<SVector<f64, N>>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    check_len("cable_velocities", cable_velocities.len(), robot.cable_count())?;
    check_finite("cable_velocities", cable_velocities.iter())?;
    let w = cable_geometry(robot, model, x)?.wrench_matrix(robot);
    let a: OMatrix<f64, M, Const<N>> = -w.transpose();
    let qr = Qr::<M, Const<N>>::new(a);
    if !qr.is_full_rank(RANK_TOLERANCE) {
        return Err(KinematicsError::RankDeficient { matrix: "W" });
    }
    Ok(qr.solve_least_squares(cable_velocities))
}

/// The winch model `l = l_ref - (r_d / N_g) (q - q_ref)` with its reference point, for
/// cables counted by the nalgebra dimension `M` ([`WinchCalibration<M>`] for a fixed m,
/// [`DynWinchCalibration`] for one known at run time).
///
/// The conversions panic when a vector does not have one entry per cable (only possible
/// with a run-time cable count).
#[derive(Debug, Clone, PartialEq)]
pub struct GenericWinchCalibration<M: Dim>
where
    DefaultAllocator: Allocator<M>,
{
    /// Cable lengths at the reference (m).
    pub length_ref: CableVector<M>,
    /// Motor angles at the reference (rad).
    pub angle_ref: CableVector<M>,
    /// `dl/dq = -r_d / N_g` (m/rad), from the robot's winch.
    pub length_per_angle: f64,
}

/// [`GenericWinchCalibration`] of m cables fixed at compile time (arrays, `Copy`).
pub type WinchCalibration<const M: usize> = GenericWinchCalibration<Const<M>>;
/// [`GenericWinchCalibration`] of a cable count known at run time.
pub type DynWinchCalibration = GenericWinchCalibration<Dyn>;

impl<const M: usize> Copy for WinchCalibration<M> {}

impl<M: Dim> GenericWinchCalibration<M>
where
    DefaultAllocator: Allocator<M>,
{
    /// A calibration from reference lengths and motor angles, with the robot's winch.
    pub fn new<const N: usize>(
        robot: &GenericRobot<N, M>,
        length_ref: CableVector<M>,
        angle_ref: CableVector<M>,
    ) -> Result<Self>
    where
        DefaultAllocator: CableAllocator<N, M>,
    {
        check_len("length_ref", length_ref.len(), robot.cable_count())?;
        check_len("angle_ref", angle_ref.len(), robot.cable_count())?;
        check_finite("length_ref", length_ref.iter())?;
        check_finite("angle_ref", angle_ref.iter())?;
        Ok(GenericWinchCalibration {
            length_ref,
            angle_ref,
            length_per_angle: robot.model().winch.length_per_motor_angle(),
        })
    }

    /// The calibration in which the motors read `angle_ref` at the pose `x_ref`.
    pub fn at_pose<const N: usize>(
        robot: &GenericRobot<N, M>,
        model: KinematicModel,
        x_ref: &SVector<f64, N>,
        angle_ref: CableVector<M>,
    ) -> Result<Self>
    where
        DefaultAllocator: CableAllocator<N, M>,
    {
        let lengths = cable_geometry(robot, model, x_ref)?.lengths;
        Self::new(robot, lengths, angle_ref)
    }

    /// Cable lengths for motor angles `q`.
    pub fn lengths(&self, motor_angles: &CableVector<M>) -> CableVector<M> {
        &self.length_ref + (motor_angles - &self.angle_ref) * self.length_per_angle
    }

    /// Motor angles for cable lengths `l`.
    pub fn motor_angles(&self, lengths: &CableVector<M>) -> CableVector<M> {
        &self.angle_ref + (lengths - &self.length_ref) / self.length_per_angle
    }

    /// Cable velocities for motor rates: `ldot = -(r_d / N_g) qdot`.
    pub fn length_rates(&self, motor_rates: &CableVector<M>) -> CableVector<M> {
        motor_rates * self.length_per_angle
    }

    /// Motor rates for cable velocities: `qdot = -(N_g / r_d) ldot`.
    pub fn motor_rates(&self, length_rates: &CableVector<M>) -> CableVector<M> {
        length_rates / self.length_per_angle
    }
}
