//! The `cdpr model show|validate|convert` contract (issue 2): field names, planar
//! 2-vectors, nulls for absent pulleys, JSON on stdout, errors on stderr with exit code 2,
//! and every kind of `--robot` spec.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn cdpr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cdpr")).args(args).output().expect("run cdpr")
}

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cdpr-model/tests/fixtures")
        .join(name)
        .display()
        .to_string()
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_model");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Runs `cdpr model show --robot spec`, which must succeed with JSON on stdout and
/// nothing on stderr but warnings about defaulted numbers.
fn show(spec: &str) -> Value {
    let out = cdpr(&["model", "show", "--robot", spec]);
    assert!(out.status.success(), "{spec}: {}", String::from_utf8_lossy(&out.stderr));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.lines().all(|l| l.starts_with("warning: ")), "{spec}: stderr {stderr}");
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{spec}: not JSON: {e}"))
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(numbers).collect()
}

/// The fields other tools read, with their shapes.
fn check_contract(v: &Value, planar: bool) {
    let dim = if planar { 2 } else { 3 };
    assert!(v["name"].is_string());
    let pattern = v["motion_pattern"].as_str().unwrap();
    assert!(["3T3R", "3T", "2T1R"].contains(&pattern), "{pattern}");
    let dof = v["dof"].as_u64().unwrap();
    assert_eq!(dof, if pattern == "3T3R" { 6 } else { 3 });
    let cables = v["cables"].as_array().unwrap();
    assert!(cables.len() as u64 >= dof);
    for c in cables {
        assert_eq!(numbers(&c["anchor"]).len(), dim, "{c}");
        assert_eq!(numbers(&c["attachment"]).len(), dim, "{c}");
        assert!(c["tension_min"].as_f64().unwrap() < c["tension_max"].as_f64().unwrap());
        let (radius, frame) = (&c["pulley_radius"], &c["pulley_frame"]);
        assert!(
            c.as_object().unwrap().contains_key("pulley_radius"),
            "pulley_radius present, maybe null"
        );
        assert!(
            c.as_object().unwrap().contains_key("pulley_frame"),
            "pulley_frame present, maybe null"
        );
        assert_eq!(radius.is_null(), frame.is_null());
        if !frame.is_null() {
            assert!(radius.as_f64().unwrap() >= 0.0);
            let f = matrix(frame);
            assert!(f.len() == 3 && f.iter().all(|r| r.len() == 3));
        }
    }
    let p = &v["platform"];
    assert!(p["mass"].as_f64().unwrap() > 0.0);
    assert_eq!(numbers(&p["com"]).len(), 3);
    let inertia = matrix(&p["inertia"]);
    assert!(inertia.len() == 3 && inertia.iter().all(|r| r.len() == 3));
}

#[test]
fn show_hrpcable() {
    let v = show("hrpcable");
    check_contract(&v, false);
    assert_eq!(v["name"], "HRPCable");
    assert_eq!((v["motion_pattern"].as_str(), v["dof"].as_u64()), (Some("3T3R"), Some(6)));
    let cables = v["cables"].as_array().unwrap();
    assert_eq!(cables.len(), 8);
    // docs/hrpcable.md#geometry, cable 1.
    assert_eq!(numbers(&cables[0]["anchor"]), [-4.1948, -1.7756, 3.0136]);
    assert_eq!(numbers(&cables[0]["attachment"]), [-0.2492, 0.2021, 0.1291]);
    assert_eq!(
        (cables[0]["tension_min"].as_f64(), cables[0]["tension_max"].as_f64()),
        (Some(100.0), Some(400.0))
    );
    assert!(cables[0]["pulley_radius"].is_null() && cables[0]["pulley_frame"].is_null());
    assert_eq!(v["platform"]["mass"].as_f64(), Some(23.0305));
    assert_eq!(matrix(&v["platform"]["inertia"])[1], [0.0, 4.0, 0.0]);
}

#[test]
fn show_planar_robots_prints_2_vectors() {
    let v = show("planar4");
    check_contract(&v, true);
    assert_eq!((v["motion_pattern"].as_str(), v["dof"].as_u64()), (Some("2T1R"), Some(3)));
    assert_eq!(numbers(&v["cables"][3]["anchor"]), [1.12, 1.05]);
    assert_eq!(numbers(&v["platform"]["com"]), [0.0, 0.0, 0.0]);
    // A .wcrfx that says 3R3T but is flat is shown as planar.
    let v = show(&fixture("planar.wcrfx"));
    check_contract(&v, true);
    assert_eq!(v["motion_pattern"], "2T1R");
    assert_eq!(numbers(&v["cables"][0]["anchor"]), [-2.0, -1.0]);
    assert_eq!(numbers(&v["cables"][0]["pulley_frame"][0]), [0.0, -1.0, 0.0]);
    assert_eq!(v["cables"][0]["pulley_radius"].as_f64(), Some(0.03));
    assert!(v["cables"][2]["pulley_radius"].is_null());
}

#[test]
fn show_pulleys_of_ipanema1() {
    let v = show("ipanema1");
    check_contract(&v, false);
    assert!(
        v["cables"].as_array().unwrap().iter().all(|c| c["pulley_radius"].as_f64() == Some(0.1))
    );
    assert_eq!(
        matrix(&v["cables"][0]["pulley_frame"]),
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    );
}

#[test]
fn robot_specs_of_every_kind() {
    let native = show(&fixture("box.toml"));
    check_contract(&native, false);
    let wirex = show(&fixture("box.wcrfx"));
    let dir = show(&fixture("caspr_box"));
    let pair = show(&format!(
        "{},{}",
        fixture("caspr_box/box_bodies.xml"),
        fixture("caspr_box/box_cables.xml")
    ));
    let reversed = show(&format!(
        "{},{}",
        fixture("caspr_box/box_cables.xml"),
        fixture("caspr_box/box_bodies.xml")
    ));
    let urdf = show(&fixture("box.urdf"));
    assert_eq!(dir, pair);
    assert_eq!(pair, reversed);
    for v in [&wirex, &dir, &urdf] {
        check_contract(v, false);
        for (a, b) in
            native["cables"].as_array().unwrap().iter().zip(v["cables"].as_array().unwrap())
        {
            for key in ["anchor", "attachment"] {
                let (x, y) = (numbers(&a[key]), numbers(&b[key]));
                assert!(
                    x.iter().zip(&y).all(|(p, q)| (p - q).abs() < 1e-12),
                    "{key}: {x:?} vs {y:?}"
                );
            }
        }
        assert_eq!(v["platform"]["mass"], native["platform"]["mass"]);
    }
}

#[test]
fn validate_prints_one_line() {
    let out = cdpr(&["model", "validate", &fixture("box.toml")]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.trim_end().lines().count(), 1, "{text}");
    assert!(text.starts_with("ok: box (3T3R, n = 6, m = 8"), "{text}");
    assert!(out.stderr.is_empty());
    let out = cdpr(&["model", "validate", "planar4"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("2T1R, n = 3, m = 4") && text.trim_end().lines().count() == 1);
}

/// A model whose file leaves out the winch or the cable material (CASPR and URDF never
/// have them) says so: `validate` adds a warning line naming each defaulted number with
/// its value, `show` prints the warning on stderr and the same JSON as before on stdout.
#[test]
fn defaulted_numbers_are_named() {
    for spec in [fixture("caspr_box"), fixture("box.urdf")] {
        let out = cdpr(&["model", "validate", &spec]);
        assert!(out.status.success());
        let text = String::from_utf8(out.stdout).unwrap();
        let lines: Vec<&str> = text.trim_end().lines().collect();
        assert_eq!(lines.len(), 2, "{text}");
        assert!(lines[0].starts_with("ok: box (3T3R"), "{text}");
        for field in [
            "winch.drum_radius = 0.075",
            "winch.gear_ratio = 25",
            "winch.motor_speed_limit = ",
            "winch.motor_acceleration_limit = 20000",
            "winch.motor_inertia = 0.001527",
            "cable_properties.axial_stiffness = ",
            "cable_properties.damping = ",
            "cable_properties.mass_per_metre = 0.14",
            "cable_properties.diameter = 0.006",
        ] {
            assert!(lines[1].starts_with("warning: box: ") && lines[1].contains(field), "{text}");
        }
        let out = cdpr(&["model", "show", "--robot", &spec]);
        assert!(out.status.success());
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert_eq!(stderr.trim_end(), lines[1], "show warns as validate does");
        // The JSON is the native copy's, which writes every number and warns about none.
        let copy = tmp("defaulted.toml");
        assert!(cdpr(&["model", "convert", &spec, copy.to_str().unwrap()]).status.success());
        let native = cdpr(&["model", "show", "--robot", copy.to_str().unwrap()]);
        assert!(native.stderr.is_empty(), "{}", String::from_utf8_lossy(&native.stderr));
        assert_eq!(out.stdout, native.stdout);
    }
    // The WireX box gives its winch and rope; only the damping ratio is the default.
    let out = cdpr(&["model", "validate", &fixture("box.wcrfx")]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("defaults used: cable_properties.damping = "), "{text}");
    assert!(!text.contains("winch."), "{text}");
}

/// A pulley frame written to 7 digits is re-orthonormalised, and both `validate` and
/// `show` say so on a `warning:` line naming the cable and the error; to 3 digits it is
/// refused with the error.
#[test]
fn rounded_rotations_are_repaired_and_reported() {
    let text = std::fs::read_to_string(fixture("box.toml")).unwrap();
    let header = "[[cables]] # cable 1\n";
    assert!(text.contains(header));
    let frame = |c: &str, s: &str| {
        format!(
            "{header}pulley_radius = 0.05\npulley_frame = [[{c}, -{s}, 0.0], [{s}, {c}, 0.0], \
             [0.0, 0.0, 1.0]]\n"
        )
    };
    let rounded = tmp("rounded_frame.toml");
    std::fs::write(&rounded, text.replacen(header, &frame("0.8660254", "0.5"), 1)).unwrap();
    let out = cdpr(&["model", "validate", rounded.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text_out = String::from_utf8(out.stdout).unwrap();
    let warning = text_out
        .lines()
        .find(|l| l.contains("re-orthonormalised"))
        .unwrap_or_else(|| panic!("{text_out}"));
    assert!(warning.starts_with("warning: box: changed on import: cable 1 pulley_frame"));
    assert!(warning.contains("orthonormality error 6.6e-9"), "{warning}");
    let out = cdpr(&["model", "show", "--robot", rounded.to_str().unwrap()]);
    assert!(out.status.success());
    assert_eq!(String::from_utf8(out.stderr).unwrap().trim_end(), warning);
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    let f = matrix(&json["cables"][0]["pulley_frame"]);
    // The corrected matrix: orthonormal to rounding.
    let dot = f[0][0] * f[0][0] + f[1][0] * f[1][0] + f[2][0] * f[2][0];
    assert!((dot - 1.0).abs() < 1e-15, "{f:?}");

    let coarse = tmp("coarse_frame.toml");
    std::fs::write(&coarse, text.replacen(header, &frame("0.866", "0.5"), 1)).unwrap();
    let out = cdpr(&["model", "validate", coarse.to_str().unwrap()]);
    assert_bad_input(&out, "cable 1");
    assert_bad_input(&out, "pulley_frame");
    assert_bad_input(&out, "= 4.4");
    assert_bad_input(&out, "more than the 1e-5");
}

/// An OCDPR JSON file (GRAB lab) loads as such, not as a native JSON model.
#[test]
fn ocdpr_json_files_load() {
    let path = tmp("two_by_two_ocdpr.json");
    let actuator = |a: [f64; 3], b: [f64; 3]| {
        format!(
            "{{\"active\": true, \"pulley\": {{\"radius\": 0, \"pos_OD_glob\": [[{}], [{}], [{}]],}}, \
             \"winch\": {{\"pos_PA_loc\": [[{}], [{}], [{}]]}}}}",
            a[0], a[1], a[2], b[0], b[1], b[2]
        )
    };
    let cables = [
        actuator([-1.0, -1.0, 0.0], [-0.1, -0.1, 0.0]),
        actuator([1.0, -1.0, 0.0], [0.1, -0.1, 0.0]),
        actuator([1.0, 1.0, 0.0], [0.1, 0.1, 0.0]),
        actuator([-1.0, 1.0, 0.0], [-0.1, 0.1, 0.0]),
    ];
    let text = format!(
        "{{\"motion_pattern\": \"ONE_R_TWO_T\", \"actuator\": [{},], \"platform\": {{\"mass\": 2, \
         \"inertia_mat_G_loc\": [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.02]]}}}}",
        cables.join(",")
    );
    std::fs::write(&path, text).unwrap();
    let spec = path.to_str().unwrap();
    let v = show(spec);
    check_contract(&v, true);
    assert_eq!(v["motion_pattern"], "2T1R");
    assert_eq!(v["cables"].as_array().unwrap().len(), 4);
    let out = cdpr(&["model", "show", "--robot", spec]);
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(stderr.contains("cables.tension_max = 1000"), "{stderr}");
}

fn assert_bad_input(out: &Output, needle: &str) {
    assert_eq!(out.status.code(), Some(2), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stdout.is_empty(), "stdout: {}", String::from_utf8_lossy(&out.stdout));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(needle), "stderr {err:?} should contain {needle:?}");
}

#[test]
fn bad_files_exit_2_with_the_error_on_stderr() {
    // A .wcrfx missing a coordinate: file, line and element.
    let out = cdpr(&["model", "validate", &fixture("missing_z.wcrfx")]);
    assert_bad_input(&out, "missing_z.wcrfx:9");
    assert_bad_input(&out, "<base>");
    let out = cdpr(&["model", "show", "--robot", &fixture("missing_z.wcrfx")]);
    assert_bad_input(&out, "base.z");
    // A native file with a broken value.
    let path = tmp("bad.toml");
    let text = std::fs::read_to_string(fixture("box.toml")).unwrap().replacen(
        "mass = 12.5",
        "mass = -12.5",
        1,
    );
    std::fs::write(&path, text).unwrap();
    let out = cdpr(&["model", "validate", path.to_str().unwrap()]);
    assert_bad_input(&out, "platform.mass");
    // Neither a file nor a preset.
    assert_bad_input(&cdpr(&["model", "show", "--robot", "no-such-robot"]), "not a preset");
    // A CASPR file alone.
    assert_bad_input(
        &cdpr(&["model", "validate", &fixture("caspr_box/box_bodies.xml")]),
        "two files",
    );
    // Usage errors are bad input too.
    assert_eq!(cdpr(&["model", "show"]).status.code(), Some(2));
}

#[test]
fn convert_writes_native_files_that_read_back_the_same() {
    let original = show(&fixture("box.wcrfx"));
    for ext in ["toml", "json"] {
        let path = tmp(&format!("box.{ext}"));
        let out = cdpr(&["model", "convert", &fixture("box.wcrfx"), path.to_str().unwrap()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(show(path.to_str().unwrap()), original, "{ext}");
    }
    let planar = tmp("planar.toml");
    assert!(cdpr(&["model", "convert", "planar4", planar.to_str().unwrap()]).status.success());
    assert_eq!(show(planar.to_str().unwrap()), show("planar4"));
    let out = cdpr(&["model", "convert", "hrpcable", tmp("robot.yaml").to_str().unwrap()]);
    assert_bad_input(&out, "toml");
}
