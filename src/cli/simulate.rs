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
    /// `nominal`, `reduced`, `payload` (the paper's experiments on HRPCable), `demo` (a
    /// slow move chosen for the robot, with its own tension limits), or a scenario TOML
    /// file.
    #[arg(long)]
    scenario: String,
    /// Minimum tension of every cable (N); default: the scenario's, else each cable's own
    /// from the model.
    #[arg(long, allow_hyphen_values = true)]
    tension_min: Option<f64>,
    /// Maximum tension of every cable (N); default: the scenario's, else each cable's own
    /// from the model.
    #[arg(long, allow_hyphen_values = true)]
    tension_max: Option<f64>,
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
    let mut scenario = Scenario::from_spec_for(&args.scenario, &model)?;
    for (flag, value, field) in [
        ("--tension-min", args.tension_min, &mut scenario.tension_min),
        ("--tension-max", args.tension_max, &mut scenario.tension_max),
    ] {
        if let Some(v) = value {
            if !(v.is_finite() && (0.0..=super::kinematics::MAX_MAGNITUDE).contains(&v)) {
                let reason =
                    format!("{} must be a finite tension in [0, 1e9] N", super::error::number(v));
                return Err(CliError::argument(flag, reason));
            }
            *field = Some(v);
        }
    }
    scenario.check()?;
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
        // Where the limits came from: a model's own limits are per cable.
        if let Some(r) = outcome.reports.first() {
            text.push_str(&format!(
                "tension limits: [{}, {}] N, from the {}\n",
                r.tension_min_limit, r.tension_max_limit, r.tension_limits_source
            ));
        }
        for line in experiments::report::verdicts(&outcome.reports) {
            text.push_str(&line);
            text.push('\n');
        }
        text.push_str(&format!("wrote {}", outcome.summary_path.display()));
        Ok(text)
    }
}
