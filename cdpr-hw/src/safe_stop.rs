//! The safe stop after a trip, in the style of IEC 61800-5-2 SS1 / SS2.
//!
//! A cable robot cannot simply stop its winches: the platform, moving at up to a metre per
//! second, is held by stiff cables, and winches that stop within milliseconds hand its
//! kinetic energy to the cables (1.5 kN on HRPCable's 400 N cables, measured with the
//! former zero-velocity hold). The stop therefore decelerates the platform along its
//! current motion at a deceleration the tensions can produce, in one of two modes chosen
//! from the trip's reason:
//!
//! - **controlled stop** ([`StopMode::Controlled`], SS2-like), while the load pins and the
//!   pose estimate are valid (a controller failure or stall, a following error, a tension
//!   out of range): a stop trajectory `x_s(tau)` from the state at the trip, with the
//!   twist ramped linearly to zero in `T = |t_0| / a`, tracked by a computed-torque law and
//!   a tension distribution within the limits, with the tension loop active (its
//!   feedforward from the stop trajectory's twist); at rest the same law holds the pose,
//!   drives enabled;
//! - **coordinated ramp** ([`StopMode::Ramp`], SS1-like), when a load pin, an encoder, the
//!   estimate or a drive cannot be trusted: every winch's velocity command at the trip is
//!   scaled by the same factor `1 - tau / T`, so the cable speeds keep the proportions of
//!   the platform's motion and the platform decelerates along it, never to an instant zero;
//!   the winches then hold still, drives enabled.
//!
//! `a` ([`SafeStop::deceleration`]) comes from the model at the home pose, unless set:
//! the acceleration whose inertial wrench a quarter of the smallest tension range can make
//! in the platform's weakest direction, `a = sigma_min(W) min_i(tau_max - tau_min) /
//! (4 lambda_max(M))`. The supervisor keeps watching the stop
//! ([`crate::Supervisor::monitor_stop`]) and disables the drives when it fails.

use cdpr_kinematics::{TdMethod, TensionDistribution};
use cdpr_model::Robot;
use cdpr_model::pose::rotation_log;
use nalgebra::{DMatrix, SVector, Vector6};

use crate::error::{HwError, Result};
use crate::supervisor::TripReason;

/// Settings of the safe stop; every `None` is derived from the model.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct SafeStopSettings {
    /// Deceleration of the platform (m/s^2 and rad/s^2, applied to the twist's norm);
    /// `None`: from the model at the home pose (module docs).
    pub deceleration: Option<f64>,
    /// Bandwidth of the controlled stop's position loop (rad/s); `None`: a hundredth of the
    /// tension loop's rate in rad/s (10 rad/s at 1 kHz), so that the two loops stay apart.
    pub bandwidth: Option<f64>,
}

impl SafeStopSettings {
    /// Sets the platform's deceleration (m/s^2, rad/s^2).
    pub fn deceleration(mut self, deceleration: Option<f64>) -> Self {
        self.deceleration = deceleration;
        self
    }
    /// Sets the bandwidth of the controlled stop's position loop (rad/s).
    pub fn bandwidth(mut self, bandwidth: Option<f64>) -> Self {
        self.bandwidth = bandwidth;
        self
    }
}

/// How the platform is brought to rest.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopMode {
    /// Along a stop trajectory with the tension loop active, then holding the pose.
    Controlled,
    /// All winches ramped down together from their commands at the trip.
    Ramp,
}

impl StopMode {
    /// The mode for a trip: a controlled stop while the load pins, the encoders, the
    /// estimate and every drive can be trusted, the coordinated ramp otherwise.
    pub fn for_trip(reason: &TripReason) -> StopMode {
        use crate::supervisor::Signal;
        match reason {
            TripReason::DriveFault { .. }
            | TripReason::TensionSensorLost { .. }
            | TripReason::TensionSensorStuck { .. }
            | TripReason::EncoderJump { .. }
            | TripReason::FkNotConverged { .. }
            | TripReason::NonFinite {
                signal:
                    Signal::MeasuredTension
                    | Signal::MotorPosition
                    | Signal::MotorVelocity
                    | Signal::EstimatedPose
                    | Signal::EstimatedTwist,
                ..
            } => StopMode::Ramp,
            _ => StopMode::Controlled,
        }
    }
}

/// The state of a stop in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Active<const N: usize, const M: usize> {
    mode: StopMode,
    start: f64,
    duration: f64,
    pose: SVector<f64, N>,
    pose_rate: SVector<f64, N>,
    twist: SVector<f64, N>,
    motor_commands: SVector<f64, M>,
}

/// The stop trajectory at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopReference<const N: usize> {
    /// Pose.
    pub pose: SVector<f64, N>,
    /// Twist.
    pub twist: SVector<f64, N>,
    /// Twist rate.
    pub twist_rate: SVector<f64, N>,
}

/// The safe stop: its settings, the tension distribution of the controlled stop and the
/// stop in progress. Allocation-free after construction (and [`SafeStop::prepare`]).
#[derive(Debug, Clone)]
pub struct SafeStop<const N: usize, const M: usize> {
    settings: SafeStopSettings,
    deceleration: f64,
    kp: f64,
    kd: f64,
    td: TensionDistribution<N, M>,
    active: Option<Active<N, M>>,
}

impl<const N: usize, const M: usize> SafeStop<N, M> {
    /// A safe stop with `settings` for a tension loop at `loop_rate` (Hz).
    pub fn new(settings: SafeStopSettings, loop_rate: f64) -> Result<Self> {
        if let Some(a) = settings.deceleration {
            crate::error::positive("safe_stop.deceleration", a)?;
        }
        let bandwidth = match settings.bandwidth {
            Some(b) => crate::error::positive("safe_stop.bandwidth", b)?,
            None => loop_rate / 100.0,
        };
        let td = TensionDistribution::new(TdMethod::ClosedForm).map_err(|_| {
            HwError::InvalidSetting {
                field: "safe_stop",
                value: M as f64,
                reason: "no tension distribution for this robot size",
            }
        })?;
        Ok(SafeStop {
            settings,
            deceleration: settings.deceleration.unwrap_or(f64::NAN),
            kp: bandwidth * bandwidth,
            kd: 2.0 * bandwidth,
            td,
            active: None,
        })
    }

    /// Derives the deceleration from the model at `home` unless set (allocates; at
    /// start-up).
    pub fn prepare(&mut self, robot: &Robot<N, M>, home: &SVector<f64, N>) {
        if self.settings.deceleration.is_some() {
            return;
        }
        self.deceleration = model_deceleration(robot, home);
    }

    /// The platform's deceleration of the stop (m/s^2, rad/s^2).
    pub fn deceleration(&self) -> f64 {
        self.deceleration
    }

    /// Whether a stop is in progress (or holding).
    pub fn is_active(&self) -> bool {
        self.active.is_some()
    }

    /// The mode of the stop in progress.
    pub fn mode(&self) -> Option<StopMode> {
        self.active.map(|a| a.mode)
    }

    /// The planned time from the trip to rest (s).
    pub fn duration(&self) -> Option<f64> {
        self.active.map(|a| a.duration)
    }

    /// When the stop began (s).
    pub fn start_time(&self) -> Option<f64> {
        self.active.map(|a| a.start)
    }

    /// Begins a stop at `time` from the last valid state `(pose, twist)` and the motor
    /// commands in force.
    pub fn begin(
        &mut self,
        robot: &Robot<N, M>,
        mode: StopMode,
        time: f64,
        pose: &SVector<f64, N>,
        twist: &SVector<f64, N>,
        motor_commands: &SVector<f64, M>,
    ) {
        let a = if self.deceleration.is_finite() && self.deceleration > 0.0 {
            self.deceleration
        } else {
            1.0
        };
        let speed = twist.norm();
        let duration = if speed.is_finite() { speed / a } else { 0.0 };
        let pose_rate = robot.pose_rate(pose, twist).unwrap_or(*twist);
        self.active = Some(Active {
            mode,
            start: time,
            duration,
            pose: *pose,
            pose_rate,
            twist: *twist,
            motor_commands: motor_commands.map(|v| if v.is_finite() { v } else { 0.0 }),
        });
    }

    /// Switches a controlled stop to the coordinated ramp (its sensors failed), from the
    /// motor commands in force, with the time left of the stop.
    pub fn fall_back_to_ramp(&mut self, time: f64, motor_commands: &SVector<f64, M>) {
        if let Some(a) = &mut self.active
            && a.mode == StopMode::Controlled
        {
            let left = (a.start + a.duration - time).max(0.0);
            a.mode = StopMode::Ramp;
            a.start = time;
            a.duration = left;
            a.motor_commands = motor_commands.map(|v| if v.is_finite() { v } else { 0.0 });
        }
    }

    /// Ends the stop (after a reset).
    pub fn clear(&mut self) {
        self.active = None;
    }

    /// The speed factor `max(0, 1 - tau / T)` at `time`.
    fn factor(a: &Active<N, M>, time: f64) -> f64 {
        if a.duration <= 0.0 {
            return 0.0;
        }
        (1.0 - (time - a.start) / a.duration).clamp(0.0, 1.0)
    }

    /// The stop trajectory at `time` (constant deceleration to rest, then hold).
    pub fn reference(&self, time: f64) -> Option<StopReference<N>> {
        let a = self.active?;
        let tau = (time - a.start).clamp(0.0, a.duration);
        let (pose, twist, twist_rate) = if a.duration > 0.0 {
            let s = tau - tau * tau / (2.0 * a.duration);
            let moving = time - a.start < a.duration;
            (
                a.pose + a.pose_rate * s,
                a.twist * Self::factor(&a, time),
                if moving { -a.twist / a.duration } else { SVector::zeros() },
            )
        } else {
            (a.pose, SVector::zeros(), SVector::zeros())
        };
        Some(StopReference { pose, twist, twist_rate })
    }

    /// The coordinated ramp's motor commands at `time`.
    pub fn ramp_commands(&self, time: f64) -> SVector<f64, M> {
        match self.active {
            Some(a) => a.motor_commands * Self::factor(&a, time),
            None => SVector::zeros(),
        }
    }

    /// The controlled stop's tension set-points at `time` for the estimated state: a
    /// computed-torque law on the stop trajectory and a tension distribution within
    /// `[tau_min, tau_max]` (clamped). `None` when no controlled stop is in progress or the
    /// model fails.
    pub fn controlled_tensions(
        &mut self,
        robot: &Robot<N, M>,
        time: f64,
        pose: &SVector<f64, N>,
        twist: &SVector<f64, N>,
    ) -> Option<(SVector<f64, M>, SVector<f64, N>)> {
        if self.mode() != Some(StopMode::Controlled) {
            return None;
        }
        let r = self.reference(time)?;
        let f = robot.frame(pose);
        let fd = robot.frame(&r.pose);
        let dp = fd.position - f.position;
        let dr = rotation_log(&(fd.rotation * f.rotation.transpose()));
        let e = robot.project(&Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z));
        let acceleration = r.twist_rate + (r.twist - twist) * self.kd + e * self.kp;
        let dynamics = robot.dynamics(pose, twist);
        let requested = dynamics.mass * acceleration + dynamics.coriolis - dynamics.gravity;
        let w = robot.wrench_matrix(pose);
        let tensions = self
            .td
            .distribute(&(-requested), &w, robot.tension_min(), robot.tension_max())
            .ok()?
            .tensions;
        tensions.iter().all(|v| v.is_finite()).then_some((tensions, r.twist))
    }
}

/// `sigma_min(W) min_i(tau_max - tau_min) / (4 lambda_max(M))` at `pose` (module docs);
/// 1 when the model cannot be evaluated there.
pub fn model_deceleration<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
) -> f64 {
    let w = robot.wrench_matrix(pose);
    let sigma = DMatrix::<f64>::from_fn(N, M, |r, c| w[(r, c)]).singular_values().min();
    let mass = robot.mass_matrix(pose);
    let lambda = DMatrix::<f64>::from_fn(N, N, |r, c| mass[(r, c)]).symmetric_eigenvalues().max();
    let range = (robot.tension_max() - robot.tension_min()).min();
    let a = sigma * range / (4.0 * lambda);
    if a.is_finite() && a > 0.0 { a } else { 1.0 }
}
