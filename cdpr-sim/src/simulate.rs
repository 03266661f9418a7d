//! Simulated runs: a [`SimulationSettings`] (the plant with its events and faults, the
//! runner's settings, the duration, the log) run by [`simulate`] in one call.
//!
//! [`simulate`] composes what a run on a machine has ([`cdpr_hw::run()`]: the runner and
//! the observers of the summary) with what only a simulation has: the plant behind the
//! limit decorators, the injected controller stalls ([`StallingController`]) and the true
//! state filled into every tick before the observers see it ([`run_with_truth`]).

use cdpr_hw::error::positive;
use cdpr_hw::{
    AccelerationLimiter, Backend, Clock, ManualClock, MonotonicClock, Observer, Observers,
    RunSummary, Runner, RunnerSettings, VelocityLimiter,
};
use cdpr_kinematics::control::Controller;
use cdpr_kinematics::trajectory::Reference;
use cdpr_model::{Robot, RobotModel};
use nalgebra::SVector;
use std::path::PathBuf;

use crate::error::{Result, SimError};
use crate::plant::{PlantSettings, SimPlant};
use crate::stall::StallingController;
use crate::truth::TruthSource;

/// How the controller's compute time is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Timing {
    /// With the wall clock ([`MonotonicClock`]).
    #[default]
    Wall,
    /// Not at all ([`ManualClock`]: every time is 0), so that logs are byte-identical
    /// between runs of the same seed.
    Deterministic,
}

/// A complete simulated run: plant (with events and faults), runner settings, duration,
/// logging.
///
/// ```
/// use cdpr_sim::{PlantSettings, SimulationSettings, Timing};
/// use nalgebra::SVector;
///
/// let start = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
/// let plant = PlantSettings::<6, 8>::new(cdpr_model::presets::hrpcable(), start);
/// let run = SimulationSettings::new(plant, 2.0).timing(Timing::Deterministic).keep_records(false);
/// assert_eq!((run.duration, run.keep_records), (2.0, false));
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SimulationSettings<const N: usize, const M: usize> {
    /// The plant (the truth), its start pose, events, faults and seed.
    pub plant: PlantSettings<N, M>,
    /// Runner settings (tension loop, estimator, supervisor, mode, log decimation).
    pub runner: RunnerSettings,
    /// The nominal model for estimation and feedforward; `None` uses the plant's (before
    /// any payload).
    pub nominal_model: Option<RobotModel>,
    /// Run time (s).
    pub duration: f64,
    /// Where to write the CSV log, if anywhere.
    pub log_path: Option<PathBuf>,
    /// Keep the records in [`RunSummary::records`] (default true).
    pub keep_records: bool,
    /// Stop at the first trip (default false: hold until the end, logging the safe state).
    pub stop_on_trip: bool,
    /// How the controller is timed.
    pub timing: Timing,
    /// Acceleration limit of the command decorator (rad/s^2); `None` uses the plant's motor
    /// limit.
    pub command_acceleration_limit: Option<f64>,
}

impl<const N: usize, const M: usize> SimulationSettings<N, M> {
    /// A simulation of `duration` seconds on `plant` with default runner settings, timed
    /// by the wall clock, keeping its records, writing no log.
    pub fn new(plant: PlantSettings<N, M>, duration: f64) -> Self {
        SimulationSettings {
            plant,
            runner: RunnerSettings::default(),
            nominal_model: None,
            duration,
            log_path: None,
            keep_records: true,
            stop_on_trip: false,
            timing: Timing::Wall,
            command_acceleration_limit: None,
        }
    }
    /// Sets the runner's settings.
    pub fn runner(mut self, runner: RunnerSettings) -> Self {
        self.runner = runner;
        self
    }
    /// Sets the controller's model, when it differs from the plant's.
    pub fn nominal_model(mut self, model: RobotModel) -> Self {
        self.nominal_model = Some(model);
        self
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
    /// Sets how the controller is timed.
    pub fn timing(mut self, timing: Timing) -> Self {
        self.timing = timing;
        self
    }
    /// Sets the acceleration limit of the command decorator (rad/s^2).
    pub fn command_acceleration_limit(mut self, limit: f64) -> Self {
        self.command_acceleration_limit = Some(limit);
        self
    }
}

/// The simulated backend [`simulate`] uses: the plant behind the velocity and acceleration
/// decorators.
pub type SimBackend<const N: usize, const M: usize> =
    VelocityLimiter<AccelerationLimiter<SimPlant<N, M>, M>, M>;

/// Builds the decorated plant of a simulation.
pub fn sim_backend<const N: usize, const M: usize>(
    simulation: &SimulationSettings<N, M>,
) -> Result<SimBackend<N, M>> {
    let plant = SimPlant::new(&simulation.plant)?;
    let speed = simulation
        .runner
        .tension_loop
        .speed_limit
        .unwrap_or(plant.robot().model().winch.motor_speed_limit);
    let accel =
        simulation.command_acceleration_limit.unwrap_or(simulation.plant.motor.acceleration_limit);
    let period = 1.0 / positive("tension_loop.rate", simulation.runner.tension_loop.rate)?;
    Ok(VelocityLimiter::new(
        AccelerationLimiter::new(plant, SVector::repeat(accel), period)?,
        SVector::repeat(speed),
    )?)
}

/// [`Runner::run`] on a backend that knows the true state: each tick gets the true pose,
/// tensions and errors ([`cdpr_hw::Tick::set_truth`]) before `observer` sees it.
///
/// Fails with [`SimError::Diverged`] as soon as the backend reports a divergence
/// ([`TruthSource::divergence`]), with the supervisor's trip if one came before: that tick
/// is not observed, nothing after it runs. The
/// check runs at every tick, before and after a supervisor trip alike, so that a run
/// never goes on reporting the figures of a plant that blew up.
#[allow(clippy::too_many_arguments)]
pub fn run_with_truth<const N: usize, const M: usize, B, C, R, K, O>(
    runner: &mut Runner<N, M>,
    backend: &mut B,
    controller: &mut C,
    reference: &R,
    clock: &mut K,
    duration: f64,
    stop_on_trip: bool,
    observer: &mut O,
) -> Result<()>
where
    B: Backend<N, M> + TruthSource<N, M>,
    C: Controller<N, M>,
    R: Reference<N>,
    K: Clock,
    O: Observer<N, M>,
{
    let ticks = runner.tick_count(duration);
    while runner.ticks() < ticks {
        let mut tick = runner.tick(backend, controller, reference, clock);
        if let Some(divergence) = backend.divergence() {
            return Err(SimError::Diverged { divergence, trip: runner.supervisor().trip() });
        }
        if let Some(truth) = backend.ground_truth() {
            tick.set_truth(runner.robot(), &truth.pose, &truth.tensions);
        }
        observer.observe(&tick);
        if stop_on_trip && runner.supervisor().is_tripped() {
            break;
        }
    }
    Ok(())
}

/// Runs a simulation in one call: builds the plant and the decorators, the runner for the
/// nominal model, the controller's stalls, homes the estimator at the start pose, runs
/// `controller` against `reference` for the simulation's duration, writes the CSV log, and
/// returns the summary with the logged series. A plant that diverges ends the run with
/// [`SimError::Diverged`] (the time, the quantity, its value and the bound).
pub fn simulate<const N: usize, const M: usize, C, R>(
    simulation: &SimulationSettings<N, M>,
    reference: &R,
    controller: &mut C,
) -> Result<RunSummary<N, M>>
where
    C: Controller<N, M>,
    R: Reference<N>,
{
    let mut backend = sim_backend(simulation)?;
    let nominal = Robot::<N, M>::new(
        simulation.nominal_model.clone().unwrap_or_else(|| simulation.plant.model.clone()),
    )?;
    let mut controller = StallingController::new(controller, &simulation.plant.faults);
    let mut runner = Runner::new(
        nominal,
        simulation.runner.clone(),
        controller.period(),
        controller.reference_len(),
    )?;
    let mut observers = Observers::new(
        &runner,
        simulation.duration,
        simulation.keep_records,
        simulation.log_path.as_deref(),
    )?;
    let start = &simulation.plant.start_pose;
    let (duration, stop) = (simulation.duration, simulation.stop_on_trip);
    let wall = std::time::Instant::now();
    match simulation.timing {
        Timing::Wall => {
            let mut clock = MonotonicClock::new();
            runner.start(&mut backend, &mut clock, start)?;
            run_with_truth(
                &mut runner,
                &mut backend,
                &mut controller,
                reference,
                &mut clock,
                duration,
                stop,
                &mut observers,
            )?;
        }
        Timing::Deterministic => {
            let mut clock = ManualClock::new();
            runner.start(&mut backend, &mut clock, start)?;
            run_with_truth(
                &mut runner,
                &mut backend,
                &mut controller,
                reference,
                &mut clock,
                duration,
                stop,
                &mut observers,
            )?;
        }
    }
    let wall_time = wall.elapsed().as_secs_f64();
    Ok(observers.finish(&runner, controller.name(), wall_time)?)
}
