//! The OCDPR JSON importer, on files written here from the box robot (in the layout of the
//! GRAB lab's files: column vectors, trailing commas, an inactive actuator).

use crate::common::{assert_same_robot, fixture};
use cdpr_model::io::{self, ocdpr};
use cdpr_model::{DefaultedField as D, ErrorKind, MotionPattern, RobotModel, Winch};
use nalgebra::Vector3;

fn column(v: &Vector3<f64>) -> String {
    format!("[[{}], [{}], [{}]]", v.x, v.y, v.z)
}

/// The OCDPR text of `model`: every cable, plus an inactive decoy after the first, and
/// the pulley of cable `pulley.0` given by its rows `pulley.1` (as text).
fn ocdpr_text(model: &RobotModel, pattern: &str, pulley: Option<(usize, [&str; 3])>) -> String {
    let mut actuators = Vec::new();
    for (i, c) in model.cables.iter().enumerate() {
        let axes = match pulley {
            Some((k, axes)) if k == i => format!(
                "\"radius\": 0.04, \"vers_i\": {}, \"vers_j\": {}, \"vers_k\": {},",
                axes[0], axes[1], axes[2]
            ),
            _ => "\"radius\": 0, \"vers_i\": [[1],[0],[0]], \"vers_j\": [[0],[1],[0]], \
                  \"vers_k\": [[0],[0],[1]],"
                .into(),
        };
        actuators.push(format!(
            "{{\"active\": true, \"pulley\": {{\"transmission_ratio\": 1e-05, {axes} \
             \"pos_OD_glob\": {},}}, \"winch\": {{\"transmission_ratio\": 1e-08, \"l0\": 1, \
             \"pos_PA_loc\": {},}},}}",
            column(&c.anchor),
            column(&c.attachment)
        ));
        if i == 0 {
            actuators.push(
                "{\"active\": false, \"pulley\": {\"radius\": 0, \"pos_OD_glob\": [[9],[9],[9]]}, \
                 \"winch\": {\"pos_PA_loc\": [[9],[9],[9]]}}"
                    .into(),
            );
        }
    }
    let p = &model.platform;
    let rows: Vec<String> = (0..3)
        .map(|r| format!("[{}, {}, {}]", p.inertia[(r, 0)], p.inertia[(r, 1)], p.inertia[(r, 2)]))
        .collect();
    format!(
        "{{\n  \"motion_pattern\" : \"{pattern}\",\n  \"permutation_mask\": [1,2,3,6,4,5],\n  \
         \"actuator\": [\n{},\n  ],\n  \"platform\": {{\"mass\": {}, \"pos_PG_loc\": {}, \
         \"inertia_mat_G_loc\": [{}], \"gravity_axis\": [[0],[0],[1]], \"ext_force_loc\": \
         [[0],[0],[0]], \"ext_torque_loc\": [[0],[0],[0]], \"rotation_parametrization\": \
         \"TAIT_BRYAN\",}}\n}}\n",
        actuators.join(",\n"),
        p.mass,
        column(&p.com),
        rows.join(", ")
    )
}

fn box_model() -> RobotModel {
    io::load(&fixture("box.toml")).unwrap()
}

#[test]
fn an_ocdpr_file_gives_the_robot_and_says_what_it_lacks() {
    let native = box_model();
    let text = ocdpr_text(&native, "THREE_R_THREE_T", None);
    assert!(serde_json::from_str::<serde_json::Value>(&text).is_err(), "trailing commas");
    let model = ocdpr::parse(&text, "box.json", "box").unwrap();
    // The format has no tension limits: 0 and the importers' default maximum.
    let mut limited = native.clone();
    limited.set_tension_limits(0.0, io::DEFAULT_TENSION_MAX);
    assert_same_robot(&model, &limited, 0.0);
    assert!(model.cables.iter().all(|c| c.pulley.is_none()), "radius 0: point anchors");
    assert_eq!(model.gravity, Vector3::new(0.0, 0.0, -9.81));
    assert_eq!(model.name, "box");
    let mut expected: Vec<D> = D::WINCH.into_iter().chain(D::CABLE_PROPERTIES).collect();
    expected.push(D::TensionMax);
    assert_eq!(model.defaulted, expected);
    assert_eq!(model.winch, Winch::default());

    // io::load tells it from a native JSON model by its `actuator` array.
    let dir = std::env::temp_dir().join(format!("cdpr-model-ocdpr-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("box_ocdpr.json");
    std::fs::write(&path, &text).unwrap();
    let loaded = io::load(&path).unwrap();
    assert_eq!(loaded, ocdpr::parse(&text, "x", "box_ocdpr").unwrap());
    let native_json = dir.join("box_native.json");
    io::save(&native, &native_json).unwrap();
    assert_eq!(io::load(&native_json).unwrap(), native);
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(ocdpr::is_ocdpr(&text) && !ocdpr::is_ocdpr(&io::to_json_string(&native).unwrap()));
}

#[test]
fn ocdpr_pulley_frames_are_the_columns_and_are_repaired_when_rounded() {
    let native = box_model();
    // vers_i, vers_j, vers_k of a frame turned by 45 degrees about z, to 4 digits: an
    // error of about 1e-5 -- too much; to 7 digits it is repaired.
    let h7 = "0.7071068";
    let axes = [
        format!("[[{h7}], [{h7}], [0]]"),
        format!("[[-{h7}], [{h7}], [0]]"),
        "[[0], [0], [1]]".to_string(),
    ];
    let text = ocdpr_text(&native, "THREE_R_THREE_T", Some((2, [&axes[0], &axes[1], &axes[2]])));
    let model = ocdpr::parse(&text, "box.json", "box").unwrap();
    let pulley = model.cables[2].pulley.unwrap();
    assert_eq!(pulley.radius, 0.04);
    let exact = cdpr_model::pose::rot_z(std::f64::consts::FRAC_PI_4);
    assert!((pulley.frame - exact).abs().max() < 1e-7, "{}", pulley.frame);
    assert!(cdpr_model::pose::rotation_error(&pulley.frame) < 1e-12);
    assert_eq!(model.import_notes.len(), 1);

    let h3 = "0.707";
    let coarse = [
        format!("[[{h3}], [{h3}], [0]]"),
        format!("[[-{h3}], [{h3}], [0]]"),
        "[[0], [0], [1]]".to_string(),
    ];
    let text =
        ocdpr_text(&native, "THREE_R_THREE_T", Some((2, [&coarse[0], &coarse[1], &coarse[2]])));
    let err = ocdpr::parse(&text, "box.json", "box").unwrap_err();
    assert_eq!(
        (err.kind(), err.cable(), err.field()),
        (ErrorKind::InvalidRotation, Some(2), Some("pulley_frame"))
    );
    // |R^T R - I| = 1 - 2 (0.707)^2 = 3.02e-4, |det - 1| = the same.
    let measured = 1.0 - 2.0 * 0.707f64 * 0.707;
    assert!((err.value().unwrap() - measured).abs() < 1e-12, "{err}");
    assert_eq!(err.file(), Some("box.json"));
}

#[test]
fn every_motion_pattern_name_of_the_format() {
    // A planar robot: the box's points put in the plane z = 0.3.
    let mut planar = box_model();
    planar.cables.truncate(4);
    for c in &mut planar.cables {
        c.anchor.z = 0.3;
        c.attachment.z = 0.3;
    }
    planar.platform.com.z = 0.3;
    let model = ocdpr::parse(&ocdpr_text(&planar, "ONE_R_TWO_T", None), "p.json", "p").unwrap();
    assert_eq!(model.motion_pattern, MotionPattern::Planar);
    assert!(model.cables.iter().all(|c| c.anchor.z == 0.0 && c.attachment.z == 0.0));
    assert_eq!(model.cables[1].anchor.x, planar.cables[1].anchor.x);

    let model = ocdpr::parse(&ocdpr_text(&box_model(), "THREE_T", None), "t.json", "t").unwrap();
    assert_eq!(model.motion_pattern, MotionPattern::Translational);

    for unsupported in ["TWO_T", "FOUR_T"] {
        let err =
            ocdpr::parse(&ocdpr_text(&box_model(), unsupported, None), "u.json", "u").unwrap_err();
        assert_eq!((err.kind(), err.field()), (ErrorKind::Unsupported, Some("motion_pattern")));
        assert!(err.to_string().contains(unsupported), "{err}");
    }
}

#[test]
fn bad_ocdpr_files_name_the_key_and_the_cable() {
    let text = ocdpr_text(&box_model(), "THREE_R_THREE_T", None);
    // The third actuator entry (the second cable, after the inactive decoy) loses a
    // coordinate.
    let anchor = box_model().cables[1].anchor;
    let needle = format!("\"pos_OD_glob\": {}", column(&anchor));
    assert!(text.contains(&needle));
    let broken =
        text.replace(&needle, &format!("\"pos_OD_glob\": [[{}], [{}]]", anchor.x, anchor.y));
    let err = ocdpr::parse(&broken, "b.json", "b").unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Parse);
    assert_eq!((err.cable(), err.field()), (Some(1), Some("actuator[2].pulley.pos_OD_glob")));
    let broken = text.replace("\"mass\": 12.5", "\"mass\": \"heavy\"");
    let err = ocdpr::parse(&broken, "b.json", "b").unwrap_err();
    assert_eq!(err.field(), Some("platform.mass"), "{err}");
    // A constant external force has no place in a model: refused, not dropped.
    let broken =
        text.replace("\"ext_force_loc\": [[0],[0],[0]]", "\"ext_force_loc\": [[0],[0],[-5]]");
    let err = ocdpr::parse(&broken, "b.json", "b").unwrap_err();
    assert_eq!((err.kind(), err.field()), (ErrorKind::Unsupported, Some("platform.ext_force_loc")));
    // Not JSON even without trailing commas: the line.
    let err = ocdpr::parse("{\n\"actuator\": [\n}", "b.json", "b").unwrap_err();
    assert_eq!((err.kind(), err.line()), (ErrorKind::Parse, Some(3)));
    // A singular inertia is the validation's error, with the file.
    let zero = text.replace(
        &format!("\"inertia_mat_G_loc\": [[{}", box_model().platform.inertia[(0, 0)]),
        "\"inertia_mat_G_loc\": [[-1",
    );
    let err = ocdpr::parse(&zero, "b.json", "b").unwrap_err();
    assert_eq!((err.kind(), err.file()), (ErrorKind::InvalidInertia, Some("b.json")));
}
