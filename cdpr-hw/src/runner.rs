//! The multi-rate loop: outer controller (MPC, default 100 Hz), tension loop (1 kHz),
//! plant (10 kHz in simulation), with the supervisor checked at every tick and a per-tick
//! log.
//!
//! The runner's tick is the tension loop's. At each tick it brings the backend to the tick
//! time ([`Backend::advance_to`]: the simulator integrates, hardware exchanges process
//! data), reads drives and load pins, runs the supervisor's feedback checks, estimates the
//! pose by FK from the encoders, runs the controller when the tick is one of its sampling
//! instants (its period must be a whole number of ticks), runs the tension loop and sends
//! the motor velocities (zero once tripped). `cdpr_sim::simulate` does all of it in one call for a
//! scenario.
//!
//! In [`RunMode::RealTime`] the runner waits on its [`Clock`] for each tick, measures the
//! wake-up latency and period jitter, and counts an overrun (a missed deadline) for each
//! tick whose work ends after the next tick's start. In [`RunMode::Simulation`] it runs as
//! fast as the CPU allows; the clock then only times the controller, and deadlines are
//! missed only through injected controller stalls.
//!
//! Nothing in [`Runner::tick`] allocates: the reference window, the record buffer, the
//! controller-time buffer and the CSV buffer are sized at construction.

use std::io::Write;
use std::path::PathBuf;

use cdpr_kinematics::control::{Controller, ControllerInput, SolveStatus};
use cdpr_kinematics::trajectory::{Reference, TrajectorySample};
use cdpr_model::Robot;
use cdpr_model::pose::rotation_log;
use nalgebra::SVector;

use crate::error::{HwError, Result, positive, rate_ratio};
use crate::estimator::{EstimatorConfig, PoseEstimator};
use crate::hardware::{Backend, Clock};
use crate::log::{CsvLog, Record};
use crate::supervisor::{Supervisor, SupervisorConfig, Trip};
use crate::tension::{TensionLoop, TensionLoopConfig};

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
pub struct RunnerConfig {
    /// The tension loop; its `rate` is the runner's tick rate (default 1 kHz).
    pub tension_loop: TensionLoopConfig,
    /// The pose estimator.
    pub estimator: EstimatorConfig,
    /// The supervisor's thresholds.
    pub supervisor: SupervisorConfig,
    /// Pacing.
    pub mode: RunMode,
    /// Log every this many ticks (default 1: every tick).
    pub log_every: usize,
}

impl Default for RunnerConfig {
    fn default() -> Self {
        RunnerConfig {
            tension_loop: TensionLoopConfig::default(),
            estimator: EstimatorConfig::default(),
            supervisor: SupervisorConfig::default(),
            mode: RunMode::Simulation,
            log_every: 1,
        }
    }
}

/// Maximum, RMS and sample count of a tracking error.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackingStats {
    /// Largest translation error (m).
    pub max_translation: f64,
    /// RMS translation error (m).
    pub rms_translation: f64,
    /// Largest orientation error: the angle of `R_a^T R_b` (rad).
    pub max_orientation: f64,
    /// RMS orientation error (rad).
    pub rms_orientation: f64,
    /// Samples.
    pub samples: u64,
}

#[derive(Debug, Clone, Copy, Default)]
struct TrackingAccumulator {
    max_t: f64,
    sum_t2: f64,
    max_o: f64,
    sum_o2: f64,
    n: u64,
}

impl TrackingAccumulator {
    fn add(&mut self, translation: f64, orientation: f64) {
        if translation.is_finite() && orientation.is_finite() {
            self.max_t = self.max_t.max(translation);
            self.max_o = self.max_o.max(orientation);
            self.sum_t2 += translation * translation;
            self.sum_o2 += orientation * orientation;
            self.n += 1;
        }
    }
    fn stats(&self) -> TrackingStats {
        let n = self.n.max(1) as f64;
        TrackingStats {
            max_translation: self.max_t,
            rms_translation: (self.sum_t2 / n).sqrt(),
            max_orientation: self.max_o,
            rms_orientation: (self.sum_o2 / n).sqrt(),
            samples: self.n,
        }
    }
}

/// Smallest and largest value seen (over all cables); `(inf, -inf)` when none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremes {
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
}

impl Default for Extremes {
    fn default() -> Self {
        Extremes { min: f64::INFINITY, max: f64::NEG_INFINITY }
    }
}

impl Extremes {
    fn add_all<const M: usize>(&mut self, v: &SVector<f64, M>) {
        for x in v.iter().filter(|x| x.is_finite()) {
            self.min = self.min.min(*x);
            self.max = self.max.max(*x);
        }
    }
}

/// Statistics of the controller's compute time (s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerTimeStats {
    /// Controller steps timed.
    pub steps: usize,
    /// Median.
    pub median: f64,
    /// 99th percentile (nearest rank).
    pub p99: f64,
    /// Largest.
    pub max: f64,
    /// Mean.
    pub mean: f64,
}

impl ControllerTimeStats {
    fn from_samples(samples: &[f64]) -> Self {
        if samples.is_empty() {
            return Self::default();
        }
        let mut s = samples.to_vec();
        s.sort_by(f64::total_cmp);
        let rank = |p: f64| s[((p * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1];
        ControllerTimeStats {
            steps: s.len(),
            median: rank(0.5),
            p99: rank(0.99),
            max: s[s.len() - 1],
            mean: s.iter().sum::<f64>() / s.len() as f64,
        }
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

/// What a run produced: statistics and the logged series.
#[derive(Debug, Clone)]
pub struct RunSummary<const N: usize, const M: usize> {
    /// The controller's [`Controller::name`].
    pub controller: &'static str,
    /// Simulated (or run) time (s).
    pub simulated_time: f64,
    /// Wall-clock time of the run (s).
    pub wall_time: f64,
    /// Tension-loop ticks.
    pub ticks: u64,
    /// Controller steps.
    pub controller_steps: u64,
    /// The supervisor's trip, if any.
    pub trip: Option<Trip>,
    /// True pose against desired pose (`None` without ground truth).
    pub tracking: Option<TrackingStats>,
    /// Estimated pose against desired pose (what the paper reports).
    pub estimated_tracking: TrackingStats,
    /// Estimated pose against true pose (`None` without ground truth).
    pub estimation_error: Option<TrackingStats>,
    /// The controller's tensions, before the clamp (N).
    pub commanded_tension: Extremes,
    /// The set-points applied to the tension loop (N).
    pub applied_tension: Extremes,
    /// Measured tensions (N).
    pub measured_tension: Extremes,
    /// Controller steps with a tension outside the limits (before the clamp).
    pub limit_violations: u64,
    /// Largest `|W tau - w_requested|` the controller reported (N, N m): how much of the
    /// wrench a wrench-requesting controller lost; 0 for the MPC.
    pub max_wrench_error: f64,
    /// Tension limits of the runner's model (N).
    pub tension_limits: (SVector<f64, M>, SVector<f64, M>),
    /// Controller compute time.
    pub controller_time: ControllerTimeStats,
    /// Real-time bookkeeping.
    pub timing: TimingStats,
    /// The logged records (every [`RunnerConfig::log_every`] ticks), when kept.
    pub records: Vec<Record<N, M>>,
    /// The CSV log written, if any.
    pub log_path: Option<PathBuf>,
}

impl<const N: usize, const M: usize> RunSummary<N, M> {
    /// Tracking statistics (true against desired, estimated against desired) over the
    /// logged records with `start <= time < end`.
    pub fn tracking_between(&self, start: f64, end: f64) -> (TrackingStats, TrackingStats) {
        let mut truth = TrackingAccumulator::default();
        let mut est = TrackingAccumulator::default();
        for r in self.records.iter().filter(|r| r.time >= start && r.time < end) {
            truth.add(r.translation_error, r.orientation_error);
            est.add(r.estimated_translation_error, r.estimated_orientation_error);
        }
        (truth.stats(), est.stats())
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

/// The multi-rate loop. See the module docs.
pub struct Runner<const N: usize, const M: usize> {
    robot: Robot<N, M>,
    config: RunnerConfig,
    tension: TensionLoop<N, M>,
    estimator: PoseEstimator<N, M>,
    supervisor: Supervisor<M>,
    period: f64,
    controller_ratio: usize,
    tick: u64,
    window: Vec<TrajectorySample<N>>,
    stalls: Vec<(f64, f64)>,
    desired_tensions: SVector<f64, M>,
    commanded_tensions: SVector<f64, M>,
    predicted_twist: SVector<f64, N>,
    last_status: Option<SolveStatus>,
    last_iterations: usize,
    last_controller_time: f64,
    controller_steps: u64,
    controller_times: Vec<f64>,
    records: Vec<Record<N, M>>,
    keep_records: bool,
    csv: Option<CsvLog<Box<dyn Write>>>,
    csv_error: Option<std::io::Error>,
    log_path: Option<PathBuf>,
    // Statistics.
    tracking: TrackingAccumulator,
    estimated_tracking: TrackingAccumulator,
    estimation_error: TrackingAccumulator,
    has_truth: bool,
    commanded: Extremes,
    applied: Extremes,
    measured: Extremes,
    limit_violations: u64,
    max_wrench_error: f64,
    // Timing.
    origin: f64,
    last_wake: Option<f64>,
    overruns: u64,
    latency_sum: f64,
    latency_max: f64,
    jitter_max: f64,
    jitter_sum2: f64,
    jitter_n: u64,
    started: bool,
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
    /// future reference samples. Buffers are sized for `duration` seconds.
    pub fn new(
        robot: Robot<N, M>,
        config: RunnerConfig,
        controller_period: f64,
        reference_len: usize,
        duration: f64,
    ) -> Result<Self> {
        let tension = TensionLoop::new(&config.tension_loop, &robot.model().winch)?;
        let period = tension.period();
        let controller_period = positive("controller.period", controller_period)?;
        let controller_ratio = rate_ratio("controller.period", controller_period, period)?;
        let duration = crate::error::non_negative("duration", duration)?;
        if config.log_every == 0 {
            return Err(HwError::InvalidConfig {
                field: "runner.log_every",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        let supervisor =
            Supervisor::new(config.supervisor, *robot.tension_min(), *robot.tension_max())?;
        let estimator = PoseEstimator::new(&robot, &config.estimator);
        let ticks = (duration / period).ceil() as usize + 2;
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
            stalls: Vec::new(),
            desired_tensions: *robot.tension_min(),
            commanded_tensions: *robot.tension_min(),
            predicted_twist: SVector::zeros(),
            last_status: None,
            last_iterations: 0,
            last_controller_time: 0.0,
            controller_steps: 0,
            controller_times: Vec::with_capacity(ticks / controller_ratio + 2),
            records: Vec::with_capacity(ticks / config.log_every + 2),
            keep_records: true,
            csv: None,
            csv_error: None,
            log_path: None,
            tracking: TrackingAccumulator::default(),
            estimated_tracking: TrackingAccumulator::default(),
            estimation_error: TrackingAccumulator::default(),
            has_truth: false,
            commanded: Extremes::default(),
            applied: Extremes::default(),
            measured: Extremes::default(),
            limit_violations: 0,
            max_wrench_error: 0.0,
            origin: 0.0,
            last_wake: None,
            overruns: 0,
            latency_sum: 0.0,
            latency_max: 0.0,
            jitter_max: 0.0,
            jitter_sum2: 0.0,
            jitter_n: 0,
            started: false,
            robot,
            config,
        })
    }

    /// Whether logged records are kept in memory (default true).
    pub fn keep_records(&mut self, keep: bool) {
        self.keep_records = keep;
        if !keep {
            self.records = Vec::new();
        }
    }

    /// Writes the log as CSV to `path` (created with its directories).
    pub fn log_to_csv(&mut self, path: &std::path::Path) -> Result<()> {
        let file = std::fs::File::create({
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)?;
            }
            path
        })?;
        let out: Box<dyn Write> =
            Box::new(std::io::BufWriter::with_capacity(crate::log::CSV_BUFFER, file));
        self.csv = Some(CsvLog::new(out, self.robot.motion_pattern(), M)?);
        self.log_path = Some(path.to_path_buf());
        Ok(())
    }

    /// Controller stalls to inject: `[start, end)` intervals in which every sampling
    /// instant is a missed deadline.
    pub fn inject_controller_stalls(&mut self, stalls: &[(f64, f64)]) {
        self.stalls = stalls.to_vec();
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

    /// The supervisor.
    pub fn supervisor(&self) -> &Supervisor<M> {
        &self.supervisor
    }

    /// The nominal robot.
    pub fn robot(&self) -> &Robot<N, M> {
        &self.robot
    }

    /// The last logged record, if any is kept.
    pub fn last_record(&self) -> Option<&Record<N, M>> {
        self.records.last()
    }

    /// Explicit reset after a trip: the supervisor runs again, the tension loop starts
    /// from zero integrators and holds the measured tensions until the controller's next
    /// step. The caller resets the controller ([`Controller::reset`]) and the drives.
    pub fn reset_supervisor(&mut self) {
        self.supervisor.reset();
        self.tension.reset();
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
        if let Some(i) = (0..M).find(|&i| !tensions.valid[i]) {
            return Err(HwError::Kinematics {
                reason: format!("cable {}: no valid tension at start", i + 1),
            });
        }
        self.estimator.calibrate(&self.robot, home_pose, &drives.position, &tensions.tensions)?;
        self.desired_tensions = self.supervisor.clamp(&tensions.tensions);
        self.commanded_tensions = self.desired_tensions;
        self.origin = clock.now();
        self.tick = 0;
        self.started = true;
        Ok(())
    }

    fn stalled(&self, t: f64) -> bool {
        self.stalls.iter().any(|&(a, b)| t >= a - 1e-12 && t < b - 1e-12)
    }

    /// One tick of the tension loop (and of the controller at its sampling instants).
    pub fn tick<B, C, R, K>(
        &mut self,
        backend: &mut B,
        controller: &mut C,
        reference: &R,
        clock: &mut K,
    ) where
        B: Backend<N, M>,
        C: Controller<N, M>,
        R: Reference<N>,
        K: Clock,
    {
        let t = self.time();
        let realtime = self.config.mode == RunMode::RealTime;
        let deadline_start = self.origin + t;
        if realtime {
            clock.wait_until(deadline_start);
            let wake = clock.now();
            let latency = wake - deadline_start;
            self.latency_sum += latency;
            self.latency_max = self.latency_max.max(latency);
            if let Some(prev) = self.last_wake {
                let err = (wake - prev - self.period).abs();
                self.jitter_max = self.jitter_max.max(err);
                self.jitter_sum2 += err * err;
                self.jitter_n += 1;
            }
            self.last_wake = Some(wake);
        }
        backend.advance_to(t);
        let drives = backend.read_drives();
        let reading = backend.read_tensions();
        let mut running = !self.supervisor.is_tripped();
        if running {
            running = self.supervisor.check_feedback(t, &drives, &reading, self.period);
        }
        let estimate = self.estimator.estimate(
            &self.robot,
            &drives.position,
            &drives.velocity,
            &reading.tensions,
        );
        if running {
            running = self.supervisor.check_estimate(t, &estimate);
        }

        let controller_instant = self.tick.is_multiple_of(self.controller_ratio as u64);
        let mut stall_missed = false;
        let mut controller_update = false;
        if controller_instant && running {
            if self.stalled(t) {
                stall_missed = true;
            } else {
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
                self.last_controller_time = elapsed;
                if self.controller_times.len() < self.controller_times.capacity() {
                    self.controller_times.push(elapsed);
                }
                self.controller_steps += 1;
                controller_update = true;
                match output {
                    Ok(out) => {
                        self.commanded_tensions = out.tensions;
                        self.last_status = Some(out.status);
                        self.last_iterations = out.iterations;
                        self.commanded.add_all(&out.tensions);
                        if out.wrench_error.is_finite() {
                            self.max_wrench_error = self.max_wrench_error.max(out.wrench_error);
                        }
                        if let Some((tensions, clamped)) =
                            self.supervisor.filter_command(t, &out.tensions, &out.predicted_twist)
                        {
                            self.desired_tensions = tensions;
                            self.predicted_twist = out.predicted_twist;
                            self.limit_violations += clamped as u64;
                        } else {
                            self.limit_violations += 1;
                        }
                    }
                    Err(_) => {
                        if self.supervisor.controller_failed(t) {
                            self.desired_tensions = self.supervisor.clamp(&controller.safe_hold());
                            self.predicted_twist = SVector::zeros();
                        }
                    }
                }
            }
            if !realtime {
                self.supervisor.deadline(t, stall_missed);
            }
        }

        let commands = if self.supervisor.is_tripped() {
            self.tension.reset();
            SVector::zeros()
        } else {
            self.tension.update(
                &self.desired_tensions,
                &reading.tensions,
                &estimate.wrench_matrix,
                &self.predicted_twist,
            )
        };
        let commands = self.supervisor.gate_motor_commands(t, &commands);
        backend.command_velocity(&commands);

        if realtime {
            let end = clock.now();
            let overrun = end > deadline_start + self.period;
            self.overruns += overrun as u64;
            self.supervisor.deadline(t, overrun || stall_missed);
        }

        // Statistics and log.
        let desired = reference.sample(t).pose;
        let truth = backend.ground_truth();
        let (et, eo) = pose_error(&self.robot, &estimate.pose, &desired);
        self.estimated_tracking.add(et, eo);
        let (true_pose, true_tensions, (tt, to)) = match &truth {
            Some(g) => {
                self.has_truth = true;
                let e = pose_error(&self.robot, &g.pose, &desired);
                self.tracking.add(e.0, e.1);
                let (ft, fo) = pose_error(&self.robot, &estimate.pose, &g.pose);
                self.estimation_error.add(ft, fo);
                (g.pose, g.tensions, e)
            }
            None => (SVector::repeat(f64::NAN), SVector::repeat(f64::NAN), (f64::NAN, f64::NAN)),
        };
        self.applied.add_all(&self.desired_tensions);
        for i in 0..M {
            if reading.valid[i] && reading.tensions[i].is_finite() {
                self.measured.min = self.measured.min.min(reading.tensions[i]);
                self.measured.max = self.measured.max.max(reading.tensions[i]);
            }
        }
        if self.tick.is_multiple_of(self.config.log_every as u64) {
            let record = Record {
                time: t,
                desired_pose: desired,
                estimated_pose: estimate.pose,
                true_pose,
                estimated_twist: estimate.twist,
                commanded_tensions: self.commanded_tensions,
                desired_tensions: self.desired_tensions,
                measured_tensions: reading.tensions,
                true_tensions,
                motor_positions: drives.position,
                motor_velocities: drives.velocity,
                motor_commands: commands,
                controller_update,
                qp_iterations: self.last_iterations,
                qp_status: self.last_status,
                controller_time: self.last_controller_time,
                fk_iterations: estimate.iterations,
                fk_residual: estimate.residual,
                translation_error: tt,
                orientation_error: to,
                estimated_translation_error: et,
                estimated_orientation_error: eo,
                trip: self.supervisor.trip().map(|t| t.reason),
            };
            if let Some(csv) = &mut self.csv
                && self.csv_error.is_none()
                && let Err(e) = csv.write(&record)
            {
                self.csv_error = Some(e);
            }
            if self.keep_records && self.records.len() < self.records.capacity() {
                self.records.push(record);
            }
        }
        self.tick += 1;
    }

    /// Runs ticks until the run time exceeds `duration` (or the first trip, with
    /// `stop_on_trip`).
    pub fn run<B, C, R, K>(
        &mut self,
        backend: &mut B,
        controller: &mut C,
        reference: &R,
        clock: &mut K,
        duration: f64,
        stop_on_trip: bool,
    ) where
        B: Backend<N, M>,
        C: Controller<N, M>,
        R: Reference<N>,
        K: Clock,
    {
        let ticks = (duration / self.period + 1e-9).floor() as u64 + 1;
        while self.tick < ticks {
            self.tick(backend, controller, reference, clock);
            if stop_on_trip && self.supervisor.is_tripped() {
                break;
            }
        }
    }

    /// Flushes the CSV log and returns the summary.
    pub fn finish(mut self, controller: &'static str, wall_time: f64) -> Result<RunSummary<N, M>> {
        if let Some(csv) = self.csv.take() {
            csv.finish()?;
        }
        if let Some(e) = self.csv_error.take() {
            return Err(HwError::Io(e));
        }
        let jn = self.jitter_n.max(1) as f64;
        let ticks = self.tick;
        Ok(RunSummary {
            controller,
            simulated_time: ticks.saturating_sub(1) as f64 * self.period,
            wall_time,
            ticks,
            controller_steps: self.controller_steps,
            trip: self.supervisor.trip(),
            tracking: self.has_truth.then(|| self.tracking.stats()),
            estimated_tracking: self.estimated_tracking.stats(),
            estimation_error: self.has_truth.then(|| self.estimation_error.stats()),
            commanded_tension: self.commanded,
            applied_tension: self.applied,
            measured_tension: self.measured,
            limit_violations: self.limit_violations,
            max_wrench_error: self.max_wrench_error,
            tension_limits: (*self.robot.tension_min(), *self.robot.tension_max()),
            controller_time: ControllerTimeStats::from_samples(&self.controller_times),
            timing: TimingStats {
                ticks,
                overruns: self.overruns,
                missed_deadlines: self.supervisor.missed_deadlines(),
                max_wake_latency: self.latency_max,
                mean_wake_latency: self.latency_sum / ticks.max(1) as f64,
                max_period_jitter: self.jitter_max,
                rms_period_jitter: (self.jitter_sum2 / jn).sqrt(),
            },
            records: self.records,
            log_path: self.log_path,
        })
    }
}
