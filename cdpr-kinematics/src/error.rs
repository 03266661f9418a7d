//! The crate's error type.
//!
//! Every variant names the cable, field or value at fault. Cables are reported counting
//! from 1 (as model files and papers do) and stored counting from 0.
//!
//! The conventions are those of `cdpr-qp`'s `QpError`: one `#[non_exhaustive]` enum; a
//! wrapped error comes through `#[from]` and is not printed again in the variant's own
//! message (`#[error(transparent)]` shows the inner message once and forwards its
//! source); and the failures of the per-tick functions (IK, W, FK, tension distribution,
//! twist estimation) carry `&'static str` names, indices and numbers, never a `String`
//! built for the occasion, so that failing allocates nothing.
//!
//! Answers such as "no feasible tensions" or "FK did not converge" are not errors: they
//! come back in the result's status.

use cdpr_model::{ModelError, SingularityError};
use cdpr_qp::QpError;

/// Errors of the kinematics, trajectory and tension-distribution functions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// A point-anchor cable of zero length: its direction is undefined.
    #[error("cable {}: zero length {value} m, its direction is undefined", .cable + 1)]
    ZeroLength {
        /// 0-based cable index.
        cable: usize,
        /// The length (m).
        value: f64,
    },
    /// The platform point lies on the swivel axis of the pulley (`rho` about 0), where the
    /// swivel angle is undefined.
    #[error("cable {}: platform point on the pulley's swivel axis (rho = {rho} m), the swivel angle is undefined", .cable + 1)]
    OnSwivelAxis {
        /// 0-based cable index.
        cable: usize,
        /// Distance of the platform point from the swivel axis (m).
        rho: f64,
    },
    /// The platform point is closer than `2 r_p` to the pulley centre (`BM < 2 r_p`).
    #[error("cable {}: platform point too close to the pulley, BM = {bm} m < 2 r_p = {} m", .cable + 1, 2.0 * .radius)]
    TooCloseToPulley {
        /// 0-based cable index.
        cable: usize,
        /// Distance from the platform point to the pulley centre (m).
        bm: f64,
        /// Pulley radius `r_p` (m).
        radius: f64,
    },
    /// The pulley model was asked for but the cable has no pulley in the model.
    #[error("cable {}: no pulley in the model; the pulley model needs one on every cable", .cable + 1)]
    MissingPulley {
        /// 0-based cable index.
        cable: usize,
    },
    /// A negative measured cable length.
    #[error("cable {}: negative length {value} m", .cable + 1)]
    NegativeLength {
        /// 0-based cable index.
        cable: usize,
        /// The length (m).
        value: f64,
    },
    /// A NaN or infinite input.
    #[error("`{field}[{index}]` = {value} is not finite")]
    NonFinite {
        /// Name of the argument.
        field: &'static str,
        /// Index of the entry (column-major for matrices).
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A cable length that overflows `f64` at the pose: the pose is so far from the
    /// drawing points (beyond about 1e154 m) that its geometry cannot be computed.
    #[error("cable {}: the length overflows at this pose (a pose beyond about 1e154 m from the drawing points)", .cable + 1)]
    LengthOverflow {
        /// 0-based cable index.
        cable: usize,
    },
    /// A scalar parameter out of its range (durations, step sizes, tolerances, ...).
    #[error("`{field}` = {value}: {reason}")]
    InvalidParameter {
        /// Name of the parameter.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What was expected.
        reason: &'static str,
    },
    /// A tension limit that is NaN, infinite or negative.
    #[error("`{field}[{cable}]` = {value} must be a finite non-negative tension (N)")]
    InvalidTension {
        /// `"tension_min"` or `"tension_max"`.
        field: &'static str,
        /// 0-based cable index.
        cable: usize,
        /// The limit (N).
        value: f64,
    },
    /// Tension limits with `tension_min > tension_max` for a cable.
    #[error("cable {}: `tension_min` = {min} N exceeds `tension_max` = {max} N", .cable + 1)]
    InvalidLimits {
        /// 0-based cable index.
        cable: usize,
        /// Minimum tension (N).
        min: f64,
        /// Maximum tension (N).
        max: f64,
    },
    /// A buffer or vector has the wrong length.
    #[error("`{field}` has length {got}, expected {expected}")]
    Dimension {
        /// Name of the argument.
        field: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// An external wrench with neither 6 spatial components nor the robot's n.
    #[error("`wrench`: expected 6 values (fx, fy, fz, mx, my, mz) or {n}, got {got}")]
    WrenchComponents {
        /// The robot's degrees of freedom n.
        n: usize,
        /// The number of components given.
        got: usize,
    },
    /// A method that does not apply to this robot (for example the barycentric method
    /// with a redundancy other than 2).
    #[error("{method} is unsupported for n = {n}, m = {m}: {reason}")]
    Unsupported {
        /// The method.
        method: &'static str,
        /// Degrees of freedom.
        n: usize,
        /// Cables.
        m: usize,
        /// Why.
        reason: &'static str,
    },
    /// A matrix that must have full rank does not at this pose (for example `W` when a
    /// twist is estimated from cable velocities: the twist is then not observable).
    #[error("{matrix} is rank deficient at this pose")]
    RankDeficient {
        /// The matrix (`"W"`).
        matrix: &'static str,
    },
    /// The robot could not be evaluated at the state (the Euler singularity, ...).
    #[error(transparent)]
    Singularity(#[from] SingularityError),
    /// An error of the robot model (an invalid model, a size that does not fit, ...).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// An error of the QP solver (bad input; infeasibility is not an error).
    #[error(transparent)]
    Qp(#[from] QpError),
}

/// Shorthand for results of this crate.
pub type Result<T, E = KinematicsError> = core::result::Result<T, E>;

/// Fails with [`KinematicsError::NonFinite`] on the first non-finite entry.
pub(crate) fn check_finite<'a>(
    field: &'static str,
    values: impl IntoIterator<Item = &'a f64>,
) -> Result<()> {
    for (index, &value) in values.into_iter().enumerate() {
        if !value.is_finite() {
            return Err(KinematicsError::NonFinite { field, index, value });
        }
    }
    Ok(())
}

/// Fails with [`KinematicsError::Dimension`] unless `got == expected` (a vector of a
/// run-time cable count that does not match the robot's).
pub(crate) fn check_len(field: &'static str, got: usize, expected: usize) -> Result<()> {
    if got == expected { Ok(()) } else { Err(KinematicsError::Dimension { field, expected, got }) }
}
