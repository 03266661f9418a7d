//! The robot's own actuation data (issue 16, item 4): the winch's motor acceleration limit
//! and rotor inertia, and the cable material, read by every format that has them, with
//! documented defaults recorded in `defaulted` where a file has none.

use crate::common::fixture;
use cdpr_model::io::{self, caspr, wirex};
use cdpr_model::{CableProperties, DefaultedField as D, ErrorKind, Winch, presets};

fn box_wcrfx() -> String {
    std::fs::read_to_string(fixture("box.wcrfx")).unwrap()
}

#[test]
fn the_defaults_are_the_documented_hrpcable_values() {
    let w = Winch::default();
    // The simulator's drives have always limited the motor to 2e4 rad/s^2; the rotor
    // inertia is the HRPCable winch's motor of WireX's file.
    assert_eq!(w.motor_acceleration_limit, 2e4);
    assert_eq!(w.motor_inertia, 0.001527);
    // The HRPCable preset writes them explicitly, with the same values: its results do
    // not depend on the defaults.
    let hrpcable = presets::hrpcable();
    assert_eq!(hrpcable.winch, w);
    assert_eq!(hrpcable.defaulted, []);
    assert_eq!(D::MotorAccelerationLimit.name(), "winch.motor_acceleration_limit");
    assert_eq!(D::MotorInertia.name(), "winch.motor_inertia");
    assert_eq!(D::MotorInertia.value(&hrpcable), 0.001527);
}

#[test]
fn the_native_format_reads_and_writes_the_motor_data() {
    let model = io::load(&fixture("box.toml")).unwrap();
    assert_eq!((model.winch.motor_acceleration_limit, model.winch.motor_inertia), (1500.0, 4e-4));
    assert_eq!(model.defaulted, []);
    for text in [io::to_toml_string(&model).unwrap(), io::to_json_string(&model).unwrap()] {
        assert!(text.contains("motor_acceleration_limit") && text.contains("motor_inertia"));
    }
    let toml = io::to_toml_string(&model).unwrap();
    let back = io::from_toml_str(&toml).unwrap();
    assert_eq!(back.winch, model.winch);
    let json = io::to_json_string(&model).unwrap();
    assert_eq!(io::from_json_str(&json).unwrap().winch, model.winch);

    // A [winch] without them: the defaults, recorded, and everything else as written.
    let text = std::fs::read_to_string(fixture("box.toml")).unwrap();
    let older = text
        .lines()
        .filter(|l| !l.starts_with("motor_acceleration_limit") && !l.starts_with("motor_inertia"))
        .collect::<Vec<_>>()
        .join("\n");
    let model = io::from_toml_str(&older).unwrap();
    assert_eq!(model.defaulted, [D::MotorAccelerationLimit, D::MotorInertia]);
    assert_eq!(model.winch.motor_acceleration_limit, Winch::DEFAULT_MOTOR_ACCELERATION_LIMIT);
    assert_eq!(model.winch.motor_inertia, Winch::DEFAULT_MOTOR_INERTIA);
    assert_eq!(model.winch.gear_ratio, 10.0);
}

#[test]
fn bad_motor_data_is_a_typed_error_naming_the_field() {
    let text = std::fs::read_to_string(fixture("box.toml")).unwrap();
    for (line, value, kind, field) in [
        (
            "motor_inertia = 0.0004",
            "motor_inertia = 0.0",
            ErrorKind::InvalidWinch,
            "winch.motor_inertia",
        ),
        (
            "motor_inertia = 0.0004",
            "motor_inertia = -1e-3",
            ErrorKind::InvalidWinch,
            "winch.motor_inertia",
        ),
        (
            "motor_inertia = 0.0004",
            "motor_inertia = nan",
            ErrorKind::NonFinite,
            "winch.motor_inertia",
        ),
        (
            "motor_acceleration_limit = 1500.0",
            "motor_acceleration_limit = 0.0",
            ErrorKind::InvalidWinch,
            "winch.motor_acceleration_limit",
        ),
        (
            "motor_acceleration_limit = 1500.0",
            "motor_acceleration_limit = inf",
            ErrorKind::NonFinite,
            "winch.motor_acceleration_limit",
        ),
    ] {
        assert!(text.contains(line));
        let err = io::from_toml_str(&text.replace(line, value)).unwrap_err();
        assert_eq!((err.kind(), err.field()), (kind, Some(field)), "{value}: {err}");
        assert!(err.to_string().contains(field), "{err}");
    }
}

#[test]
fn wirex_reads_the_motor_and_treats_0_as_not_set() {
    let model = wirex::parse(&box_wcrfx(), "box.wcrfx", "box").unwrap();
    // <motor inertia="0.0004" angular_acceleration="1500">.
    assert_eq!((model.winch.motor_inertia, model.winch.motor_acceleration_limit), (4e-4, 1500.0));
    assert!(!model.defaulted.contains(&D::MotorInertia));
    // As WireLib writes an unset number: 0.
    let unset = box_wcrfx()
        .replace("angular_acceleration=\"1500\"", "angular_acceleration=\"0\"")
        .replace("inertia=\"0.0004\"", "inertia=\"0.000000\"");
    let model = wirex::parse(&unset, "box.wcrfx", "box").unwrap();
    assert_eq!(model.winch.motor_acceleration_limit, Winch::DEFAULT_MOTOR_ACCELERATION_LIMIT);
    assert_eq!(model.winch.motor_inertia, Winch::DEFAULT_MOTOR_INERTIA);
    assert_eq!(model.defaulted, [D::MotorAccelerationLimit, D::MotorInertia, D::Damping]);
    // A negative one is read, and refused by the validation, naming it.
    let negative = box_wcrfx().replace("inertia=\"0.0004\"", "inertia=\"-0.0004\"");
    let err = wirex::parse(&negative, "box.wcrfx", "box").unwrap_err();
    assert_eq!(err.field(), Some("winch.motor_inertia"), "{err}");
    assert_eq!(err.file(), Some("box.wcrfx"));
}

fn caspr_box(cables: &str) -> Result<cdpr_model::RobotModel, cdpr_model::ModelError> {
    let bodies = std::fs::read_to_string(fixture("caspr_box/box_bodies.xml")).unwrap();
    caspr::parse(&bodies, "box_bodies.xml", cables, "box_cables.xml")
}

#[test]
fn caspr_reads_the_linear_springs_stiffness_and_the_diameter() {
    let text = std::fs::read_to_string(fixture("caspr_box/box_cables.xml")).unwrap();
    let ideal = caspr_box(&text).unwrap();
    assert_eq!(ideal.cable_properties, CableProperties::default());

    // Every cable of the set a linear spring with K = EA = 2e6 N and a 5 mm rope.
    let springs = text
        .replace("<cable_ideal", "<cable_linear_spring")
        .replace("</cable_ideal>", "</cable_linear_spring>")
        .replace(
            "<force_min>5</force_min>",
            "<force_min>5</force_min><K>2e6</K><diameter>0.005</diameter>",
        );
    let model = caspr_box(&springs).unwrap();
    let default = CableProperties::default();
    assert_eq!(model.cable_properties.axial_stiffness, 2e6);
    assert_eq!(model.cable_properties.diameter, 0.005);
    // The damping keeps the default ratio to the stiffness; the mass per metre is the default.
    let ratio = default.damping / default.axial_stiffness;
    assert!((model.cable_properties.damping - ratio * 2e6).abs() <= 1e-9 * ratio * 2e6);
    assert_eq!(model.cable_properties.mass_per_metre, default.mass_per_metre);
    let mut expected: Vec<D> = D::WINCH.into();
    expected.extend([D::Damping, D::MassPerMetre]);
    assert_eq!(model.defaulted, expected);
    // The geometry is the ideal cables'.
    crate::common::assert_same_robot(&model, &ideal, 0.0);

    // One cable with another stiffness: the model has one material; the error names it.
    let first = springs.find("<K>2e6</K>").unwrap();
    let second = first + 1 + springs[first + 1..].find("<K>2e6</K>").unwrap();
    let mut differing = springs.clone();
    differing.replace_range(second..second + "<K>2e6</K>".len(), "<K>3e6</K>");
    let err = caspr_box(&differing).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Unsupported, "{err}");
    assert_eq!((err.cable(), err.field(), err.value()), (Some(1), Some("properties.K"), Some(3e6)));
    assert_eq!(err.file(), Some("box_cables.xml"));
}

#[test]
fn formats_without_actuation_data_say_every_field_is_a_default() {
    // URDF has no winch or cable element: every field is a default, and listed.
    let urdf = io::load(&fixture("box.urdf")).unwrap();
    let everything: Vec<D> = D::WINCH.into_iter().chain(D::CABLE_PROPERTIES).collect();
    assert_eq!(urdf.defaulted, everything);
    assert_eq!(urdf.winch, Winch::default());
}
