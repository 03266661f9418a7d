//! The `cdpr` command line (feature `cli`): the parser, one module per command group, and
//! the error type. `src/main.rs` only parses, calls [`run`] and prints.
//!
//! Every command returns the text to print on stdout, or a [`CliError`]; the binary prints
//! the error with its causes ([`report`]) on stderr and exits with code 2 (bad input).
//! Answers such as "infeasible" are not errors. The commands are functions of their clap
//! arguments, so that tests (and other programs) can call them without the binary.

use clap::{Parser, Subcommand};

pub mod error;
pub mod kinematics;
pub mod memory;
pub mod model;
pub mod qp;
pub mod simulate;
pub mod workspace;

pub use error::{CliError, Report, report};

/// The result of a command: the text for stdout, or the error.
pub type CliResult<T = String> = Result<T, CliError>;

/// `cdpr`'s arguments.
#[derive(Debug, Parser)]
#[command(
    name = "cdpr",
    version,
    about = "Cable-driven parallel robots: models, kinematics, QP, MPC, simulation"
)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands of `cdpr`.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Robot models: show, validate, convert.
    #[command(subcommand)]
    Model(model::ModelCommand),
    /// Inverse kinematics: cable lengths at a pose.
    Ik(kinematics::IkArgs),
    /// The wrench matrix W (n rows of m) at a pose.
    WrenchMatrix(kinematics::WrenchMatrixArgs),
    /// Forward kinematics: the pose from cable lengths.
    Fk(kinematics::FkArgs),
    /// Tension distribution: W tau + w = 0 within the limits.
    Td(kinematics::TdArgs),
    /// Simulate a scenario (nominal, reduced, payload, demo, or a file) on the simulated plant.
    Simulate(simulate::SimulateArgs),
    /// Workspace analysis on a grid (wrench-feasible, wrench-closure, interference).
    Workspace(workspace::WorkspaceArgs),
    /// Solve a QP given as JSON (`{"H", "d", "lo", "hi"[, "A", "b"]}`) and print JSON.
    Qp {
        /// The problem file.
        #[arg(long)]
        input: std::path::PathBuf,
    },
}

/// Runs a command: the text for stdout.
///
/// # Errors
/// The command's [`CliError`].
pub fn run(command: &Command) -> CliResult {
    match command {
        Command::Model(cmd) => model::run(cmd),
        Command::Qp { input } => qp::run(input),
        Command::Workspace(args) => workspace::run(args),
        Command::Ik(args) => kinematics::run_ik(args),
        Command::WrenchMatrix(args) => kinematics::run_wrench_matrix(args),
        Command::Fk(args) => kinematics::run_fk(args),
        Command::Td(args) => kinematics::run_td(args),
        Command::Simulate(args) => simulate::run(args),
    }
}

/// JSON pretty-printing shared by the commands.
pub fn to_json(value: &serde_json::Value) -> CliResult {
    serde_json::to_string_pretty(value).map_err(CliError::Output)
}
