//! The error type of the workspace analysis.

use std::string::String;

use cdpr_model::ModelError;
use cdpr_qp::QpError;

/// Bad input to the workspace analysis. Every variant names the field and value at fault;
/// cables and obstacles are reported counting from 1.
///
/// A pose that fails a criterion is not an error: it is an answer
/// ([`PoseReport::inside`](super::PoseReport::inside) is `false`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WorkspaceError {
    /// A NaN or infinite number.
    #[error("`{field}` = {value} is not finite")]
    NonFinite {
        /// The field at fault.
        field: String,
        /// Its value.
        value: f64,
    },
    /// A number outside its allowed range.
    #[error("`{field}` = {value}: {reason}")]
    OutOfRange {
        /// The field at fault.
        field: String,
        /// Its value.
        value: f64,
        /// What the range is.
        reason: &'static str,
    },
    /// A grid axis with zero points, or more than one point on a zero-width axis.
    #[error("grid axis {axis}: {reason}")]
    InvalidGrid {
        /// `x`, `y` or `z`.
        axis: char,
        /// What is wrong.
        reason: String,
    },
    /// The request does not fit the robot's motion pattern (e.g. a z extent or tilt for a
    /// planar robot, an orientation for a translational one).
    #[error("{0}")]
    Pattern(String),
    /// An obstacle shape is degenerate (zero extent, or a mesh whose hull is flat).
    #[error("obstacle {}: {reason}", .index + 1)]
    InvalidObstacle {
        /// 0-based obstacle index.
        index: usize,
        /// What is wrong.
        reason: String,
    },
    /// The platform shape could not be built for the interference checks.
    #[error("platform shape: {0}")]
    InvalidPlatformShape(String),
    /// A vector or matrix without one entry per cable of the solver it is given to (only
    /// possible with a cable count known at run time).
    #[error("`{field}` has {got} entries, expected {expected} (one per cable)")]
    Dimension {
        /// The argument at fault.
        field: &'static str,
        /// The solver's cable count.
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
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The system's message.
        message: String,
    },
}

/// Result of the workspace functions.
pub type Result<T> = core::result::Result<T, WorkspaceError>;

pub(crate) fn check_finite(field: &str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(WorkspaceError::NonFinite { field: field.into(), value })
    }
}
