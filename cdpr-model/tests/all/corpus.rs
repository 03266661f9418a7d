//! Other projects' model files (`CDPR_MODEL_CORPUS`, `.ci/run` sets it to
//! `../shared/robots`): every file loads, the same robot agrees across formats, and the
//! presets match their sources. Without the variable each test prints a skip line.

use std::path::{Path, PathBuf};

use crate::common::{assert_same_robot, corpus};
use cdpr_model::{ErrorKind, MotionPattern, RobotModel, io, presets, with_dyn_robot};
use nalgebra::{SVector, Vector3};

fn files_with_extension(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some(ext))
        .collect();
    out.sort();
    out
}

/// W at the reference pose of the model: finite, and of full rank when the robot is
/// fully constrained.
fn wrench_matrix_rank(model: RobotModel) -> usize {
    with_dyn_robot!(model, robot => {
        let x = SVector::zeros();
        let w = robot.wrench_matrix(&x);
        assert!(w.iter().all(|v| v.is_finite()));
        w.rank(1e-9)
    })
    .unwrap()
}

#[test]
#[ignore = "needs CDPR_MODEL_CORPUS"]
fn every_wirex_file_loads() {
    let root = corpus();
    let files = files_with_extension(&root.join("wirex"), "wcrfx");
    assert!(files.len() >= 3, "expected the shared .wcrfx files, found {files:?}");
    for path in files {
        let model = io::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let file = path.file_name().unwrap().to_str().unwrap();
        if file == "2DIPAnema2.wcrfx" {
            // Says 3R3T, but every point is at z = 0: imported as planar (see io::wirex).
            assert_eq!(model.motion_pattern, MotionPattern::Planar, "{file}");
            assert_eq!(model.cable_count(), 4);
            assert_eq!(model.cables[1].anchor, Vector3::new(4.946, 3.478, 0.0));
            // <application min_cable_load="40" max_cable_load="1000">, no <winch>.
            assert!(model.cables.iter().all(|c| c.tension_min == 40.0 && c.tension_max == 1000.0));
            assert_eq!(model.winch, cdpr_model::Winch::default());
        } else {
            assert_eq!(model.motion_pattern, MotionPattern::Spatial, "{file}");
            assert_eq!(model.cable_count(), 8, "{file}");
            assert!(model.cables.iter().all(|c| c.tension_max == 720.0), "{file}: f_max");
            assert!(
                model.cables.iter().all(|c| c.pulley.is_some_and(|p| p.radius == 0.1)),
                "{file}"
            );
        }
        let n = model.dof();
        let rank = wrench_matrix_rank(model);
        assert_eq!(rank, n, "{file}: W has rank {rank}");
        println!("loaded {file}");
    }
}

#[test]
#[ignore = "needs CDPR_MODEL_CORPUS"]
fn wirex_hrpcables_winch_and_platform() {
    let root = corpus();
    let model = io::load(&root.join("wirex/HRPCables.wcrfx")).unwrap();
    // The Tecnalia winch (the chains name "IPAnema-Winde", which the file lacks).
    assert_eq!((model.winch.drum_radius, model.winch.gear_ratio), (0.075, 25.0));
    assert!((model.winch.motor_speed_limit - 6000.0 * std::f64::consts::TAU / 60.0).abs() < 1e-9);
    // <motor inertia="0.001527" angular_acceleration="0">: 0 is "not set".
    assert_eq!(model.winch.motor_inertia, 0.001527);
    assert_eq!(
        model.winch.motor_acceleration_limit,
        cdpr_model::Winch::DEFAULT_MOTOR_ACCELERATION_LIMIT
    );
    assert!(model.defaulted.contains(&cdpr_model::DefaultedField::MotorAccelerationLimit));
    assert!(!model.defaulted.contains(&cdpr_model::DefaultedField::MotorInertia));
    assert_eq!(model.platform.mass, 5.0);
    assert_eq!(model.platform.com, Vector3::new(0.0, 0.0, 0.2));
    assert_eq!(
        model.platform.inertia,
        nalgebra::Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0))
    );
    assert_eq!(model.cables[0].anchor, Vector3::new(-4.1995, -1.7748, 3.0132));
    assert_eq!(model.cables[7].attachment, Vector3::new(-0.25, -0.17, 0.5));
}

#[test]
#[ignore = "needs CDPR_MODEL_CORPUS"]
fn every_caspr_model_loads() {
    let root = corpus();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root.join("caspr"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.is_dir()
                && std::fs::read_dir(p)
                    .unwrap()
                    .flatten()
                    .any(|e| e.file_name().to_string_lossy().ends_with("_bodies.xml"))
        })
        .collect();
    dirs.sort();
    assert!(dirs.len() >= 2, "expected the shared CASPR models, found {dirs:?}");
    for dir in dirs {
        let model = io::load(&dir).unwrap_or_else(|e| panic!("{e}"));
        let n = model.dof();
        assert_eq!(wrench_matrix_rank(model.clone()), n, "{}", dir.display());
        // The directory and the pair give the same model.
        let stem = dir.file_name().unwrap().to_str().unwrap();
        let spec = format!(
            "{},{}",
            dir.join(format!("{stem}_bodies.xml")).display(),
            dir.join(format!("{stem}_cables.xml")).display()
        );
        assert_eq!(io::load_spec(&spec).unwrap(), model);
        println!("loaded {}", dir.display());
    }
}

/// Pairs each cable of `a` with the cable of `b` nearest in (anchor, attachment), and
/// checks the pairing is one to one.
fn match_cables(a: &RobotModel, b: &RobotModel) -> Vec<usize> {
    let pairing: Vec<usize> = a
        .cables
        .iter()
        .map(|ca| {
            let d = |cb: &cdpr_model::Cable| {
                (ca.anchor - cb.anchor).norm() + (ca.attachment - cb.attachment).norm()
            };
            (0..b.cable_count())
                .min_by(|&i, &j| d(&b.cables[i]).total_cmp(&d(&b.cables[j])))
                .unwrap()
        })
        .collect();
    let mut seen = pairing.clone();
    seen.sort();
    seen.dedup();
    assert_eq!(seen.len(), pairing.len(), "cables do not match one to one: {pairing:?}");
    pairing
}

#[test]
#[ignore = "needs CDPR_MODEL_CORPUS"]
fn ipanema1_agrees_between_wirex_and_caspr_and_the_preset() {
    let root = corpus();
    let wirex = io::load(&root.join("wirex/IPAnema.wcrfx")).unwrap();
    let caspr = io::load(&root.join("caspr/IPAnema_1")).unwrap();
    assert_eq!(wirex.cable_count(), caspr.cable_count());
    for (i, j) in match_cables(&wirex, &caspr).into_iter().enumerate() {
        let (cw, cc) = (&wirex.cables[i], &caspr.cables[j]);
        assert!((cw.anchor - cc.anchor).norm() < 1e-12, "cable {}: a_i", i + 1);
        assert!((cw.attachment - cc.attachment).norm() < 1e-12, "cable {}: b_i", i + 1);
        assert_eq!(cw.tension_max, cc.tension_max, "cable {}: f_max vs force_max", i + 1);
    }
    assert_eq!(wirex.platform.mass, caspr.platform.mass);
    // WireX's Ixx alone is the isotropic tensor CASPR spells out.
    assert_eq!(wirex.platform.inertia, caspr.platform.inertia);

    // The preset: CASPR's geometry, limits and inertia, WireX's pulleys and winch.
    let preset = presets::ipanema1();
    assert_same_robot(&preset, &caspr, 1e-12);
    for (p, w) in preset.cables.iter().zip(&wirex.cables) {
        assert_eq!(p.pulley, w.pulley);
    }
    assert_eq!(preset.winch, wirex.winch);
    let (a, b) = (&preset.cable_properties, &wirex.cable_properties);
    assert_eq!((a.mass_per_metre, a.diameter), (b.mass_per_metre, b.diameter));
    assert!(crate::common::close(a.axial_stiffness, b.axial_stiffness, 1e-12));
}

#[test]
#[ignore = "needs CDPR_MODEL_CORPUS"]
fn planar4_preset_is_kntu_planar() {
    let root = corpus();
    let caspr = io::load(&root.join("caspr/KNTU_planar")).unwrap();
    let preset = presets::planar4();
    assert_same_robot(&preset, &caspr, 1e-12);
    assert_eq!(caspr.platform.inertia[(0, 0)], 0.0, "CASPR's planar Ixx = 0 is accepted");
}

/// The ocdpr file is JSON with trailing commas; drop them (outside strings) to parse it.
fn strip_trailing_commas(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut in_string = false;
    for (i, &c) in chars.iter().enumerate() {
        if c == '"' && (i == 0 || chars[i - 1] != '\\') {
            in_string = !in_string;
        }
        if c == ',' && !in_string {
            let next = chars[i + 1..].iter().find(|c| !c.is_whitespace());
            if matches!(next, Some(']') | Some('}')) {
                continue;
            }
        }
        out.push(c);
    }
    out
}

fn column(v: &serde_json::Value) -> Vector3<f64> {
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 3);
    Vector3::from_fn(|i, _| rows[i][0].as_f64().unwrap())
}

#[test]
#[ignore = "needs CDPR_MODEL_CORPUS"]
fn hrpcable_preset_matches_the_ocdpr_file() {
    let root = corpus();
    let text = std::fs::read_to_string(root.join("ocdpr/8_cable_HRPCable.json")).unwrap();
    assert!(
        serde_json::from_str::<serde_json::Value>(&text).is_err(),
        "the file is not strict JSON"
    );
    let json: serde_json::Value = serde_json::from_str(&strip_trailing_commas(&text)).unwrap();
    let actuators = json["actuator"].as_array().unwrap();
    let preset = presets::hrpcable();
    assert_eq!(actuators.len(), preset.cable_count());
    for (i, (act, cable)) in actuators.iter().zip(&preset.cables).enumerate() {
        assert_eq!(column(&act["pulley"]["pos_OD_glob"]), cable.anchor, "cable {}: a_i", i + 1);
        assert_eq!(column(&act["winch"]["pos_PA_loc"]), cable.attachment, "cable {}: b_i", i + 1);
    }
    assert_eq!(json["platform"]["mass"].as_f64().unwrap(), preset.platform.mass);
    assert_eq!(column(&json["platform"]["pos_PG_loc"]), preset.platform.com);
    assert_eq!(json["motion_pattern"], "THREE_R_THREE_T");

    // The OCDPR importer reads the same file (trailing commas and all) into the same
    // geometry and mass; the limits, winch and rope are defaults, and it says so.
    let model = io::load(&root.join("ocdpr/8_cable_HRPCable.json")).unwrap();
    assert_eq!(model.motion_pattern, MotionPattern::Spatial);
    assert_eq!(model.cable_count(), preset.cable_count());
    for (i, (a, b)) in model.cables.iter().zip(&preset.cables).enumerate() {
        assert_eq!((a.anchor, a.attachment), (b.anchor, b.attachment), "cable {}", i + 1);
        assert!(a.pulley.is_none(), "radius 0: a point anchor");
    }
    assert_eq!(
        (model.platform.mass, model.platform.com),
        (preset.platform.mass, preset.platform.com)
    );
    assert_eq!(model.gravity, preset.gravity, "gravity_axis [0; 0; 1] is z up");
    assert!(model.defaulted.contains(&cdpr_model::DefaultedField::TensionMax));
    assert!(model.defaulted.contains(&cdpr_model::DefaultedField::MotorInertia));
    assert!(model.import_notes.is_empty());
    assert_eq!(wrench_matrix_rank(model), 6);
}

/// Every model file of the corpus, whatever its format, loads through `io::load` (as
/// `cdpr model show --robot PATH` does), validates, and gives a finite W of full rank.
#[test]
#[ignore = "needs CDPR_MODEL_CORPUS"]
fn every_corpus_file_loads() {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<PathBuf> =
            std::fs::read_dir(dir).unwrap().flatten().map(|e| e.path()).collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                let is_caspr = std::fs::read_dir(&p)
                    .unwrap()
                    .flatten()
                    .any(|e| e.file_name().to_string_lossy().ends_with("_bodies.xml"));
                if is_caspr {
                    out.push(p);
                } else {
                    walk(&p, out);
                }
            } else if matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("wcrfx" | "json" | "toml" | "urdf")
            ) {
                out.push(p);
            }
        }
    }
    let mut specs = Vec::new();
    walk(&corpus(), &mut specs);
    // 3 WireX files, 2 CASPR models, the OCDPR file.
    assert!(specs.len() >= 6, "{specs:?}");
    assert!(specs.iter().any(|p| p.extension().is_some_and(|e| e == "json")), "{specs:?}");
    for spec in specs {
        let model = io::load(&spec).unwrap_or_else(|e| panic!("{}: {e}", spec.display()));
        let n = model.dof();
        assert_eq!(wrench_matrix_rank(model.clone()), n, "{}", spec.display());
        // Its native copy is the same robot.
        let copy = io::from_toml_str(&io::to_toml_string(&model).unwrap()).unwrap();
        assert_eq!(copy, model, "{}", spec.display());
        println!(
            "loaded {} ({}, m = {})",
            spec.display(),
            model.motion_pattern,
            model.cable_count()
        );
    }
}

#[test]
fn hrpcable_preset_matches_the_design_table() {
    // The table of docs/hrpcable.md, which the preset was typed from.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/hrpcable.md");
    let text = std::fs::read_to_string(&path).expect("docs/hrpcable.md");
    let start = text.find("## Geometry").unwrap();
    let section = &text[start..text.find("## Tension limits").unwrap()];
    let triple = |s: &str| -> Vector3<f64> {
        let v: Vec<f64> = s
            .trim()
            .trim_matches(|c| c == '(' || c == ')')
            .split(',')
            .map(|x| x.trim().parse().unwrap())
            .collect();
        Vector3::new(v[0], v[1], v[2])
    };
    let preset = presets::hrpcable();
    let mut rows = 0;
    for line in section.lines().filter(|l| l.starts_with("| ") && l.contains('(')) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let i: usize = cells[1].parse().unwrap();
        assert_eq!(triple(cells[2]), preset.cables[i - 1].anchor, "docs a_{i}");
        assert_eq!(triple(cells[3]), preset.cables[i - 1].attachment, "docs b_{i}");
        rows += 1;
    }
    assert_eq!(rows, 8);
    assert!(section.contains("Platform mass 23.0305 kg"));
}

#[test]
#[ignore = "needs CDPR_MODEL_CORPUS"]
fn caspr_single_file_is_a_clear_error() {
    let root = corpus();
    let err = io::load(&root.join("caspr/IPAnema_1/IPAnema_1_bodies.xml")).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Unsupported);
}
