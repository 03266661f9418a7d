//! `cdpr model show|validate|convert`.

use std::path::Path;

use cdpr_model::RobotModel;
use cdpr_model::format::ModelFile;
use cdpr_model::io;
use clap::Subcommand;
use serde_json::Value;

use super::{CliResult, to_json};

/// `cdpr model ...`
#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// Print the model as JSON.
    Show {
        /// Preset name, model file (.toml, .json, .wcrfx, .urdf), CASPR directory or
        /// `bodies.xml,cables.xml`.
        #[arg(long)]
        robot: String,
    },
    /// Check a model file: exit 0 with a one-line summary (and a warning line naming the
    /// numbers the file does not give, filled in with defaults), or 2 with the error.
    Validate {
        /// The robot spec, as for `--robot`.
        path: String,
    },
    /// Convert a model to the native format (`.toml` or `.json`, by extension).
    Convert {
        /// The robot spec to read.
        input: String,
        /// The file to write.
        output: String,
    },
}

/// Loads a `--robot` spec (a preset name, a model file, a CASPR directory or pair).
///
/// # Errors
/// The model's error, naming the file and field.
pub fn load_robot(spec: &str) -> CliResult<RobotModel> {
    Ok(io::load_spec(spec)?)
}

/// The JSON of `cdpr model show`: the native schema (`name`, `motion_pattern`, `cables`
/// with `anchor`, `attachment`, `tension_min`, `tension_max`, `pulley_radius` and
/// `pulley_frame` (null without a pulley), `platform`, ...) plus `dof`. Planar robots
/// print 2-vectors for `anchor` and `attachment`; `platform.com` is always `[x, y, z]`.
pub fn model_json(model: &RobotModel) -> Value {
    let mut v = serde_json::to_value(ModelFile::from(model)).unwrap_or(Value::Null);
    if let Value::Object(map) = &mut v {
        map.insert("dof".into(), Value::from(model.dof()));
        if let Some(Value::Object(platform)) = map.get_mut("platform") {
            let c = model.platform.com;
            platform.insert("com".into(), serde_json::json!([c.x, c.y, c.z]));
        }
    }
    v
}

/// The warning about the numbers `model`'s file did not give and that were filled in with
/// defaults (an importer's winch, rope or maximum tension), naming each with its value;
/// `None` when there are none.
pub fn defaults_warning(model: &RobotModel) -> Option<String> {
    if model.defaulted.is_empty() {
        return None;
    }
    let fields: Vec<String> =
        model.defaulted.iter().map(|f| format!("{} = {}", f.name(), f.value(model))).collect();
    Some(format!(
        "warning: {}: not in the file, defaults used: {} (edit a native copy, from `cdpr model \
         convert`, to give the robot's own)",
        model.name,
        fields.join(", ")
    ))
}

/// Runs a `cdpr model` subcommand.
///
/// # Errors
/// The model could not be loaded or written.
pub fn run(cmd: &ModelCommand) -> CliResult {
    match cmd {
        ModelCommand::Show { robot } => {
            let m = load_robot(robot)?;
            // On stderr: stdout stays the model's JSON.
            if let Some(warning) = defaults_warning(&m) {
                eprintln!("{warning}");
            }
            to_json(&model_json(&m))
        }
        ModelCommand::Validate { path } => {
            let m = load_robot(path)?;
            let mut text = format!(
                "ok: {} ({}, n = {}, m = {} cables, platform {} kg)",
                m.name,
                m.motion_pattern,
                m.dof(),
                m.cable_count(),
                m.platform.mass
            );
            if let Some(warning) = defaults_warning(&m) {
                text.push('\n');
                text.push_str(&warning);
            }
            Ok(text)
        }
        ModelCommand::Convert { input, output } => {
            let m = load_robot(input)?;
            io::save(&m, Path::new(output))?;
            Ok(format!("wrote {output}"))
        }
    }
}
