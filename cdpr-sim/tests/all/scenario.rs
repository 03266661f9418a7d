//! Scenario files: the fault kinds as a tagged enum, their defaults, and the errors that
//! name the field at fault.

use cdpr_sim::Fault;
use cdpr_sim::scenario::{FaultSpec, Scenario, ScenarioError};

/// A scenario file with `faults` appended (TOML `[[faults]]` tables).
fn with_faults(faults: &str) -> String {
    format!(
        "format = 1\nname = \"f\"\ntension_min = 100.0\ntension_max = 400.0\n\
         start = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]\n{faults}"
    )
}

fn parse(text: &str) -> Result<Scenario, String> {
    let s: Scenario = toml::from_str(text).map_err(|e| e.to_string())?;
    s.check().map_err(|e| e.to_string())?;
    Ok(s)
}

/// The module docs' example, kept in sync by hand: it must parse.
pub(crate) const DOC_EXAMPLE: &str = r#"
format = 1
name = "my-path"
tension_min = 100.0
tension_max = 400.0
start = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
initial_dwell = 2.0
quick_end = 10.0

[[segments]]
to = [-1.5, 0.0, 1.5, 0.0, 0.0, 0.0]
duration = 6.0
dwell = 2.0

[[payloads]]
time = 7.0
mass = 11.5
com = [0.0, 0.0, 0.0]
inertia = [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]]

[[faults]]
kind = "load_pin_lost"
time = 20.0
cable = 3

[[faults]]
kind = "encoder_glitch"
time = 21.0
axis = 4
duration = 0.05
counts = 500

[[faults]]
kind = "drive_fault"
time = 25.0
axis = 6
code = 0x2310
"#;

#[test]
fn every_fault_kind_parses_to_the_plants_fault_with_indices_from_zero() {
    let text = with_faults(
        r#"
[[faults]]
kind = "load_pin_lost"
time = 1.0
cable = 3
[[faults]]
kind = "load_pin_stuck"
time = 1.5
cable = 8
[[faults]]
kind = "encoder_glitch"
time = 2.0
axis = 1
duration = 0.05
counts = 500
[[faults]]
kind = "cable_slack"
time = 2.5
cable = 5
payout = 0.02
[[faults]]
kind = "drive_fault"
time = 3.0
axis = 6
code = 29952
[[faults]]
kind = "controller_stall"
time = 3.5
duration = 0.08
"#,
    );
    let s = parse(&text).unwrap();
    let faults = s.plant_faults(8).unwrap();
    assert_eq!(
        faults,
        vec![
            Fault::LoadPinLost { cable: 2, time: 1.0 },
            Fault::LoadPinStuck { cable: 7, time: 1.5 },
            Fault::EncoderGlitch { axis: 0, time: 2.0, duration: 0.05, counts: 500 },
            Fault::CableSlack { cable: 4, time: 2.5, payout: 0.02 },
            Fault::DriveFault { axis: 5, time: 3.0, code: 0x7500 },
            Fault::ControllerStall { time: 3.5, duration: 0.08 },
        ]
    );
    let doc = parse(DOC_EXAMPLE).unwrap();
    assert_eq!(doc.faults.len(), 3);
    assert_eq!(
        doc.plant_faults(8).unwrap()[2],
        Fault::DriveFault { axis: 5, time: 25.0, code: 0x2310 }
    );
}

#[test]
fn absent_fields_take_the_documented_defaults() {
    let text = with_faults(
        r#"
[[faults]]
kind = "encoder_glitch"
time = 1.0
axis = 2
[[faults]]
kind = "cable_slack"
time = 1.0
cable = 2
[[faults]]
kind = "drive_fault"
time = 1.0
axis = 2
[[faults]]
kind = "controller_stall"
time = 1.0
"#,
    );
    let faults = parse(&text).unwrap().plant_faults(8).unwrap();
    assert_eq!(
        faults,
        vec![
            Fault::EncoderGlitch { axis: 1, time: 1.0, duration: 0.1, counts: 1000 },
            Fault::CableSlack { cable: 1, time: 1.0, payout: 0.05 },
            Fault::DriveFault { axis: 1, time: 1.0, code: 0x7500 },
            Fault::ControllerStall { time: 1.0, duration: 0.1 },
        ]
    );
}

#[test]
fn unknown_kinds_and_fields_are_refused() {
    for (faults, expect) in [
        ("kind = \"tornado\"\ntime = 1.0", "tornado"),
        // `amount` was the old catch-all field; each kind now has its own.
        ("kind = \"cable_slack\"\ntime = 1.0\ncable = 1\namount = 0.02", "amount"),
        // An encoder has an axis, not a cable.
        ("kind = \"encoder_glitch\"\ntime = 1.0\ncable = 1", "cable"),
        ("kind = \"load_pin_lost\"\ntime = 1.0", "cable"),
        ("kind = \"load_pin_lost\"\ncable = 1", "time"),
        // A fractional count is not silently truncated (the parser names the value and
        // the table: the fields of a tagged table reach serde without their names).
        ("kind = \"encoder_glitch\"\ntime = 1.0\naxis = 1\ncounts = 500.5", "500.5"),
    ] {
        let err = parse(&with_faults(&format!("[[faults]]\n{faults}\n"))).unwrap_err();
        assert!(err.contains(expect), "{faults:?}: {err}");
    }
}

#[test]
fn out_of_range_values_are_refused_naming_the_field() {
    for (faults, field) in [
        ("kind = \"drive_fault\"\ntime = 1.0\naxis = 1\ncode = -1", "faults[0].code"),
        ("kind = \"drive_fault\"\ntime = 1.0\naxis = 1\ncode = 70000", "faults[0].code"),
        ("kind = \"encoder_glitch\"\ntime = 1.0\naxis = 1\ncounts = -5", "faults[0].counts"),
        ("kind = \"encoder_glitch\"\ntime = 1.0\naxis = 1\ncounts = 0", "faults[0].counts"),
        (
            "kind = \"encoder_glitch\"\ntime = 1.0\naxis = 1\ncounts = 4294967296",
            "faults[0].counts",
        ),
        ("kind = \"encoder_glitch\"\ntime = 1.0\naxis = 1\nduration = -0.1", "faults[0].duration"),
        ("kind = \"load_pin_lost\"\ntime = 1.0\ncable = 0", "faults[0].cable"),
        ("kind = \"load_pin_stuck\"\ntime = -1.0\ncable = 1", "faults[0].time"),
        ("kind = \"cable_slack\"\ntime = 1.0\ncable = 1\npayout = nan", "faults[0].payout"),
        ("kind = \"controller_stall\"\ntime = 1.0\nduration = inf", "faults[0].duration"),
    ] {
        let err = parse(&with_faults(&format!("[[faults]]\n{faults}\n"))).unwrap_err();
        assert!(err.starts_with(field), "{faults:?}: {err}");
    }
    // Beyond the robot's cables: only the robot knows.
    let s = parse(&with_faults("[[faults]]\nkind = \"load_pin_lost\"\ntime = 1.0\ncable = 9\n"))
        .unwrap();
    match s.plant_faults(8).unwrap_err() {
        ScenarioError::NoSuchCable { field, value: 9, cables: 8 } => {
            assert_eq!(field, "faults[0].cable")
        }
        e => panic!("{e:?}"),
    }
    assert_eq!(s.plant_faults(9).unwrap(), vec![Fault::LoadPinLost { cable: 8, time: 1.0 }]);
}

#[test]
fn faults_round_trip_through_toml() {
    let s = parse(DOC_EXAMPLE).unwrap();
    let text = toml::to_string(&s).unwrap();
    assert!(text.contains("kind = \"encoder_glitch\""), "{text}");
    assert_eq!(parse(&text).unwrap(), s);
    let spec = FaultSpec::ControllerStall { time: 1.0, duration: 0.2 };
    assert_eq!(spec.time(), 1.0);
}
