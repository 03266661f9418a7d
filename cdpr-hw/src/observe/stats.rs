//! The statistics of a run: tracking errors, tension extremes, limit violations and the
//! controller's compute time, accumulated tick by tick.

use std::path::PathBuf;

use nalgebra::SVector;

use super::{Observer, ticks_for};
use crate::log::Record;
use crate::runner::{ControlStep, Runner, Tick, TimingStats};
use crate::supervisor::Trip;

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
    /// Adds a sample; a non-finite one (no truth, failed FK) is not a sample.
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
    fn add(&mut self, x: f64) {
        if x.is_finite() {
            self.min = self.min.min(x);
            self.max = self.max.max(x);
        }
    }
    fn add_all<const M: usize>(&mut self, v: &SVector<f64, M>) {
        for x in v.iter() {
            self.add(*x);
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
    /// The statistics of `samples` (s).
    pub fn from_samples(samples: &[f64]) -> Self {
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

/// What a run produced: statistics and the logged series.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct RunSummary<const N: usize, const M: usize> {
    /// The controller's [`Controller::name`](cdpr_kinematics::control::Controller::name).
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
    /// The logged records (every [`RunnerSettings::log_every`](crate::RunnerSettings)
    /// ticks), when kept.
    pub records: Vec<Record<N, M>>,
    /// The CSV log written, if any.
    pub log_path: Option<PathBuf>,
    /// Logged records the CSV log lost because its writer fell behind (real-time mode
    /// only: a simulation waits for the writer instead).
    pub dropped_records: u64,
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

/// The most controller times [`Statistics::for_run`] keeps for the median and the 99th
/// percentile: 2^22 (32 MiB; 11.6 h of steps at 100 Hz).
pub const CONTROLLER_TIMES: usize = 1 << 22;

/// The observer behind a [`RunSummary`]'s figures.
#[derive(Debug, Clone)]
pub struct Statistics<const M: usize> {
    controller_steps: u64,
    controller_times: Vec<f64>,
    tracking: TrackingAccumulator,
    estimated_tracking: TrackingAccumulator,
    estimation_error: TrackingAccumulator,
    has_truth: bool,
    commanded: Extremes,
    applied: Extremes,
    measured: Extremes,
    limit_violations: u64,
    max_wrench_error: f64,
}

impl<const M: usize> Statistics<M> {
    /// Statistics with room for the controller times of a run of `duration` seconds with
    /// `runner`, up to [`CONTROLLER_TIMES`] of them (steps beyond it are counted, not
    /// timed), so that no duration makes it reserve more.
    pub fn for_run<const N: usize>(runner: &Runner<N, M>, duration: f64) -> Self {
        let capacity = (ticks_for(runner, duration) / runner.controller_ratio())
            .saturating_add(2)
            .min(CONTROLLER_TIMES);
        Statistics {
            controller_steps: 0,
            controller_times: Vec::with_capacity(capacity),
            tracking: TrackingAccumulator::default(),
            estimated_tracking: TrackingAccumulator::default(),
            estimation_error: TrackingAccumulator::default(),
            has_truth: false,
            commanded: Extremes::default(),
            applied: Extremes::default(),
            measured: Extremes::default(),
            limit_violations: 0,
            max_wrench_error: 0.0,
        }
    }

    /// The summary of the run so far: these statistics with the runner's trip, timing and
    /// limits, and the records and log of the run.
    pub fn summary<const N: usize>(
        &self,
        runner: &Runner<N, M>,
        controller: &'static str,
        wall_time: f64,
        records: Vec<Record<N, M>>,
        log_path: Option<PathBuf>,
        dropped_records: u64,
    ) -> RunSummary<N, M> {
        let ticks = runner.ticks();
        let robot = runner.robot();
        RunSummary {
            controller,
            simulated_time: ticks.saturating_sub(1) as f64 * runner.period(),
            wall_time,
            ticks,
            controller_steps: self.controller_steps,
            trip: runner.supervisor().trip(),
            tracking: self.has_truth.then(|| self.tracking.stats()),
            estimated_tracking: self.estimated_tracking.stats(),
            estimation_error: self.has_truth.then(|| self.estimation_error.stats()),
            commanded_tension: self.commanded,
            applied_tension: self.applied,
            measured_tension: self.measured,
            limit_violations: self.limit_violations,
            max_wrench_error: self.max_wrench_error,
            tension_limits: (*robot.tension_min(), *robot.tension_max()),
            controller_time: ControllerTimeStats::from_samples(&self.controller_times),
            timing: runner.timing(),
            records,
            log_path,
            dropped_records,
        }
    }
}

impl<const N: usize, const M: usize> Observer<N, M> for Statistics<M> {
    fn observe(&mut self, tick: &Tick<N, M>) {
        let r = &tick.record;
        if let Some(step) = tick.control {
            if let Some(elapsed) = step.elapsed() {
                self.controller_steps += 1;
                if self.controller_times.len() < self.controller_times.capacity() {
                    self.controller_times.push(elapsed);
                }
            }
            if let ControlStep::Command { tensions, wrench_error, check, .. } = step {
                self.commanded.add_all(&tensions);
                if wrench_error.is_finite() {
                    self.max_wrench_error = self.max_wrench_error.max(wrench_error);
                }
                self.limit_violations += check.violated_limits() as u64;
            }
        }
        self.estimated_tracking.add(r.estimated_translation_error, r.estimated_orientation_error);
        if let Some((translation, orientation)) = tick.estimation_error {
            self.has_truth = true;
            self.tracking.add(r.translation_error, r.orientation_error);
            self.estimation_error.add(translation, orientation);
        }
        self.applied.add_all(&r.desired_tensions);
        for i in 0..M {
            if tick.tension_valid[i] {
                self.measured.add(r.measured_tensions[i]);
            }
        }
    }
}
