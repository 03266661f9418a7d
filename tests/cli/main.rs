//! The facade's integration tests, in one binary (one link instead of one per file): the
//! `cdpr` commands in this process (through `cdpr::cli`, as the binary parses and runs
//! them) and through the binary (`CARGO_BIN_EXE_cdpr`: exit codes, stdout and stderr), the
//! SVG figures, and the example `own_robot_size`.

mod hostile_cli;
mod hostile_model;
mod hostile_sim;
mod kinematics;
mod limits;
mod model;
mod own_robot_size;
mod plant_divergence;
mod plot;
mod qp_proptest;
mod simulate;
mod workspace;

use clap::Parser;

/// Parses `args` (without the program name) as `cdpr` does and runs the command in this
/// process: the text for stdout, or the error as the binary prints it, with its causes.
pub fn run_cdpr(args: &[&str]) -> Result<String, String> {
    let cli = cdpr::cli::Cli::try_parse_from(std::iter::once("cdpr").chain(args.iter().copied()))
        .map_err(|e| e.to_string())?;
    cdpr::cli::run(&cli.command).map_err(|e| cdpr::cli::report(&e).to_string())
}
