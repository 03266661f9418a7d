//! The crate's error type.

use cdpr_kinematics::KinematicsError;
use cdpr_kinematics::tension::TdStatus;
use cdpr_model::ModelError;

pub use cdpr_hw::HwError;

/// Why a simulation could not be set up or run, or a recorded log not be read.
///
/// Settings of the plant and of the runner fail as [`SimError::Hw`] with
/// [`HwError::InvalidSetting`] naming the field and value (the same checks as on a
/// machine).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A setting, the start of the run or its log failed as it would on a machine.
    #[error(transparent)]
    Hw(#[from] HwError),
    /// The plant's robot model is invalid or does not fit the fixed sizes.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The tension distribution at the start pose rejected its input.
    #[error("start pose: no tension distribution")]
    StartTensions(#[source] KinematicsError),
    /// No tensions within the limits hold the start pose.
    #[error(
        "start pose is not statically feasible: no tensions within the limits balance the wrench (tension distribution: {}, residual {residual:.3e})",
        .status.as_str()
    )]
    InfeasibleStart {
        /// How the tension distribution ended.
        status: TdStatus,
        /// Its equilibrium residual `|W tau + w|` (N, N m).
        residual: f64,
    },
    /// A recorded log could not be read.
    #[error("log {path}:{line}: {reason}")]
    Log {
        /// The file (or the name given to the text).
        path: String,
        /// 1-based line.
        line: usize,
        /// What is wrong there.
        reason: LogError,
    },
    /// A scenario could not be read or does not fit the robot.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The controller's settings were refused.
    #[error(transparent)]
    Controller(#[from] cdpr_mpc::SettingsError),
    /// The output directory could not be created.
    #[error("output directory {}", .path.display())]
    OutputDir {
        /// The directory.
        path: std::path::PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A recorded log could not be read from disk.
    #[error("log {path}: cannot be read")]
    LogFile {
        /// The file.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

/// What is wrong in a line of a recorded log.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LogError {
    /// The file has no header.
    #[error("empty file")]
    Empty,
    /// A column the replay needs is missing.
    #[error("missing column `{column}` (expected a {pattern} log with {cables} cables)")]
    MissingColumn {
        /// The column.
        column: String,
        /// The motion pattern asked for.
        pattern: cdpr_model::MotionPattern,
        /// The cables asked for.
        cables: usize,
    },
    /// The motion pattern asked for does not have the robot's degrees of freedom.
    #[error("motion pattern {pattern} has {coordinates} coordinates, not {dof}")]
    Pattern {
        /// The motion pattern asked for.
        pattern: cdpr_model::MotionPattern,
        /// Its coordinates.
        coordinates: usize,
        /// The robot's degrees of freedom.
        dof: usize,
    },
    /// A row has not as many fields as the header.
    #[error("{found} fields, header has {expected}")]
    FieldCount {
        /// Fields in the row.
        found: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// A field is not a number.
    #[error("`{column}` = `{text}` is not a number")]
    NotANumber {
        /// The column.
        column: String,
        /// The field's text.
        text: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T, E = SimError> = core::result::Result<T, E>;
