//! Kinematics, statics and workspace analysis of cable-driven parallel robots.
//!
//! Everything here works on a [`GenericRobot<N, M>`](cdpr_model::GenericRobot) from
//! `cdpr-model` (n = `N` degrees of freedom, the cables counted by the nalgebra dimension
//! `M`), in two instantiations of the same code: [`Robot<N, M>`](cdpr_model::Robot), whose
//! m is fixed at compile time and which allocates nothing per call, and
//! [`DynRobot<N>`](cdpr_model::DynRobot), whose m comes from the model file (any m >= n)
//! and which gives the same bits. Types that carry per-cable data are named in threes:
//! `Generic*` over `M: Dim` ([`GenericTensionDistribution`]), the old name for a fixed m
//! ([`TensionDistribution<N, M>`]) and `Dyn*` for a run-time one
//! ([`DynTensionDistribution<N>`]). Generic code states one bound,
//! `where DefaultAllocator: CableAllocator<N, M>` ([`cdpr_model::CableAllocator`]).
//!
//!
//! * [`ik`]: cable lengths, unit vectors and the wrench matrix W for the point-anchor and
//!   the pulley model ([`KinematicModel`]);
//! * [`diff`]: `ldot = -W^T t`, the Jacobian `J = -W^T T(psi)`, `Wdot` and cable
//!   accelerations for feedforward;
//! * [`fk`]: forward kinematics from lengths or motor angles (Gauss-Newton with QR steps
//!   and a Levenberg-Marquardt fallback), twist estimation;
//! * [`trajectory`]: quintic point-to-point moves, waypoint paths with dwells, sampling
//!   and the MPC reference window;
//! * [`control`]: the [`Controller`] interface that the MPC and the baselines implement
//!   and that the runner and the simulator drive;
//! * [`tension`]: tension distribution (closed form, improved closed form, QP, puncture,
//!   barycentric) through a reusable [`TensionDistribution`];
//! * [`equilibrium`]: the tensions that hold a pose ([`equilibrium_tensions`]) and steps
//!   of the internal force along the null space of W ([`null_space_step`]);
//! * `workspace` (feature `std`): workspace analysis.
//!
//! Conventions are those of [docs/conventions.md](https://github.com/cdpr-rs/cdpr/blob/main/docs/conventions.md): SI units, `R = Rx Ry Rz`, `u_i` from the
//! platform towards the base, `f = W tau`, static equilibrium `W tau + w = 0` with `w` the
//! external wrench (gravity included).
//!
//! ```
//! use cdpr_kinematics::{ForwardKinematics, KinematicModel, TdMethod, TensionDistribution};
//! use cdpr_kinematics::{cable_lengths, wrench_matrix};
//! use cdpr_model::{presets, Robot};
//! use nalgebra::SVector;
//!
//! # fn main() -> Result<(), cdpr_kinematics::KinematicsError> {
//! let robot = Robot::<6, 8>::new(presets::hrpcable())?;
//! let x = SVector::<f64, 6>::new(0.2, -0.1, 1.2, 0.0, 0.05, 0.0);
//!
//! // Inverse kinematics, and back with the forward kinematics.
//! let lengths = cable_lengths(&robot, KinematicModel::Point, &x)?;
//! let guess = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
//! let fk = ForwardKinematics::new(KinematicModel::Point).solve(&robot, &lengths, &guess)?;
//! assert!(fk.converged() && (fk.pose - x).amax() < 1e-7);
//!
//! // Tensions holding the platform against gravity within [100, 400] N.
//! let w = robot.gravity_wrench(&x);
//! let wm = wrench_matrix(&robot, KinematicModel::Point, &x)?;
//! let mut td = TensionDistribution::<6, 8>::new(TdMethod::ImprovedClosedForm)?;
//! let r = td.distribute(&w, &wm, robot.tension_min(), robot.tension_max())?;
//! assert!(r.feasible && (wm * r.tensions + w).norm() < 1e-6);
//! # Ok(())
//! # }
//! ```
//!
//! The same on a robot read from a file, whose cable count is only known at run time:
//!
//! ```
//! use cdpr_kinematics::{DynTensionDistribution, ForwardKinematics, KinematicModel, TdMethod};
//! use cdpr_kinematics::{cable_lengths, wrench_matrix};
//! use cdpr_model::{DynRobot, io, presets};
//! use nalgebra::SVector;
//!
//! # fn main() -> Result<(), cdpr_kinematics::KinematicsError> {
//! let model = io::from_toml_str(presets::HRPCABLE_TOML)?; // any file, any m
//! let robot = DynRobot::<6>::new(model)?;
//! let x = SVector::<f64, 6>::new(0.2, -0.1, 1.2, 0.0, 0.05, 0.0);
//! let lengths = cable_lengths(&robot, KinematicModel::Point, &x)?; // a DVector
//! let guess = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
//! let fk = ForwardKinematics::new(KinematicModel::Point).solve(&robot, &lengths, &guess)?;
//! assert!(fk.converged() && (fk.pose - x).amax() < 1e-7);
//! let w = robot.gravity_wrench(&x);
//! let wm = wrench_matrix(&robot, KinematicModel::Point, &x)?; // 6 x m
//! let mut td = DynTensionDistribution::<6>::for_robot(TdMethod::ImprovedClosedForm, &robot)?;
//! let r = td.distribute(&w, &wm, robot.tension_min(), robot.tension_max())?;
//! assert!(r.feasible && (&wm * &r.tensions + w).norm() < 1e-6);
//! # Ok(())
//! # }
//! ```
//!
//! # Features
//!
//! * `std` (default): the workspace analysis ([`workspace`]: interference checks with
//!   parry3d-f64, CSV output).
//! * `parallel` (default; implies `std`): workspace grids on rayon's thread pool; without
//!   it they are evaluated one pose after the other, with the same answers.
//!
//! With `default-features = false` the crate builds for `no_std` targets with `alloc`
//! (allocation happens only when paths and tension solvers are constructed). The crate
//! draws nothing: the SVG cross-sections of workspace maps are in the `cdpr` facade
//! (`cdpr::plot`).
#![no_std]
#![forbid(unsafe_code)]

extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

pub mod control;
pub mod diff;
pub mod equilibrium;
pub mod error;
pub mod fk;
pub mod ik;
mod linalg;
pub mod modes;
pub mod tension;
pub mod trajectory;
#[cfg(feature = "std")]
pub mod workspace;

/// The README's example, compiled and run as a doc test.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

pub use control::{ControlError, Controller, ControllerInput, ControllerOutput, SolveStatus};
pub use diff::{
    CableKinematics, DynCableKinematics, GenericCableKinematics, cable_accelerations,
    cable_kinematics, cable_velocities, length_jacobian, wrench_matrix_rate,
};
pub use equilibrium::{equilibrium_tensions, null_space_projector, null_space_step};
pub use error::{KinematicsError, Result};
pub use fk::{
    DynWinchCalibration, FkSettings, FkSolution, FkStatus, ForwardKinematics,
    GenericWinchCalibration, WinchCalibration, default_fk_starts, estimate_twist,
};
pub use ik::{
    CableGeometry, DynCableGeometry, GenericCableGeometry, KinematicModel, cable_geometry,
    cable_lengths, wrench_matrix,
};
pub use tension::{
    DynTdResult, DynTdSettings, DynTensionDistribution, GenericTdResult, GenericTdSettings,
    GenericTensionDistribution, TdMethod, TdResult, TdSettings, TdStatus, TensionDistribution,
    check_tension_limits, external_wrench,
};
pub use trajectory::{
    FixedStepSamples, PointToPoint, Reference, TrajectorySample, WaypointPath, WaypointPathBuilder,
    fixed_step_samples, reference_window,
};
