//! The classical baseline: a computed-torque PID in operational space that asks for a
//! wrench, followed by a tension distribution method from `cdpr-kinematics`.
//!
//! ```text
//! w_d = M (tdot_d + K_d e_dot + K_p e + K_i int e) + C t - g
//! ```
//!
//! with `e = [p_d - p; log(R_d R^T)]` (the orientation error is the rotation vector of
//! `R_d R^T`, in the base frame like `omega`, so `d e/dt = omega_d - omega` near `e = 0`)
//! projected on the motion pattern, and `e_dot = t_d - t`. With the model
//! `M tdot + C t = g + W tau`, the wrench the cables must produce is `W tau = w_d`, so the
//! tension distribution solves `W tau + w = 0` with `w = -w_d`. Without any tension limit the
//! closed loop follows `e_ddot + K_d e_dot + K_p e + K_i int e = 0`; the default gains put the
//! three poles at `-omega_n` ([`ComputedTorqueSettings::with_bandwidth`]).
//!
//! The controller reports, per step, whether the requested wrench was feasible within the
//! limits and `|W tau - w_d|` ([`BaselineReport`]). This is the comparison of the paper:
//! when the reference needs more than `tau_max`, the baseline either exceeds the limits
//! ([`LimitHandling::Unclamped`]) or loses the wrench it asked for ([`LimitHandling::Clamp`]).

use cdpr_kinematics::{TdMethod, TdStatus, TensionDistribution};
use cdpr_model::Robot;
use cdpr_model::pose::rotation_log;
// `ComplexField` for sqrt without std (libm).
use nalgebra::{ComplexField, SVector, Vector6};

use crate::prediction::all_finite;
use crate::settings::{DEFAULT_SAMPLING_TIME, SettingsError, check_tension_limits};
use cdpr_kinematics::control::{
    ControlError, Controller, ControllerInput, ControllerOutput, SolveStatus,
};

/// What happens to tensions outside the limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LimitHandling {
    /// The tensions are clamped into `[tau_min, tau_max]` (the distribution methods of
    /// `cdpr-kinematics` always return clamped tensions); the wrench is then lost.
    #[default]
    Clamp,
    /// Demonstration of the failure mode only, never for hardware: the distribution runs
    /// in the wider box `[0, tau_min + tau_max]`, which has the same middle `tau_m` (so the
    /// closed form is unchanged), and its answer is applied as is. The commands may then
    /// exceed `tau_max`, which breaks the [`Controller`] contract on purpose.
    Unclamped,
}

/// Settings of [`ComputedTorque`]. Build with [`ComputedTorqueSettings::with_bandwidth`]
/// or [`Default`] and the builder methods.
///
/// ```
/// use cdpr_kinematics::TdMethod;
/// use cdpr_mpc::{ComputedTorqueSettings, LimitHandling};
/// let s = ComputedTorqueSettings::<6, 8>::with_bandwidth(8.0)
///     .method(TdMethod::ClosedForm)
///     .limit_handling(LimitHandling::Unclamped);
/// assert_eq!(s.kp[0], 3.0 * 64.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ComputedTorqueSettings<const N: usize, const M: usize> {
    /// Sampling time (s).
    pub dt: f64,
    /// Proportional gains `K_p` (1/s^2), per pose coordinate.
    pub kp: SVector<f64, N>,
    /// Derivative gains `K_d` (1/s).
    pub kd: SVector<f64, N>,
    /// Integral gains `K_i` (1/s^3).
    pub ki: SVector<f64, N>,
    /// Anti-windup: each entry of `int e` is kept within `[-limit, limit]` (m s or rad s;
    /// infinite for none).
    pub integral_limit: SVector<f64, N>,
    /// The tension distribution method.
    pub method: TdMethod,
    /// Clamping of the tensions.
    pub limit_handling: LimitHandling,
    /// Per-cable tension limits; `None` takes the robot's. Must lie within the robot's.
    pub tension_limits: Option<(SVector<f64, M>, SVector<f64, M>)>,
}

impl<const N: usize, const M: usize> Default for ComputedTorqueSettings<N, M> {
    /// `omega_n = 10 rad/s`, `dt = 10 ms`, integral limit 0.05, the improved closed form,
    /// clamped: HRPCable's values of [`ComputedTorqueSettings::for_robot`].
    fn default() -> Self {
        Self::with_bandwidth(10.0)
    }
}

/// `omega_n dt` of the sample-time bound of [`bandwidth`]: the closed-loop poles at
/// `-omega_n` map to `exp(-0.1) = 0.905` in the sampled loop, ten samples per time
/// constant, where the zero-order hold's half-sample delay costs about 3 degrees of phase
/// at `omega_n` (HRPCable at 10 ms: 10 rad/s, the former fixed default).
pub const BANDWIDTH_TIMES_SAMPLE_TIME: f64 = 0.1;

/// How far below the fastest cable-platform mode the bound of [`bandwidth`] keeps
/// `omega_n`: a decade, so that the rigid-body model the computed torque inverts (stiff
/// cables) holds at the closed loop's frequencies.
pub const MODE_SEPARATION: f64 = 10.0;

/// The fastest cable-platform mode at `pose` (rad/s): `sqrt(lambda_max(M^-1 W K W^T))`
/// with `K = diag(EA / l_i)` the cables' axial stiffnesses at their lengths `l_i` at
/// `pose` and `M` the mass matrix; the platform on its cables as springs, with the
/// winches held. `None` when `M` is not positive definite or a number is not finite.
pub fn fastest_cable_mode<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
) -> Option<f64> {
    let stiffness = cdpr_kinematics::modes::axial_stiffnesses(robot, pose);
    let (_, fastest) = cdpr_kinematics::modes::cable_modes_squared(robot, pose, &stiffness)?;
    let mode = ComplexField::sqrt(fastest);
    (mode.is_finite() && mode > 0.0).then_some(mode)
}

/// The default bandwidth `omega_n` (rad/s) of the baseline for `robot` at `pose` with
/// sample time `dt` (s):
///
/// ```text
/// omega_n = min(BANDWIDTH_TIMES_SAMPLE_TIME / dt, omega_fastest / MODE_SEPARATION)
/// ```
///
/// with `omega_fastest` the [fastest cable-platform mode](fastest_cable_mode): the
/// sampled loop and the elastic cables both bound how fast the computed torque may close
/// its loop. On HRPCable at (0, 0, 1) m the mode is 452 rad/s and the sample time
/// binds: 10 rad/s at 10 ms. Without a mode (a pose where it cannot be evaluated) the
/// sample-time bound alone.
pub fn bandwidth<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
    dt: f64,
) -> f64 {
    let sampled = BANDWIDTH_TIMES_SAMPLE_TIME / dt;
    match fastest_cable_mode(robot, pose) {
        Some(mode) => sampled.min(mode / MODE_SEPARATION),
        None => sampled,
    }
}

impl<const N: usize, const M: usize> ComputedTorqueSettings<N, M> {
    /// Gains with a triple pole at `-omega_n`: `K_p = 3 omega_n^2`, `K_d = 3 omega_n`,
    /// `K_i = omega_n^3`, on every coordinate; the other fields as [`Default`].
    pub fn with_bandwidth(omega_n: f64) -> Self {
        ComputedTorqueSettings {
            dt: DEFAULT_SAMPLING_TIME,
            kp: SVector::repeat(3.0 * omega_n * omega_n),
            kd: SVector::repeat(3.0 * omega_n),
            ki: SVector::repeat(omega_n * omega_n * omega_n),
            integral_limit: SVector::repeat(0.05),
            method: TdMethod::ImprovedClosedForm,
            limit_handling: LimitHandling::Clamp,
            tension_limits: None,
        }
    }

    /// The default gains for `robot` around `pose` at sample time `dt` (s): a triple pole
    /// at `-omega_n` ([`ComputedTorqueSettings::with_bandwidth`]) with `omega_n` the
    /// [`bandwidth`] the sample time and the cables allow; the other fields as
    /// [`Default`]. HRPCable at 10 ms: `omega_n = 10 rad/s`, the [`Default`] (test
    /// `baseline_bandwidth_of_hrpcable_is_the_former_default`).
    pub fn for_robot(robot: &Robot<N, M>, pose: &SVector<f64, N>, dt: f64) -> Self {
        Self::with_bandwidth(bandwidth(robot, pose, dt)).sampling_time(dt)
    }

    /// Sets the sampling time (s).
    pub fn sampling_time(mut self, dt: f64) -> Self {
        self.dt = dt;
        self
    }

    /// Sets `K_p`, `K_d` and `K_i`.
    pub fn gains(mut self, kp: SVector<f64, N>, kd: SVector<f64, N>, ki: SVector<f64, N>) -> Self {
        self.kp = kp;
        self.kd = kd;
        self.ki = ki;
        self
    }

    /// Sets the anti-windup limit of the integral.
    pub fn integral_limit(mut self, limit: SVector<f64, N>) -> Self {
        self.integral_limit = limit;
        self
    }

    /// Sets the tension distribution method.
    pub fn method(mut self, method: TdMethod) -> Self {
        self.method = method;
        self
    }

    /// Sets the clamping of the tensions.
    pub fn limit_handling(mut self, handling: LimitHandling) -> Self {
        self.limit_handling = handling;
        self
    }

    /// Sets the same tension limits on every cable (within the robot's).
    pub fn uniform_tension_limits(mut self, min: f64, max: f64) -> Self {
        self.tension_limits = Some((SVector::repeat(min), SVector::repeat(max)));
        self
    }

    /// Sets per-cable tension limits (within the robot's).
    pub fn tension_limits(mut self, min: SVector<f64, M>, max: SVector<f64, M>) -> Self {
        self.tension_limits = Some((min, max));
        self
    }

    /// Checks the settings against `robot` (whether the method supports `(N, M)` is checked
    /// by [`ComputedTorque::new`]).
    pub fn validate(&self, robot: &Robot<N, M>) -> Result<(), SettingsError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(SettingsError::SamplingTime { value: self.dt });
        }
        for (field, v) in [("kp", &self.kp), ("kd", &self.kd), ("ki", &self.ki)] {
            if let Some(index) = v.iter().position(|g| !(g.is_finite() && *g >= 0.0)) {
                return Err(SettingsError::Weight { field, index, value: v[index] });
            }
        }
        if let Some(index) = self.integral_limit.iter().position(|g| g.is_nan() || *g < 0.0) {
            return Err(SettingsError::Weight {
                field: "integral_limit",
                index,
                value: self.integral_limit[index],
            });
        }
        check_tension_limits(robot, self.tension_limits.as_ref())?;
        Ok(())
    }
}

/// What the baseline asked for and what it got, at the last step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaselineReport<const N: usize> {
    /// The requested wrench `w_d` (what `W tau` should be).
    pub requested_wrench: SVector<f64, N>,
    /// The pose error `e` (position, then rotation vector, projected on the pattern).
    pub pose_error: SVector<f64, N>,
    /// The twist error `t_d - t`.
    pub twist_error: SVector<f64, N>,
    /// Whether tensions within the limits produce `w_d` (as found by the method).
    pub feasible: bool,
    /// `|W tau - w_d|_2` of the applied tensions.
    pub wrench_error: f64,
    /// How far the applied tensions lie outside `[tau_min, tau_max]` (N; nonzero only with
    /// [`LimitHandling::Unclamped`]).
    pub limit_excess: f64,
    /// How far the method's own answer left its box before it was clamped (N).
    pub method_violation: f64,
    /// The distribution's status.
    pub status: TdStatus,
}

/// Computed-torque PID plus tension distribution, the classical controller the paper
/// compares the MPC with. See the [module docs](self).
#[derive(Debug, Clone)]
pub struct ComputedTorque<const N: usize, const M: usize> {
    robot: Robot<N, M>,
    settings: ComputedTorqueSettings<N, M>,
    td: TensionDistribution<N, M>,
    tension_min: SVector<f64, M>,
    tension_max: SVector<f64, M>,
    integral: SVector<f64, N>,
    last_command: Option<SVector<f64, M>>,
    report: Option<BaselineReport<N>>,
}

impl<const N: usize, const M: usize> ComputedTorque<N, M> {
    /// Builds the baseline for `robot` with validated `settings`.
    pub fn new(
        robot: Robot<N, M>,
        settings: ComputedTorqueSettings<N, M>,
    ) -> Result<Self, SettingsError> {
        settings.validate(&robot)?;
        let td = TensionDistribution::new(settings.method)
            .map_err(SettingsError::TensionDistribution)?;
        let (tension_min, tension_max) =
            settings.tension_limits.unwrap_or((*robot.tension_min(), *robot.tension_max()));
        Ok(ComputedTorque {
            robot,
            settings,
            td,
            tension_min,
            tension_max,
            integral: SVector::zeros(),
            last_command: None,
            report: None,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &ComputedTorqueSettings<N, M> {
        &self.settings
    }

    /// The tension limits `(tau_min, tau_max)`.
    pub fn tension_limits(&self) -> (&SVector<f64, M>, &SVector<f64, M>) {
        (&self.tension_min, &self.tension_max)
    }

    /// The report of the last successful step.
    pub fn report(&self) -> Option<&BaselineReport<N>> {
        self.report.as_ref()
    }

    /// The integral of the pose error.
    pub fn integral(&self) -> &SVector<f64, N> {
        &self.integral
    }

    /// The pose error `e = [p_d - p; log(R_d R^T)]` projected on the motion pattern.
    pub fn pose_error(&self, pose: &SVector<f64, N>, desired: &SVector<f64, N>) -> SVector<f64, N> {
        let f = self.robot.frame(pose);
        let fd = self.robot.frame(desired);
        let dp = fd.position - f.position;
        let dr = rotation_log(&(fd.rotation * f.rotation.transpose()));
        self.robot.project(&Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z))
    }
}

impl<const N: usize, const M: usize> Controller<N, M> for ComputedTorque<N, M> {
    fn period(&self) -> f64 {
        self.settings.dt
    }

    fn reference_len(&self) -> usize {
        1
    }

    fn step(
        &mut self,
        input: &ControllerInput<'_, N, M>,
    ) -> Result<ControllerOutput<N, M>, ControlError> {
        if !all_finite(input.pose.as_slice()) {
            return Err(ControlError::NonFiniteState { field: "pose" });
        }
        if !all_finite(input.twist.as_slice()) {
            return Err(ControlError::NonFiniteState { field: "twist" });
        }
        let Some(reference) = input.reference.first() else {
            return Err(ControlError::InvalidReference { reason: "empty reference" });
        };
        let finite_ref = all_finite(reference.pose.as_slice())
            && all_finite(reference.twist.as_slice())
            && all_finite(reference.twist_rate.as_slice());
        if !finite_ref {
            return Err(ControlError::InvalidReference { reason: "non-finite reference" });
        }
        let s = &self.settings;
        // The timing contract: the state belongs to `time`, `reference[0]` to `time + dt`.
        // The law needs the reference at `time`, reconstructed from the sample at
        // `time + dt` by a second-order step back along it (exact for a quadratic path;
        // O(dt^3) otherwise).
        let twist_rate_d = reference.twist_rate;
        let twist_d = reference.twist - twist_rate_d * s.dt;
        let mid_twist = reference.twist - twist_rate_d * (0.5 * s.dt);
        let back =
            self.robot.pose_rate(&reference.pose, &mid_twist).map_err(ControlError::Singularity)?;
        let pose_d = reference.pose - back * s.dt;
        let e = self.pose_error(&input.pose, &pose_d);
        let e_dot = twist_d - input.twist;
        let integral = (self.integral + e * s.dt).zip_map(&s.integral_limit, |v, l| v.clamp(-l, l));
        let acceleration = twist_rate_d
            + s.kd.component_mul(&e_dot)
            + s.kp.component_mul(&e)
            + s.ki.component_mul(&integral);
        let dynamics = self.robot.dynamics(&input.pose, &input.twist);
        let requested = dynamics.mass * acceleration + dynamics.coriolis - dynamics.gravity;
        let w = self.robot.wrench_matrix(&input.pose);
        let (lo, hi) = match s.limit_handling {
            LimitHandling::Clamp => (self.tension_min, self.tension_max),
            LimitHandling::Unclamped => (SVector::zeros(), self.tension_min + self.tension_max),
        };
        let result = self
            .td
            .distribute(&(-requested), &w, &lo, &hi)
            .map_err(ControlError::TensionDistribution)?;
        let tau = result.tensions;
        if !all_finite(tau.as_slice()) {
            return Err(ControlError::NonFiniteOutput { what: "tensions" });
        }
        let excess = (0..M).fold(0.0f64, |m, i| {
            m.max(self.tension_min[i] - tau[i]).max(tau[i] - self.tension_max[i])
        });
        let wrench_error = (w * tau - requested).norm();
        let tol = 1e-9 * (1.0 + self.tension_max.amax());
        let feasible = result.feasible && excess <= tol;
        let at_limit = (0..M)
            .any(|i| tau[i] <= self.tension_min[i] + tol || tau[i] >= self.tension_max[i] - tol);
        self.integral = integral;
        self.last_command = Some(tau);
        self.report = Some(BaselineReport {
            requested_wrench: requested,
            pose_error: e,
            twist_error: e_dot,
            feasible,
            wrench_error,
            limit_excess: excess.max(0.0),
            method_violation: result.limit_violation,
            status: result.status,
        });
        let status = match (feasible, result.status) {
            (true, _) => SolveStatus::Optimal,
            (false, TdStatus::MaxIterations) => SolveStatus::MaxIterations,
            (false, _) => SolveStatus::Infeasible,
        };
        // The inner loop's feedforward: the twist the model predicts at `time + dt` under
        // the tensions applied, as the MPC gives (not the reference twist, which would
        // turn any tracking error into a fight between the stiff cables and the loop).
        let acceleration_model = self
            .robot
            .forward_dynamics(&input.pose, &input.twist, &tau, &SVector::zeros())
            .map_err(ControlError::Singularity)?;
        let predicted_twist = input.twist + acceleration_model * s.dt;
        if !all_finite(predicted_twist.as_slice()) {
            return Err(ControlError::NonFiniteOutput { what: "predicted twist" });
        }
        Ok(ControllerOutput {
            tensions: tau,
            predicted_twist,
            status,
            iterations: result.iterations,
            kkt_residual: 0.0,
            limits_active: at_limit || excess > tol,
            wrench_error,
        })
    }

    fn safe_hold(&self) -> SVector<f64, M> {
        let last = self.last_command.unwrap_or(self.tension_min);
        SVector::from_fn(|i, _| {
            let v = if last[i].is_finite() { last[i] } else { self.tension_min[i] };
            v.clamp(self.tension_min[i], self.tension_max[i])
        })
    }

    fn reset(&mut self) {
        self.integral = SVector::zeros();
        self.last_command = None;
        self.report = None;
    }

    fn name(&self) -> &'static str {
        "baseline"
    }
}
