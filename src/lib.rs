//! `cdpr`: cable-driven parallel robots in Rust.
//!
//! This facade re-exports the member crates under short names, so that one dependency
//! gives the whole stack. Each crate can also be used on its own.
//!
//! | module | crate | what |
//! |---|---|---|
//! | [`model`] | `cdpr-model` | robots, poses, wrench matrix, dynamics, model files |
//! | [`kinematics`] | `cdpr-kinematics` | IK/FK, trajectories, tension distribution, workspace |
//! | [`qp`] | `cdpr-qp` | exact dense QP solvers |
//! | [`mpc`] | `cdpr-mpc` | the paper's MPC and classical baselines |
//! | [`hw`] | `cdpr-hw` | hardware traits, tension loop, estimator, runner, supervisor |
//! | [`sim`] | `cdpr-sim` | simulated plant, faults, replay, scenarios, experiments |
//! | [`plot`] | this crate | every SVG figure: workspace sections, runs' time series and paths |
//!
//! ```
//! let robot = cdpr::model::presets::hrpcable();
//! assert_eq!((robot.dof(), robot.cable_count()), (6, 8));
//! ```
#![forbid(unsafe_code)]

pub mod experiments;
pub mod plot;

pub use cdpr_hw as hw;
pub use cdpr_kinematics as kinematics;
pub use cdpr_model as model;
pub use cdpr_mpc as mpc;
pub use cdpr_qp as qp;
pub use cdpr_sim as sim;
