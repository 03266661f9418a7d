//! Model files: the native TOML/JSON format, URDF, WireX `.wcrfx` and CASPR XML.
//!
//! [`load`] picks the reader from the path: `.toml` and `.json` are native (a `.json`
//! with an `actuator` array is an OCDPR file), `.urdf` is URDF, `.wcrfx` is WireX, a
//! directory or a `bodies.xml,cables.xml` pair is CASPR.
//! [`load_spec`] also accepts the name of a preset.
//!
//! | format | read | write | module |
//! |---|---|---|---|
//! | native TOML / JSON (`format = 1`) | [`from_toml_str`], [`from_json_str`] | [`to_toml_string`], [`to_json_string`], [`save`] | [`crate::format`] |
//! | WireX `.wcrfx` | [`wirex::load`] | | [`wirex`] |
//! | CASPR bodies + cables XML | [`caspr::load_pair`], [`caspr::load_dir`] | | [`caspr`] |
//! | URDF, by naming convention | [`urdf::load`] | | [`urdf`] |
//! | OCDPR JSON (GRAB lab, Bologna) | [`ocdpr::load`], [`ocdpr::parse`] | | [`ocdpr`] |
//!
//! The importers are tolerant of what real files contain (unknown elements and
//! attributes, whitespace, missing optional parts) and strict about what the model needs:
//! a missing coordinate is an [`ErrorKind::Parse`] error with the file, element and line.
//! Rotation matrices written with few digits (orthonormal to 1e-5) are replaced by the
//! nearest rotation and recorded ([`RobotModel::orthonormalize_rotations`],
//! [`RobotModel::import_notes`]); beyond that they are refused with the measured error.
//! Every loaded model is validated ([`RobotModel::validate`]). The native writer is
//! lossless: reading back what it wrote gives an equal [`RobotModel`].

use std::path::Path;
use std::string::{String, ToString};

use crate::error::{ErrorKind, ModelError, Result};
use crate::format::ModelFile;
use crate::model::{Cable, RobotModel};
use crate::pattern::MotionPattern;

pub mod caspr;
pub mod ocdpr;
pub mod urdf;
pub mod wirex;
mod xml;

/// The maximum tension (N) of the importers whose file gives none (a WireX file without
/// `f_max` and `max_cable_load`, an OCDPR file): listed in the model's
/// [`defaulted`](RobotModel::defaulted) as `cables.tension_max`.
pub const DEFAULT_TENSION_MAX: f64 = 1000.0;

/// Reads a native TOML model.
pub fn from_toml_str(text: &str) -> Result<RobotModel> {
    let file: ModelFile = toml::from_str(text).map_err(|e| {
        // The line holding the span's first byte: one more than the newlines before it.
        let line = e.span().map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let mut err = ModelError::new(ErrorKind::Parse).with_detail(e.message().to_string());
        if let Some(line) = line {
            err = err.with_line(line);
        }
        err
    })?;
    file.into_model()
}

/// Reads a native JSON model.
pub fn from_json_str(text: &str) -> Result<RobotModel> {
    let file: ModelFile = serde_json::from_str(text).map_err(|e| {
        ModelError::new(ErrorKind::Parse).with_line(e.line()).with_detail(e.to_string())
    })?;
    file.into_model()
}

/// Writes a model as native TOML.
pub fn to_toml_string(model: &RobotModel) -> Result<String> {
    toml::to_string(&ModelFile::from(model))
        .map_err(|e| ModelError::new(ErrorKind::Io).with_detail(e.to_string()))
}

/// Writes a model as native JSON (pretty-printed).
pub fn to_json_string(model: &RobotModel) -> Result<String> {
    serde_json::to_string_pretty(&ModelFile::from(model))
        .map_err(|e| ModelError::new(ErrorKind::Io).with_detail(e.to_string()))
}

/// The text of the model file at `path`, through [`crate::limits::read_input_file`]: a
/// path that is not a regular file, or a file larger than
/// [`MAX_INPUT_BYTES`](crate::limits::MAX_INPUT_BYTES), is refused before it is read.
pub(crate) fn read_text(path: &Path) -> Result<String> {
    crate::limits::read_input_file(path, crate::limits::MAX_INPUT_BYTES).map_err(|e| {
        let kind = match e.kind() {
            std::io::ErrorKind::FileTooLarge => ErrorKind::TooLarge,
            _ => ErrorKind::Io,
        };
        ModelError::new(kind).with_file(path.display().to_string()).with_detail(e.to_string())
    })
}

fn with_file(e: ModelError, path: &Path) -> ModelError {
    if e.file().is_some() { e } else { e.with_file(path.display().to_string()) }
}

/// Loads a model file, choosing the reader from the extension (a directory is CASPR).
pub fn load(path: &Path) -> Result<RobotModel> {
    if path.is_dir() {
        return caspr::load_dir(path);
    }
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("toml") => from_toml_str(&read_text(path)?).map_err(|e| with_file(e, path)),
        Some("json") => {
            let text = read_text(path)?;
            if ocdpr::is_ocdpr(&text) {
                let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("OCDPR robot");
                ocdpr::parse(&text, &path.display().to_string(), stem)
            } else {
                from_json_str(&text).map_err(|e| with_file(e, path))
            }
        }
        Some("wcrfx") => wirex::load(path),
        Some("urdf") => urdf::load(path, None),
        Some("xml") => Err(ModelError::new(ErrorKind::Unsupported)
            .with_file(path.display().to_string())
            .with_detail("a CASPR model is two files: pass `bodies.xml,cables.xml` or their directory")),
        _ => Err(ModelError::new(ErrorKind::Unsupported)
            .with_file(path.display().to_string())
            .with_detail("unknown model file type; expected .toml, .json, .wcrfx, .urdf or a CASPR directory")),
    }
}

/// Loads a robot from a command-line spec: a preset name, a model file, a CASPR
/// directory, or a CASPR pair `bodies.xml,cables.xml`.
///
/// A path that exists is loaded as such, even when its name holds a comma; only then is
/// a comma read as the separator of a CASPR pair.
pub fn load_spec(spec: &str) -> Result<RobotModel> {
    let path = Path::new(spec);
    if path.exists() {
        return load(path);
    }
    if let Some((a, b)) = spec.split_once(',') {
        return caspr::load_pair(Path::new(a.trim()), Path::new(b.trim()));
    }
    if crate::presets::NAMES.iter().any(|n| n.eq_ignore_ascii_case(spec)) {
        return crate::presets::by_name(spec);
    }
    Err(ModelError::new(ErrorKind::Io).with_file(spec).with_detail(std::format!(
        "no such file, and not a preset ({})",
        crate::presets::NAMES.join(", ")
    )))
}

/// Writes a model as native TOML or JSON, chosen by the extension of `path`.
pub fn save(model: &RobotModel, path: &Path) -> Result<()> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let text = match ext.as_deref() {
        Some("toml") => to_toml_string(model)?,
        Some("json") => to_json_string(model)?,
        _ => {
            return Err(ModelError::new(ErrorKind::Unsupported)
                .with_file(path.display().to_string())
                .with_detail("write .toml or .json"));
        }
    };
    std::fs::write(path, text).map_err(|e| {
        ModelError::new(ErrorKind::Io)
            .with_file(path.display().to_string())
            .with_detail(e.to_string())
    })
}

/// The common z of every anchor and attachment, when they all lie in one plane
/// `z = c` (to 1e-9 m).
pub(crate) fn common_z(cables: &[Cable]) -> Option<f64> {
    let first = cables.first()?.anchor.z;
    cables
        .iter()
        .flat_map(|c| [c.anchor.z, c.attachment.z])
        .all(|z| (z - first).abs() <= 1e-9)
        .then_some(first)
}

/// Makes `model` a planar robot in the plane of its points: the z of every anchor,
/// attachment and of the centre of mass is dropped. The caller checked [`common_z`].
pub(crate) fn flatten_to_plane(model: &mut RobotModel) {
    model.motion_pattern = MotionPattern::Planar;
    for c in &mut model.cables {
        c.anchor.z = 0.0;
        c.attachment.z = 0.0;
    }
    model.platform.com.z = 0.0;
}
