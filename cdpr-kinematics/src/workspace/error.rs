//! The error type of the workspace analysis.
//!
//! It follows the conventions of the crate's [`KinematicsError`](crate::KinematicsError)
//! (those of `cdpr-qp`): `#[non_exhaustive]`, wrapped errors through `#[from]` or
//! `#[source]` and never printed again in the variant's own message, and no `String`
//! built on a failure path. Fields are `&'static str` names with an optional index, so
//! that a pose that fails (a non-finite pose, a pose vector of the wrong pattern) costs
//! no allocation.

use core::fmt;
use std::boxed::Box;
use std::path::PathBuf;

use cdpr_model::{ModelError, MotionPattern, ShapeProblem};
use cdpr_qp::QpError;

/// Bad input to the workspace analysis. Every variant names the field and value at fault;
/// cables and obstacles are reported counting from 1.
///
/// A pose that fails a criterion is not an error: it is an answer
/// ([`PoseReport::inside`](super::PoseReport::inside) is `false`).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WorkspaceError {
    /// A NaN or infinite number.
    #[error("`{field}{}` = {value} is not finite", Index(*.index))]
    NonFinite {
        /// The field at fault (`pose`, `wrench_box.lo`, `bounds.x0`, ...).
        field: &'static str,
        /// The entry of the field, for vectors and lists.
        index: Option<usize>,
        /// Its value.
        value: f64,
    },
    /// A number outside its allowed range.
    #[error("`{field}{}` = {value}: {reason}", Index(*.index))]
    OutOfRange {
        /// The field at fault.
        field: &'static str,
        /// The entry of the field, for vectors.
        index: Option<usize>,
        /// Its value.
        value: f64,
        /// What the range is.
        reason: &'static str,
    },
    /// A grid axis with zero points, crossed bounds, or more than one point on a
    /// zero-width axis.
    #[error("grid axis {axis} over [{min}, {max}] with {count} points: {reason}")]
    InvalidGrid {
        /// `x`, `y` or `z`.
        axis: char,
        /// The lower bound.
        min: f64,
        /// The upper bound.
        max: f64,
        /// The number of points.
        count: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// An empty orientation set, or an axis of an orientation grid without angles.
    #[error("{}", NoOrientations(*.axis))]
    NoOrientations {
        /// The axis of the orientation grid (0 to 2), or `None` for an empty list.
        axis: Option<usize>,
    },
    /// The request does not fit the robot's motion pattern (e.g. a z extent for a planar
    /// robot, or a pose vector of another size).
    #[error("{pattern} robots: {reason}")]
    Pattern {
        /// The robot's motion pattern.
        pattern: MotionPattern,
        /// What does not fit.
        reason: &'static str,
    },
    /// An orientation of the set that the robot's motion pattern cannot take (a tilt of a
    /// planar robot, any rotation of a translational one).
    #[error("{pattern} robots: orientation ({}, {}, {}) {reason}", .angles[0], .angles[1], .angles[2])]
    Orientation {
        /// The robot's motion pattern.
        pattern: MotionPattern,
        /// The Euler angles `(alpha, beta, gamma)` (rad).
        angles: [f64; 3],
        /// What does not fit.
        reason: &'static str,
    },
    /// An obstacle shape is degenerate (zero extent, too few or coplanar points, ...).
    #[error("obstacle {}: {problem}", .index + 1)]
    InvalidObstacle {
        /// 0-based obstacle index.
        index: usize,
        /// What is wrong with its shape.
        problem: ShapeProblem,
    },
    /// An obstacle placed with a non-finite position or a matrix that is not a rotation.
    #[error("obstacle {}: {reason}", .index + 1)]
    InvalidObstaclePose {
        /// 0-based obstacle index.
        index: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// The platform shape cannot be used for the interference checks (a flat hull).
    #[error("platform shape: {0}")]
    InvalidPlatformShape(ShapeProblem),
    /// A vector or matrix of the wrong size: without one entry per cable of the solver it
    /// is given to (only possible with a cable count known at run time), or a pose vector
    /// of another motion pattern's size.
    #[error("`{field}` has {got} entries, expected {expected}")]
    Dimension {
        /// The argument at fault.
        field: &'static str,
        /// The size expected (the solver's cable count, the pattern's n).
        expected: usize,
        /// The entries given.
        got: usize,
    },
    /// The robot model was rejected. Its message is this error's (`transparent`), so that
    /// a reporter walking the source chain does not print it twice.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The feasibility solver rejected its input (a bug if it ever happens with a valid
    /// model); its message is this error's.
    #[error(transparent)]
    Solver(#[from] QpError),
    /// Writing an output file failed.
    #[error("cannot write {}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Drawing a figure failed.
    #[error("cannot draw the figure")]
    Plot(#[source] Box<dyn std::error::Error + Send + Sync>),
}

/// `[k]` after a field name, or nothing.
struct Index(Option<usize>);

impl fmt::Display for Index {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(k) => write!(f, "[{k}]"),
            None => Ok(()),
        }
    }
}

/// The message of [`WorkspaceError::NoOrientations`].
struct NoOrientations(Option<usize>);

impl fmt::Display for NoOrientations {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(k) => write!(f, "orientation axis {k} needs at least 1 angle"),
            None => f.write_str("the orientation set is empty"),
        }
    }
}

/// Result of the workspace functions.
pub type Result<T> = core::result::Result<T, WorkspaceError>;

pub(crate) fn check_finite(field: &'static str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(WorkspaceError::NonFinite { field, index: None, value })
    }
}

/// [`check_finite`] of entry `index` of a vector field.
pub(crate) fn check_finite_at(field: &'static str, index: usize, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(WorkspaceError::NonFinite { field, index: Some(index), value })
    }
}
