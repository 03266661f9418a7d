//! CASPR XML import: a `*_bodies.xml` and `*_cables.xml` pair, or a directory with one of
//! each.
//!
//! Bodies file: `<bodies_system><links><link_rigid>` with `<joint type="..">` and
//! `<physical>` (`<mass>`, `<com_location>`, `<inertia ref="com|joint">` with `Ixx`,
//! `Iyy`, `Izz` and optional products `Ixy`, `Ixz`, `Iyz`, which are 0 when absent). A
//! cable robot has exactly one rigid link, the platform. Joint types:
//!
//! | CASPR joint | motion pattern | pose |
//! |---|---|---|
//! | `SPATIAL_EULER_XYZ` | `3T3R` | `[x, y, z, alpha, beta, gamma]`, `R = Rx Ry Rz`, as here |
//! | `PLANAR_XY` | `2T1R` | `[x, y, theta]` |
//! | `T_XYZ` | `3T` | `[x, y, z]` |
//!
//! Cables file: `<cables default_cable_set=".."><cable_set id=".."><cable_ideal
//! attachment_reference="com|joint">` with `<properties>` (`force_min`, `force_max`)
//! and two `<attachment>`s: `<link>0</link>` is the base (the drawing point), `<link>1`
//! the platform. The set named by `default_cable_set` is read (the first set when the
//! attribute is absent); [`parse_with_cable_set`] picks another. Every `cable_*` element
//! of the set is a cable (other CASPR cable models carry the same fields).
//!
//! Frames: the platform frame is CASPR's joint frame, so the reference point is the
//! joint origin and the pose is CASPR's `q` (plus the joint's `<parent><location>`, a
//! constant offset of the base frame). With `attachment_reference="com"` the platform
//! locations are relative to the centre of mass and are shifted by `com_location` into
//! the joint frame; base locations are absolute either way. With `<inertia ref="joint">`
//! the inertia is moved to the centre of mass by the parallel-axis theorem
//! (`I_G = I_O - m (|c|^2 I - c c^T)`).
//!
//! Planar robots keep all points in one plane `z = c`; z is dropped (an error otherwise).
//! CASPR's planar files give `Ixx = Iyy = 0`, which is legal here: a planar platform only
//! uses `Izz`.
//!
//! Actuation data: the winch is not part of CASPR models, so [`Winch::default`] applies.
//! Of the cable material, CASPR's cable `<properties>` may give:
//!
//! | model field | CASPR source |
//! |---|---|
//! | axial stiffness `EA` (N) | `<K>` of a `cable_linear_spring` (CASPR's stiffness is `K / length`, so `K` is `EA`) |
//! | rope diameter (m) | `<diameter>` of any cable element (0, CASPR's "not given", is ignored) |
//!
//! The model has one cable material for all cables: the cables that give a value must
//! agree (else an [`ErrorKind::Unsupported`] error names the first cable that differs);
//! cables that give none (`cable_ideal`) take it too. What no cable gives keeps
//! [`CableProperties::default`] (the damping always does; a given diameter with the
//! default modulus scales the default stiffness as WireX's does), and the model's
//! [`defaulted`](RobotModel::defaulted) lists every defaulted field. Unknown elements and
//! attributes are ignored; a missing number is an [`ErrorKind::Parse`] error with the
//! file, element and line.

use std::format;
use std::path::{Path, PathBuf};
use std::string::{String, ToString};
use std::vec::Vec;

use nalgebra::{Matrix3, Vector3};
use roxmltree::{Document, Node};

use super::xml::{
    child, elements, error_at, line_of, parse_document, required_child, text_f64, text_numbers,
};
use crate::error::{ErrorKind, ModelError, Result};
use crate::model::{
    Cable, CableProperties, DefaultedField, Platform, RobotModel, STANDARD_GRAVITY, Winch,
};
use crate::pattern::MotionPattern;

/// Loads the CASPR model in `dir`: the one `*_bodies.xml` and the one `*_cables.xml`
/// there (other files, such as `*_trajectories.xml`, are ignored).
pub fn load_dir(dir: &Path) -> Result<RobotModel> {
    let entries = std::fs::read_dir(dir).map_err(|e| {
        ModelError::new(ErrorKind::Io)
            .with_file(dir.display().to_string())
            .with_detail(e.to_string())
    })?;
    let mut bodies = Vec::new();
    let mut cables = Vec::new();
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().to_ascii_lowercase();
        if name.ends_with("bodies.xml") {
            bodies.push(path);
        } else if name.ends_with("cables.xml") {
            cables.push(path);
        }
    }
    let one = |mut v: Vec<PathBuf>, what: &str| -> Result<PathBuf> {
        if v.len() == 1 {
            Ok(v.remove(0))
        } else {
            Err(ModelError::new(ErrorKind::Parse).with_file(dir.display().to_string()).with_detail(
                format!("a CASPR directory needs exactly one *_{what}.xml, found {}", v.len()),
            ))
        }
    };
    let bodies = one(bodies, "bodies")?;
    let cables = one(cables, "cables")?;
    load_pair(&bodies, &cables)
}

/// Loads a bodies file and a cables file, in either order (told apart by their root
/// elements `<bodies_system>` and `<cables>`). The robot is named after the bodies file,
/// without its `_bodies` suffix (`IPAnema_1_bodies.xml` gives `IPAnema_1`).
pub fn load_pair(first: &Path, second: &Path) -> Result<RobotModel> {
    let a = super::read_text(first)?;
    let b = super::read_text(second)?;
    let (sa, sb) = (first.display().to_string(), second.display().to_string());
    let a_is_bodies = root_name(&a, &sa)? == "bodies_system";
    let (bodies, bodies_src, cables, cables_src, bodies_path) =
        if a_is_bodies { (&a, &sa, &b, &sb, first) } else { (&b, &sb, &a, &sa, second) };
    let name = bodies_path
        .file_stem()
        .and_then(|s| s.to_str())
        .map(|s| s.trim_end_matches("_bodies").trim_end_matches("bodies").to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "CASPR robot".into());
    let mut model = parse(bodies, bodies_src, cables, cables_src)?;
    model.name = name;
    Ok(model)
}

fn root_name(text: &str, source: &str) -> Result<String> {
    Ok(parse_document(text, source)?.root_element().tag_name().name().to_string())
}

/// Reads a model from the text of a bodies file and a cables file (the default cable
/// set). `*_source` name the files in errors; the robot takes the rigid link's `name`.
pub fn parse(
    bodies: &str,
    bodies_source: &str,
    cables: &str,
    cables_source: &str,
) -> Result<RobotModel> {
    parse_with_cable_set(bodies, bodies_source, cables, cables_source, None)
}

/// As [`parse`], reading the cable set `cable_set` (by `id`) instead of the default one.
pub fn parse_with_cable_set(
    bodies: &str,
    bodies_source: &str,
    cables: &str,
    cables_source: &str,
    cable_set: Option<&str>,
) -> Result<RobotModel> {
    let bdoc = parse_document(bodies, bodies_source)?;
    let body = read_body(&bdoc, bodies_source)?;
    let cdoc = parse_document(cables, cables_source)?;
    let (mut cable_list, material) = read_cables(&cdoc, cables_source, cable_set, &body.com)?;

    let mut com = body.com;
    if body.pattern.is_planar() {
        let Some(_) = super::common_z(&cable_list) else {
            return Err(ModelError::new(ErrorKind::Parse)
                .with_file(cables_source)
                .with_field("attachment.location.z")
                .with_detail("a PLANAR_XY robot needs every location at one height z"));
        };
        for c in &mut cable_list {
            c.anchor.z = 0.0;
            c.attachment.z = 0.0;
        }
        com.z = 0.0;
    }
    let mut defaulted: Vec<DefaultedField> = DefaultedField::WINCH.into();
    let cable_properties = material.properties(&mut defaulted);
    let mut model = RobotModel {
        name: body.name,
        motion_pattern: body.pattern,
        cables: cable_list,
        winch: Winch::default(),
        cable_properties,
        platform: Platform { mass: body.mass, com, inertia: body.inertia, shape: None },
        gravity: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    };
    model.mark_defaulted(defaulted);
    model.validate().map_err(|e| e.with_file(format!("{bodies_source}, {cables_source}")))?;
    Ok(model)
}

struct Body {
    name: String,
    pattern: MotionPattern,
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

fn read_body(doc: &Document<'_>, source: &str) -> Result<Body> {
    let root = doc.root_element();
    if !root.has_tag_name("bodies_system") {
        return Err(error_at(
            root,
            source,
            format!(
                "expected a CASPR bodies file (<bodies_system>), found <{}>",
                root.tag_name().name()
            ),
        )
        .with_field("bodies_system"));
    }
    let links = required_child(root, "links", source)?;
    let rigid: Vec<Node> = elements(links).filter(|n| n.has_tag_name("link_rigid")).collect();
    if rigid.len() != 1 {
        return Err(ModelError::new(ErrorKind::Unsupported)
            .with_file(source)
            .with_line(line_of(links))
            .with_field("link_rigid")
            .with_value(rigid.len() as f64)
            .with_detail("a cable robot has exactly one rigid link (the platform)"));
    }
    let link = rigid[0];
    let joint = required_child(link, "joint", source)?;
    let kind = joint.attribute("type").map(str::trim).ok_or_else(|| {
        error_at(joint, source, "element <joint> has no attribute `type`").with_field("joint.type")
    })?;
    let pattern = match kind {
        "SPATIAL_EULER_XYZ" => MotionPattern::Spatial,
        "PLANAR_XY" => MotionPattern::Planar,
        "T_XYZ" => MotionPattern::Translational,
        other => {
            return Err(ModelError::new(ErrorKind::Unsupported)
                .with_file(source)
                .with_line(line_of(joint))
                .with_field("joint.type")
                .with_detail(format!(
                    "joint type {other:?}; supported: SPATIAL_EULER_XYZ, PLANAR_XY, T_XYZ"
                )));
        }
    };
    let physical = required_child(link, "physical", source)?;
    let mass = text_f64(required_child(physical, "mass", source)?, source)?;
    let com = Vector3::from(text_numbers::<3>(
        required_child(physical, "com_location", source)?,
        source,
    )?);
    let inertia_el = required_child(physical, "inertia", source)?;
    let get = |n: &str, required: bool| -> Result<f64> {
        match child(inertia_el, n) {
            Some(e) => text_f64(e, source),
            None if required => {
                Err(error_at(inertia_el, source, format!("element <inertia> has no child <{n}>"))
                    .with_field(format!("inertia.{n}")))
            }
            None => Ok(0.0),
        }
    };
    let (ixx, iyy, izz) = (get("Ixx", true)?, get("Iyy", true)?, get("Izz", true)?);
    let (ixy, ixz, iyz) = (get("Ixy", false)?, get("Ixz", false)?, get("Iyz", false)?);
    let mut inertia = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    match inertia_el.attribute("ref").map(str::trim) {
        None | Some("com") => {}
        Some("joint") => {
            inertia -= mass * (Matrix3::identity() * com.norm_squared() - com * com.transpose());
        }
        Some(other) => {
            return Err(error_at(
                inertia_el,
                source,
                format!("inertia ref {other:?}; expected \"com\" or \"joint\""),
            )
            .with_field("inertia.ref"));
        }
    }
    let name = link.attribute("name").unwrap_or("CASPR robot").trim().to_string();
    Ok(Body { name, pattern, mass, com, inertia })
}

/// The cable material that a cable set gives: each value with the first cable giving it.
#[derive(Default)]
struct Material {
    axial_stiffness: Option<(usize, f64)>,
    diameter: Option<(usize, f64)>,
}

impl Material {
    /// Records cable `i`'s value of `field`; a value differing from an earlier cable's is
    /// an error (the model has one material for all cables).
    fn give(
        slot: &mut Option<(usize, f64)>,
        i: usize,
        value: f64,
        field: &str,
        node: Node<'_, '_>,
        source: &str,
    ) -> Result<()> {
        match *slot {
            None => *slot = Some((i, value)),
            Some((_, v)) if v == value => {}
            Some((first, v)) => {
                return Err(ModelError::new(ErrorKind::Unsupported)
                    .with_file(source)
                    .with_line(line_of(node))
                    .with_cable(i)
                    .with_field(field)
                    .with_value(value)
                    .with_detail(format!(
                        "cable {} gives {v}: one cable material is shared by all cables",
                        first + 1
                    )));
            }
        }
        Ok(())
    }

    /// The material, the defaults where no cable gave a value (pushed to `defaulted`).
    fn properties(&self, defaulted: &mut Vec<DefaultedField>) -> CableProperties {
        let default = CableProperties::default();
        let mut p = default;
        match self.diameter {
            Some((_, d)) => p.diameter = d,
            None => defaulted.push(DefaultedField::CableDiameter),
        }
        match self.axial_stiffness {
            Some((_, ea)) => p.axial_stiffness = ea,
            None => {
                p.axial_stiffness = CableProperties::default_axial_stiffness(p.diameter);
                defaulted.push(DefaultedField::AxialStiffness);
            }
        }
        // Recomputed only for another rope, so that no data leaves the default exact.
        if p.axial_stiffness != default.axial_stiffness {
            p.damping = CableProperties::default_damping(p.axial_stiffness);
        }
        defaulted.extend([DefaultedField::Damping, DefaultedField::MassPerMetre]);
        p
    }
}

fn read_cables(
    doc: &Document<'_>,
    source: &str,
    wanted: Option<&str>,
    com: &Vector3<f64>,
) -> Result<(Vec<Cable>, Material)> {
    let root = doc.root_element();
    if !root.has_tag_name("cables") {
        return Err(error_at(
            root,
            source,
            format!("expected a CASPR cables file (<cables>), found <{}>", root.tag_name().name()),
        )
        .with_field("cables"));
    }
    let sets: Vec<Node> = elements(root).filter(|n| n.has_tag_name("cable_set")).collect();
    let wanted = wanted.or_else(|| root.attribute("default_cable_set")).map(str::trim);
    let set = match wanted {
        Some(id) => {
            sets.iter().find(|s| s.attribute("id").map(str::trim) == Some(id)).copied().ok_or_else(
                || {
                    error_at(root, source, format!("no <cable_set id={id:?}>"))
                        .with_field("default_cable_set")
                },
            )?
        }
        None => *sets
            .first()
            .ok_or_else(|| error_at(root, source, "no <cable_set>").with_field("cable_set"))?,
    };
    let mut out = Vec::new();
    let mut material = Material::default();
    for el in elements(set).filter(|n| n.tag_name().name().starts_with("cable_")) {
        let i = out.len();
        let at_cable = |e: ModelError| e.with_cable(i);
        let reference = el.attribute("attachment_reference").map(str::trim);
        let shift = match reference {
            Some("com") => *com,
            Some("joint") => Vector3::zeros(),
            _ => {
                return Err(error_at(
                    el,
                    source,
                    "attachment_reference must be \"com\" or \"joint\"",
                )
                .with_field("attachment_reference")
                .with_cable(i));
            }
        };
        let props = required_child(el, "properties", source).map_err(at_cable)?;
        let tension_min =
            text_f64(required_child(props, "force_min", source).map_err(at_cable)?, source)
                .map_err(at_cable)?;
        let tension_max =
            text_f64(required_child(props, "force_max", source).map_err(at_cable)?, source)
                .map_err(at_cable)?;
        if let Some(k) = child(props, "K") {
            let ea = text_f64(k, source).map_err(at_cable)?;
            Material::give(&mut material.axial_stiffness, i, ea, "properties.K", k, source)?;
        }
        if let Some(d) = child(props, "diameter") {
            let diameter = text_f64(d, source).map_err(at_cable)?;
            if diameter != 0.0 {
                Material::give(
                    &mut material.diameter,
                    i,
                    diameter,
                    "properties.diameter",
                    d,
                    source,
                )?;
            }
        }
        let attachments = required_child(el, "attachments", source).map_err(at_cable)?;
        let (mut anchor, mut attachment) = (None, None);
        for a in elements(attachments).filter(|n| n.has_tag_name("attachment")) {
            let link_el = required_child(a, "link", source).map_err(at_cable)?;
            let link_text = link_el.text().unwrap_or("").trim();
            let link: u32 = link_text.parse().map_err(|_| {
                error_at(link_el, source, format!("<link> is not a link number: {link_text:?}"))
                    .with_field("attachment.link")
                    .with_cable(i)
            })?;
            let location = Vector3::from(
                text_numbers::<3>(required_child(a, "location", source).map_err(at_cable)?, source)
                    .map_err(at_cable)?,
            );
            match link {
                0 if anchor.is_none() => anchor = Some(location),
                1 if attachment.is_none() => attachment = Some(location + shift),
                _ => {
                    return Err(error_at(
                        a,
                        source,
                        format!("attachment on link {link}: a cable goes from link 0 (base) to link 1 (platform), once each"),
                    )
                    .with_field("attachment.link")
                    .with_cable(i));
                }
            }
        }
        let (Some(anchor), Some(attachment)) = (anchor, attachment) else {
            return Err(error_at(
                attachments,
                source,
                "a cable needs one <attachment> on link 0 and one on link 1",
            )
            .with_field("attachments")
            .with_cable(i));
        };
        out.push(Cable { anchor, attachment, pulley: None, tension_min, tension_max });
    }
    Ok((out, material))
}
