//! The safety supervisor, checked every tick of the tension loop.
//!
//! Checks, in this order (the first that fails is the recorded reason):
//!
//! 1. a drive reports a fault ([`TripReason::DriveFault`]);
//! 2. a load pin reports no valid value ([`TripReason::TensionSensorLost`]);
//! 3. non-finite motor positions, velocities or tensions ([`TripReason::NonFinite`]);
//! 4. an encoder position that moved inconsistently with the reported velocity
//!    ([`TripReason::EncoderJump`]): `|dq - (v_k + v_{k-1}) dt / 2|` above
//!    [`SupervisorSettings::encoder_jump_tolerance`];
//! 5. a load pin whose value has not changed over [`SupervisorSettings::stuck_samples`] new
//!    samples ([`TripReason::TensionSensorStuck`]; real load pins always show some noise);
//! 6. a slack cable: a measured tension under [`SupervisorSettings::slack_threshold`]
//!    ([`TripReason::SlackCable`]);
//! 7. a measured tension outside `[tau_min - margin, tau_max + margin]`, the margin
//!    [`SupervisorSettings::tension_margin`] ([`TripReason::TensionOutOfRange`]);
//! 8. the FK not converging, or its length residual above
//!    [`SupervisorSettings::fk_residual_limit`] ([`TripReason::FkNotConverged`]), or a
//!    non-finite estimate;
//! 9. the controller's output: non-finite tensions or twist trip
//!    ([`TripReason::NonFinite`]); tensions outside the limits are **clamped and flagged**
//!    (counted; they trip only with [`SupervisorSettings::trip_on_command_clamp`]);
//!    repeated controller errors trip ([`TripReason::ControllerFailed`]);
//! 10. too many consecutive missed deadlines ([`TripReason::MissedDeadlines`]).
//!
//! 11. a following error: the largest distance between a cable attachment point at the
//!     estimated pose and at the desired pose above
//!     [`SupervisorSettings::following_error_limit`] ([`TripReason::FollowingError`]): a
//!     platform half a metre off its path is a fault long before a tension leaves its range.
//!
//! # After a trip: the safe stop, still supervised
//!
//! Once tripped, the runner stops calling the controller and brings the platform to rest
//! with the [safe stop](crate::safe_stop) (a controlled stop with the tension loop while
//! the load pins and the estimate are valid, a coordinated ramp of all winches otherwise),
//! then holds it with the drives enabled, until an explicit [`Supervisor::reset`]. The
//! supervisor keeps watching ([`Supervisor::escalate`], called by the runner): a platform
//! still moving after the planned stop ([`TripReason::StandstillLost`]), a following error
//! from the stop trajectory, or a measured tension outside
//! `[tau_min / 2, 1.25 tau_max]` during a controlled stop escalates to a drive disable, the
//! last resort (the drives' brakes). Stopping the winches at once, the former safe state,
//! hands the platform's kinetic energy to the stiff cables: 1.5 kN on a 400 N robot.
//!
//! # Tension thresholds from the limits and the noise
//!
//! By default (`None`) the margin and the slack threshold are set per cable from its
//! limits `[tau_min, tau_max]`, its range `R = tau_max - tau_min` and the load pins' noise
//! `sigma` ([`SupervisorSettings::tension_noise`]):
//!
//! ```text
//! margin = R / 10 + 10 sigma                    (default_tension_margin)
//! slack  = min(tau_min, R / 10) - 10 sigma      (default_slack_threshold)
//! ```
//!
//! `R / 10` ([`TENSION_RANGE_FRACTION`]) is the room a measured tension needs beyond a
//! limit the commands sit on: the tension loop overshoots a step by some 13 % of the step
//! (`docs/tension-loop.md`), and the commands move by fractions of the range. `10 sigma`
//! ([`NOISE_MULTIPLE`]) keeps a healthy pin from false alarms: 8 pins at 1 kHz read
//! 2.5e11 samples a year, and a Gaussian reading beyond 7 sigma has probability 1.3e-12,
//! so 10 sigma leaves room for heavier tails. The slack threshold sits below `tau_min`
//! by at least the noise allowance, so a robot whose tensions start within their limits
//! never starts in alarm; with a large `tau_min` it is a tenth of the range above zero,
//! minus the noise (a cable that carries next to nothing). A robot with `tau_min = 0`
//! (its limits allow a slack cable) gets `-10 sigma`: only a reading below zero by more
//! than the noise, which no taut or slack cable gives, calls a cable slack; the
//! out-of-range check catches the rest. HRPCable ([100, 400] N, 1 N): 40 N and 20 N.
use nalgebra::SVector;

use crate::error::{HwError, Result, non_negative, positive};
use crate::estimator::Estimate;
use crate::hardware::{DriveFeedback, TensionReading};

/// Thresholds of the supervisor.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct SupervisorSettings {
    /// Allowed excursion of measured tensions beyond the limits (N); `None`: per cable,
    /// [`default_tension_margin`] of its range and [`SupervisorSettings::tension_noise`]
    /// (module docs).
    pub tension_margin: Option<f64>,
    /// A measured tension below this means a slack cable (N); `None`: per cable,
    /// [`default_slack_threshold`] of its limits and the noise (module docs).
    pub slack_threshold: Option<f64>,
    /// Standard deviation of the load pins' noise (N), which the default margin and slack
    /// threshold allow for.
    pub tension_noise: f64,
    /// Largest acceptable FK length residual (m).
    pub fk_residual_limit: f64,
    /// Trip after this many consecutive missed deadlines.
    pub max_consecutive_missed_deadlines: u32,
    /// Trip after this many consecutive controller errors.
    pub max_consecutive_controller_errors: u32,
    /// A load pin whose value repeats over this many new samples is stuck; `None` never
    /// calls a pin stuck.
    pub stuck_samples: Option<u32>,
    /// Largest position change unexplained by the reported velocity (rad at the motor).
    pub encoder_jump_tolerance: f64,
    /// Tolerance before a commanded tension counts as outside the limits (N).
    pub command_tolerance: f64,
    /// Whether a clamped command trips (default: clamp and count only).
    pub trip_on_command_clamp: bool,
    /// Largest following error (m): the distance of a cable attachment point between the
    /// estimated and the desired pose. `None`: a fifth of the smallest extent of the box
    /// of the cable anchors (set by the runner from its model); infinite: no check.
    pub following_error_limit: Option<f64>,
}

impl Default for SupervisorSettings {
    /// Margin and slack threshold from each cable's limits and a load-pin noise of 1 N
    /// (HRPCable's pins; 40 N and 20 N with its [100, 400] N), 1 mm FK residual, 3 missed
    /// deadlines, 3 controller errors, 50 identical samples, 0.05 rad encoder jump, 1e-6 N
    /// command tolerance, clamp without tripping.
    fn default() -> Self {
        SupervisorSettings {
            tension_margin: None,
            slack_threshold: None,
            tension_noise: 1.0,
            fk_residual_limit: 1e-3,
            max_consecutive_missed_deadlines: 3,
            max_consecutive_controller_errors: 3,
            stuck_samples: Some(50),
            encoder_jump_tolerance: 0.05,
            command_tolerance: 1e-6,
            trip_on_command_clamp: false,
            following_error_limit: None,
        }
    }
}

impl SupervisorSettings {
    /// Sets the allowed excursion of measured tensions beyond the limits (N), the same
    /// for every cable.
    pub fn tension_margin(mut self, margin: f64) -> Self {
        self.tension_margin = Some(margin);
        self
    }
    /// Sets the tension under which a cable counts as slack (N), the same for every cable.
    pub fn slack_threshold(mut self, threshold: f64) -> Self {
        self.slack_threshold = Some(threshold);
        self
    }
    /// Sets the standard deviation of the load pins' noise (N) the default thresholds
    /// allow for.
    pub fn tension_noise(mut self, sigma: f64) -> Self {
        self.tension_noise = sigma;
        self
    }
    /// Sets the largest acceptable FK length residual (m).
    pub fn fk_residual_limit(mut self, limit: f64) -> Self {
        self.fk_residual_limit = limit;
        self
    }
    /// Sets how many consecutive missed deadlines trip.
    pub fn max_consecutive_missed_deadlines(mut self, count: u32) -> Self {
        self.max_consecutive_missed_deadlines = count;
        self
    }
    /// Sets how many consecutive controller errors trip.
    pub fn max_consecutive_controller_errors(mut self, count: u32) -> Self {
        self.max_consecutive_controller_errors = count;
        self
    }
    /// Sets after how many identical new samples a load pin is stuck (`None`: never).
    pub fn stuck_samples(mut self, samples: Option<u32>) -> Self {
        self.stuck_samples = samples;
        self
    }
    /// Sets the largest position change unexplained by the velocity (rad at the motor).
    pub fn encoder_jump_tolerance(mut self, tolerance: f64) -> Self {
        self.encoder_jump_tolerance = tolerance;
        self
    }
    /// Sets the tolerance before a commanded tension counts as outside the limits (N).
    pub fn command_tolerance(mut self, tolerance: f64) -> Self {
        self.command_tolerance = tolerance;
        self
    }
    /// Sets whether a clamped command trips.
    pub fn trip_on_command_clamp(mut self, trip: bool) -> Self {
        self.trip_on_command_clamp = trip;
        self
    }
    /// Sets the largest following error (m; `None`: from the model).
    pub fn following_error_limit(mut self, limit: Option<f64>) -> Self {
        self.following_error_limit = limit;
        self
    }
}

/// The fraction of a cable's tension range in its default margin and slack threshold
/// (module docs).
pub const TENSION_RANGE_FRACTION: f64 = 0.1;

/// How many standard deviations of the load pins' noise the default margin and slack
/// threshold allow for (module docs).
pub const NOISE_MULTIPLE: f64 = 10.0;

/// The default margin of a cable with limits `[tension_min, tension_max]` and load pins of
/// noise `noise` (N): `R / 10 + 10 sigma` with `R = tension_max - tension_min` (module docs).
pub fn default_tension_margin(tension_min: f64, tension_max: f64, noise: f64) -> f64 {
    TENSION_RANGE_FRACTION * (tension_max - tension_min) + NOISE_MULTIPLE * noise
}

/// The default slack threshold of a cable (N): `min(tau_min, R / 10) - 10 sigma`, below
/// `tau_min` by at least the noise allowance (module docs). Negative for `tau_min = 0`.
pub fn default_slack_threshold(tension_min: f64, tension_max: f64, noise: f64) -> f64 {
    tension_min.min(TENSION_RANGE_FRACTION * (tension_max - tension_min)) - NOISE_MULTIPLE * noise
}

/// Which signal was not finite.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Signal {
    /// Measured cable tensions.
    MeasuredTension,
    /// Motor positions.
    MotorPosition,
    /// Motor velocities.
    MotorVelocity,
    /// Estimated pose.
    EstimatedPose,
    /// Estimated twist.
    EstimatedTwist,
    /// The controller's tensions.
    CommandedTension,
    /// The controller's predicted twist.
    PredictedTwist,
    /// The motor velocity commands.
    MotorCommand,
}

/// Why the supervisor tripped. Indices are 0-based.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TripReason {
    /// A drive reported a fault.
    DriveFault {
        /// Axis.
        axis: usize,
        /// CiA-402 error code.
        code: u16,
    },
    /// A load pin reported no valid value.
    TensionSensorLost {
        /// Cable.
        cable: usize,
    },
    /// A load pin's value stopped changing.
    TensionSensorStuck {
        /// Cable.
        cable: usize,
    },
    /// A signal was NaN or infinite.
    NonFinite {
        /// Which signal.
        signal: Signal,
        /// Which entry.
        index: usize,
    },
    /// An encoder jumped.
    EncoderJump {
        /// Axis.
        axis: usize,
        /// Unexplained change (rad).
        jump: f64,
    },
    /// A cable went slack.
    SlackCable {
        /// Cable.
        cable: usize,
        /// Measured tension (N).
        tension: f64,
    },
    /// A measured tension left `[tau_min - margin, tau_max + margin]`.
    TensionOutOfRange {
        /// Cable.
        cable: usize,
        /// Measured tension (N).
        tension: f64,
    },
    /// The FK did not converge or its residual was too large.
    FkNotConverged {
        /// Length residual (m).
        residual: f64,
        /// Iterations.
        iterations: usize,
    },
    /// A commanded tension was outside the limits (only with `trip_on_command_clamp`).
    CommandOutOfLimits {
        /// Cable.
        cable: usize,
        /// The commanded tension (N).
        tension: f64,
    },
    /// The controller failed too many times in a row.
    ControllerFailed {
        /// Consecutive failures.
        consecutive: u32,
    },
    /// Too many consecutive missed deadlines.
    MissedDeadlines {
        /// Consecutive misses.
        consecutive: u32,
    },
    /// The platform left its desired pose (or, during a stop, the stop trajectory) by
    /// more than the following-error limit.
    FollowingError {
        /// The largest attachment point displacement (m).
        error: f64,
    },
    /// A stopped platform still moves: an axis above the standstill speed after the
    /// planned stop (escalation only).
    StandstillLost {
        /// Axis.
        axis: usize,
        /// Its speed (rad/s at the motor).
        velocity: f64,
    },
}

impl TripReason {
    /// A short snake_case name, for logs.
    pub fn name(&self) -> &'static str {
        match self {
            TripReason::DriveFault { .. } => "drive_fault",
            TripReason::TensionSensorLost { .. } => "tension_sensor_lost",
            TripReason::TensionSensorStuck { .. } => "tension_sensor_stuck",
            TripReason::NonFinite { .. } => "non_finite",
            TripReason::EncoderJump { .. } => "encoder_jump",
            TripReason::SlackCable { .. } => "slack_cable",
            TripReason::TensionOutOfRange { .. } => "tension_out_of_range",
            TripReason::FkNotConverged { .. } => "fk_not_converged",
            TripReason::CommandOutOfLimits { .. } => "command_out_of_limits",
            TripReason::ControllerFailed { .. } => "controller_failed",
            TripReason::MissedDeadlines { .. } => "missed_deadlines",
            TripReason::FollowingError { .. } => "following_error",
            TripReason::StandstillLost { .. } => "standstill_lost",
        }
    }
}

/// A recorded trip.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trip {
    /// When (s, run time).
    pub time: f64,
    /// Why.
    pub reason: TripReason,
}

/// The supervisor's state machine: running, or tripped with a reason until reset.
#[derive(Debug, Clone)]
pub struct Supervisor<const M: usize> {
    settings: SupervisorSettings,
    tension_min: SVector<f64, M>,
    tension_max: SVector<f64, M>,
    margin: SVector<f64, M>,
    slack: SVector<f64, M>,
    trip: Option<Trip>,
    escalation: Option<Trip>,
    last_feedback: Option<(SVector<f64, M>, SVector<f64, M>)>,
    last_sequence: u64,
    last_values: SVector<f64, M>,
    repeats: [u32; M],
    missed_in_row: u32,
    missed_total: u64,
    errors_in_row: u32,
    clamped_commands: u64,
}

impl<const M: usize> Supervisor<M> {
    /// A supervisor for the tension limits `[tension_min, tension_max]`; a margin or slack
    /// threshold left `None` is derived per cable from them (module docs).
    pub fn new(
        settings: SupervisorSettings,
        tension_min: SVector<f64, M>,
        tension_max: SVector<f64, M>,
    ) -> Result<Self> {
        if let Some(margin) = settings.tension_margin {
            non_negative("supervisor.tension_margin", margin)?;
        }
        // A negative threshold is allowed: the default one of a cable with tau_min = 0.
        if let Some(threshold) = settings.slack_threshold
            && !threshold.is_finite()
        {
            return Err(HwError::InvalidSetting {
                field: "supervisor.slack_threshold",
                value: threshold,
                reason: "must be finite",
            });
        }
        non_negative("supervisor.tension_noise", settings.tension_noise)?;
        positive("supervisor.fk_residual_limit", settings.fk_residual_limit)?;
        positive("supervisor.encoder_jump_tolerance", settings.encoder_jump_tolerance)?;
        non_negative("supervisor.command_tolerance", settings.command_tolerance)?;
        if settings.stuck_samples == Some(0) {
            return Err(HwError::InvalidSetting {
                field: "supervisor.stuck_samples",
                value: 0.0,
                reason: "must be at least 1 (None never calls a pin stuck)",
            });
        }
        for i in 0..M {
            if !(tension_min[i].is_finite()
                && tension_max[i].is_finite()
                && tension_min[i] < tension_max[i])
            {
                return Err(HwError::InvalidSetting {
                    field: "supervisor.tension_limits",
                    value: tension_max[i],
                    reason: "need finite tension_min < tension_max",
                });
            }
        }
        let noise = settings.tension_noise;
        let margin = SVector::from_fn(|i, _| {
            settings
                .tension_margin
                .unwrap_or_else(|| default_tension_margin(tension_min[i], tension_max[i], noise))
        });
        let slack = SVector::from_fn(|i, _| {
            settings
                .slack_threshold
                .unwrap_or_else(|| default_slack_threshold(tension_min[i], tension_max[i], noise))
        });
        Ok(Supervisor {
            settings,
            tension_min,
            tension_max,
            margin,
            slack,
            trip: None,
            escalation: None,
            last_feedback: None,
            last_sequence: 0,
            last_values: SVector::repeat(f64::NAN),
            repeats: [0; M],
            missed_in_row: 0,
            missed_total: 0,
            errors_in_row: 0,
            clamped_commands: 0,
        })
    }

    /// The thresholds.
    pub fn settings(&self) -> &SupervisorSettings {
        &self.settings
    }

    /// The margin in force per cable (N): measured tensions may leave the limits by this.
    pub fn tension_margins(&self) -> &SVector<f64, M> {
        &self.margin
    }

    /// The slack threshold in force per cable (N).
    pub fn slack_thresholds(&self) -> &SVector<f64, M> {
        &self.slack
    }

    /// The trip, if tripped.
    pub fn trip(&self) -> Option<Trip> {
        self.trip
    }

    /// Whether tripped (commands must be the hold).
    pub fn is_tripped(&self) -> bool {
        self.trip.is_some()
    }

    /// Number of commands clamped to the limits so far.
    pub fn clamped_commands(&self) -> u64 {
        self.clamped_commands
    }

    /// Number of missed deadlines so far.
    pub fn missed_deadlines(&self) -> u64 {
        self.missed_total
    }

    /// Trips with `reason` (the first reason is kept until reset). Returns false.
    pub fn trip_now(&mut self, time: f64, reason: TripReason) -> bool {
        if self.trip.is_none() {
            self.trip = Some(Trip { time, reason });
        }
        false
    }

    /// The escalation of a failed stop to a drive disable, if any.
    pub fn escalation(&self) -> Option<Trip> {
        self.escalation
    }

    /// Whether the stop failed and the drives must be disabled.
    pub fn is_escalated(&self) -> bool {
        self.escalation.is_some()
    }

    /// Escalates a tripped run to a drive disable with `reason` (the first is kept).
    pub fn escalate(&mut self, time: f64, reason: TripReason) {
        if self.trip.is_none() {
            self.trip = Some(Trip { time, reason });
        }
        if self.escalation.is_none() {
            self.escalation = Some(Trip { time, reason });
        }
    }

    /// Check 11: trips when the following error `error` (m) exceeds `limit`. Returns
    /// whether still running.
    pub fn check_following_error(&mut self, time: f64, error: f64, limit: f64) -> bool {
        if error.is_nan() || error > limit {
            return self.trip_now(time, TripReason::FollowingError { error });
        }
        true
    }

    /// Explicit reset: back to running, all history cleared.
    pub fn reset(&mut self) {
        self.trip = None;
        self.escalation = None;
        self.last_feedback = None;
        self.last_values = SVector::repeat(f64::NAN);
        self.repeats = [0; M];
        self.missed_in_row = 0;
        self.errors_in_row = 0;
    }

    /// Checks 1-7 on the drives' and load pins' readings; `period` is the time since the
    /// previous reading. Returns whether everything is fine.
    pub fn check_feedback(
        &mut self,
        time: f64,
        drives: &DriveFeedback<M>,
        tensions: &TensionReading<M>,
        period: f64,
    ) -> bool {
        if let Some(f) = drives.fault() {
            return self.trip_now(time, TripReason::DriveFault { axis: f.axis, code: f.code });
        }
        if let Some(cable) = (0..M).find(|&i| !tensions.valid[i]) {
            return self.trip_now(time, TripReason::TensionSensorLost { cable });
        }
        for (signal, v) in [
            (Signal::MotorPosition, &drives.position),
            (Signal::MotorVelocity, &drives.velocity),
            (Signal::MeasuredTension, &tensions.tensions),
        ] {
            if let Some(index) = (0..M).find(|&i| !v[i].is_finite()) {
                return self.trip_now(time, TripReason::NonFinite { signal, index });
            }
        }
        if let Some((q, v)) = self.last_feedback {
            for i in 0..M {
                let jump = (drives.position[i] - q[i]) - 0.5 * (drives.velocity[i] + v[i]) * period;
                if jump.is_nan() || jump.abs() > self.settings.encoder_jump_tolerance {
                    return self.trip_now(time, TripReason::EncoderJump { axis: i, jump });
                }
            }
        }
        self.last_feedback = Some((drives.position, drives.velocity));
        if tensions.sequence != self.last_sequence {
            self.last_sequence = tensions.sequence;
            for i in 0..M {
                if tensions.tensions[i] == self.last_values[i] {
                    self.repeats[i] += 1;
                } else {
                    self.repeats[i] = 0;
                }
                self.last_values[i] = tensions.tensions[i];
                if self.settings.stuck_samples.is_some_and(|n| self.repeats[i] >= n) {
                    return self.trip_now(time, TripReason::TensionSensorStuck { cable: i });
                }
            }
        }
        for i in 0..M {
            let t = tensions.tensions[i];
            if t < self.slack[i] {
                return self.trip_now(time, TripReason::SlackCable { cable: i, tension: t });
            }
        }
        for i in 0..M {
            let t = tensions.tensions[i];
            let m = self.margin[i];
            if t < self.tension_min[i] - m || t > self.tension_max[i] + m {
                return self.trip_now(time, TripReason::TensionOutOfRange { cable: i, tension: t });
            }
        }
        true
    }

    /// Check 8 on the state estimate.
    pub fn check_estimate<const N: usize>(&mut self, time: f64, estimate: &Estimate<N, M>) -> bool {
        if let Some(index) = (0..N).find(|&i| !estimate.pose[i].is_finite()) {
            return self
                .trip_now(time, TripReason::NonFinite { signal: Signal::EstimatedPose, index });
        }
        if !estimate.converged()
            || estimate.residual.is_nan()
            || estimate.residual > self.settings.fk_residual_limit
        {
            return self.trip_now(
                time,
                TripReason::FkNotConverged {
                    residual: estimate.residual,
                    iterations: estimate.iterations,
                },
            );
        }
        if let Some(index) = (0..N).find(|&i| !estimate.twist[i].is_finite()) {
            return self
                .trip_now(time, TripReason::NonFinite { signal: Signal::EstimatedTwist, index });
        }
        true
    }

    /// Check 9 on a controller output: returns the tensions clamped to the limits and
    /// whether any was clamped, or `None` (tripped) for non-finite values.
    pub fn filter_command<const N: usize>(
        &mut self,
        time: f64,
        tensions: &SVector<f64, M>,
        twist: &SVector<f64, N>,
    ) -> Option<(SVector<f64, M>, bool)> {
        self.errors_in_row = 0;
        if let Some(index) = (0..M).find(|&i| !tensions[i].is_finite()) {
            self.trip_now(time, TripReason::NonFinite { signal: Signal::CommandedTension, index });
            return None;
        }
        if let Some(index) = (0..N).find(|&i| !twist[i].is_finite()) {
            self.trip_now(time, TripReason::NonFinite { signal: Signal::PredictedTwist, index });
            return None;
        }
        let tol = self.settings.command_tolerance;
        let outside = (0..M).find(|&i| {
            tensions[i] < self.tension_min[i] - tol || tensions[i] > self.tension_max[i] + tol
        });
        if let Some(cable) = outside {
            self.clamped_commands += 1;
            if self.settings.trip_on_command_clamp {
                self.trip_now(
                    time,
                    TripReason::CommandOutOfLimits { cable, tension: tensions[cable] },
                );
                return None;
            }
        }
        Some((self.clamp(tensions), outside.is_some()))
    }

    /// The tensions clamped to the limits (non-finite entries become `tau_min`).
    pub fn clamp(&self, tensions: &SVector<f64, M>) -> SVector<f64, M> {
        SVector::from_fn(|i, _| {
            let t = tensions[i];
            if t.is_finite() {
                t.clamp(self.tension_min[i], self.tension_max[i])
            } else {
                self.tension_min[i]
            }
        })
    }

    /// Records a controller error; trips after too many in a row. Returns whether still
    /// running.
    pub fn controller_failed(&mut self, time: f64) -> bool {
        self.errors_in_row += 1;
        if self.errors_in_row >= self.settings.max_consecutive_controller_errors {
            let consecutive = self.errors_in_row;
            return self.trip_now(time, TripReason::ControllerFailed { consecutive });
        }
        true
    }

    /// Check 10: records whether a deadline was missed. Returns whether still running.
    pub fn deadline(&mut self, time: f64, missed: bool) -> bool {
        if !missed {
            self.missed_in_row = 0;
            return true;
        }
        self.missed_total += 1;
        self.missed_in_row += 1;
        if self.missed_in_row >= self.settings.max_consecutive_missed_deadlines {
            let consecutive = self.missed_in_row;
            return self.trip_now(time, TripReason::MissedDeadlines { consecutive });
        }
        true
    }

    /// The motor commands that may go out: `commands` while finite (a non-finite one
    /// trips; the runner's commands after a trip are the safe stop's), zero once escalated
    /// or when non-finite.
    pub fn gate_motor_commands(
        &mut self,
        time: f64,
        commands: &SVector<f64, M>,
    ) -> SVector<f64, M> {
        if let Some(index) = (0..M).find(|&i| !commands[i].is_finite()) {
            self.trip_now(time, TripReason::NonFinite { signal: Signal::MotorCommand, index });
            return SVector::zeros();
        }
        if self.is_escalated() { SVector::zeros() } else { *commands }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hardware::AxisState;

    fn sup() -> Supervisor<2> {
        Supervisor::new(
            SupervisorSettings::default(),
            SVector::from([100.0, 100.0]),
            SVector::from([400.0, 400.0]),
        )
        .unwrap()
    }

    fn fb(q: [f64; 2], v: [f64; 2]) -> DriveFeedback<2> {
        DriveFeedback {
            position: SVector::from(q),
            velocity: SVector::from(v),
            state: [AxisState::OperationEnabled; 2],
            error_code: [0; 2],
        }
    }

    fn reading(t: [f64; 2], seq: u64) -> TensionReading<2> {
        TensionReading { tensions: SVector::from(t), valid: [true; 2], sequence: seq }
    }

    #[test]
    fn healthy_feedback_passes_and_each_check_names_its_reason() {
        let mut s = sup();
        assert!(s.check_feedback(
            0.0,
            &fb([0.0, 0.0], [0.0, 0.0]),
            &reading([200.0, 210.0], 1),
            1e-3
        ));
        // Consistent motion: dq = v dt.
        assert!(s.check_feedback(
            1e-3,
            &fb([0.1, 0.0], [100.0, 0.0]),
            &reading([201.0, 211.0], 2),
            1e-3
        ));
        assert!(!s.is_tripped());

        type Case = (fn(&mut Supervisor<2>) -> bool, &'static str);
        let cases: [Case; 6] = [
            (
                |s| {
                    s.check_feedback(
                        0.0,
                        &fb([0.0, 0.0], [0.0, 0.0]),
                        &reading([200.0, 19.0], 1),
                        1e-3,
                    )
                },
                "slack_cable",
            ),
            (
                |s| {
                    s.check_feedback(
                        0.0,
                        &fb([0.0, 0.0], [0.0, 0.0]),
                        &reading([200.0, 441.0], 1),
                        1e-3,
                    )
                },
                "tension_out_of_range",
            ),
            (
                |s| {
                    s.check_feedback(
                        0.0,
                        &fb([0.0, 0.0], [0.0, 0.0]),
                        &reading([200.0, 59.0], 1),
                        1e-3,
                    )
                },
                "tension_out_of_range",
            ),
            (
                |s| {
                    let mut r = reading([200.0, 200.0], 1);
                    r.valid[1] = false;
                    s.check_feedback(0.0, &fb([0.0, 0.0], [0.0, 0.0]), &r, 1e-3)
                },
                "tension_sensor_lost",
            ),
            (
                |s| {
                    s.check_feedback(
                        0.0,
                        &fb([f64::NAN, 0.0], [0.0, 0.0]),
                        &reading([200.0, 200.0], 1),
                        1e-3,
                    )
                },
                "non_finite",
            ),
            (
                |s| {
                    let mut f = fb([0.0, 0.0], [0.0, 0.0]);
                    f.state[1] = AxisState::Fault;
                    f.error_code[1] = 0x2310;
                    s.check_feedback(0.0, &f, &reading([200.0, 200.0], 1), 1e-3)
                },
                "drive_fault",
            ),
        ];
        for (case, name) in cases {
            let mut s = sup();
            assert!(!case(&mut s));
            assert_eq!(s.trip().unwrap().reason.name(), name);
        }
    }

    #[test]
    fn default_thresholds_are_hrpcables_and_scale_with_the_limits_and_the_noise() {
        // HRPCable, [100, 400] N, 1 N noise: the former absolute 40 N and 20 N.
        let s = sup();
        assert_eq!(s.tension_margins(), &SVector::from([40.0, 40.0]));
        assert_eq!(s.slack_thresholds(), &SVector::from([20.0, 20.0]));
        let make = |settings: SupervisorSettings, lo: [f64; 2], hi: [f64; 2]| {
            Supervisor::new(settings, SVector::from(lo), SVector::from(hi)).unwrap()
        };
        // Per cable: cable 2 has twice the range; with 2 N noise the allowance doubles.
        let s =
            make(SupervisorSettings::default().tension_noise(2.0), [100.0, 100.0], [400.0, 700.0]);
        assert_eq!(s.tension_margins(), &SVector::from([30.0 + 20.0, 60.0 + 20.0]));
        assert_eq!(s.slack_thresholds(), &SVector::from([30.0 - 20.0, 60.0 - 20.0]));
        // A small tau_min bounds the slack threshold: tau_min - 10 sigma.
        let s = make(SupervisorSettings::default(), [5.0, 5.0], [60.0, 60.0]);
        assert_eq!(s.slack_thresholds(), &SVector::from([-5.0, -5.0]));
        // CASPR's IPAnema_1, [0, 720] N: 82 N margin, slack only 10 sigma below zero.
        let s = make(SupervisorSettings::default(), [0.0, 0.0], [720.0, 720.0]);
        assert_eq!(s.tension_margins()[0], 82.0);
        assert_eq!(s.slack_thresholds()[0], -10.0);
        // Explicit values win, for every cable.
        let s = make(
            SupervisorSettings::default().tension_margin(5.0).slack_threshold(-1.0),
            [0.0, 0.0],
            [720.0, 100.0],
        );
        assert_eq!(s.tension_margins(), &SVector::from([5.0, 5.0]));
        assert_eq!(s.slack_thresholds(), &SVector::from([-1.0, -1.0]));
        for bad in [
            SupervisorSettings::default().tension_noise(-1.0),
            SupervisorSettings::default().slack_threshold(f64::NAN),
            SupervisorSettings::default().tension_margin(-1.0),
        ] {
            assert!(Supervisor::<2>::new(bad, SVector::repeat(0.0), SVector::repeat(1.0)).is_err());
        }
    }

    #[test]
    fn a_small_robot_starting_near_tau_min_is_not_in_alarm() {
        // A KNTU-planar-like robot: [0.001, 60] N, tensions at start within 1 N of tau_min
        // with 1 N of noise; the former 20 N slack threshold tripped it at t = 0.
        let mut s = Supervisor::new(
            SupervisorSettings::default(),
            SVector::from([0.001, 0.001]),
            SVector::from([60.0, 60.0]),
        )
        .unwrap();
        for (k, t) in [[0.5, 2.0], [-2.5, 1.0], [3.0, 0.001], [58.0, 61.5]].into_iter().enumerate()
        {
            assert!(
                s.check_feedback(0.0, &fb([0.0, 0.0], [0.0, 0.0]), &reading(t, k as u64 + 1), 1e-3),
                "{t:?}: {:?}",
                s.trip()
            );
        }
        // A reading far below zero is a slack (or broken) cable; far above the range, out.
        let mut s2 = s.clone();
        assert!(!s.check_feedback(
            0.0,
            &fb([0.0, 0.0], [0.0, 0.0]),
            &reading([-10.5, 5.0], 9),
            1e-3
        ));
        assert_eq!(s.trip().unwrap().reason.name(), "slack_cable");
        assert!(!s2.check_feedback(
            0.0,
            &fb([0.0, 0.0], [0.0, 0.0]),
            &reading([5.0, 76.5], 9),
            1e-3
        ));
        assert_eq!(s2.trip().unwrap().reason.name(), "tension_out_of_range");
    }

    #[test]
    fn encoder_jump_stuck_pin_deadlines_and_first_reason_kept() {
        let mut s = sup();
        assert!(s.check_feedback(
            0.0,
            &fb([0.0, 0.0], [0.0, 0.0]),
            &reading([200.0, 200.0], 1),
            1e-3
        ));
        assert!(!s.check_feedback(
            1e-3,
            &fb([0.0, 0.06], [0.0, 0.0]),
            &reading([200.0, 201.0], 2),
            1e-3
        ));
        assert!(matches!(s.trip().unwrap().reason, TripReason::EncoderJump { axis: 1, .. }));
        // A later fault does not overwrite the first reason.
        s.deadline(1.0, true);
        s.deadline(1.0, true);
        s.deadline(1.0, true);
        assert_eq!(s.trip().unwrap().reason.name(), "encoder_jump");
        s.reset();
        assert!(!s.is_tripped());

        // Stuck: the same value over 50 new samples; repeated reads of one sample are fine.
        let mut s = sup();
        for k in 0..200 {
            assert!(s.check_feedback(
                0.0,
                &fb([0.0, 0.0], [0.0, 0.0]),
                &reading([200.0, 200.0 + k as f64 * 1e-3], 1),
                1e-3
            ));
        }
        assert!(!s.is_tripped(), "{:?}", s.trip());
        let mut tripped_at = None;
        for seq in 2..100 {
            if !s.check_feedback(
                0.0,
                &fb([0.0, 0.0], [0.0, 0.0]),
                &reading([200.0 + seq as f64 * 1e-3, 250.0], seq),
                1e-3,
            ) {
                tripped_at = Some(seq);
                break;
            }
        }
        assert_eq!(tripped_at, Some(52)); // first sample at seq 2, then 50 repeats
        assert!(matches!(s.trip().unwrap().reason, TripReason::TensionSensorStuck { cable: 1 }));

        let mut s = sup();
        assert!(s.deadline(0.0, true) && s.deadline(0.0, true));
        assert!(s.deadline(0.0, false)); // a met deadline resets the run
        assert!(s.deadline(0.0, true) && s.deadline(0.0, true));
        assert!(!s.deadline(0.0, true));
        assert!(matches!(s.trip().unwrap().reason, TripReason::MissedDeadlines { consecutive: 3 }));
    }

    #[test]
    fn commands_are_clamped_flagged_and_nan_trips() {
        let mut s = sup();
        let z = SVector::<f64, 1>::zeros();
        let (t, clamped) = s.filter_command(0.0, &SVector::from([50.0, 1e9]), &z).unwrap();
        assert!(clamped);
        assert_eq!(t, SVector::from([100.0, 400.0]));
        assert_eq!(s.clamped_commands(), 1);
        assert!(!s.is_tripped());
        let (_, clamped) = s.filter_command(0.0, &SVector::from([150.0, 399.9999999]), &z).unwrap();
        assert!(!clamped);
        assert!(s.filter_command(0.0, &SVector::from([f64::NAN, 200.0]), &z).is_none());
        assert!(matches!(
            s.trip().unwrap().reason,
            TripReason::NonFinite { signal: Signal::CommandedTension, index: 0 }
        ));
        // Tripped, the safe stop's commands go out; escalated, nothing does.
        assert_eq!(
            s.gate_motor_commands(0.0, &SVector::from([1.0, 2.0])),
            SVector::from([1.0, 2.0])
        );
        s.escalate(0.1, TripReason::StandstillLost { axis: 0, velocity: 3.0 });
        assert_eq!(s.escalation().unwrap().time, 0.1);
        assert_eq!(s.trip().unwrap().reason.name(), "non_finite", "the first reason is kept");
        assert_eq!(
            s.gate_motor_commands(0.0, &SVector::from([1.0, 2.0])),
            SVector::<f64, 2>::zeros()
        );
    }
}
