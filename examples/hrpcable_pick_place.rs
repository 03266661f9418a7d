//! Reproduces the three experiments of Santos, Chemori and Gouttefarde (ICRA 2020),
//! section IV, in simulation: the pick-and-place with nominal limits, the same path with
//! the maximum tension cut to 260 N, and the payload robustness test, each with the MPC
//! and the computed-torque baseline, on the simulated HRPCable.
//!
//! ```sh
//! cargo run --release --example hrpcable_pick_place
//! cargo run --release --example hrpcable_pick_place -- --scenario reduced --controller mpc --quick
//! ```
//!
//! It prints a table, a verdict per scenario, and writes CSV logs, `summary.json` and SVG
//! figures to `--out` (default `target/hrpcable/`).

use std::io::IsTerminal;
use std::process::ExitCode;

use cdpr::experiments::{self, ControllerChoice, RunFlags, Scenario};
use clap::{Parser, ValueEnum};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ScenarioArg {
    Nominal,
    Reduced,
    Payload,
    All,
}

/// Reproduce the paper's three experiments on the simulated HRPCable.
#[derive(Debug, Parser)]
struct Args {
    /// Which scenario to run.
    #[arg(long, value_enum, default_value = "all")]
    scenario: ScenarioArg,
    /// Which controller to run.
    #[arg(long, value_enum, default_value = "both")]
    controller: ControllerChoice,
    #[command(flatten)]
    run: RunFlags,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let scenarios: Vec<Scenario> = match args.scenario {
        ScenarioArg::Nominal => vec![Scenario::nominal()],
        ScenarioArg::Reduced => vec![Scenario::reduced()],
        ScenarioArg::Payload => vec![Scenario::payload()],
        ScenarioArg::All => vec![Scenario::nominal(), Scenario::reduced(), Scenario::payload()],
    };
    let controllers = args.controller.kinds();
    let options = args.run.options();
    let progress = std::io::stderr().is_terminal();
    match experiments::run_experiments(
        &cdpr::model::presets::hrpcable(),
        &scenarios,
        &controllers,
        &options,
        progress,
    ) {
        Ok(outcome) => {
            print!("{}", experiments::report::table(&outcome.reports));
            println!();
            for line in experiments::report::verdicts(&outcome.reports) {
                println!("{line}");
            }
            println!();
            println!("wrote {}", outcome.summary_path.display());
            for f in &outcome.figures {
                println!("wrote {}", f.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{}", cdpr::cli::report(&e));
            ExitCode::from(2)
        }
    }
}
