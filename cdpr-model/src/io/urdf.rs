//! URDF import (parsed by `urdf-rs`), with a naming convention for the cable robot.
//!
//! URDF describes trees of links and joints; a cable robot is read from it by names:
//!
//! - **Platform**: the link named `platform` ([`DEFAULT_PLATFORM_LINK`]; pick another with
//!   [`UrdfSettings::platform_link`]). Its `<inertial>` gives the mass, the centre of mass
//!   (`<origin xyz>`, in the platform frame) and the inertia about the centre of mass,
//!   rotated from the inertial frame (`<origin rpy>`) to the platform frame. A platform
//!   link without `<inertial>` is an error: `urdf-rs` fills a missing tag with zeros, and
//!   a zero mass is never loaded.
//! - **Motion pattern**: from the joint whose child is the platform: `floating` (or no
//!   such joint) is `3T3R`; `planar` with axis z is `2T1R`. Other joint types are
//!   unsupported.
//! - **Attachment points** `b_i`: the links `attachment_<i>` ([`ATTACHMENT_PREFIX`]), each
//!   the child of a `fixed` joint whose parent is the platform; `b_i` is that joint's
//!   `<origin xyz>`.
//! - **Drawing points** `a_i`: the links `anchor_<i>` ([`ANCHOR_PREFIX`]), each the child
//!   of a `fixed` joint whose parent is the base link (the same link for all anchors, not
//!   the platform); `a_i` is that joint's `<origin xyz>`, in the base link's frame.
//!   Anchors are point anchors (URDF has no pulley radius).
//! - Cable i joins `anchor_<i>` and `attachment_<i>`: the two index sets must be equal
//!   (any integers; cables are ordered by index). Several attachment links may share a
//!   point. The prefixes are reserved: a link named `anchor_x` is an error.
//! - **Tension limits**: the maximum is the `effort` of the anchor joint's `<limit>`
//!   (URDF's largest actuator force; `urdf-rs` requires `velocity` in a `<limit>`, any
//!   value), else [`UrdfSettings::tension_max`]; the minimum is
//!   [`UrdfSettings::tension_min`] (0 N by default).
//! - **Shape**: a single `<collision>` box of the platform link, unrotated, becomes the
//!   platform's box shape.
//!
//! The winch and the cable material are not in URDF (it has no element for a drum, a
//! gearbox, a motor's limits or inertia, or a rope, and `urdf-rs` drops unknown
//! elements, so no extension element is read either): [`Winch::default`] (HRPCable's
//! winch, with [`Winch::DEFAULT_MOTOR_ACCELERATION_LIMIT`] and
//! [`Winch::DEFAULT_MOTOR_INERTIA`]) and [`CableProperties::default`] (a 6 mm steel rope)
//! apply, and the model's [`defaulted`](RobotModel::defaulted) lists all their fields.
//! Give the robot's own values in a native copy (`cdpr model convert`). A minimal file:
//!
//! ```xml
//! <robot name="two_cables">
//!   <link name="world"/>
//!   <link name="platform">
//!     <inertial>
//!       <origin xyz="0 0 0.1" rpy="0 0 0"/>
//!       <mass value="10"/>
//!       <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
//!     </inertial>
//!   </link>
//!   <joint name="platform_joint" type="floating">
//!     <parent link="world"/><child link="platform"/>
//!   </joint>
//!   <link name="anchor_1"/>
//!   <joint name="anchor_1_joint" type="fixed">
//!     <parent link="world"/><child link="anchor_1"/>
//!     <origin xyz="-2 -2 3"/>
//!     <limit effort="500" velocity="0"/>
//!   </joint>
//!   <link name="attachment_1"/>
//!   <joint name="attachment_1_joint" type="fixed">
//!     <parent link="platform"/><child link="attachment_1"/>
//!     <origin xyz="-0.1 -0.1 0.1"/>
//!   </joint>
//!   <!-- ... one anchor and one attachment for each cable ... -->
//! </robot>
//! ```

use std::collections::BTreeMap;
use std::format;
use std::path::Path;
use std::string::{String, ToString};
use std::vec::Vec;

use nalgebra::{Matrix3, Vector3};
use urdf_rs::{Geometry, JointType};

use super::xml::{elements, line_of, parse_document};
use crate::error::{ErrorKind, ModelError, Result};
use crate::model::{
    Cable, CableProperties, DefaultedField, Platform, RobotModel, STANDARD_GRAVITY, Winch,
};
use crate::pattern::MotionPattern;
use crate::pose::{rot_x, rot_y, rot_z};
use crate::shape::Shape;

/// The platform link's name when none is given.
pub const DEFAULT_PLATFORM_LINK: &str = "platform";
/// Links named `anchor_<i>` are the drawing points.
pub const ANCHOR_PREFIX: &str = "anchor_";
/// Links named `attachment_<i>` are the attachment points.
pub const ATTACHMENT_PREFIX: &str = "attachment_";

/// How to read a URDF file as a cable robot. Build with [`UrdfSettings::default`] and
/// the builder methods.
///
/// ```
/// use cdpr_model::io::urdf::UrdfSettings;
/// let s = UrdfSettings::default().platform_link("plate").tension_max(300.0);
/// assert_eq!(s.platform_link, "plate");
/// assert_eq!((s.tension_min, s.tension_max), (0.0, Some(300.0)));
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct UrdfSettings {
    /// The link that is the platform.
    pub platform_link: String,
    /// The minimum tension of every cable (N).
    pub tension_min: f64,
    /// The maximum tension of cables whose anchor joint has no `<limit effort>` (N).
    pub tension_max: Option<f64>,
}

impl Default for UrdfSettings {
    fn default() -> Self {
        UrdfSettings {
            platform_link: DEFAULT_PLATFORM_LINK.into(),
            tension_min: 0.0,
            tension_max: None,
        }
    }
}

impl UrdfSettings {
    /// Sets [`UrdfSettings::platform_link`].
    pub fn platform_link(mut self, link: impl Into<String>) -> Self {
        self.platform_link = link.into();
        self
    }
    /// Sets [`UrdfSettings::tension_min`] (N).
    pub fn tension_min(mut self, tension: f64) -> Self {
        self.tension_min = tension;
        self
    }
    /// Sets [`UrdfSettings::tension_max`] (N), for anchors without `<limit effort>`.
    pub fn tension_max(mut self, tension: f64) -> Self {
        self.tension_max = Some(tension);
        self
    }
}

/// Loads a URDF file; `platform_link` overrides the platform link's name.
pub fn load(path: &Path, platform_link: Option<&str>) -> Result<RobotModel> {
    let mut settings = UrdfSettings::default();
    if let Some(link) = platform_link {
        settings = settings.platform_link(link);
    }
    load_with(path, &settings)
}

/// Loads a URDF file with `settings`.
pub fn load_with(path: &Path, settings: &UrdfSettings) -> Result<RobotModel> {
    let text = super::read_text(path)?;
    parse(&text, &path.display().to_string(), settings)
}

/// `R = Rz(yaw) Ry(pitch) Rx(roll)`, URDF's `rpy`.
fn rpy_matrix(rpy: &[f64; 3]) -> Matrix3<f64> {
    rot_z(rpy[2]) * rot_y(rpy[1]) * rot_x(rpy[0])
}

/// Reads a URDF document; `source` names it in errors.
pub fn parse(text: &str, source: &str, settings: &UrdfSettings) -> Result<RobotModel> {
    // roxmltree for line numbers and for what urdf-rs cannot tell (a missing <inertial>).
    let doc = parse_document(text, source)?;
    let root = doc.root_element();
    let named = |tag: &str, name: &str| {
        elements(root).find(|n| n.has_tag_name(tag) && n.attribute("name") == Some(name))
    };
    let line_of_named = |tag: &str, name: &str| named(tag, name).map_or(line_of(root), line_of);
    let err = |line: usize, field: &str, detail: String| {
        ModelError::new(ErrorKind::Parse)
            .with_file(source)
            .with_line(line)
            .with_field(field)
            .with_detail(detail)
    };

    let robot = urdf_rs::read_from_string(text).map_err(|e| {
        ModelError::new(ErrorKind::Parse).with_file(source).with_detail(format!("URDF: {e}"))
    })?;
    let platform_name = settings.platform_link.as_str();
    let link = robot.links.iter().find(|l| l.name == platform_name).ok_or_else(|| {
        err(
            line_of(root),
            "platform_link",
            format!("no <link name={platform_name:?}> (the platform)"),
        )
    })?;
    let inertial = &link.inertial;
    let i = &inertial.inertia;
    // urdf-rs reads a missing <inertial> as zeros; look at the XML to tell, and treat an
    // all-zero block as missing when the XML cannot say.
    let link_el = named("link", platform_name);
    let has_inertial = match link_el {
        Some(el) => elements(el).any(|n| n.has_tag_name("inertial")),
        None => {
            inertial.mass.value != 0.0
                || [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz].iter().any(|&v| v != 0.0)
        }
    };
    if !has_inertial {
        return Err(err(
            link_el.map_or(line_of(root), line_of),
            "platform.inertial",
            format!(
                "the platform link {platform_name:?} has no <inertial>: its mass and inertia are required"
            ),
        ));
    }
    let local = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    let r = rpy_matrix(&inertial.origin.rpy);
    let inertia = r * local * r.transpose();
    let com = Vector3::from(*inertial.origin.xyz);

    let mut pattern = MotionPattern::Spatial;
    if let Some(j) = robot.joints.iter().find(|j| j.child.link == platform_name) {
        match j.joint_type {
            JointType::Floating => {}
            JointType::Planar => {
                let axis = Vector3::from(*j.axis.xyz).try_normalize(1e-12);
                let along_z = axis.is_some_and(|a| a.x.abs() < 1e-9 && a.y.abs() < 1e-9);
                if !along_z {
                    return Err(ModelError::new(ErrorKind::Unsupported)
                        .with_file(source)
                        .with_line(line_of_named("joint", &j.name))
                        .with_field("platform_joint.axis")
                        .with_detail(
                            "a planar platform joint must have axis z (motion in the xy plane)",
                        ));
                }
                pattern = MotionPattern::Planar;
            }
            ref other => {
                return Err(ModelError::new(ErrorKind::Unsupported)
                    .with_file(source)
                    .with_line(line_of_named("joint", &j.name))
                    .with_field("platform_joint.type")
                    .with_detail(format!(
                        "the platform joint {:?} is {other:?}; expected floating or planar",
                        j.name
                    )));
            }
        }
    }

    let index = |name: &str, prefix: &str, joint: &str| -> Result<Option<i64>> {
        let Some(suffix) = name.strip_prefix(prefix) else { return Ok(None) };
        suffix.parse::<i64>().map(Some).map_err(|_| {
            err(
                line_of_named("joint", joint),
                "link name",
                format!("link {name:?} should be {prefix}<integer>"),
            )
        })
    };
    let mut anchors: BTreeMap<i64, (Vector3<f64>, Option<f64>, String)> = BTreeMap::new();
    let mut attachments: BTreeMap<i64, Vector3<f64>> = BTreeMap::new();
    let mut base: Option<String> = None;
    for j in &robot.joints {
        let line = || line_of_named("joint", &j.name);
        let child = j.child.link.as_str();
        let xyz = Vector3::from(*j.origin.xyz);
        if let Some(k) = index(child, ATTACHMENT_PREFIX, &j.name)? {
            if j.joint_type != JointType::Fixed || j.parent.link != platform_name {
                return Err(err(
                    line(),
                    "attachment joint",
                    format!(
                        "{child:?} must be fixed to the platform {platform_name:?} by a fixed joint"
                    ),
                ));
            }
            if attachments.insert(k, xyz).is_some() {
                return Err(err(line(), "attachment", format!("{child:?} appears twice")));
            }
        } else if let Some(k) = index(child, ANCHOR_PREFIX, &j.name)? {
            if j.joint_type != JointType::Fixed || j.parent.link == platform_name {
                return Err(err(
                    line(),
                    "anchor joint",
                    format!("{child:?} must be fixed to the base link by a fixed joint"),
                ));
            }
            match &base {
                Some(b) if *b != j.parent.link => {
                    return Err(err(
                        line(),
                        "anchor joint",
                        format!(
                            "anchors hang from {b:?} and {:?}; all must share the base link",
                            j.parent.link
                        ),
                    ));
                }
                Some(_) => {}
                None => base = Some(j.parent.link.clone()),
            }
            let effort = (j.limit.effort > 0.0).then_some(j.limit.effort);
            if anchors.insert(k, (xyz, effort, j.name.clone())).is_some() {
                return Err(err(line(), "anchor", format!("{child:?} appears twice")));
            }
        }
    }
    let a_keys: Vec<i64> = anchors.keys().copied().collect();
    let b_keys: Vec<i64> = attachments.keys().copied().collect();
    if a_keys != b_keys {
        return Err(err(
            line_of(root),
            "cables",
            format!(
                "anchor_<i> links {a_keys:?} and attachment_<i> links {b_keys:?} must have the same indices"
            ),
        ));
    }
    let mut cables = Vec::with_capacity(a_keys.len());
    for (k, (anchor, effort, joint)) in &anchors {
        let tension_max = effort.or(settings.tension_max).ok_or_else(|| {
            err(
                line_of_named("joint", joint),
                "tension_max",
                format!(
                    "joint {joint:?} has no <limit effort> and no default maximum tension was given"
                ),
            )
            .with_cable(cables.len())
        })?;
        cables.push(Cable::new(*anchor, attachments[k], settings.tension_min, tension_max));
    }

    let shape = match link.collision.as_slice() {
        [c] if c.origin.rpy.iter().all(|&v| v == 0.0) => match &c.geometry {
            Geometry::Box { size } => Some(Shape::Box {
                center: Vector3::from(*c.origin.xyz),
                half_extents: Vector3::from(**size) / 2.0,
            }),
            _ => None,
        },
        _ => None,
    };

    let mut model = RobotModel {
        name: robot.name.clone(),
        motion_pattern: pattern,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform { mass: inertial.mass.value, com, inertia, shape },
        gravity: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    };
    model.mark_defaulted(DefaultedField::WINCH.into_iter().chain(DefaultedField::CABLE_PROPERTIES));
    if pattern.is_planar() {
        if super::common_z(&model.cables).is_none() {
            return Err(err(
                line_of(root),
                "anchor.z",
                "a planar robot needs every anchor and attachment at one height z".into(),
            ));
        }
        super::flatten_to_plane(&mut model);
        model.platform.shape = None;
    }
    model.validate().map_err(|e| if e.file().is_some() { e } else { e.with_file(source) })?;
    Ok(model)
}
