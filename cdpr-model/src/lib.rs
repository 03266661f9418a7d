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
//! ([`CableAllocator`]). Conventions (DESIGN section 2): `R = Rx Ry Rz`, `u_i` points from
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
//! Robots whose sizes are only known when a file is read go through [`with_robot!`],
//! which matches the model's `(n, m)` against the supported sizes and runs the same
//! generic code on the fixed-size robot.
//!
//! Features: `std` (default) adds the file formats ([`io`]) and the presets; `serde`
//! derives the native file schema. Without `std` the geometry and dynamics build for
//! `no_std` targets (nalgebra with `libm`).
#![no_std]
#![forbid(unsafe_code)]

extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

pub mod error;
pub mod model;
pub mod pattern;
pub mod pose;
pub mod robot;

#[cfg(feature = "serde")]
pub mod format;
#[cfg(feature = "std")]
pub mod io;
#[cfg(feature = "std")]
pub mod presets;

pub use error::{ErrorKind, ModelError, Result};
pub use model::{
    Cable, CableProperties, Platform, PlatformShape, Pulley, RobotModel, STANDARD_GRAVITY, Winch,
};
pub use pattern::MotionPattern;
pub use pose::{PlanarPose, PlanarTwist, SpatialPose, SpatialTwist};
pub use robot::{
    CableAllocator, CablePoints, CableVector, DynRobot, DynamicsTerms, GenericRobot, PlatformFrame,
    Robot, Robot3, SpatialRobot, WrenchMatrix, solve_spd,
};

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

#[doc(hidden)]
pub mod __private {
    pub use alloc::format;
}

/// The `(n, m)` pairs that [`with_robot!`] dispatches to.
#[rustfmt::skip]
pub const SUPPORTED_SIZES: &[(usize, usize)] = &[
    (3, 3), (3, 4), (3, 5), (3, 6), (3, 7), (3, 8),
    (6, 6), (6, 7), (6, 8), (6, 9), (6, 10), (6, 12),
];

/// Runs generic code on a [`RobotModel`] whose sizes are only known at run time.
///
/// `with_robot!(model, robot => expr)` builds `Robot::<N, M>` for the model's `(n, m)`
/// (one of [`SUPPORTED_SIZES`]) and evaluates `expr` with `robot` bound to it. It
/// evaluates to `Result<T, ModelError>` where `expr: T`.
///
/// ```
/// use cdpr_model::{presets, with_robot};
/// let lengths = with_robot!(presets::hrpcable(), robot => {
///     let x = nalgebra::SVector::zeros();
///     robot.lengths(&x).iter().copied().collect::<Vec<f64>>()
/// }).unwrap();
/// assert_eq!(lengths.len(), 8);
/// ```
#[macro_export]
macro_rules! with_robot {
    ($model:expr, $robot:ident => $body:expr) => {{
        let model: $crate::RobotModel = $model;
        match (model.dof(), model.cable_count()) {
            (3, 3) => $crate::with_robot!(@arm model, 3, 3, $robot, $body),
            (3, 4) => $crate::with_robot!(@arm model, 3, 4, $robot, $body),
            (3, 5) => $crate::with_robot!(@arm model, 3, 5, $robot, $body),
            (3, 6) => $crate::with_robot!(@arm model, 3, 6, $robot, $body),
            (3, 7) => $crate::with_robot!(@arm model, 3, 7, $robot, $body),
            (3, 8) => $crate::with_robot!(@arm model, 3, 8, $robot, $body),
            (6, 6) => $crate::with_robot!(@arm model, 6, 6, $robot, $body),
            (6, 7) => $crate::with_robot!(@arm model, 6, 7, $robot, $body),
            (6, 8) => $crate::with_robot!(@arm model, 6, 8, $robot, $body),
            (6, 9) => $crate::with_robot!(@arm model, 6, 9, $robot, $body),
            (6, 10) => $crate::with_robot!(@arm model, 6, 10, $robot, $body),
            (6, 12) => $crate::with_robot!(@arm model, 6, 12, $robot, $body),
            (n, m) => ::core::result::Result::Err(
                $crate::ModelError::new($crate::ErrorKind::Unsupported)
                    .with_field("cables")
                    .with_value(m as f64)
                    .with_detail($crate::__private::format!(
                        "no fixed-size robot for n = {n}, m = {m}; supported: {:?}",
                        $crate::SUPPORTED_SIZES
                    )),
            ),
        }
    }};
    (@arm $model:ident, $n:literal, $m:literal, $robot:ident, $body:expr) => {
        match $crate::Robot::<$n, $m>::new($model) {
            ::core::result::Result::Ok($robot) => ::core::result::Result::Ok($body),
            ::core::result::Result::Err(e) => ::core::result::Result::Err(e),
        }
    };
}
