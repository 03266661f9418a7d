//! `cdpr`: cable-driven parallel robots in Rust.
//!
//! This facade re-exports the member crates under short names, so that one dependency
//! gives the whole stack, and holds what spans several of them: the SVG figures
//! (`plot`), the `cdpr` command line (`cli`) and the glue of the
//! paper's experiments (`experiments`). Each crate can also be used on
//! its own.
//!
//! | module | crate | what | feature |
//! |---|---|---|---|
//! | [`model`] | `cdpr-model` | robots, poses, wrench matrix, dynamics, model files | |
//! | [`kinematics`] | `cdpr-kinematics` | IK/FK, trajectories, tension distribution, workspace | |
//! | [`qp`] | `cdpr-qp` | exact dense QP solvers | |
//! | [`mpc`] | `cdpr-mpc` | the paper's MPC and classical baselines | |
//! | `hw` | `cdpr-hw` | hardware traits, tension loop, estimator, runner, supervisor | `std` |
//! | `sim` | `cdpr-sim` | simulated plant, faults, replay, scenarios, experiments | `std` |
//! | `plot` | this crate | workspace sections, time series and path figures (SVG) | `plot` |
//! | `cli`, `experiments` | this crate | the `cdpr` commands, the experiments' files and table | `cli` |
//!
//! ```
//! # #[cfg(feature = "formats")] {
//! let robot = cdpr::model::presets::hrpcable();
//! assert_eq!((robot.dof(), robot.cable_count()), (6, 8));
//! # }
//! ```
//!
//! # Features
//!
//! * `std`: the standard library in every crate, and the crates that need it, `hw` and
//!   `sim`.
//! * `serde`: `Serialize`/`Deserialize` for the model types (works without `std`).
//! * `formats` (implies `std`, `serde`): robot model files and the presets
//!   (`model::io`, `model::presets`), scenario files, `mpc::Mpc::hrpcable()`; toml,
//!   serde_json, roxmltree and urdf-rs.
//! * `parallel` (implies `std`): workspace grids on rayon's thread pool.
//! * `plot` (implies `std`): the SVG figures, with plotters.
//! * `cli` (default; implies all of the above): the `cdpr` binary, `cli` and `experiments`; clap and serde_json.
//!
//! A library that depends on `cdpr` with `default-features = false` gets the `no_std`
//! (+ `alloc`) core of `model`, `kinematics`, `qp` and `mpc`, and no clap, plotters or
//! toml; it adds what it needs, e.g. `features = ["formats", "parallel"]`.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

#[cfg(feature = "cli")]
pub mod cli;
#[cfg(feature = "cli")]
pub mod experiments;
#[cfg(feature = "plot")]
pub mod plot;

#[cfg(feature = "std")]
pub use cdpr_hw as hw;
pub use cdpr_kinematics as kinematics;
pub use cdpr_model as model;
pub use cdpr_mpc as mpc;
pub use cdpr_qp as qp;
#[cfg(feature = "std")]
pub use cdpr_sim as sim;
