//! `cdpr model show|validate|convert`.

use std::path::Path;

use cdpr_model::format::ModelFile;
use cdpr_model::io;
use cdpr_model::{ErrorKind, ModelError, RobotModel};
use clap::Subcommand;
use serde_json::Value;

use super::{CliResult, to_json};

/// `cdpr model ...`
#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// Print the model as JSON (the native copy's numbers); on stderr, warnings naming
    /// the numbers that are defaults and those changed on import.
    Show {
        /// Preset name, model file (.toml, .json, .wcrfx, .urdf), CASPR directory or
        /// `bodies.xml,cables.xml`.
        #[arg(long)]
        robot: String,
    },
    /// Check a model file: exit 0 with a one-line summary (and warning lines naming the
    /// numbers the file does not give, filled in with defaults, the rotations written with
    /// few digits and re-orthonormalised, and cables that share an anchor or attachment
    /// point), or 2 with the error (also for a geometry that cannot
    /// hold the platform at the zero pose: a zero-length cable, W of rank below n).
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

/// The warning about the numbers the importer changed to make `model` valid (rotation
/// matrices written with few digits, re-orthonormalised), naming each with its measured
/// error; `None` when there are none.
pub fn import_notes_warning(model: &RobotModel) -> Option<String> {
    if model.import_notes.is_empty() {
        return None;
    }
    let notes: Vec<String> = model.import_notes.iter().map(ToString::to_string).collect();
    Some(format!(
        "warning: {}: changed on import: {} (the nearest rotation; `cdpr model convert` writes \
         the corrected matrices)",
        model.name,
        notes.join(", ")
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
            for warning in [defaults_warning(&m), import_notes_warning(&m)].into_iter().flatten() {
                eprintln!("{warning}");
            }
            to_json(&model_json(&m))
        }
        ModelCommand::Validate { path } => {
            let m = load_robot(path)?;
            let issues = m.geometry_issues();
            let errors: Vec<String> =
                issues.iter().filter(|i| i.is_error()).map(ToString::to_string).collect();
            if !errors.is_empty() {
                return Err(ModelError::new(ErrorKind::DegenerateGeometry)
                    .with_file(path.as_str())
                    .with_detail(errors.join("; "))
                    .into());
            }
            let mut text = format!(
                "ok: {} ({}, n = {}, m = {} cables, platform {} kg)",
                m.name,
                m.motion_pattern,
                m.dof(),
                m.cable_count(),
                m.platform.mass
            );
            for warning in [defaults_warning(&m), import_notes_warning(&m)].into_iter().flatten() {
                text.push('\n');
                text.push_str(&warning);
            }
            for issue in &issues {
                text.push_str(&format!("\nwarning: {}: {issue}", m.name));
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
