//! WireX / WireLib `.wcrfx` import.
//!
//! A `.wcrfx` file is `<models><robot motionpattern=".."><geometry><chain>..</chain>..
//! </geometry><platform mass=".."><inertiatensor ../><centerofgravity ../></platform>
//! </robot><cable ../><winch>..</winch></models>`. What is read, and from where:
//!
//! | model field | WireX source |
//! |---|---|
//! | `motion_pattern` | `robot@motionpattern` (`3R3T`, `3T`, `1R2T`); see *planar files* below |
//! | anchor `a_i` | `chain/base@x,y,z` |
//! | pulley frame `R_Ai` | `chain/base@a11..a33` (`aij` = row i, column j); identity when absent; re-orthonormalised when written with few digits ([`RobotModel::orthonormalize_rotations`]) |
//! | pulley radius | `chain/base@radius`; no pulley when absent or 0 |
//! | attachment `b_i` | `chain/platform@x,y,z` (its `a11..a33` orientation is not used) |
//! | platform mass | `robot/platform@mass` |
//! | inertia | `platform/inertiatensor@Ixx..Izz` (see below) |
//! | centre of mass | `platform/centerofgravity@x,y,z`; the reference point when absent |
//! | `tension_max` | the smallest of `winch/cable@f_max` and `robot/application@max_cable_load` |
//! | `tension_min` | the largest of `cable@minimum_load` and `robot/application@min_cable_load` |
//! | drum radius, gear ratio | `winch/drum@r_drum`, `winch/motor@gear_ratio` |
//! | motor speed limit | `winch/motor@angular_velocity` (rpm) |
//! | motor acceleration limit | `winch/motor@angular_acceleration` (rad/s^2, see below) |
//! | motor rotor inertia | `winch/motor@inertia` (kg m^2) |
//! | cable EA, mass per metre | `cable@elasticity` x the rope area, `cable@weight` (kg/m) |
//!
//! Tolerance: unknown elements and attributes are ignored, numbers may carry whitespace,
//! and the optional parts may be missing: without `<winch>` the [`Winch::default`] is
//! used, without `<cable>` the [`CableProperties::default`]. A 0 in a limit or winch
//! field (`f_max="0"`, `r_drum="0"`, ...) means "not set", as WireLib writes it. When no
//! maximum tension is given at all, [`DEFAULT_TENSION_MAX`] is used. Every number filled
//! in this way is listed in the model's [`defaulted`](RobotModel::defaulted). When several
//! `<winch>` elements exist, the one named by the first chain's `winchtype` is used (else
//! the first; `HRPCables.wcrfx` names a winch it does not contain).
//!
//! Strictness: a missing coordinate, mass or a malformed number is an
//! [`ErrorKind::Parse`] error naming the file, the element and its line.
//!
//! Interpretations (WireLib does not document them):
//! - `cable@radius` is read as the rope **diameter**: both shared files give 0.006 for
//!   the 6 mm ropes (IPAnema's winch description says "2,5mm und 6mm Dyneema Seil", and
//!   [docs/hrpcable.md](https://github.com/cdpr-rs/cdpr/blob/main/docs/hrpcable.md#winch-and-cable) computes HRPCable's EA on a
//!   6 mm rope). `cable@damping` has no
//!   stated unit and is not read (the default damping ratio is kept).
//! - An `<inertiatensor>` with `Ixx` only (as `IPAnema.wcrfx` has) is isotropic,
//!   `Ixx I3`; CASPR's IPAnema 1 model gives `Ixx = Iyy = Izz = 14`, the same tensor.
//!   Missing off-diagonal terms are 0; when both `Ixy` and `Iyx` (etc.) are given they
//!   must agree. Giving some but not all of `Iyy`, `Izz` is an error.
//!
//! Planar files: a file that says `3R3T` but whose points all lie in one plane `z = c`
//! (all base and platform z equal, to 1e-9 m), like `2DIPAnema2.wcrfx`, cannot be a
//! spatial robot (every cable force and moment lies in the plane at `p_z = 0`). It is
//! imported as a planar `2T1R` robot in that plane: z is dropped from the points and
//! from the centre of gravity. A file that says `1R2T` must have its points in one plane
//! too, or it is an error.

use std::format;
use std::path::Path;
use std::string::ToString;
use std::vec::Vec;

use nalgebra::{Matrix3, Vector3};
use roxmltree::Node;

use super::xml::{
    attr_f64, attr_point, child, elements, error_at, parse_document, required_attr_f64,
    required_child,
};
use crate::error::{ErrorKind, ModelError, Result};
use crate::model::{
    Cable, CableProperties, DefaultedField, Platform, Pulley, RobotModel, STANDARD_GRAVITY, Winch,
};
use crate::pattern::MotionPattern;

/// The maximum tension (N) used when a file gives none (no `f_max`, no `max_cable_load`).
pub use super::DEFAULT_TENSION_MAX;

/// Loads a `.wcrfx` file.
pub fn load(path: &Path) -> Result<RobotModel> {
    let text = super::read_text(path)?;
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("wirex");
    parse(&text, &path.display().to_string(), stem)
}

/// Reads a `.wcrfx` document. `source` names the file in errors; `default_name` is the
/// robot's name when the file has none.
pub fn parse(text: &str, source: &str, default_name: &str) -> Result<RobotModel> {
    let doc = parse_document(text, source)?;
    let root = doc.root_element();
    let robot = if root.has_tag_name("robot") {
        root
    } else {
        elements(root).find(|n| n.has_tag_name("robot")).ok_or_else(|| {
            error_at(root, source, "no <robot> element (expected <models><robot ..>)")
                .with_field("robot")
        })?
    };
    let declared = match robot.attribute("motionpattern") {
        Some(p) => MotionPattern::from_name(p).ok_or_else(|| {
            ModelError::new(ErrorKind::Unsupported)
                .with_file(source)
                .with_line(super::xml::line_of(robot))
                .with_field("robot.motionpattern")
                .with_detail(format!("motion pattern {p:?}; supported: 3R3T, 3T, 1R2T"))
        })?,
        None => {
            return Err(error_at(
                robot,
                source,
                "element <robot> has no attribute `motionpattern`",
            )
            .with_field("robot.motionpattern"));
        }
    };

    let geometry = required_child(robot, "geometry", source)?;
    let chains: Vec<Node> = elements(geometry).filter(|n| n.has_tag_name("chain")).collect();
    if chains.is_empty() {
        return Err(error_at(geometry, source, "<geometry> has no <chain>").with_field("chain"));
    }

    // Limits: the cable-level and application-level values; 0 means "not set".
    let set = |v: Option<f64>| v.filter(|&x| x != 0.0);
    let cable_el = elements(root).find(|n| n.has_tag_name("cable"));
    let application = child(robot, "application");
    let winch_el = pick_winch(root, chains[0]);
    let winch_cable = winch_el.and_then(|w| child(w, "cable"));
    let mut max_candidates = Vec::new();
    if let Some(c) = winch_cable {
        max_candidates.extend(set(attr_f64(c, "f_max", source)?));
    }
    let mut min_candidates = Vec::new();
    if let Some(c) = cable_el {
        min_candidates.extend(set(attr_f64(c, "minimum_load", source)?));
    }
    if let Some(a) = application {
        max_candidates.extend(set(attr_f64(a, "max_cable_load", source)?));
        min_candidates.extend(set(attr_f64(a, "min_cable_load", source)?));
    }
    let mut defaulted = Vec::new();
    let tension_max = max_candidates.into_iter().reduce(f64::min).unwrap_or_else(|| {
        defaulted.push(DefaultedField::TensionMax);
        DEFAULT_TENSION_MAX
    });
    let tension_min = min_candidates.into_iter().reduce(f64::max).unwrap_or(0.0);

    let mut cables = Vec::with_capacity(chains.len());
    for (i, chain) in chains.iter().enumerate() {
        let at_cable = |e: ModelError| e.with_cable(i);
        let base = required_child(*chain, "base", source).map_err(at_cable)?;
        let platform = required_child(*chain, "platform", source).map_err(at_cable)?;
        let anchor = attr_point(base, source).map_err(at_cable)?;
        let attachment = attr_point(platform, source).map_err(at_cable)?;
        let radius = set(attr_f64(base, "radius", source).map_err(at_cable)?);
        let pulley = match radius {
            Some(radius) => {
                Some(Pulley { frame: rotation_attrs(base, source).map_err(at_cable)?, radius })
            }
            None => None,
        };
        cables.push(Cable { anchor, attachment, pulley, tension_min, tension_max });
    }

    let platform_el = required_child(robot, "platform", source)?;
    let mass = required_attr_f64(platform_el, "mass", source)?;
    let inertia = inertia_tensor(required_child(platform_el, "inertiatensor", source)?, source)?;
    let com = match child(platform_el, "centerofgravity") {
        Some(c) => attr_point(c, source)?,
        None => Vector3::zeros(),
    };

    let winch = read_winch(winch_el, source, &mut defaulted)?;
    let cable_properties = read_cable(cable_el, source, &mut defaulted)?;

    let name = robot.attribute("name").map(str::trim).filter(|n| !n.is_empty());
    let mut model = RobotModel {
        name: name.unwrap_or(default_name).to_string(),
        motion_pattern: declared,
        cables,
        winch,
        cable_properties,
        platform: Platform { mass, com, inertia, shape: None },
        gravity: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    };
    model.mark_defaulted(defaulted);
    let in_one_plane = super::common_z(&model.cables).is_some();
    match declared {
        MotionPattern::Planar if !in_one_plane => {
            return Err(error_at(
                geometry,
                source,
                "a 1R2T robot needs all base and platform points at one height z",
            )
            .with_field("chain.z"));
        }
        MotionPattern::Planar => super::flatten_to_plane(&mut model),
        MotionPattern::Spatial if in_one_plane => super::flatten_to_plane(&mut model),
        _ => {}
    }
    model
        .orthonormalize_rotations()
        .and_then(|()| model.validate())
        .map_err(|e| if e.file().is_some() { e } else { e.with_file(source) })?;
    Ok(model)
}

/// The `<winch>` named by the chain's `winchtype`, else the first one.
fn pick_winch<'a, 'i>(root: Node<'a, 'i>, chain: Node<'a, 'i>) -> Option<Node<'a, 'i>> {
    let winches: Vec<Node> = elements(root).filter(|n| n.has_tag_name("winch")).collect();
    let wanted = chain.attribute("winchtype").map(str::trim);
    winches
        .iter()
        .find(|w| wanted.is_some() && w.attribute("name").map(str::trim) == wanted)
        .or(winches.first())
        .copied()
}

/// `a11..a33` as a rotation (row i, column j); identity when none is given.
fn rotation_attrs(node: Node<'_, '_>, source: &str) -> Result<Matrix3<f64>> {
    let mut m = Matrix3::identity();
    let mut given = 0;
    for r in 0..3 {
        for c in 0..3 {
            if let Some(v) = attr_f64(node, &format!("a{}{}", r + 1, c + 1), source)? {
                m[(r, c)] = v;
                given += 1;
            }
        }
    }
    match given {
        0 | 9 => Ok(m),
        _ => Err(error_at(node, source, "a rotation needs all of a11..a33, or none")
            .with_field(format!("{}.a11..a33", node.tag_name().name()))),
    }
}

fn inertia_tensor(node: Node<'_, '_>, source: &str) -> Result<Matrix3<f64>> {
    let get = |n: &str| attr_f64(node, n, source);
    let (ixx, iyy, izz) = (get("Ixx")?, get("Iyy")?, get("Izz")?);
    let mut m = match (ixx, iyy, izz) {
        (Some(x), Some(y), Some(z)) => Matrix3::from_diagonal(&Vector3::new(x, y, z)),
        // WireLib writes an isotropic tensor as Ixx alone (IPAnema.wcrfx).
        (Some(x), None, None) => Matrix3::from_diagonal_element(x),
        _ => {
            return Err(error_at(
                node,
                source,
                "<inertiatensor> needs Ixx, Iyy and Izz (or Ixx alone for an isotropic tensor)",
            )
            .with_field("inertiatensor"));
        }
    };
    let names = ["x", "y", "z"];
    for r in 0..3 {
        for c in (r + 1)..3 {
            let upper = get(&format!("I{}{}", names[r], names[c]))?;
            let lower = get(&format!("I{}{}", names[c], names[r]))?;
            let v = match (upper, lower) {
                (Some(u), Some(l)) if u != l => {
                    return Err(error_at(
                        node,
                        source,
                        format!(
                            "I{0}{1} = {u} and I{1}{0} = {l} differ: the tensor must be symmetric",
                            names[r], names[c]
                        ),
                    )
                    .with_field(format!("inertiatensor.I{}{}", names[r], names[c]))
                    .with_value(l));
                }
                (Some(u), _) => u,
                (None, Some(l)) => l,
                (None, None) => 0.0,
            };
            m[(r, c)] = v;
            m[(c, r)] = v;
        }
    }
    Ok(m)
}

/// The winch of `<winch>`; the fields it does not set (or sets to 0) keep
/// [`Winch::default`] and go to `defaulted`.
fn read_winch(
    winch: Option<Node<'_, '_>>,
    source: &str,
    defaulted: &mut Vec<DefaultedField>,
) -> Result<Winch> {
    let mut w = Winch::default();
    let set = |v: Option<f64>| v.filter(|&x| x != 0.0);
    let (mut drum, mut gear, mut speed) = (None, None, None);
    let (mut acceleration, mut inertia) = (None, None);
    if let Some(winch) = winch {
        if let Some(d) = child(winch, "drum") {
            drum = set(attr_f64(d, "r_drum", source)?);
        }
        if let Some(motor) = child(winch, "motor") {
            gear = set(attr_f64(motor, "gear_ratio", source)?);
            speed = set(attr_f64(motor, "angular_velocity", source)?);
            acceleration = set(attr_f64(motor, "angular_acceleration", source)?);
            inertia = set(attr_f64(motor, "inertia", source)?);
        }
    }
    match drum {
        Some(r) => w.drum_radius = r,
        None => defaulted.push(DefaultedField::DrumRadius),
    }
    match gear {
        Some(g) => w.gear_ratio = g,
        None => defaulted.push(DefaultedField::GearRatio),
    }
    match speed {
        Some(rpm) => w.motor_speed_limit = rpm * core::f64::consts::TAU / 60.0,
        None => defaulted.push(DefaultedField::MotorSpeedLimit),
    }
    match acceleration {
        Some(a) => w.motor_acceleration_limit = a,
        None => defaulted.push(DefaultedField::MotorAccelerationLimit),
    }
    match inertia {
        Some(j) => w.motor_inertia = j,
        None => defaulted.push(DefaultedField::MotorInertia),
    }
    Ok(w)
}

/// The cable material of `<cable>`; what it does not set (or sets to 0) keeps
/// [`CableProperties::default`] and goes to `defaulted`. The damping is always the
/// default ratio times the stiffness (`cable@damping` is not read, see the module docs).
fn read_cable(
    cable: Option<Node<'_, '_>>,
    source: &str,
    defaulted: &mut Vec<DefaultedField>,
) -> Result<CableProperties> {
    let mut p = CableProperties::default();
    let Some(cable) = cable else {
        defaulted.extend(DefaultedField::CABLE_PROPERTIES);
        return Ok(p);
    };
    let set = |v: Option<f64>| v.filter(|&x| x != 0.0);
    match set(attr_f64(cable, "radius", source)?) {
        Some(d) => p.diameter = d,
        None => defaulted.push(DefaultedField::CableDiameter),
    }
    if let Some(e) = set(attr_f64(cable, "elasticity", source)?) {
        p.axial_stiffness = e * core::f64::consts::PI * p.diameter * p.diameter / 4.0;
    } else {
        // Keep the default modulus on the file's diameter.
        p.axial_stiffness = CableProperties::default_axial_stiffness(p.diameter);
        defaulted.push(DefaultedField::AxialStiffness);
    }
    p.damping = CableProperties::default_damping(p.axial_stiffness);
    defaulted.push(DefaultedField::Damping);
    match set(attr_f64(cable, "weight", source)?) {
        Some(kg_per_m) => p.mass_per_metre = kg_per_m,
        None => defaulted.push(DefaultedField::MassPerMetre),
    }
    Ok(p)
}
