//! The multi-rate loop: outer controller (MPC, default 100 Hz), tension loop (1 kHz),
//! and whatever the backend runs underneath (the plant at 10 kHz in simulation), with the
//! supervisor checked at every tick.
//!
//! The runner's tick is the tension loop's. [`Runner::tick`] is a fixed sequence of steps:
//!
//! 1. **pace**: in [`RunMode::RealTime`], wait on the [`Clock`] for the tick's time and
//!    measure the wake-up latency and period jitter;
//! 2. **read**: bring the backend to the tick time ([`Backend::advance_to`]: the simulator
//!    integrates, hardware exchanges process data), read drives and load pins;
//! 3. **check feedback**: the supervisor's checks on the readings;
//! 4. **estimate**: the pose by FK from the encoders, and the supervisor's check of it;
//! 5. **control**: at the controller's sampling instants (its period must be a whole
//!    number of ticks), the controller's step and the supervisor's filter of its command;
//! 6. **tension loop**: motor velocities from the tension set-points (zero once tripped);
//! 7. **command**: the supervisor's gate, then the velocities to the drives;
//! 8. **deadline**: whether the tick met its deadline;
//! 9. **record**: what happened, returned as a [`Tick`].
//!
//! The runner keeps no statistics and writes no log: a [`Tick`] goes to
//! [`Observer`]s ([`Statistics`](crate::Statistics), [`Recorder`](crate::Recorder),
//! [`CsvObserver`](crate::CsvObserver)), composed with the runner by [`crate::run()`] on
//! a machine and by `cdpr_sim::simulate` in simulation, which also fills in the true state
//! ([`Tick::set_truth`]).
//!
//! A controller that returns [`ControlError::DeadlineMissed`] has no result this period:
//! the runner holds the last command, counts a missed deadline and counts and times no
//! step, exactly as when a real controller overruns. In [`RunMode::RealTime`] the runner
//! also counts an overrun (a missed deadline) for each tick whose work ends after the next
//! tick's start; in [`RunMode::Simulation`] it runs as fast as the CPU allows and the clock
//! only times the controller.
//!
//! Nothing in [`Runner::tick`] allocates: the reference window is sized at construction.

use cdpr_kinematics::control::{ControlError, Controller, ControllerInput, SolveStatus};
use cdpr_kinematics::null_space_projector;
use cdpr_kinematics::trajectory::{Reference, TrajectorySample};
use cdpr_model::Robot;
use cdpr_model::pose::rotation_log;
use nalgebra::SVector;

use crate::error::{HwError, Result, positive, rate_ratio};
use crate::estimator::{Estimate, EstimatorSettings, PoseEstimator};
use crate::hardware::{Backend, Clock, TensionReading};
use crate::log::Record;
use crate::observe::Observer;
use crate::safe_stop::{SafeStop, SafeStopSettings, StopMode};
use crate::supervisor::{Supervisor, SupervisorSettings, TripReason};
use crate::tension::{TensionLoop, TensionLoopSettings};

/// How the runner paces its ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RunMode {
    /// As fast as the CPU allows (simulation).
    #[default]
    Simulation,
    /// Each tick waits for its time on the clock; jitter and overruns are measured.
    RealTime,
}

/// Settings of the runner.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct RunnerSettings {
    /// The tension loop; its `rate` is the runner's tick rate (default 1 kHz).
    pub tension_loop: TensionLoopSettings,
    /// The pose estimator.
    pub estimator: EstimatorSettings,
    /// The supervisor's thresholds.
    pub supervisor: SupervisorSettings,
    /// Pacing.
    pub mode: RunMode,
    /// Log every this many ticks (default 1: every tick).
    pub log_every: usize,
    /// The safe stop after a trip.
    pub safe_stop: SafeStopSettings,
}

impl Default for RunnerSettings {
    fn default() -> Self {
        RunnerSettings {
            tension_loop: TensionLoopSettings::default(),
            estimator: EstimatorSettings::default(),
            supervisor: SupervisorSettings::default(),
            mode: RunMode::Simulation,
            log_every: 1,
            safe_stop: SafeStopSettings::default(),
        }
    }
}

impl RunnerSettings {
    /// The defaults for `robot`: the tension loop's gains from its winch, cables and frame
    /// ([`TensionLoopSettings::for_robot`]), the supervisor's thresholds from its limits
    /// (the [`SupervisorSettings`] defaults, derived by the runner), the rest [`Default`]'s.
    /// HRPCable gets exactly [`RunnerSettings::default`].
    pub fn for_robot<const N: usize, const M: usize>(robot: &Robot<N, M>) -> Self {
        RunnerSettings {
            tension_loop: TensionLoopSettings::for_robot(robot),
            ..RunnerSettings::default()
        }
    }

    /// Sets the tension loop (its rate is the tick rate).
    pub fn tension_loop(mut self, tension_loop: TensionLoopSettings) -> Self {
        self.tension_loop = tension_loop;
        self
    }
    /// Sets the pose estimator.
    pub fn estimator(mut self, estimator: EstimatorSettings) -> Self {
        self.estimator = estimator;
        self
    }
    /// Sets the supervisor's thresholds.
    pub fn supervisor(mut self, supervisor: SupervisorSettings) -> Self {
        self.supervisor = supervisor;
        self
    }
    /// Sets the pacing.
    pub fn mode(mut self, mode: RunMode) -> Self {
        self.mode = mode;
        self
    }
    /// Logs every `ticks` ticks (at least 1).
    pub fn log_every(mut self, ticks: usize) -> Self {
        self.log_every = ticks;
        self
    }
    /// Sets the safe stop after a trip.
    pub fn safe_stop(mut self, safe_stop: SafeStopSettings) -> Self {
        self.safe_stop = safe_stop;
        self
    }
}

/// Real-time bookkeeping.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TimingStats {
    /// Ticks run.
    pub ticks: u64,
    /// Ticks whose work ended after the next tick's start (real-time mode).
    pub overruns: u64,
    /// Missed deadlines counted by the supervisor (overruns and controller stalls).
    pub missed_deadlines: u64,
    /// Largest wake-up latency `now - tick time` (s, real-time mode).
    pub max_wake_latency: f64,
    /// Mean wake-up latency (s, real-time mode).
    pub mean_wake_latency: f64,
    /// Largest `|period measured - period|` between consecutive wake-ups (s, real-time mode).
    pub max_period_jitter: f64,
    /// RMS of the period error (s, real-time mode).
    pub rms_period_jitter: f64,
}

/// How the supervisor took a controller's command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandCheck {
    /// Within the limits: applied as it was.
    Accepted,
    /// Outside the limits: clamped and applied.
    Clamped,
    /// Refused (non-finite, or clamped with `trip_on_command_clamp`): the supervisor tripped.
    Rejected,
}

impl CommandCheck {
    /// Whether the command left the tension limits (clamped or refused for it).
    pub fn violated_limits(self) -> bool {
        self != CommandCheck::Accepted
    }
}

/// What the controller did at a sampling instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControlStep<const M: usize> {
    /// It returned tensions.
    Command {
        /// Its compute time (s).
        elapsed: f64,
        /// Its tensions, before the supervisor's clamp (N).
        tensions: SVector<f64, M>,
        /// `|W tau - w_requested|` it reported.
        wrench_error: f64,
        /// How the supervisor took them.
        check: CommandCheck,
    },
    /// It failed; its safe hold applies once the supervisor has counted enough failures.
    Failed {
        /// Its compute time (s).
        elapsed: f64,
    },
    /// It had no result this period ([`ControlError::DeadlineMissed`]): the last command
    /// holds, a missed deadline is counted, and the step is neither counted nor timed.
    Missed,
}

impl<const M: usize> ControlStep<M> {
    /// The compute time of a step that ran (`None` for a missed one).
    pub fn elapsed(&self) -> Option<f64> {
        match *self {
            ControlStep::Command { elapsed, .. } | ControlStep::Failed { elapsed } => Some(elapsed),
            ControlStep::Missed => None,
        }
    }
}

/// What one tick produced, for the [`Observer`]s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick<const N: usize, const M: usize> {
    /// The tick's record; its true pose, tensions and errors are NaN until
    /// [`Tick::set_truth`].
    pub record: Record<N, M>,
    /// Whether the record is one of the logged ones ([`RunnerSettings::log_every`]).
    pub logged: bool,
    /// Which load pins reported a valid value.
    pub tension_valid: [bool; M],
    /// The controller's step, at a sampling instant while running.
    pub control: Option<ControlStep<M>>,
    /// Estimated against true pose, translation (m) and orientation (rad), when the true
    /// state is known.
    pub estimation_error: Option<(f64, f64)>,
}

impl<const N: usize, const M: usize> Tick<N, M> {
    /// Fills in the true state (known in simulation and in recorded logs) and the errors
    /// against it, measured on the runner's nominal `robot`.
    pub fn set_truth(
        &mut self,
        robot: &Robot<N, M>,
        pose: &SVector<f64, N>,
        tensions: &SVector<f64, M>,
    ) {
        let r = &mut self.record;
        r.true_pose = *pose;
        r.true_tensions = *tensions;
        (r.translation_error, r.orientation_error) = pose_error(robot, pose, &r.desired_pose);
        self.estimation_error = Some(pose_error(robot, &r.estimated_pose, pose));
    }
}

/// Translation (m) and orientation (rad) error between two poses.
pub fn pose_error<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    a: &SVector<f64, N>,
    b: &SVector<f64, N>,
) -> (f64, f64) {
    let fa = robot.frame(a);
    let fb = robot.frame(b);
    let translation = (fa.position - fb.position).norm();
    let orientation = rotation_log(&(fb.rotation.transpose() * fa.rotation)).norm();
    (translation, orientation)
}

/// The following error between two poses: the largest distance between a cable
/// attachment point on the platform at `a` and at `b` (m), which weighs a rotation by the
/// platform's own size.
pub fn following_error<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    a: &SVector<f64, N>,
    b: &SVector<f64, N>,
) -> f64 {
    let fa = robot.frame(a);
    let fb = robot.frame(b);
    robot.attachments().iter().fold(0.0f64, |worst, p| {
        let d = (fa.position + fa.rotation * p) - (fb.position + fb.rotation * p);
        let d = d.norm();
        if d.is_nan() { f64::NAN } else { worst.max(d) }
    })
}

/// Whether the pose estimate can still be trusted after a trip for `reason` (the encoders
/// and the forward kinematics were not the fault).
/// Whether a trip puts the tension readings in doubt: a lost, stuck or non-finite load pin,
/// or a measured tension out of range (which may be the pin's fault, not the cable's).
fn tensions_distrusted(reason: &TripReason) -> bool {
    use crate::supervisor::Signal;
    matches!(
        reason,
        TripReason::TensionSensorLost { .. }
            | TripReason::TensionSensorStuck { .. }
            | TripReason::NonFinite { signal: Signal::MeasuredTension, .. }
            | TripReason::TensionOutOfRange { .. }
            | TripReason::SlackCable { .. }
    )
}

fn estimate_trusted(reason: &TripReason) -> bool {
    use crate::supervisor::Signal;
    !matches!(
        reason,
        TripReason::EncoderJump { .. }
            | TripReason::FkNotConverged { .. }
            | TripReason::NonFinite {
                signal: Signal::MotorPosition
                    | Signal::MotorVelocity
                    | Signal::EstimatedPose
                    | Signal::EstimatedTwist,
                ..
            }
    )
}

/// The default following-error limit: a fifth of the smallest extent of the box of the
/// cable anchors (the frame, [`RobotModel::anchor_box_smallest_extent`](cdpr_model::RobotModel::anchor_box_smallest_extent)), at least a millimetre.
pub fn default_following_error_limit<const N: usize, const M: usize>(robot: &Robot<N, M>) -> f64 {
    let smallest = robot.model().anchor_box_smallest_extent();
    if smallest.is_finite() { (0.2 * smallest).max(1e-3) } else { f64::INFINITY }
}

/// Wake-up latency, period jitter and overruns of real-time mode.
#[derive(Debug, Clone, Copy, Default)]
struct Pacing {
    origin: f64,
    last_wake: Option<f64>,
    overruns: u64,
    latency_sum: f64,
    latency_max: f64,
    jitter_max: f64,
    jitter_sum2: f64,
    jitter_n: u64,
}

impl Pacing {
    /// Waits for `start` and records the wake-up.
    fn wait<K: Clock>(&mut self, clock: &mut K, start: f64, period: f64) {
        clock.wait_until(start);
        let wake = clock.now();
        let latency = wake - start;
        self.latency_sum += latency;
        self.latency_max = self.latency_max.max(latency);
        if let Some(prev) = self.last_wake {
            let err = (wake - prev - period).abs();
            self.jitter_max = self.jitter_max.max(err);
            self.jitter_sum2 += err * err;
            self.jitter_n += 1;
        }
        self.last_wake = Some(wake);
    }

    /// Whether the work of the tick that started at `start` ran past the next tick's start.
    fn overran<K: Clock>(&mut self, clock: &mut K, start: f64, period: f64) -> bool {
        let overrun = clock.now() > start + period;
        self.overruns += overrun as u64;
        overrun
    }
}

/// The multi-rate loop. See the module docs.
pub struct Runner<const N: usize, const M: usize> {
    robot: Robot<N, M>,
    settings: RunnerSettings,
    tension: TensionLoop<N, M>,
    estimator: PoseEstimator<N, M>,
    supervisor: Supervisor<M>,
    period: f64,
    controller_ratio: usize,
    tick: u64,
    window: Vec<TrajectorySample<N>>,
    // What holds between controller steps.
    desired_tensions: SVector<f64, M>,
    commanded_tensions: SVector<f64, M>,
    predicted_twist: SVector<f64, N>,
    last_status: Option<SolveStatus>,
    last_iterations: usize,
    last_controller_time: f64,
    pacing: Pacing,
    stop: SafeStop<N, M>,
    /// The last estimate that passed the supervisor's checks: where a stop starts from.
    last_valid_pose: SVector<f64, N>,
    last_valid_twist: SVector<f64, N>,
    /// The motor commands of the previous tick.
    last_motor_commands: SVector<f64, M>,
    following_error_limit: f64,
    drives_disabled: bool,
    /// When the measured tensions left the stop's band, during a controlled stop.
    tension_excursion_since: Option<f64>,
}

impl<const N: usize, const M: usize> core::fmt::Debug for Runner<N, M> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Runner")
            .field("tick", &self.tick)
            .field("period", &self.period)
            .finish_non_exhaustive()
    }
}

impl<const N: usize, const M: usize> Runner<N, M> {
    /// A runner for the nominal `robot` (the model used for estimation and feedforward)
    /// and a controller of sampling period `controller_period` that needs `reference_len`
    /// future reference samples.
    pub fn new(
        robot: Robot<N, M>,
        settings: RunnerSettings,
        controller_period: f64,
        reference_len: usize,
    ) -> Result<Self> {
        let tension = TensionLoop::new(&settings.tension_loop, &robot.model().winch)?;
        let period = tension.period();
        let controller_period = positive("controller.period", controller_period)?;
        let controller_ratio = rate_ratio("controller.period", controller_period, period)?;
        if settings.log_every == 0 {
            return Err(HwError::InvalidSetting {
                field: "runner.log_every",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        let supervisor =
            Supervisor::new(settings.supervisor, *robot.tension_min(), *robot.tension_max())?;
        let estimator = PoseEstimator::new(&robot, &settings.estimator);
        let stop = SafeStop::new(settings.safe_stop, 1.0 / period)?;
        let following_error_limit = match settings.supervisor.following_error_limit {
            Some(limit) => {
                if limit.is_nan() || limit <= 0.0 {
                    return Err(HwError::InvalidSetting {
                        field: "supervisor.following_error_limit",
                        value: limit,
                        reason: "must be positive",
                    });
                }
                limit
            }
            None => default_following_error_limit(&robot),
        };
        let zero = TrajectorySample {
            time: 0.0,
            pose: SVector::zeros(),
            twist: SVector::zeros(),
            twist_rate: SVector::zeros(),
        };
        Ok(Runner {
            window: vec![zero; reference_len],
            tension,
            estimator,
            supervisor,
            period,
            controller_ratio,
            tick: 0,
            desired_tensions: *robot.tension_min(),
            commanded_tensions: *robot.tension_min(),
            predicted_twist: SVector::zeros(),
            last_status: None,
            last_iterations: 0,
            last_controller_time: 0.0,
            pacing: Pacing::default(),
            stop,
            last_valid_pose: SVector::zeros(),
            last_valid_twist: SVector::zeros(),
            last_motor_commands: SVector::zeros(),
            following_error_limit,
            drives_disabled: false,
            tension_excursion_since: None,
            robot,
            settings,
        })
    }

    /// The safe stop (its deceleration, the stop in progress).
    pub fn safe_stop(&self) -> &SafeStop<N, M> {
        &self.stop
    }

    /// The following-error limit in force (m).
    pub fn following_error_limit(&self) -> f64 {
        self.following_error_limit
    }

    /// Whether the supervisor escalated a failed stop and the drives were disabled.
    pub fn drives_disabled(&self) -> bool {
        self.drives_disabled
    }

    /// The settings.
    pub fn settings(&self) -> &RunnerSettings {
        &self.settings
    }

    /// The tick period (s).
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Ticks per controller sampling period.
    pub fn controller_ratio(&self) -> usize {
        self.controller_ratio
    }

    /// The run time of the next tick (s).
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.period
    }

    /// Ticks run so far.
    pub fn ticks(&self) -> u64 {
        self.tick
    }

    /// How many ticks a run of `duration` seconds has: every tick at a time `<= duration`.
    /// Saturates at `u64::MAX` (a duration too long to count runs until stopped), in
    /// release and debug builds alike.
    pub fn tick_count(&self, duration: f64) -> u64 {
        // `as` saturates (NaN and negatives to 0); only the `+ 1` could overflow.
        ((duration / self.period + 1e-9).floor() as u64).saturating_add(1)
    }

    /// The supervisor.
    pub fn supervisor(&self) -> &Supervisor<M> {
        &self.supervisor
    }

    /// The nominal robot.
    pub fn robot(&self) -> &Robot<N, M> {
        &self.robot
    }

    /// Real-time bookkeeping so far.
    pub fn timing(&self) -> TimingStats {
        let p = &self.pacing;
        let ticks = self.tick;
        TimingStats {
            ticks,
            overruns: p.overruns,
            missed_deadlines: self.supervisor.missed_deadlines(),
            max_wake_latency: p.latency_max,
            mean_wake_latency: p.latency_sum / ticks.max(1) as f64,
            max_period_jitter: p.jitter_max,
            rms_period_jitter: (p.jitter_sum2 / p.jitter_n.max(1) as f64).sqrt(),
        }
    }

    /// Explicit reset after a trip: the supervisor runs again, the tension loop starts
    /// from zero integrators and holds the measured tensions until the controller's next
    /// step. The caller resets the controller ([`Controller::reset`]) and the drives.
    pub fn reset_supervisor(&mut self) {
        self.supervisor.reset();
        self.tension.reset();
        self.stop.clear();
        self.drives_disabled = false;
        self.tension_excursion_since = None;
        self.predicted_twist = SVector::zeros();
    }

    /// Enables the drives and calibrates the estimator with the platform at the known
    /// `home_pose` (homing); starts the run clock.
    pub fn start<B: Backend<N, M>, K: Clock>(
        &mut self,
        backend: &mut B,
        clock: &mut K,
        home_pose: &SVector<f64, N>,
    ) -> Result<()> {
        backend.enable()?;
        backend.advance_to(0.0);
        let drives = backend.read_drives();
        let tensions = backend.read_tensions();
        if let Some(cable) = (0..M).find(|&i| !tensions.valid[i]) {
            return Err(HwError::Homing { cable, reason: "no valid tension" });
        }
        self.estimator.calibrate(&self.robot, home_pose, &drives.position, &tensions.tensions)?;
        self.stop.prepare(&self.robot, home_pose);
        self.last_valid_pose = *home_pose;
        self.last_valid_twist = SVector::zeros();
        self.desired_tensions = self.supervisor.clamp(&tensions.tensions);
        self.commanded_tensions = self.desired_tensions;
        self.pacing.origin = clock.now();
        self.tick = 0;
        Ok(())
    }

    /// One tick of the tension loop (and of the controller at its sampling instants). See
    /// the module docs for its steps.
    pub fn tick<B, C, R, K>(
        &mut self,
        backend: &mut B,
        controller: &mut C,
        reference: &R,
        clock: &mut K,
    ) -> Tick<N, M>
    where
        B: Backend<N, M>,
        C: Controller<N, M>,
        R: Reference<N>,
        K: Clock,
    {
        let t = self.time();
        let realtime = self.settings.mode == RunMode::RealTime;
        let start = self.pacing.origin + t;
        if realtime {
            self.pacing.wait(clock, start, self.period);
        }

        backend.advance_to(t);
        let drives = backend.read_drives();
        let reading = backend.read_tensions();

        let mut running = !self.supervisor.is_tripped()
            && self.supervisor.check_feedback(t, &drives, &reading, self.period);

        let estimate = self.estimator.estimate(
            &self.robot,
            &drives.position,
            &drives.velocity,
            &reading.tensions,
        );
        running = running && self.supervisor.check_estimate(t, &estimate);
        if running {
            let desired = reference.sample(t).pose;
            let error = following_error(&self.robot, &estimate.pose, &desired);
            running = self.supervisor.check_following_error(t, error, self.following_error_limit);
        }
        if running {
            self.last_valid_pose = estimate.pose;
            self.last_valid_twist = estimate.twist;
        }

        let control = (running && self.tick.is_multiple_of(self.controller_ratio as u64))
            .then(|| self.control(t, &estimate, &reading, controller, reference, clock));
        let missed = matches!(control, Some(ControlStep::Missed));
        if control.is_some() && !realtime {
            self.supervisor.deadline(t, missed);
        }

        let commands = if self.supervisor.is_tripped() {
            self.stop_tick(t, &estimate, &drives, &reading)
        } else {
            self.tension_loop(&estimate, &reading)
        };

        let commands = self.supervisor.gate_motor_commands(t, &commands);
        if self.supervisor.is_escalated() && !self.drives_disabled {
            backend.disable();
            self.drives_disabled = true;
        }
        backend.command_velocity(&commands);
        self.last_motor_commands = commands;

        if realtime {
            let overrun = self.pacing.overran(clock, start, self.period);
            self.supervisor.deadline(t, overrun || missed);
        }

        let tick = self.record(t, reference, &estimate, &drives, &reading, commands, control);
        self.tick += 1;
        tick
    }

    /// The controller's step at a sampling instant, and the supervisor's filter of its
    /// command.
    fn control<C, R, K>(
        &mut self,
        t: f64,
        estimate: &Estimate<N, M>,
        reading: &TensionReading<M>,
        controller: &mut C,
        reference: &R,
        clock: &mut K,
    ) -> ControlStep<M>
    where
        C: Controller<N, M>,
        R: Reference<N>,
        K: Clock,
    {
        let dt = controller.period();
        for (j, slot) in self.window.iter_mut().enumerate() {
            *slot = reference.sample(t + (j + 1) as f64 * dt);
        }
        let input = ControllerInput {
            time: t,
            pose: estimate.pose,
            twist: estimate.twist,
            reference: &self.window,
            measured_tensions: reading.tensions,
        };
        let c0 = clock.now();
        let output = controller.step(&input);
        let elapsed = clock.now() - c0;
        match output {
            Err(ControlError::DeadlineMissed) => ControlStep::Missed,
            Ok(out) => {
                self.last_controller_time = elapsed;
                self.commanded_tensions = out.tensions;
                self.last_status = Some(out.status);
                self.last_iterations = out.iterations;
                let check =
                    match self.supervisor.filter_command(t, &out.tensions, &out.predicted_twist) {
                        Some((tensions, clamped)) => {
                            self.desired_tensions = tensions;
                            self.predicted_twist = out.predicted_twist;
                            if clamped { CommandCheck::Clamped } else { CommandCheck::Accepted }
                        }
                        None => CommandCheck::Rejected,
                    };
                ControlStep::Command {
                    elapsed,
                    tensions: out.tensions,
                    wrench_error: out.wrench_error,
                    check,
                }
            }
            Err(_) => {
                self.last_controller_time = elapsed;
                if self.supervisor.controller_failed(t) {
                    self.desired_tensions = self.supervisor.clamp(&controller.safe_hold());
                    self.predicted_twist = SVector::zeros();
                }
                ControlStep::Failed { elapsed }
            }
        }
    }

    /// One tick of the safe stop after a trip ([`crate::safe_stop`]): begins it on the
    /// first tripped tick, gives its motor commands, and lets the supervisor escalate a
    /// stop that fails.
    fn stop_tick(
        &mut self,
        t: f64,
        estimate: &Estimate<N, M>,
        drives: &crate::hardware::DriveFeedback<M>,
        reading: &TensionReading<M>,
    ) -> SVector<f64, M> {
        if !self.stop.is_active() {
            self.tension_excursion_since = None;
            let mode = self
                .supervisor
                .trip()
                .map_or(StopMode::Ramp, |trip| StopMode::for_trip(&trip.reason));
            self.stop.begin(
                &self.robot,
                mode,
                t,
                &self.last_valid_pose,
                &self.last_valid_twist,
                &self.last_motor_commands,
            );
            // A faulted drive stops on its own quick-stop ramp whatever it is sent: the
            // stop lasts at least as long as its ramp.
            if let Some(TripReason::DriveFault { axis, .. }) =
                self.supervisor.trip().map(|trip| trip.reason)
                && axis < M
            {
                let own = drives.velocity[axis].abs() / self.stop.drive_quick_stop_deceleration();
                let planned = self.stop.duration().unwrap_or(0.0);
                self.stop.set_duration(planned.max(own));
            }
        }
        // A controlled stop needs its sensors: without them, the ramp from here on.
        let sensors_valid = reading.valid.iter().all(|&v| v)
            && reading.tensions.iter().all(|v| v.is_finite())
            && estimate.converged()
            && estimate.residual <= self.supervisor.settings().fk_residual_limit
            && estimate.pose.iter().chain(estimate.twist.iter()).all(|v| v.is_finite())
            && drives.fault().is_none();
        if self.stop.mode() == Some(StopMode::Controlled) && !sensors_valid {
            self.stop.fall_back_to_ramp(t, &self.last_motor_commands);
        }
        let start = self.stop.start_time().unwrap_or(t);
        let duration = self.stop.duration().unwrap_or(0.0);
        // Monitoring: standstill after the planned stop and the settling of the stop's
        // position loop (4 / bandwidth: a critically damped loop within 10 % of its
        // error), or a tenth of the stop if longer.
        let settle = (0.1 * duration).max(4.0 / self.stop.bandwidth()).max(10.0 * self.period);
        if t > start + duration + settle
            && let Some(axis) =
                (0..M).find(|&i| drives.velocity[i].abs() > self.stop.standstill_speed())
        {
            let velocity = drives.velocity[axis];
            self.supervisor.escalate(t, TripReason::StandstillLost { axis, velocity });
        }
        match self.stop.mode() {
            Some(StopMode::Controlled) => {
                if let Some(r) = self.stop.reference(t) {
                    let error = following_error(&self.robot, &estimate.pose, &r.pose);
                    if error > self.following_error_limit {
                        self.supervisor.escalate(t, TripReason::FollowingError { error });
                    }
                }
                // A tension outside the band escalates only once the stop's loop has had
                // its settling time to bring it back: the excursion that caused the trip
                // (a slack cable) is the stop's to correct, not a reason to brake at once.
                let (lo, hi) = (self.robot.tension_min(), self.robot.tension_max());
                match (0..M).find(|&i| {
                    let v = reading.tensions[i];
                    v < 0.5 * lo[i] || v > 1.25 * hi[i]
                }) {
                    Some(cable) => {
                        let since = *self.tension_excursion_since.get_or_insert(t);
                        if t - since > settle {
                            let tension = reading.tensions[cable];
                            self.supervisor
                                .escalate(t, TripReason::TensionOutOfRange { cable, tension });
                        }
                    }
                    None => self.tension_excursion_since = None,
                }
                match self.stop.controlled_tensions(&self.robot, t, &estimate.pose, &estimate.twist)
                {
                    Some((tensions, twist)) => {
                        self.desired_tensions = tensions;
                        self.predicted_twist = twist;
                        self.tension.update(
                            &self.desired_tensions,
                            &reading.tensions,
                            &estimate.wrench_matrix,
                            &self.predicted_twist,
                        )
                    }
                    None => {
                        self.stop.fall_back_to_ramp(t, &self.last_motor_commands);
                        self.tension.reset();
                        self.stop.ramp_commands(t)
                    }
                }
            }
            _ => {
                // The ramp along the platform's motion: while the encoders and the
                // estimate can be trusted (a lost pin, a drive fault), each winch follows
                // the inverse kinematics of the decelerating stop twist at the current
                // pose, so that no cable is stretched by a stale direction; otherwise every
                // command at the trip is scaled down by the same factor.
                let trusted =
                    self.supervisor.trip().is_some_and(|trip| estimate_trusted(&trip.reason))
                        && estimate.converged()
                        && estimate.residual <= self.supervisor.settings().fk_residual_limit
                        && estimate.pose.iter().all(|v| v.is_finite());
                match self.stop.reference(t) {
                    Some(r) if trusted => {
                        let w = &estimate.wrench_matrix;
                        let mut twist = r.twist;
                        // A faulted drive runs its own quick-stop ramp: the stop twist is
                        // corrected along that cable's direction (the smallest change) so
                        // that its cable rate is the one the faulted drive actually runs,
                        // and no cable is stretched or slackened by the mismatch.
                        if let Some(TripReason::DriveFault { axis, .. }) =
                            self.supervisor.trip().map(|trip| trip.reason)
                            && axis < M
                        {
                            let direction = w.column(axis).into_owned();
                            let gain = self.tension.feedforward(w, &direction)[axis];
                            let running = self.tension.feedforward(w, &twist)[axis];
                            let shift = (drives.velocity[axis] - running) / gain;
                            if shift.is_finite() {
                                twist += direction * shift;
                            }
                        }
                        // The tension loop keeps correcting the internal force (the
                        // null-space part of the tension error, which moves no platform)
                        // towards the one at the trip: the drives' velocity lag on the ramp
                        // and the faulted drive's own ramp otherwise drift the cables'
                        // tensions apart until one slackens. Only while every reading is
                        // trusted: after a trip on a load pin or on a measured tension, an
                        // unknown cable tension would be pulled along blindly.
                        let trip = self.supervisor.trip().map(|trip| trip.reason);
                        let readings_trusted = !trip.is_some_and(|r| tensions_distrusted(&r))
                            && reading.valid.iter().all(|&v| v)
                            && reading.tensions.iter().all(|v| v.is_finite());
                        let error = self.desired_tensions - reading.tensions;
                        match null_space_projector(w).filter(|_| readings_trusted) {
                            Some(projector) => {
                                // The ramp's own motion is always fed forward, whatever the
                                // loop's feedforward setting; the loop adds its correction.
                                let target = reading.tensions + projector * error;
                                let measured = reading.tensions;
                                let still = SVector::<f64, N>::zeros();
                                let correction = self.tension.update(&target, &measured, w, &still);
                                let limit = self.tension.speed_limit();
                                (self.tension.feedforward(w, &twist) + correction).map(|v| {
                                    if v.is_finite() { v.clamp(-limit, limit) } else { 0.0 }
                                })
                            }
                            None => {
                                self.tension.reset();
                                self.tension.feedforward(w, &twist)
                            }
                        }
                    }
                    _ => {
                        self.tension.reset();
                        self.stop.ramp_commands(t)
                    }
                }
            }
        }
    }

    /// The tension loop's motor velocities while running.
    fn tension_loop(
        &mut self,
        estimate: &Estimate<N, M>,
        reading: &TensionReading<M>,
    ) -> SVector<f64, M> {
        self.tension.update(
            &self.desired_tensions,
            &reading.tensions,
            &estimate.wrench_matrix,
            &self.predicted_twist,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn record<R: Reference<N>>(
        &self,
        t: f64,
        reference: &R,
        estimate: &Estimate<N, M>,
        drives: &crate::hardware::DriveFeedback<M>,
        reading: &TensionReading<M>,
        commands: SVector<f64, M>,
        control: Option<ControlStep<M>>,
    ) -> Tick<N, M> {
        let desired = reference.sample(t).pose;
        let (et, eo) = pose_error(&self.robot, &estimate.pose, &desired);
        let unknown = f64::NAN;
        let record = Record {
            time: t,
            desired_pose: desired,
            estimated_pose: estimate.pose,
            true_pose: SVector::repeat(unknown),
            estimated_twist: estimate.twist,
            commanded_tensions: self.commanded_tensions,
            desired_tensions: self.desired_tensions,
            measured_tensions: reading.tensions,
            true_tensions: SVector::repeat(unknown),
            motor_positions: drives.position,
            motor_velocities: drives.velocity,
            motor_commands: commands,
            controller_update: control.is_some_and(|c| c.elapsed().is_some()),
            qp_iterations: self.last_iterations,
            qp_status: self.last_status,
            controller_time: self.last_controller_time,
            fk_iterations: estimate.iterations,
            fk_residual: estimate.residual,
            translation_error: unknown,
            orientation_error: unknown,
            estimated_translation_error: et,
            estimated_orientation_error: eo,
            trip: self.supervisor.trip().map(|t| t.reason),
        };
        Tick {
            record,
            logged: self.tick.is_multiple_of(self.settings.log_every as u64),
            tension_valid: reading.valid,
            control,
            estimation_error: None,
        }
    }

    /// Runs ticks until the run time exceeds `duration` (or the first trip, with
    /// `stop_on_trip`), handing each to `observer`.
    #[allow(clippy::too_many_arguments)]
    pub fn run<B, C, R, K, O>(
        &mut self,
        backend: &mut B,
        controller: &mut C,
        reference: &R,
        clock: &mut K,
        duration: f64,
        stop_on_trip: bool,
        observer: &mut O,
    ) where
        B: Backend<N, M>,
        C: Controller<N, M>,
        R: Reference<N>,
        K: Clock,
        O: Observer<N, M>,
    {
        let ticks = self.tick_count(duration);
        while self.tick < ticks {
            let tick = self.tick(backend, controller, reference, clock);
            observer.observe(&tick);
            if stop_on_trip && self.supervisor.is_tripped() {
                break;
            }
        }
    }
}
