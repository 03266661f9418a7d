//! The redundancy-resolution MPC of Santos, Chemori and Gouttefarde (ICRA 2020) for
//! cable-driven parallel robots, and the classical computed-torque baseline it is compared to.
//!
//! The MPC ([`Mpc`]) chooses the cable tensions directly: at each sampling instant it freezes
//! the dynamics at the measured state, predicts `hp` states ahead with `hc` free tension
//! vectors, and solves a box QP whose bounds are the tension limits. Tension distribution is
//! part of the optimisation, so the command is always within the limits, even when the
//! reference leaves the wrench-feasible workspace. The formulation is [docs/mpc.md](https://github.com/cdpr-rs/cdpr/blob/main/docs/mpc.md):
//! [`prediction`] holds the discretisation and the closed form of `Y = D y + E U + F`,
//! [`condense`] the construction of `Hc` and `d` and its flop count, [`settings`] the
//! parameters (paper values by default).
//!
//! ```
//! use cdpr_kinematics::trajectory::TrajectorySample;
//! use cdpr_mpc::{Controller, ControllerInput, Mpc};
//! use nalgebra::SVector;
//!
//! let mut mpc = Mpc::hrpcable()?; // paper settings, dt = 10 ms, limits [100, 400] N
//! let pose = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
//! let hold = TrajectorySample { time: 0.0, pose, twist: SVector::zeros(), twist_rate: SVector::zeros() };
//! let reference = vec![hold; mpc.reference_len()];
//! let input = ControllerInput {
//!     time: 0.0,
//!     pose,
//!     twist: SVector::zeros(),
//!     reference: &reference,
//!     measured_tensions: SVector::repeat(150.0),
//! };
//! let out = mpc.step(&input)?;
//! assert!(out.tensions.iter().all(|&t| (100.0..=400.0).contains(&t)));
//! // The first command moves smoothly from the measured tensions towards a distribution
//! // that holds the platform against gravity.
//! assert!(out.predicted_twist.norm() < 0.05);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The baseline ([`ComputedTorque`], module [`baseline`]) is a computed-torque PID in
//! operational space followed by a tension distribution method of `cdpr-kinematics`; it
//! reports per step whether the wrench it asked for was feasible and `|W tau - w_d|`.
//!
//! Every step is allocation-free after construction. The crate README has the flop counts
//! and a timing table over the horizons.
//!
//! # Features
//!
//! * `std` (default): the standard library.
//! * `presets` (default; implies `std`): the `Mpc::hrpcable()` shortcut, which reads
//!   cdpr-model's HRPCable preset (cdpr-model's `formats`: toml).
//!
//! With `default-features = false` the crate builds for `no_std` targets (with `alloc`,
//! used at construction only).
#![no_std]
#![forbid(unsafe_code)]

extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

pub mod baseline;
pub mod condense;
pub mod mpc;
pub mod prediction;
pub mod settings;

pub use baseline::{BaselineReport, ComputedTorque, ComputedTorqueSettings, LimitHandling};
/// The controller interface, defined in `cdpr-kinematics` (re-exported for convenience).
pub use cdpr_kinematics::control::{
    ControlError, Controller, ControllerInput, ControllerOutput, SolveStatus,
};
pub use mpc::{Mpc, MpcDiagnostics, PredictedTrajectory};
pub use settings::{LimitProblem, MpcSettings, PreviousTensions, SettingsError, StateWeights};

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
