//! A whole run on a machine: the runner with the observers behind a [`RunSummary`].
//!
//! [`run()`] homes, runs the loop and returns the summary, with the statistics, the
//! records in memory and the CSV log ([`Observers`]) that `cdpr_sim::simulate` uses too.

use std::path::{Path, PathBuf};

use cdpr_kinematics::control::Controller;
use cdpr_kinematics::trajectory::Reference;
use nalgebra::SVector;

use crate::error::{Result, non_negative};
use crate::hardware::{Backend, Clock};
use crate::observe::{Backpressure, CsvObserver, Observer, Recorder, RunSummary, Statistics};
use crate::runner::{Runner, Tick};

/// What a run does besides the loop: how long, what it keeps and logs, whether a trip
/// ends it.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct RunSettings {
    /// Run time (s).
    pub duration: f64,
    /// Where to write the CSV log, if anywhere.
    pub log_path: Option<PathBuf>,
    /// Keep the records in [`RunSummary::records`] (default true).
    pub keep_records: bool,
    /// Stop at the first trip (default false: hold until the end, logging the safe state).
    pub stop_on_trip: bool,
}

impl RunSettings {
    /// A run of `duration` seconds that keeps its records, writes no log and holds the
    /// safe state after a trip until the end.
    pub fn new(duration: f64) -> Self {
        RunSettings { duration, log_path: None, keep_records: true, stop_on_trip: false }
    }
    /// Writes the CSV log to `path`.
    pub fn log_path(mut self, path: impl Into<PathBuf>) -> Self {
        self.log_path = Some(path.into());
        self
    }
    /// Whether to keep the records in memory.
    pub fn keep_records(mut self, keep: bool) -> Self {
        self.keep_records = keep;
        self
    }
    /// Whether the first trip ends the run.
    pub fn stop_on_trip(mut self, stop: bool) -> Self {
        self.stop_on_trip = stop;
        self
    }
}

/// The observers of a [`RunSummary`]: statistics, the records in memory (optional), the
/// CSV log (optional; it waits for its writer in simulation and drops records rather than
/// block in real time).
#[derive(Debug)]
pub struct Observers<const N: usize, const M: usize> {
    /// The figures of the summary.
    pub statistics: Statistics<M>,
    /// The records kept in memory.
    pub recorder: Option<Recorder<N, M>>,
    /// The CSV log.
    pub csv: Option<CsvObserver<N, M>>,
    log_path: Option<PathBuf>,
}

impl<const N: usize, const M: usize> Observers<N, M> {
    /// Observers for a run of `duration` seconds with `runner`, keeping the records when
    /// `keep_records`, logging to `log_path` when given. Fails naming a negative duration,
    /// or when the log cannot be created.
    pub fn new(
        runner: &Runner<N, M>,
        duration: f64,
        keep_records: bool,
        log_path: Option<&Path>,
    ) -> Result<Self> {
        let duration = non_negative("duration", duration)?;
        let csv = log_path
            .map(|path| {
                let backpressure = Backpressure::for_mode(runner.settings().mode);
                CsvObserver::create(path, runner.robot().motion_pattern(), backpressure)
            })
            .transpose()?;
        Ok(Observers {
            statistics: Statistics::for_run(runner, duration),
            recorder: keep_records.then(|| Recorder::for_run(runner, duration)),
            csv,
            log_path: log_path.map(Path::to_path_buf),
        })
    }

    /// Flushes the log and returns the summary of the run `runner` made with `controller`.
    pub fn finish(
        self,
        runner: &Runner<N, M>,
        controller: &'static str,
        wall_time: f64,
    ) -> Result<RunSummary<N, M>> {
        let dropped = match self.csv {
            Some(csv) => csv.finish()?.dropped,
            None => 0,
        };
        let records = self.recorder.map(Recorder::into_records).unwrap_or_default();
        Ok(self.statistics.summary(runner, controller, wall_time, records, self.log_path, dropped))
    }
}

impl<const N: usize, const M: usize> Observer<N, M> for Observers<N, M> {
    fn observe(&mut self, tick: &Tick<N, M>) {
        self.statistics.observe(tick);
        self.recorder.observe(tick);
        self.csv.observe(tick);
    }
}

/// A run on a machine: enables the drives and homes the estimator at `home_pose`, runs
/// `controller` against `reference` for the settings' duration, and returns the summary.
/// Without a simulator there is no true state: the true pose and tensions are logged as
/// NaN and the summary has no true tracking.
pub fn run<const N: usize, const M: usize, B, C, R, K>(
    runner: &mut Runner<N, M>,
    backend: &mut B,
    controller: &mut C,
    reference: &R,
    clock: &mut K,
    home_pose: &SVector<f64, N>,
    settings: &RunSettings,
) -> Result<RunSummary<N, M>>
where
    B: Backend<N, M>,
    C: Controller<N, M>,
    R: Reference<N>,
    K: Clock,
{
    let mut observers = Observers::new(
        runner,
        settings.duration,
        settings.keep_records,
        settings.log_path.as_deref(),
    )?;
    let wall = std::time::Instant::now();
    runner.start(backend, clock, home_pose)?;
    runner.run(
        backend,
        controller,
        reference,
        clock,
        settings.duration,
        settings.stop_on_trip,
        &mut observers,
    );
    let wall_time = wall.elapsed().as_secs_f64();
    observers.finish(runner, controller.name(), wall_time)
}
