//! Simulated runs: a [`Simulation`] (the plant with its events and faults, the runner's
//! settings, the duration, the log) run by [`simulate`] in one call.

use cdpr_hw::error::positive;
use cdpr_hw::{
    AccelerationLimiter, ManualClock, MonotonicClock, RunSummary, Runner, RunnerConfig,
    VelocityLimiter,
};
use cdpr_kinematics::control::Controller;
use cdpr_kinematics::trajectory::Reference;
use cdpr_model::{Robot, RobotModel};
use nalgebra::SVector;
use std::path::PathBuf;

use crate::error::Result;
use crate::plant::{Fault, PlantConfig, SimPlant};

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
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation<const N: usize, const M: usize> {
    /// The plant (the truth), its start pose, events, faults and seed.
    pub plant: PlantConfig<N, M>,
    /// Runner settings (tension loop, estimator, supervisor, mode, log decimation).
    pub runner: RunnerConfig,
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

impl<const N: usize, const M: usize> Simulation<N, M> {
    /// A simulation of `duration` seconds on `plant` with default runner settings.
    pub fn new(plant: PlantConfig<N, M>, duration: f64) -> Self {
        Simulation {
            plant,
            runner: RunnerConfig::default(),
            nominal_model: None,
            duration,
            log_path: None,
            keep_records: true,
            stop_on_trip: false,
            timing: Timing::Wall,
            command_acceleration_limit: None,
        }
    }
}

/// The simulated backend [`simulate`] uses: the plant behind the velocity and acceleration
/// decorators.
pub type SimBackend<const N: usize, const M: usize> =
    VelocityLimiter<AccelerationLimiter<SimPlant<N, M>, M>, M>;

/// Builds the decorated plant of a simulation.
pub fn sim_backend<const N: usize, const M: usize>(
    simulation: &Simulation<N, M>,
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
    VelocityLimiter::new(
        AccelerationLimiter::new(plant, SVector::repeat(accel), period)?,
        SVector::repeat(speed),
    )
}

/// Runs a simulation in one call: builds the plant and the decorators, the runner for the
/// nominal model, homes the estimator at the start pose, runs `controller` against
/// `reference` for the simulation's duration, writes the CSV log, and returns the summary
/// with the logged series.
pub fn simulate<const N: usize, const M: usize, C, R>(
    simulation: &Simulation<N, M>,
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
    let mut runner = Runner::new(
        nominal,
        simulation.runner.clone(),
        controller.period(),
        controller.reference_len(),
        simulation.duration,
    )?;
    runner.keep_records(simulation.keep_records);
    runner.inject_controller_stalls(&controller_stalls(&simulation.plant.faults));
    if let Some(path) = &simulation.log_path {
        runner.log_to_csv(path)?;
    }
    let wall = std::time::Instant::now();
    match simulation.timing {
        Timing::Wall => {
            let mut clock = MonotonicClock::new();
            runner.start(&mut backend, &mut clock, &simulation.plant.start_pose)?;
            runner.run(
                &mut backend,
                controller,
                reference,
                &mut clock,
                simulation.duration,
                simulation.stop_on_trip,
            );
        }
        Timing::Deterministic => {
            let mut clock = ManualClock::new();
            runner.start(&mut backend, &mut clock, &simulation.plant.start_pose)?;
            runner.run(
                &mut backend,
                controller,
                reference,
                &mut clock,
                simulation.duration,
                simulation.stop_on_trip,
            );
        }
    }
    let wall_time = wall.elapsed().as_secs_f64();
    runner.finish(controller.name(), wall_time)
}

/// The `[start, end)` intervals of the simulation's controller stalls.
pub fn controller_stalls(faults: &[Fault]) -> Vec<(f64, f64)> {
    faults
        .iter()
        .filter_map(|f| match *f {
            Fault::ControllerStall { time, duration } => Some((time, time + duration)),
            _ => None,
        })
        .collect()
}
