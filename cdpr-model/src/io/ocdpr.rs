//! OCDPR JSON import: the robot files of the cable-robot software of the GRAB lab
//! (University of Bologna), such as `config/8_cable_HRPCable.json` of
//! `fzoffoli/OCDPR_SelfCalibration`.
//!
//! A file is `{"motion_pattern": .., "actuator": [{"active": .., "pulley": {..},
//! "winch": {..}}, ..], "platform": {..}}`. What is read, and from where:
//!
//! | model field | OCDPR source |
//! |---|---|
//! | `motion_pattern` | `motion_pattern`: `THREE_R_THREE_T` (3T3R), `THREE_T` (3T), `ONE_R_TWO_T` (2T1R); `TWO_T` (2 DOF) is not supported |
//! | the cables | the `actuator` entries with `"active": true` (or non-zero, or no `active`), in order (inactive ones are skipped, as the format's own reader does) |
//! | anchor `a_i` | `pulley.pos_OD_glob`, base frame |
//! | pulley radius | `pulley.radius`; no pulley when 0 or absent |
//! | pulley frame `R_Ai` | the columns `pulley.vers_i`, `vers_j`, `vers_k` (the swivel axis is `vers_k`); identity when absent; re-orthonormalised when written with few digits ([`RobotModel::orthonormalize_rotations`]) |
//! | attachment `b_i` | `winch.pos_PA_loc`, platform frame |
//! | platform mass | `platform.mass` |
//! | centre of mass | `platform.pos_PG_loc`; the reference point when absent |
//! | inertia | `platform.inertia_mat_G_loc` (rows, about the centre of mass) |
//! | gravity | `-9.81 m/s^2` times the unit vector of `platform.gravity_axis` (the upward vertical); `-z` when absent |
//!
//! Vectors are written as columns (`[[x], [y], [z]]`); flat `[x, y, z]` is accepted too.
//!
//! Not in the format, hence defaults, listed in the model's
//! [`defaulted`](RobotModel::defaulted): the tension limits (0 N and
//! [`DEFAULT_TENSION_MAX`](super::DEFAULT_TENSION_MAX)), the winch ([`Winch::default`]) and
//! the cable material ([`CableProperties::default`]).
//!
//! Not read: `pulley.transmission_ratio` and `winch.transmission_ratio` (the encoders'
//! radians or metres per count, not a gear ratio), `winch.l0`, `permutation_mask` (for
//! under-actuated robots), `rotation_parametrization` (how their software writes
//! orientations; the model does not depend on it). `platform.ext_force_loc` and
//! `ext_torque_loc`, a constant external wrench, must be zero (the model has no place for
//! one): a non-zero one is an [`ErrorKind::Unsupported`] error rather than a robot that
//! silently differs from the file.
//!
//! Tolerance: such files are often not strict JSON (the HRPCable file has trailing commas
//! before closing brackets); trailing commas are dropped before parsing. Unknown keys are
//! ignored. Strictness: a missing or malformed number is an [`ErrorKind::Parse`] error
//! naming the file and the key (`actuator[3].pulley.pos_OD_glob`) and the cable.
//!
//! Planar files (`ONE_R_TWO_T`) must have all points in one plane `z = c`; z is dropped.

use std::format;
use std::path::Path;
use std::string::{String, ToString};
use std::vec::Vec;

use nalgebra::{Matrix3, Vector3};
use serde_json::Value;

use crate::error::{ErrorKind, ModelError, Result};
use crate::model::{
    Cable, CableProperties, DefaultedField, Platform, Pulley, RobotModel, STANDARD_GRAVITY, Winch,
};
use crate::pattern::MotionPattern;

/// Loads an OCDPR `.json` file; the robot is named after the file.
pub fn load(path: &Path) -> Result<RobotModel> {
    let text = super::read_text(path)?;
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("OCDPR robot");
    parse(&text, &path.display().to_string(), stem)
}

/// Whether `text` is an OCDPR file rather than a native JSON model: a JSON object (trailing
/// commas allowed) with an `actuator` array.
pub fn is_ocdpr(text: &str) -> bool {
    serde_json::from_str::<Value>(&strip_trailing_commas(text))
        .is_ok_and(|v| v.get("actuator").is_some_and(Value::is_array))
}

/// `text` without the commas that stand right before a `]` or `}` (outside strings), so
/// that a strict JSON parser reads it. Newlines are kept: line numbers do not change.
pub(crate) fn strip_trailing_commas(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let (mut in_string, mut escaped) = (false, false);
    for (i, c) in text.char_indices() {
        if in_string {
            match c {
                _ if escaped => escaped = false,
                '\\' => escaped = true,
                '"' => in_string = false,
                _ => {}
            }
        } else if c == '"' {
            in_string = true;
        } else if c == ',' {
            let next = text[i + 1..].chars().find(|c| !c.is_whitespace());
            if matches!(next, Some(']' | '}')) {
                continue;
            }
        }
        out.push(c);
    }
    out
}

/// Reads an OCDPR document. `source` names the file in errors; `name` is the robot's name.
pub fn parse(text: &str, source: &str, name: &str) -> Result<RobotModel> {
    let doc: Value = serde_json::from_str(&strip_trailing_commas(text)).map_err(|e| {
        ModelError::new(ErrorKind::Parse)
            .with_file(source)
            .with_line(e.line())
            .with_detail(e.to_string())
    })?;
    let err = |kind: ErrorKind, field: &str, detail: String| {
        ModelError::new(kind).with_file(source).with_field(field).with_detail(detail)
    };
    let pattern_name = doc
        .get("motion_pattern")
        .and_then(Value::as_str)
        .ok_or_else(|| err(ErrorKind::Parse, "motion_pattern", "missing (a string)".into()))?;
    let pattern = MotionPattern::from_name(pattern_name).ok_or_else(|| {
        err(
            ErrorKind::Unsupported,
            "motion_pattern",
            format!(
                "motion pattern {pattern_name:?}; supported: THREE_R_THREE_T, THREE_T, ONE_R_TWO_T"
            ),
        )
    })?;
    let actuators = doc
        .get("actuator")
        .and_then(Value::as_array)
        .ok_or_else(|| err(ErrorKind::Parse, "actuator", "missing (an array)".into()))?;

    let mut defaulted = std::vec![DefaultedField::TensionMax];
    let mut cables = Vec::with_capacity(actuators.len());
    for (k, actuator) in actuators.iter().enumerate() {
        let active = actuator.get("active").map_or(Ok(true), |v| {
            // MATLAB writers may give a logical as 0 or 1.
            v.as_bool().or_else(|| v.as_f64().map(|x| x != 0.0)).ok_or_else(|| {
                err(ErrorKind::Parse, &format!("actuator[{k}].active"), "not a boolean".into())
            })
        })?;
        if !active {
            continue;
        }
        let i = cables.len();
        let at = |key: &str| format!("actuator[{k}].{key}");
        let section = |key: &str| {
            actuator.get(key).filter(|v| v.is_object()).ok_or_else(|| {
                err(ErrorKind::Parse, &at(key), "missing (an object)".into()).with_cable(i)
            })
        };
        let (pulley, winch) = (section("pulley")?, section("winch")?);
        let anchor = vector3(pulley.get("pos_OD_glob"), source, &at("pulley.pos_OD_glob"))
            .map_err(|e| e.with_cable(i))?;
        let attachment = vector3(winch.get("pos_PA_loc"), source, &at("winch.pos_PA_loc"))
            .map_err(|e| e.with_cable(i))?;
        let radius = match pulley.get("radius") {
            None => 0.0,
            Some(r) => number(r, source, &at("pulley.radius")).map_err(|e| e.with_cable(i))?,
        };
        let pulley = if radius == 0.0 {
            None
        } else {
            let mut frame = Matrix3::identity();
            let axes = ["vers_i", "vers_j", "vers_k"];
            if axes.iter().any(|a| pulley.get(*a).is_some()) {
                for (c, axis) in axes.iter().enumerate() {
                    let v = vector3(pulley.get(*axis), source, &at(&format!("pulley.{axis}")))
                        .map_err(|e| e.with_cable(i))?;
                    frame.set_column(c, &v);
                }
            }
            Some(Pulley { frame, radius })
        };
        cables.push(Cable {
            anchor,
            attachment,
            pulley,
            tension_min: 0.0,
            tension_max: super::DEFAULT_TENSION_MAX,
        });
    }

    let platform = doc
        .get("platform")
        .filter(|v| v.is_object())
        .ok_or_else(|| err(ErrorKind::Parse, "platform", "missing (an object)".into()))?;
    let mass = number(platform.get("mass").unwrap_or(&Value::Null), source, "platform.mass")?;
    let com = match platform.get("pos_PG_loc") {
        None => Vector3::zeros(),
        v => vector3(v, source, "platform.pos_PG_loc")?,
    };
    let inertia = matrix3(platform.get("inertia_mat_G_loc"), source, "platform.inertia_mat_G_loc")?;
    let gravity = match platform.get("gravity_axis") {
        None => Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
        v => {
            let axis = vector3(v, source, "platform.gravity_axis")?;
            let norm = axis.norm();
            if norm == 0.0 || !norm.is_finite() {
                return Err(err(
                    ErrorKind::Parse,
                    "platform.gravity_axis",
                    "must be a non-zero, finite vector (the upward vertical)".into(),
                ));
            }
            -STANDARD_GRAVITY * axis / norm
        }
    };
    for key in ["ext_force_loc", "ext_torque_loc"] {
        if let Some(v) = platform.get(key) {
            let field = format!("platform.{key}");
            let w = vector3(Some(v), source, &field)?;
            if w != Vector3::zeros() {
                return Err(err(
                    ErrorKind::Unsupported,
                    &field,
                    format!(
                        "a constant external wrench [{}, {}, {}] is not part of a model; \
                         give it to the tools that take one",
                        w.x, w.y, w.z
                    ),
                ));
            }
        }
    }

    let mut model = RobotModel {
        name: name.to_string(),
        motion_pattern: pattern,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform { mass, com, inertia, shape: None },
        gravity,
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    };
    defaulted.extend(DefaultedField::WINCH);
    defaulted.extend(DefaultedField::CABLE_PROPERTIES);
    model.mark_defaulted(defaulted);
    if pattern.is_planar() {
        if super::common_z(&model.cables).is_none() {
            return Err(err(
                ErrorKind::Parse,
                "actuator.pos_OD_glob",
                "a ONE_R_TWO_T robot needs every pos_OD_glob and pos_PA_loc at one height z".into(),
            ));
        }
        super::flatten_to_plane(&mut model);
    }
    model
        .orthonormalize_rotations()
        .and_then(|()| model.validate())
        .map_err(|e| if e.file().is_some() { e } else { e.with_file(source) })?;
    Ok(model)
}

fn number(v: &Value, source: &str, field: &str) -> Result<f64> {
    // A 1 x 1 matrix, as MATLAB's writer may give a scalar, is its entry.
    let v = match v.as_array() {
        Some(a) if a.len() == 1 => &a[0],
        _ => v,
    };
    v.as_f64().ok_or_else(|| {
        ModelError::new(ErrorKind::Parse).with_file(source).with_field(field).with_detail(
            if v.is_null() { "missing (a number)".into() } else { format!("not a number: {v}") },
        )
    })
}

/// A 3-vector written as a column `[[x], [y], [z]]` or flat `[x, y, z]`.
fn vector3(v: Option<&Value>, source: &str, field: &str) -> Result<Vector3<f64>> {
    let bad = |detail: String| {
        ModelError::new(ErrorKind::Parse).with_file(source).with_field(field).with_detail(detail)
    };
    let Some(v) = v else {
        return Err(bad("missing (a 3-vector)".into()));
    };
    let entries = v.as_array().filter(|a| a.len() == 3).ok_or_else(|| {
        bad(format!("expected a 3-vector, [[x], [y], [z]] or [x, y, z], found {v}"))
    })?;
    let mut out = Vector3::zeros();
    for (k, e) in entries.iter().enumerate() {
        out[k] = number(e, source, field)?;
    }
    Ok(out)
}

/// A 3 x 3 matrix written as an array of rows.
fn matrix3(v: Option<&Value>, source: &str, field: &str) -> Result<Matrix3<f64>> {
    let bad = |detail: String| {
        ModelError::new(ErrorKind::Parse).with_file(source).with_field(field).with_detail(detail)
    };
    let Some(v) = v else {
        return Err(bad("missing (a 3 x 3 matrix)".into()));
    };
    let rows = v
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or_else(|| bad(format!("expected 3 rows of 3 numbers, found {v}")))?;
    let mut m = Matrix3::zeros();
    for (r, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .filter(|a| a.len() == 3)
            .ok_or_else(|| bad(format!("row {} is not 3 numbers: {row}", r + 1)))?;
        for (c, e) in row.iter().enumerate() {
            m[(r, c)] = number(e, source, field)?;
        }
    }
    Ok(m)
}
