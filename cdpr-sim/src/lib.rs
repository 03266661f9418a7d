//! The simulator of cable-driven parallel robots: a plant behind the hardware traits of
//! `cdpr-hw` (rigid platform, elastic unilateral cables, velocity-controlled winches,
//! noisy load pins, quantised encoders), events and fault injection, the ground truth
//! that only a simulation has, a replay backend for recorded logs, scenario files, and
//! the experiments of Santos, Chemori and Gouttefarde (ICRA 2020) run with any controller
//! of `cdpr-mpc`.
//!
//! The real-time runner of `cdpr-hw` drives the simulated plant exactly as it drives real
//! drives; [`simulate()`] runs a whole [`SimulationSettings`] in one call:
//!
//! ```
//! use cdpr_hw::ConstantTensions;
//! use cdpr_kinematics::trajectory::{Reference, TrajectorySample};
//! use cdpr_model::{presets, Robot};
//! use cdpr_sim::{PlantSettings, SimulationSettings, resting_tensions, simulate};
//! use nalgebra::SVector;
//!
//! /// Hold one pose.
//! struct Hover(SVector<f64, 6>);
//! impl Reference<6> for Hover {
//!     fn sample(&self, time: f64) -> TrajectorySample<6> {
//!         TrajectorySample { time, pose: self.0, twist: SVector::zeros(), twist_rate: SVector::zeros() }
//!     }
//!     fn duration(&self) -> f64 { 0.0 }
//! }
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let model = presets::hrpcable();
//! let start = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
//! let robot = Robot::<6, 8>::new(model.clone())?;
//! let hold = resting_tensions(&robot, &start)?;
//! let mut controller = ConstantTensions::new(hold, 0.01);
//! let simulation = SimulationSettings::new(PlantSettings::new(model, start), 0.2);
//! let summary = simulate(&simulation, &Hover(start), &mut controller)?;
//! assert!(summary.trip.is_none());
//! assert!(summary.tracking.unwrap().max_translation < 1e-3); // holds within 1 mm
//! assert_eq!(summary.records.len(), 201); // one record per 1 kHz tick
//! # Ok(())
//! # }
//! ```
//!
//! Modules: [`plant`] (the simulator, events, faults, integrator), [`truth`] (the true
//! state and the backends that know it), [`stall`] (injected controller stalls),
//! [`replay`] (a recorded log as a backend), [`simulate`](mod@simulate) (a run in one
//! call), [`scenario`] (the scenario files and the paper's experiments), [`demo`] (a demo
//! scenario for any robot, from its model), [`experiments`]
//! (a scenario run with a controller, and its report). The sensor noise comes from
//! [`Rng`] (`cdpr-rng`), seeded per run.
//!
//! # Features
//!
//! * `std` (default): always on in practice (files, clocks, threads); it exists so that
//!   dependants can name it as for the other crates.
//! * `formats` (default): scenario files (`Scenario::load`, file paths in
//!   `Scenario::from_spec`; toml). Without it the built-in scenarios and scenarios built
//!   in code still run.
#![forbid(unsafe_code)]

pub mod demo;
pub mod error;
pub mod experiments;
pub mod plant;
pub mod replay;
pub mod scenario;
pub mod simulate;
pub mod stall;
pub mod truth;

pub use cdpr_rng::Rng;
pub use error::{DivergedQuantity, Divergence, LogError, Result, SimError};
pub use plant::{
    EncoderSettings, Fault, LoadPinSettings, MotorSettings, Payload, PlantEvent, PlantSettings,
    SimPlant, resting_tensions, stable_step_bound,
};
pub use replay::{ReplayBackend, ReplayFrame};
pub use scenario::{LimitsSource, Scenario};
pub use simulate::{SimBackend, SimulationSettings, Timing, run_with_truth, sim_backend, simulate};
pub use stall::StallingController;
pub use truth::{GroundTruth, TruthSource};
