//! The command line's error: what went wrong, naming the flag, field or file at fault.

use std::error::Error;
use std::fmt;
use std::path::PathBuf;

use cdpr_kinematics::KinematicsError;
use cdpr_kinematics::workspace::WorkspaceError;
use cdpr_model::ModelError;
use cdpr_model::error::error_chain;
use cdpr_qp::QpError;
use cdpr_sim::SimError;
use cdpr_sim::scenario::ScenarioError;

use crate::plot::PlotError;

/// Why a command failed; `main` prints it with [`report`] and exits with code 2.
///
/// A variant that wraps another error either shows it as its own message
/// (`#[error(transparent)]`) or gives context and leaves the wrapped error to the
/// source chain, never both: [`report`] prints every source once.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CliError {
    /// A command-line value is malformed, out of range or inconsistent with another.
    #[error("{flag}: {reason}")]
    Argument {
        /// The flag at fault, with its dashes (`--pose`).
        flag: &'static str,
        /// What is wrong with its value.
        reason: String,
    },
    /// A command-line value that a crate refused (the source says why).
    #[error("{flag}: invalid value")]
    ArgumentRejected {
        /// The flag (or flags) at fault, with their dashes.
        flag: &'static str,
        /// The crate's error.
        #[source]
        source: WorkspaceError,
    },
    /// An input file's content is not what the command expects (`cdpr qp`).
    #[error("{}: {reason}", .path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// What is missing or wrong, naming the field.
        reason: String,
    },
    /// An input file is not valid JSON.
    #[error("invalid JSON in {}", .path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's message, with the line.
        #[source]
        source: serde_json::Error,
    },
    /// A file or folder could not be read, written or created.
    #[error("{}: cannot be {action}", .path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// `read`, `written` or `created`.
        action: &'static str,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// An answer holds a NaN or an infinity (an input far out of range); it is not
    /// printed, since JSON would show `null` where a number is promised.
    #[error("the result `{field}[{index}]` = {value} is not finite: an input is out of range")]
    NotFinite {
        /// The output field.
        field: &'static str,
        /// The entry of the field (flat, column-major for a matrix).
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A computation would need more memory than the limit.
    #[error("{what} needs about {} of memory, more than the limit of {} ({limit_source})", Bytes(*.bytes), Bytes(*.limit))]
    Memory {
        /// What would be allocated (`the workspace map of --grid`).
        what: &'static str,
        /// The estimate (bytes).
        bytes: u64,
        /// The limit (bytes).
        limit: u64,
        /// Where the limit comes from (`MemAvailable in /proc/meminfo`, ...).
        limit_source: &'static str,
    },
    /// The JSON answer could not be serialised.
    #[error("the JSON output could not be written")]
    Output(#[source] serde_json::Error),
    /// A robot model could not be loaded, validated, written or sized.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Kinematics or tension distribution refused its input.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The workspace analysis refused its input.
    #[error(transparent)]
    Workspace(#[from] WorkspaceError),
    /// The QP solver refused its problem.
    #[error(transparent)]
    Qp(#[from] QpError),
    /// A scenario could not be read or does not fit the robot.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A simulation could not be set up or run.
    #[error(transparent)]
    Simulation(#[from] SimError),
    /// A figure could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

impl CliError {
    /// A bad value of `flag`.
    pub fn argument(flag: &'static str, reason: impl Into<String>) -> Self {
        CliError::Argument { flag, reason: reason.into() }
    }
}

/// A number for messages: as written for ordinary magnitudes, in exponent form for
/// huge or tiny ones (`1e300`, not three hundred digits).
pub fn number(v: f64) -> String {
    if v != 0.0 && !(1e-4..1e15).contains(&v.abs()) { format!("{v:e}") } else { format!("{v}") }
}

/// A byte count for messages: `144.0 GB`, `1.5 GB`, `12.0 MB`.
struct Bytes(u64);

impl fmt::Display for Bytes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let b = self.0 as f64;
        if b >= 1e9 { write!(f, "{:.1} GB", b / 1e9) } else { write!(f, "{:.1} MB", b / 1e6) }
    }
}

/// The lines the command line prints for an error: `error: <error>`, then
/// `caused by: <source>` for each source in the chain, once each.
pub fn report(error: &dyn Error) -> Report<'_> {
    Report(error)
}

/// An error and its source chain, formatted by [`report`].
#[derive(Debug, Clone, Copy)]
pub struct Report<'a>(&'a dyn Error);

impl fmt::Display for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, e) in error_chain(self.0).enumerate() {
            let label = if k == 0 { "error" } else { "\ncaused by" };
            write!(f, "{label}: {e}")?;
        }
        Ok(())
    }
}
