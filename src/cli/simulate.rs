//! `cdpr simulate`: the experiments engine of `examples/hrpcable_pick_place` from the CLI.

use std::io::IsTerminal;

use clap::Args;

use super::{CliError, CliResult};
use crate::experiments::{self, ControllerChoice, RunFlags, Scenario};

/// `cdpr simulate --robot R --scenario S [...]`
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Preset name, model file, CASPR directory or `bodies.xml,cables.xml`.
    #[arg(long, default_value = "hrpcable")]
    robot: String,
    /// `nominal`, `reduced`, `payload`, or a scenario TOML file.
    #[arg(long)]
    scenario: String,
    /// Which controller to run.
    #[arg(long, value_enum, default_value = "mpc")]
    controller: ControllerChoice,
    /// Print the run objects (the summary.json shape) as JSON on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    run: RunFlags,
}

/// Runs `cdpr simulate`.
///
/// # Errors
/// The robot or the scenario cannot be loaded, the robot's size is not one of
/// [`StandardSizes`](cdpr_model::StandardSizes), a run or its files failed.
pub fn run(args: &SimulateArgs) -> CliResult {
    let model = super::model::load_robot(&args.robot)?;
    let scenario = Scenario::from_spec(&args.scenario)?;
    let controllers = args.controller.kinds();
    let options = args.run.options();
    let outcome = experiments::run_experiments(
        &model,
        std::slice::from_ref(&scenario),
        &controllers,
        &options,
        std::io::stderr().is_terminal(),
    )?;
    if args.json {
        serde_json::to_string_pretty(&serde_json::json!({ "runs": outcome.reports }))
            .map_err(CliError::Output)
    } else {
        let mut text = experiments::report::table(&outcome.reports);
        for line in experiments::report::verdicts(&outcome.reports) {
            text.push_str(&line);
            text.push('\n');
        }
        text.push_str(&format!("wrote {}", outcome.summary_path.display()));
        Ok(text)
    }
}
