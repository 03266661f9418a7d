//! The native model file schema (`format = 1`), shared by TOML and JSON.
//!
//! [`ModelFile`] is the serde image of a [`RobotModel`]; converting back and forth is
//! lossless (every `f64` is written in its shortest exact form). Field names match the
//! JSON that `cdpr model show` prints. See `cdpr-model/examples/robot.toml` for a
//! commented example.

use alloc::string::String;
use alloc::vec::Vec;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{ErrorKind, ModelError, Result};
use crate::model::{Cable, CableProperties, DefaultedField, Platform, Pulley, RobotModel, Winch};
use crate::pattern::MotionPattern;
use crate::shape::Shape;

/// The version this crate writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// A model file. Points are 3-vectors (2-vectors for planar robots), matrices are arrays
/// of rows, all in SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Schema version, must be 1.
    pub format: u32,
    /// Robot name.
    pub name: String,
    /// `3T3R`, `3T` or `2T1R`.
    pub motion_pattern: MotionPattern,
    /// Gravity (m/s^2); `[0, 0, -9.81]` when absent.
    #[serde(default)]
    pub gravity: Option<[f64; 3]>,
    /// The cables, in order.
    pub cables: Vec<CableEntry>,
    /// The winch; HRPCable's when absent (and the model's
    /// [`defaulted`](RobotModel::defaulted) says so).
    #[serde(default)]
    pub winch: Option<WinchEntry>,
    /// The cable material; a 6 mm rope when absent (and the model's
    /// [`defaulted`](RobotModel::defaulted) says so).
    #[serde(default)]
    pub cable_properties: Option<CablePropertiesEntry>,
    /// The platform.
    pub platform: PlatformEntry,
}

/// One cable of a [`ModelFile`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CableEntry {
    /// Drawing point `a_i`, base frame (m).
    pub anchor: Vec<f64>,
    /// Attachment point `b_i`, platform frame (m).
    pub attachment: Vec<f64>,
    /// Minimum tension (N).
    pub tension_min: f64,
    /// Maximum tension (N).
    pub tension_max: f64,
    /// Pulley radius (m), with `pulley_frame`.
    #[serde(default)]
    pub pulley_radius: Option<f64>,
    /// Pulley frame `R_Ai` as rows, with `pulley_radius`. A matrix written with few digits
    /// (orthonormal to 1e-5) is replaced by the nearest rotation, and the model's
    /// [`import_notes`](RobotModel::import_notes) say so.
    #[serde(default)]
    pub pulley_frame: Option<[[f64; 3]; 3]>,
}

/// The winch of a [`ModelFile`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WinchEntry {
    /// Drum radius (m).
    pub drum_radius: f64,
    /// Gear ratio.
    pub gear_ratio: f64,
    /// Motor speed limit (rad/s).
    pub motor_speed_limit: f64,
    /// Motor acceleration limit (rad/s^2);
    /// [`Winch::DEFAULT_MOTOR_ACCELERATION_LIMIT`] when absent (and the model's
    /// [`defaulted`](RobotModel::defaulted) says so).
    #[serde(default)]
    pub motor_acceleration_limit: Option<f64>,
    /// Rotor inertia of the motor (kg m^2); [`Winch::DEFAULT_MOTOR_INERTIA`] when absent
    /// (and the model's [`defaulted`](RobotModel::defaulted) says so).
    #[serde(default)]
    pub motor_inertia: Option<f64>,
}

/// The cable material of a [`ModelFile`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CablePropertiesEntry {
    /// Axial stiffness EA (N).
    pub axial_stiffness: f64,
    /// Specific damping (N s).
    pub damping: f64,
    /// Mass per metre (kg/m).
    pub mass_per_metre: f64,
    /// Diameter (m).
    pub diameter: f64,
}

/// The platform of a [`ModelFile`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlatformEntry {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass, platform frame (m).
    pub com: Vec<f64>,
    /// Inertia about the centre of mass, platform frame, rows (kg m^2).
    pub inertia: [[f64; 3]; 3],
    /// Optional shape, platform frame (tagged by `type`: `box`, `ball`, `convex_hull`).
    #[serde(default)]
    pub shape: Option<Shape>,
}

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    core::array::from_fn(|r| core::array::from_fn(|c| m[(r, c)]))
}

fn from_rows(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| r[i][j])
}

fn point_out(v: &Vector3<f64>, planar: bool) -> Vec<f64> {
    if planar { alloc::vec![v.x, v.y] } else { alloc::vec![v.x, v.y, v.z] }
}

fn point_in(v: &[f64], planar: bool, field: &str, cable: Option<usize>) -> Result<Vector3<f64>> {
    let expected = if planar { 2 } else { 3 };
    if v.len() != expected {
        let mut e = ModelError::new(ErrorKind::DimensionMismatch)
            .with_field(field)
            .with_value(v.len() as f64)
            .with_detail(alloc::format!("expected {expected} coordinates"));
        if let Some(c) = cable {
            e = e.with_cable(c);
        }
        return Err(e);
    }
    Ok(Vector3::new(v[0], v[1], if planar { 0.0 } else { v[2] }))
}

impl From<&RobotModel> for ModelFile {
    fn from(m: &RobotModel) -> Self {
        let planar = m.motion_pattern.is_planar();
        ModelFile {
            format: FORMAT_VERSION,
            name: m.name.clone(),
            motion_pattern: m.motion_pattern,
            gravity: Some([m.gravity.x, m.gravity.y, m.gravity.z]),
            cables: m
                .cables
                .iter()
                .map(|c| CableEntry {
                    anchor: point_out(&c.anchor, planar),
                    attachment: point_out(&c.attachment, planar),
                    tension_min: c.tension_min,
                    tension_max: c.tension_max,
                    pulley_radius: c.pulley.map(|p| p.radius),
                    pulley_frame: c.pulley.map(|p| rows(&p.frame)),
                })
                .collect(),
            winch: Some(WinchEntry {
                drum_radius: m.winch.drum_radius,
                gear_ratio: m.winch.gear_ratio,
                motor_speed_limit: m.winch.motor_speed_limit,
                motor_acceleration_limit: Some(m.winch.motor_acceleration_limit),
                motor_inertia: Some(m.winch.motor_inertia),
            }),
            cable_properties: Some(CablePropertiesEntry {
                axial_stiffness: m.cable_properties.axial_stiffness,
                damping: m.cable_properties.damping,
                mass_per_metre: m.cable_properties.mass_per_metre,
                diameter: m.cable_properties.diameter,
            }),
            platform: PlatformEntry {
                mass: m.platform.mass,
                com: point_out(&m.platform.com, planar),
                inertia: rows(&m.platform.inertia),
                shape: m.platform.shape.clone(),
            },
        }
    }
}

impl ModelFile {
    /// Converts to a validated [`RobotModel`].
    pub fn into_model(self) -> Result<RobotModel> {
        if self.format != FORMAT_VERSION {
            return Err(ModelError::new(ErrorKind::Unsupported)
                .with_field("format")
                .with_value(self.format as f64)
                .with_detail(alloc::format!("this version reads format = {FORMAT_VERSION}")));
        }
        let planar = self.motion_pattern.is_planar();
        let mut cables = Vec::with_capacity(self.cables.len());
        for (i, c) in self.cables.iter().enumerate() {
            let pulley = match (c.pulley_radius, c.pulley_frame) {
                (Some(radius), Some(frame)) => Some(Pulley { frame: from_rows(&frame), radius }),
                (None, None) => None,
                (Some(_), None) | (None, Some(_)) => {
                    return Err(ModelError::new(ErrorKind::Parse)
                        .with_cable(i)
                        .with_field("pulley_frame")
                        .with_detail("pulley_radius and pulley_frame go together"));
                }
            };
            cables.push(Cable {
                anchor: point_in(&c.anchor, planar, "anchor", Some(i))?,
                attachment: point_in(&c.attachment, planar, "attachment", Some(i))?,
                pulley,
                tension_min: c.tension_min,
                tension_max: c.tension_max,
            });
        }
        let mut defaulted = Vec::new();
        if self.winch.is_none() {
            defaulted.extend(DefaultedField::WINCH);
        }
        if self.cable_properties.is_none() {
            defaulted.extend(DefaultedField::CABLE_PROPERTIES);
        }
        let winch = match self.winch {
            None => Winch::default(),
            Some(w) => {
                // The motor's acceleration and inertia came later than the other winch
                // fields: files without them keep reading, with the defaults recorded.
                let default = Winch::default();
                if w.motor_acceleration_limit.is_none() {
                    defaulted.push(DefaultedField::MotorAccelerationLimit);
                }
                if w.motor_inertia.is_none() {
                    defaulted.push(DefaultedField::MotorInertia);
                }
                Winch {
                    drum_radius: w.drum_radius,
                    gear_ratio: w.gear_ratio,
                    motor_speed_limit: w.motor_speed_limit,
                    motor_acceleration_limit: w
                        .motor_acceleration_limit
                        .unwrap_or(default.motor_acceleration_limit),
                    motor_inertia: w.motor_inertia.unwrap_or(default.motor_inertia),
                }
            }
        };
        let cable_properties =
            self.cable_properties.map_or_else(CableProperties::default, |c| CableProperties {
                axial_stiffness: c.axial_stiffness,
                damping: c.damping,
                mass_per_metre: c.mass_per_metre,
                diameter: c.diameter,
            });
        let mut model = RobotModel {
            name: self.name,
            motion_pattern: self.motion_pattern,
            cables,
            winch,
            cable_properties,
            platform: Platform {
                mass: self.platform.mass,
                com: point_in(&self.platform.com, planar, "platform.com", None)?,
                inertia: from_rows(&self.platform.inertia),
                shape: self.platform.shape,
            },
            gravity: self
                .gravity
                .map_or(Vector3::new(0.0, 0.0, -crate::model::STANDARD_GRAVITY), Vector3::from),
            defaulted: Vec::new(),
            import_notes: Vec::new(),
        };
        model.mark_defaulted(defaulted);
        model.orthonormalize_rotations()?;
        model.validate()?;
        Ok(model)
    }
}

impl Serialize for RobotModel {
    fn serialize<S: serde::Serializer>(&self, s: S) -> core::result::Result<S::Ok, S::Error> {
        ModelFile::from(self).serialize(s)
    }
}

impl<'de> Deserialize<'de> for RobotModel {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> core::result::Result<Self, D::Error> {
        ModelFile::deserialize(d)?.into_model().map_err(serde::de::Error::custom)
    }
}
