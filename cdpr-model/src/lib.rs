//! Models of cable-driven parallel robots: poses, the wrench matrix, platform dynamics and
//! model files.
//!
//! A robot is described by a [`RobotModel`] (cables, winch, cable material, platform),
//! which files are read into and which is validated once. The math runs on a
//! [`GenericRobot<N, M>`](GenericRobot) built from it: n = `N` degrees of freedom fixed at
//! compile time, m cables counted by the nalgebra dimension `M`:
//!
//! * [`Robot<N, M>`](Robot) (`M = Const<m>`): m fixed at compile time, nalgebra's
//!   fixed-size types, no allocation: the per-tick path of controllers and simulators;
//! * [`DynRobot<N>`](DynRobot) (`M = Dyn`): m read from the model, per-cable data on the
//!   heap: for tools that load robots of any size.
//!
//! Generic code over both states one bound, `where DefaultAllocator: CableAllocator<N, M>`
//! ([`CableAllocator`]). Conventions ([docs/conventions.md](https://github.com/cdpr-rs/cdpr/blob/main/docs/conventions.md)): `R = Rx Ry Rz`, `u_i` points from
//! the platform towards the base, `f = W tau`, `W tau + w_e = 0`.
//!
//! ```
//! use cdpr_model::{presets, Robot};
//! use nalgebra::SVector;
//!
//! # fn main() -> Result<(), cdpr_model::ModelError> {
//! let robot = Robot::<6, 8>::new(presets::hrpcable())?;
//! let x = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
//! let w = robot.wrench_matrix(&x); // 6 x 8
//! let g = robot.gravity_wrench(&x); // [0, 0, -m g, 0, 0, 0]
//! assert!((g[2] + 23.0305 * 9.81).abs() < 1e-9);
//! assert!((w.column(0).fixed_rows::<3>(0).norm() - 1.0).abs() < 1e-12);
//! # Ok(())
//! # }
//! ```
//!
//! Robots whose sizes are only known when a file is read take the dynamic path,
//! [`with_dyn_robot!`], which dispatches on n alone (3 or 6) and accepts any m:
//!
//! ```
//! use cdpr_model::{presets, with_dyn_robot};
//!
//! # fn main() -> Result<(), cdpr_model::ModelError> {
//! let mut model = presets::hrpcable();
//! model.cables.extend_from_within(..); // 16 cables
//! let rank = with_dyn_robot!(model, robot => {
//!     let w = robot.wrench_matrix(&nalgebra::SVector::zeros()); // 6 x 16, on the heap
//!     w.rank(1e-9)
//! })?;
//! assert_eq!(rank, 6);
//! # Ok(())
//! # }
//! ```
//!
//! Code that must stay allocation-free (controllers, the simulator) is compiled for a list
//! of fixed sizes instead: see [`dispatch`] ([`FixedSizes`], [`fixed_sizes!`],
//! [`StandardSizes`]).
//!
//! # Features
//!
//! * `std` (default): the standard library (`std::error::Error` for [`ModelError`]).
//! * `serde`: `Serialize`/`Deserialize` and the native file schema ([`format`]); works
//!   without `std`.
//! * `formats` (default; implies `std` and `serde`): the model files ([`io`]: native
//!   TOML/JSON, URDF, WireX, CASPR, OCDPR JSON; toml, serde_json, roxmltree, urdf-rs) and the
//!   [`presets`], which are TOML files compiled into the crate.
//!
//! With `default-features = false` the geometry and dynamics build for `no_std` targets
//! with `alloc` (nalgebra with `libm`).
#![no_std]
#![forbid(unsafe_code)]

extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

pub mod dispatch;
pub mod error;
#[cfg(feature = "std")]
pub mod geometry;
pub mod model;
pub mod pattern;
pub mod pose;
pub mod robot;
pub mod shape;

#[cfg(feature = "serde")]
pub mod format;
#[cfg(feature = "formats")]
pub mod io;
#[cfg(feature = "std")]
pub mod limits;
#[cfg(feature = "formats")]
pub mod presets;

pub use dispatch::{FixedSizeVisitor, FixedSizes, StandardSizes, Visit};
pub use error::{ErrorKind, ModelError, Result, SingularityError};
pub use model::{
    Cable, CableProperties, DefaultedField, ImportNote, Platform, Pulley, RobotModel,
    STANDARD_GRAVITY, Winch,
};
pub use pattern::MotionPattern;
pub use robot::{
    CableAllocator, CablePoints, CableVector, DynRobot, DynamicsTerms, GenericRobot, PlatformFrame,
    Robot, Robot3, SpatialRobot, WrenchMatrix, solve_spd,
};
pub use shape::{Shape, ShapeProblem};

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

#[doc(hidden)]
pub mod __private {
    pub use alloc::string::String;
    pub use alloc::vec::Vec;
}
