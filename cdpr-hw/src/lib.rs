//! What runs on a real cable robot: drive, sensor and clock traits shaped after CiA-402
//! (cyclic synchronous velocity) with its state machine, limit decorators, the inner
//! tension loop of Santos, Chemori and Gouttefarde (ICRA 2020, section III-B), the pose
//! estimator (forward kinematics from the encoders), the safety supervisor, and the
//! multi-rate real-time runner whose ticks go to observers (statistics, records, a CSV
//! log written on its own thread).
//!
//! The runner drives anything implementing [`Backend`] ([`WinchDrives`] +
//! [`TensionSensors`]) with any outer controller implementing
//! [`cdpr_kinematics::control::Controller`] (the MPC or the baselines of `cdpr-mpc`, or
//! [`ConstantTensions`]). The simulated plant that implements the same traits, and the
//! simulator's ground truth, live in `cdpr-sim`.
//!
//! ```
//! use cdpr_hw::{TensionLoop, TensionLoopSettings};
//! use cdpr_model::presets;
//! use nalgebra::{SMatrix, SVector};
//!
//! # fn main() -> Result<(), cdpr_hw::HwError> {
//! // The inner loop of an 8-cable, 6-DOF robot: PI on the tension error, at 1 kHz.
//! let model = presets::hrpcable();
//! let mut tension = TensionLoop::<6, 8>::new(&TensionLoopSettings::default(), &model.winch)?;
//! let desired = SVector::<f64, 8>::repeat(150.0);
//! let measured = SVector::<f64, 8>::repeat(140.0);
//! let w = SMatrix::<f64, 6, 8>::zeros(); // no feedforward without motion
//! let speeds = tension.update(&desired, &measured, &w, &SVector::zeros());
//! // Every winch winds in (q > 0 raises the tension of a taut cable).
//! assert!(speeds.iter().all(|&v| v > 0.0));
//! # Ok(())
//! # }
//! ```
//!
//! Modules: [`hardware`] (traits, CiA-402 mapping, clocks), [`limits`] (decorators),
//! [`tension`] (the PI loop and its tuning), [`estimator`] (FK from the encoders),
//! [`supervisor`] (checks, the monitoring of the stop), [`safe_stop`] (the stop after a trip), [`runner`] (the loop and its ticks),
//! [`observe`] (statistics, records, the threaded CSV log), [`log`] (records and the CSV
//! format), [`mod@run`] (a whole run on a machine), [`controllers`] (a constant-tension
//! controller for bring-up).
#![forbid(unsafe_code)]

pub mod controllers;
pub mod error;
pub mod estimator;
pub mod hardware;
pub mod limits;
pub mod log;
pub mod observe;
pub mod run;
pub mod runner;
pub mod safe_stop;
pub mod supervisor;
pub mod tension;

pub use controllers::ConstantTensions;
pub use error::{HwError, Result};
pub use estimator::{Estimate, EstimatorSettings, PoseEstimator};
pub use hardware::{
    AxisState, Backend, Clock, DriveFault, DriveFeedback, ManualClock, MonotonicClock,
    TensionReading, TensionSensors, WinchDrives,
};
pub use limits::{AccelerationLimiter, VelocityLimiter};
pub use log::{CsvLog, Record};
pub use observe::{
    Backpressure, CONTROLLER_TIMES, ControllerTimeStats, CsvFinished, CsvObserver, Extremes,
    Observer, RECORDER_BYTES, Recorder, RunSummary, Statistics, TrackingStats,
};
pub use run::{Observers, RunSettings, run};
pub use runner::{
    CommandCheck, ControlStep, RunMode, Runner, RunnerSettings, Tick, TimingStats, pose_error,
};
pub use safe_stop::{SafeStop, SafeStopSettings, StopMode};
pub use supervisor::{Signal, Supervisor, SupervisorSettings, Trip, TripReason};
pub use tension::{TensionLoop, TensionLoopSettings};
