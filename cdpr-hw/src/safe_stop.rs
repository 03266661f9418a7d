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
//!   pose estimate are valid (a controller failure or stall, a following error): a stop
//!   trajectory `x_s(tau)` from the state at the trip, with the
//!   twist ramped linearly to zero in `T = |t_0| / a`, tracked by a computed-torque law and
//!   a tension distribution within the limits, with the tension loop active (its
//!   feedforward from the stop trajectory's twist); at rest the same law holds the pose,
//!   drives enabled;
//! - **coordinated ramp** ([`StopMode::Ramp`], SS1-like), when a load pin, an encoder, the
//!   estimate or a drive cannot be trusted (a measured tension out of range included: a
//!   tension loop closed on a pin that may be the fault could pull the platform away): every winch's velocity command at the trip is
//!   scaled by the same factor `1 - tau / T`, so the cable speeds keep the proportions of
//!   the platform's motion and the platform decelerates along it, never to an instant zero;
//!   the winches then hold still, drives enabled.
//!
//! Every number of the stop comes from the model at the home pose, unless set:
//!
//! - the deceleration `a` ([`SafeStop::deceleration`], [`model_deceleration`]): the
//!   acceleration whose inertial wrench a quarter of the smallest tension range can make
//!   in the platform's weakest direction, `a = sigma_min(W) min_i(tau_max - tau_min) /
//!   (4 lambda_max(M))`;
//! - the controlled stop's position-loop bandwidth ([`stop_bandwidth`]): a tenth of the
//!   slowest elastic mode of the platform on its cables, `omega_e = sqrt(lambda_min(M^-1
//!   K))` with `K = W diag(EA / l_i) W^T`, and at most a hundredth of the tension loop's
//!   rate (in rad/s): the stop's computed-torque law uses the rigid model, which is wrong
//!   near `omega_e`, and must leave the tension loop to settle first;
//! - the standstill speed at the motor ([`standstill_speed`]): a cable still running at
//!   `v` when its winch stops loads the cable by about `v sqrt(k m)` (the platform's mass
//!   `m` on the stiffest cable `k = EA / l`); below a twentieth of the smallest tension
//!   range the axis counts as at rest;
//! - a faulted drive's quick-stop deceleration at the motor
//!   ([`drive_quick_stop_deceleration`]): `a / |dl / dq|`, the platform's deceleration as
//!   a cable acceleration, turned into motor units. A CiA-402 drive in Fault no longer
//!   follows the master: it stops its motor on its own quick-stop ramp, then disables.
//!   The coordinated stop after a drive fault therefore takes the faulted axis' own stop
//!   time `|q'_f| / a_qs` for all the other winches, so that every cable reaches rest at
//!   the same instant and the platform decelerates along its motion.
//!
//! # Inside the workspace
//!
//! A stop is only safe if it ends where the platform can rest: at the model's
//! deceleration a fast platform may travel metres. On HRPCable with limits 65.8..200 N,
//! tripped at 2.07 m/s on the way to a corner, `a` = 0.52 m/s^2 gave a stop of 4 s and
//! 4.1 m, while the static workspace ended 0.7 m along the motion; the ramp's winches drove
//! the platform out of it and the cables to 2 kN (100 kN without the plant's divergence
//! check). So at the trip ([`SafeStop::begin`]) the stop path `x_0 + xdot_0 sigma` is
//! checked for static equilibrium within the limits, by the exact tension distribution
//! (QP), at 16 poses up to its end and then by bisection to the edge. When the stop at
//! `a` would pass the edge, at `sigma_e`, the deceleration becomes the one that ends the
//! stop half way to it, `|t_0| / sigma_e`, at most the largest the tensions can make at
//! the trip along the motion within the stop band `[tau_min / 2, 1.25 tau_max]`
//! (bisection), and never less than `a`. A stop that stays inside keeps `a`. A trip
//! that comes already outside (on the way out) leaves no pose ahead to rest at: a ramp,
//! whose winches would drive the platform further out, is then as short as the cables
//! take without a hard stop, two periods of their slowest elastic mode
//! ([`slowest_elastic_mode`]; 92 ms on HRPCable), or `|t_0| / a` if shorter. A controlled
//! stop keeps `a` there: its tension distribution stays within the limits, and a 92 ms
//! controlled stop of the reduced-limits baseline (a following-error trip) slackened a
//! cable and reached 417 N where `a` stays within 41..330 N.
//!
//! The supervisor keeps watching the stop (the runner calls
//! [`crate::Supervisor::escalate`]) and the drives are disabled when it fails.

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
    /// Bandwidth of the controlled stop's position loop (rad/s); `None`: from the model
    /// ([`stop_bandwidth`]).
    pub bandwidth: Option<f64>,
    /// Motor speed below which an axis is at rest (rad/s); `None`: from the model
    /// ([`standstill_speed`]).
    pub standstill_speed: Option<f64>,
    /// The quick-stop deceleration of a faulted drive at the motor (rad/s^2), the rate its
    /// own fault reaction stops it at; `None`: from the model
    /// ([`drive_quick_stop_deceleration`]). Set it to the drives' configured quick-stop
    /// ramp.
    pub drive_quick_stop_deceleration: Option<f64>,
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
    /// Sets the motor speed below which an axis is at rest (rad/s).
    pub fn standstill_speed(mut self, speed: Option<f64>) -> Self {
        self.standstill_speed = speed;
        self
    }
    /// Sets the quick-stop deceleration of a faulted drive at the motor (rad/s^2).
    pub fn drive_quick_stop_deceleration(mut self, deceleration: Option<f64>) -> Self {
        self.drive_quick_stop_deceleration = deceleration;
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
            | TripReason::TensionOutOfRange { .. }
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
    loop_rate: f64,
    deceleration: f64,
    standstill_speed: f64,
    drive_quick_stop: f64,
    kp: f64,
    kd: f64,
    /// The shortest stop (s): two periods of the slowest elastic mode (module docs).
    shortest_stop: f64,
    td: TensionDistribution<N, M>,
    /// The exact tension distribution, for the static workspace along the stop path and
    /// the deceleration the tensions can make (`None` when the robot has too few cables).
    exact: Option<TensionDistribution<N, M>>,
    active: Option<Active<N, M>>,
}

impl<const N: usize, const M: usize> SafeStop<N, M> {
    /// A safe stop with `settings` for a tension loop at `loop_rate` (Hz).
    pub fn new(settings: SafeStopSettings, loop_rate: f64) -> Result<Self> {
        if let Some(a) = settings.deceleration {
            crate::error::positive("safe_stop.deceleration", a)?;
        }
        let loop_rate = crate::error::positive("safe_stop.loop_rate", loop_rate)?;
        // NaN until prepare() derives it from the model.
        let bandwidth = match settings.bandwidth {
            Some(b) => crate::error::positive("safe_stop.bandwidth", b)?,
            None => f64::NAN,
        };
        if let Some(v) = settings.standstill_speed {
            crate::error::positive("safe_stop.standstill_speed", v)?;
        }
        if let Some(a) = settings.drive_quick_stop_deceleration {
            crate::error::positive("safe_stop.drive_quick_stop_deceleration", a)?;
        }
        let td = TensionDistribution::new(TdMethod::ClosedForm).map_err(|_| {
            HwError::InvalidSetting {
                field: "safe_stop",
                value: M as f64,
                reason: "no tension distribution for this robot size",
            }
        })?;
        Ok(SafeStop {
            settings,
            loop_rate,
            deceleration: settings.deceleration.unwrap_or(f64::NAN),
            standstill_speed: settings.standstill_speed.unwrap_or(f64::NAN),
            drive_quick_stop: settings.drive_quick_stop_deceleration.unwrap_or(f64::NAN),
            kp: bandwidth * bandwidth,
            kd: 2.0 * bandwidth,
            shortest_stop: f64::NAN,
            td,
            exact: TensionDistribution::new(TdMethod::Qp).ok(),
            active: None,
        })
    }

    /// Derives what is not set from the model at `home` (module docs; allocates, at
    /// start-up).
    pub fn prepare(&mut self, robot: &Robot<N, M>, home: &SVector<f64, N>) {
        if self.settings.deceleration.is_none() {
            self.deceleration = model_deceleration(robot, home);
        }
        if self.settings.bandwidth.is_none() {
            let bandwidth = stop_bandwidth(robot, home, self.loop_rate);
            self.kp = bandwidth * bandwidth;
            self.kd = 2.0 * bandwidth;
        }
        if self.settings.standstill_speed.is_none() {
            self.standstill_speed = standstill_speed(robot, home);
        }
        self.shortest_stop = slowest_elastic_mode(robot, home)
            .map_or(f64::NAN, |omega| 2.0 * 2.0 * core::f64::consts::PI / omega);
        if self.settings.drive_quick_stop_deceleration.is_none() {
            self.drive_quick_stop = drive_quick_stop_deceleration(robot, home);
        }
    }

    /// The platform's deceleration of the stop (m/s^2, rad/s^2).
    pub fn deceleration(&self) -> f64 {
        self.deceleration
    }

    /// The bandwidth of the controlled stop's position loop (rad/s).
    pub fn bandwidth(&self) -> f64 {
        self.kp.sqrt()
    }

    /// The motor speed below which an axis is at rest (rad/s).
    pub fn standstill_speed(&self) -> f64 {
        self.standstill_speed
    }

    /// The quick-stop deceleration of a faulted drive at the motor (rad/s^2).
    pub fn drive_quick_stop_deceleration(&self) -> f64 {
        self.drive_quick_stop
    }

    /// Makes the stop in progress last `duration` from its start (s): after a drive
    /// fault, the faulted axis' own quick-stop time, so that every winch reaches rest with
    /// it.
    pub fn set_duration(&mut self, duration: f64) {
        if let Some(a) = &mut self.active
            && duration.is_finite()
            && duration >= 0.0
        {
            a.duration = duration;
        }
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
        let pose_rate = robot.pose_rate(pose, twist).unwrap_or(*twist);
        let a = if speed.is_finite() && speed > 0.0 {
            self.deceleration_within_workspace(robot, mode, pose, twist, &pose_rate, a)
        } else {
            a
        };
        let duration = if speed.is_finite() { speed / a } else { 0.0 };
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

    /// The deceleration of a stop in `mode` from `(pose, twist)` (module docs, "Inside
    /// the workspace"): `base`, unless the stop path at `base` leaves the static
    /// workspace; then the deceleration that ends the stop half way to its edge, at most
    /// the largest the tensions can make at the trip within the supervisor's stop band
    /// `[tau_min / 2, 1.25 tau_max]`, and never below `base`. A ramp that starts outside
    /// lasts at most two periods of the slowest elastic mode.
    fn deceleration_within_workspace(
        &mut self,
        robot: &Robot<N, M>,
        mode: StopMode,
        pose: &SVector<f64, N>,
        twist: &SVector<f64, N>,
        pose_rate: &SVector<f64, N>,
        base: f64,
    ) -> f64 {
        let Some(exact) = self.exact.as_mut() else { return base };
        let (lo, hi) = (robot.tension_min(), robot.tension_max());
        let speed = twist.norm();
        // At rest at the path parameter sigma (s): the pose `pose + pose_rate sigma`; the
        // stop at deceleration `a` ends at sigma = speed / (2 a).
        let mut holds = |sigma: f64| {
            let p = pose + pose_rate * sigma;
            let w = robot.wrench_matrix(&p);
            let g = robot.gravity_wrench(&p);
            w.iter().chain(g.iter()).all(|v| v.is_finite())
                && exact.distribute(&g, &w, lo, hi).is_ok_and(|r| r.feasible)
        };
        // Already outside (the trip came on the way out): no pose ahead can hold the
        // platform. The ramp's winches would drive it further out, so the ramp is as
        // short as the cables take without a hard stop, two periods of their slowest
        // mode; a controlled stop keeps its tension distribution within the limits and
        // its deceleration. Otherwise half way to the edge, when the stop at `base` would
        // pass it.
        if !holds(0.0) {
            let shortest = self.shortest_stop;
            return if mode == StopMode::Ramp && shortest.is_finite() && shortest > 0.0 {
                (speed / shortest).max(base)
            } else {
                base
            };
        }
        let wanted = {
            let end = speed / (2.0 * base);
            const SAMPLES: usize = 16;
            let Some(first_out) = (1..=SAMPLES).find(|&k| !holds(end * k as f64 / SAMPLES as f64))
            else {
                return base;
            };
            // The edge between the last pose that holds and the first that does not.
            let (mut inside, mut outside) = (
                end * (first_out - 1) as f64 / SAMPLES as f64,
                end * first_out as f64 / SAMPLES as f64,
            );
            for _ in 0..20 {
                let mid = 0.5 * (inside + outside);
                if holds(mid) {
                    inside = mid;
                } else {
                    outside = mid;
                }
            }
            speed / inside.max(f64::MIN_POSITIVE)
        };
        // What the tensions can make at the trip, along the motion, within the stop band.
        let dynamics = robot.dynamics(pose, twist);
        let w = robot.wrench_matrix(pose);
        let (band_lo, band_hi) = (lo * 0.5, hi * 1.25);
        let direction = twist / speed;
        let mut makes = |a: f64| {
            let requested = dynamics.mass * (-direction * a) + dynamics.coriolis - dynamics.gravity;
            exact.distribute(&(-requested), &w, &band_lo, &band_hi).is_ok_and(|r| r.feasible)
        };
        if makes(wanted) {
            return wanted.max(base);
        }
        if !makes(base) {
            return base;
        }
        // The largest deceleration up to `wanted` the band allows: doubling, then bisection.
        let (mut can, mut cannot) = (base, wanted);
        for _ in 0..20 {
            let next = 2.0 * can;
            if next >= cannot {
                break;
            }
            if makes(next) {
                can = next;
            } else {
                cannot = next;
                break;
            }
        }
        for _ in 0..20 {
            let mid = 0.5 * (can + cannot);
            if makes(mid) {
                can = mid;
            } else {
                cannot = mid;
            }
        }
        can.max(base)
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
    let mass = robot.mass_matrix(pose);
    // An SVD of a non-finite matrix does not converge.
    if !(w.iter().chain(mass.iter()).all(|v| v.is_finite())) {
        return 1.0;
    }
    let sigma = DMatrix::<f64>::from_fn(N, M, |r, c| w[(r, c)]).singular_values().min();
    let lambda = DMatrix::<f64>::from_fn(N, N, |r, c| mass[(r, c)]).symmetric_eigenvalues().max();
    let range = (robot.tension_max() - robot.tension_min()).min();
    let a = sigma * range / (4.0 * lambda);
    if a.is_finite() && a > 0.0 { a } else { 1.0 }
}

/// The controlled stop's position-loop bandwidth at `pose` (rad/s, module docs): a tenth
/// of the slowest elastic mode `sqrt(lambda_min(M^-1 K))`, `K = W diag(EA / l_i) W^T`, and
/// at most a hundredth of the tension loop's rate `loop_rate` (Hz) in rad/s.
pub fn stop_bandwidth<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
    loop_rate: f64,
) -> f64 {
    let loop_limit = 2.0 * core::f64::consts::PI * loop_rate / 100.0;
    match slowest_elastic_mode(robot, pose) {
        Some(omega) => (omega / 10.0).min(loop_limit),
        None => loop_limit,
    }
}

/// The slowest elastic mode of the platform on its cables at `pose` (rad/s, module docs):
/// `sqrt(lambda_min(M^-1 K))`, `K = W diag(EA / l_i) W^T`; `None` when the model cannot
/// be evaluated there or the robot is not stiff in every direction.
pub fn slowest_elastic_mode<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
) -> Option<f64> {
    let stiffness = cdpr_kinematics::modes::axial_stiffnesses(robot, pose);
    let (slowest, _) = cdpr_kinematics::modes::cable_modes_squared(robot, pose, &stiffness)?;
    (slowest.is_finite() && slowest > 0.0).then(|| slowest.sqrt())
}

/// The motor speed at `pose` below which an axis is at rest (rad/s, module docs): a cable
/// speed `v` whose sudden stop would load the stiffest cable by `v sqrt(k m)` = a
/// twentieth of the smallest tension range, turned into motor units.
pub fn standstill_speed<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
) -> f64 {
    let model = robot.model();
    let stiffest = robot
        .lengths(pose)
        .iter()
        .map(|l| model.cable_properties.axial_stiffness / l)
        .fold(0.0f64, f64::max);
    let range = (robot.tension_max() - robot.tension_min()).min();
    let cable_speed = 0.05 * range / (stiffest * model.platform.mass).sqrt();
    let motor = cable_speed / model.winch.length_per_motor_angle().abs();
    if motor.is_finite() && motor > 0.0 { motor } else { f64::INFINITY }
}

/// A faulted drive's quick-stop deceleration at the motor at `pose` (rad/s^2, module
/// docs): [`model_deceleration`] as a cable acceleration, over the metres of cable per
/// radian of motor.
pub fn drive_quick_stop_deceleration<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
) -> f64 {
    let a = model_deceleration(robot, pose) / robot.model().winch.length_per_motor_angle().abs();
    if a.is_finite() && a > 0.0 { a } else { 1.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SMatrix;

    fn hrpcable() -> (Robot<6, 8>, SVector<f64, 6>) {
        let robot = Robot::<6, 8>::new(cdpr_model::presets::hrpcable()).unwrap();
        (robot, SVector::from([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
    }

    /// The bandwidth is a tenth of the slowest elastic mode: `K - lambda M` is singular at
    /// `lambda = (10 b)^2` and positive definite just below it (no slower mode).
    #[test]
    fn the_stop_bandwidth_is_a_tenth_of_the_slowest_elastic_mode() {
        let (robot, home) = hrpcable();
        let b = stop_bandwidth(&robot, &home, 1e3);
        let w = robot.wrench_matrix(&home);
        let l = robot.lengths(&home);
        let ea = robot.model().cable_properties.axial_stiffness;
        let k = SMatrix::<f64, 6, 6>::from_fn(|r, c| {
            (0..8).map(|i| w[(r, i)] * w[(c, i)] * ea / l[i]).sum()
        });
        let m = robot.mass_matrix(&home);
        let lambda = (10.0 * b).powi(2);
        let at = (k - m * lambda).determinant() / k.determinant();
        assert!(at.abs() < 1e-6, "singular at the mode: {at}");
        assert!((k - m * (0.999 * lambda)).cholesky().is_some(), "no slower mode");
        assert!((b / (2.0 * core::f64::consts::PI) * 10.0 - 21.8).abs() < 0.1, "{b}");
        // A slow loop rate caps it: a hundredth of 100 Hz in rad/s.
        let capped = stop_bandwidth(&robot, &home, 100.0);
        assert!((capped - 2.0 * core::f64::consts::PI).abs() < 1e-12);
    }

    /// Issue 16: HRPCable with limits 65.8..200 N, tripped at 2.07 m/s on the way to a
    /// corner. At the model's deceleration (0.52 m/s^2) the stop would run 4.1 m along the
    /// motion, far out of the static workspace, which ends 0.7 m along it; the stop now
    /// ends half way to that edge. The workspace is checked by the barycentric method
    /// (the area centroid of the solution polygon), another algorithm than the QP the stop
    /// uses.
    #[test]
    fn a_stop_that_would_leave_the_static_workspace_ends_half_way_to_its_edge() {
        let mut model = cdpr_model::presets::hrpcable();
        model.set_tension_limits(65.76118219048317, 200.0);
        let robot = Robot::<6, 8>::new(model).unwrap();
        let home = SVector::from([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
        let pose = SVector::from([-0.16166, -0.21200, 0.84919, -1.167e-3, 1.792e-3, 7.03e-4]);
        let twist = SVector::from([-1.09187, -1.43687, -1.01002, -0.05355, 0.07722, 0.03634]);
        let mut stop = SafeStop::<6, 8>::new(SafeStopSettings::default(), 1e3).unwrap();
        stop.prepare(&robot, &home);
        let base = stop.deceleration();
        assert!((base - 0.5234).abs() < 1e-4, "{base}");

        let mut oracle = TensionDistribution::<6, 8>::new(TdMethod::Barycentric).unwrap();
        let mut holds = |p: &SVector<f64, 6>| {
            let (w, g) = (robot.wrench_matrix(p), robot.gravity_wrench(p));
            oracle.distribute(&g, &w, robot.tension_min(), robot.tension_max()).unwrap().feasible
        };
        let rate = robot.pose_rate(&pose, &twist).unwrap();
        let speed = twist.norm();
        assert!(holds(&pose));
        assert!(!holds(&(pose + rate * (speed / (2.0 * base)))), "the old stop ends outside");

        stop.begin(&robot, StopMode::Ramp, 0.0, &pose, &twist, &SVector::zeros());
        let a = speed / stop.duration().unwrap();
        let end = stop.reference(10.0).unwrap().pose;
        assert!((end - (pose + rate * (speed / (2.0 * a)))).norm() < 1e-12);
        // Half way: the end holds, and the edge lies at twice the stop's distance.
        assert!(holds(&end), "the stop ends inside, a = {a}");
        assert!(holds(&(pose + (end - pose) * 1.99)));
        assert!(!holds(&(pose + (end - pose) * 2.01)));
        assert!((5.0..7.0).contains(&a), "{a}");

        // A slow stop that stays well inside keeps the model's deceleration.
        let slow = twist * (0.1 / speed);
        stop.begin(&robot, StopMode::Ramp, 0.0, &pose, &slow, &SVector::zeros());
        assert_eq!(stop.duration().unwrap(), slow.norm() / base);
    }

    /// Issue 16, the proptest's second saved case: limits 82.7..286.7 N, a trip at
    /// 2.1 m/s already outside the static workspace (checked by the barycentric method):
    /// the stop takes two periods of the slowest elastic mode (21.8 Hz), 92 ms.
    #[test]
    fn a_stop_that_starts_outside_the_static_workspace_is_two_elastic_periods_long() {
        let mut model = cdpr_model::presets::hrpcable();
        model.set_tension_limits(82.67529098273144, 286.7120666149954);
        let robot = Robot::<6, 8>::new(model).unwrap();
        let home = SVector::from([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
        let pose = SVector::from([-0.001359, -1.209556, 0.404033, 0.005717, -0.001034, 3.1e-5]);
        let twist = SVector::from([0.06452, -1.87952, -1.01229, 0.08344, 0.02608, 0.03351]);
        let mut oracle = TensionDistribution::<6, 8>::new(TdMethod::Barycentric).unwrap();
        let (w, g) = (robot.wrench_matrix(&pose), robot.gravity_wrench(&pose));
        let r = oracle.distribute(&g, &w, robot.tension_min(), robot.tension_max()).unwrap();
        assert!(!r.feasible, "outside: {r:?}");

        let mut stop = SafeStop::<6, 8>::new(SafeStopSettings::default(), 1e3).unwrap();
        stop.prepare(&robot, &home);
        stop.begin(&robot, StopMode::Ramp, 0.0, &pose, &twist, &SVector::zeros());
        let mode = slowest_elastic_mode(&robot, &home).unwrap();
        assert!((mode / (2.0 * core::f64::consts::PI) - 21.8).abs() < 0.1, "{mode}");
        let periods = 2.0 * 2.0 * core::f64::consts::PI / mode;
        assert!((stop.duration().unwrap() - periods).abs() < 1e-12, "{:?}", stop.duration());
    }

    /// The standstill speed: `v sqrt(k m)` at it is a twentieth of the tension range.
    #[test]
    fn the_standstill_speed_loads_the_stiffest_cable_by_a_twentieth_of_the_range() {
        let (robot, home) = hrpcable();
        let motor = standstill_speed(&robot, &home);
        let model = robot.model();
        let cable = motor * model.winch.drum_radius / model.winch.gear_ratio;
        let shortest = robot.lengths(&home).min();
        let k = model.cable_properties.axial_stiffness / shortest;
        let load = cable * (k * model.platform.mass).sqrt();
        assert!((load - 0.05 * 300.0).abs() < 1e-9, "{load}");
        let quick = drive_quick_stop_deceleration(&robot, &home);
        let a = model_deceleration(&robot, &home);
        assert!((quick * 0.075 / 25.0 - a).abs() < 1e-12, "{quick} {a}");
    }
}
