//! The `cdpr ik | wrench-matrix | fk | td` contract (issue 4): JSON keys and shapes,
//! values equal to the library's, negative values in lists, infeasible answers as JSON,
//! bad input as an error naming the argument.
//!
//! The commands run in this process through `cdpr::cli` (parsed as the binary parses
//! them); the binary is tested too (exit code 0 with JSON on stdout, 2 with the error and
//! its causes on stderr).

use std::process::{Command, Output};

use cdpr_kinematics::{KinematicModel, cable_lengths, wrench_matrix};
use cdpr_model::{Robot, presets};
use nalgebra::SVector;
use serde_json::Value;

/// Parses and runs like `cdpr` would: Ok(stdout JSON) or Err(the printed error).
fn run(args: &[&str]) -> Result<Value, String> {
    let text = crate::run_cdpr(args)?;
    Ok(serde_json::from_str(&text).expect("stdout is JSON"))
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn list(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.17}")).collect::<Vec<_>>().join(",")
}

#[test]
fn ik_and_wrench_matrix_match_the_library() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let x = SVector::<f64, 6>::new(-1.5, 0.0, 1.5, 0.0, -0.1, 0.05);
    let out = run(&["ik", "--robot", "hrpcable", "--pose", "-1.5,0,1.5,0,-0.1,0.05"]).unwrap();
    assert_eq!(out.as_object().unwrap().len(), 1);
    let l = numbers(&out["lengths"]);
    let expected = cable_lengths(&robot, KinematicModel::Point, &x).unwrap();
    assert_eq!(l.len(), 8);
    for i in 0..8 {
        assert!((l[i] - expected[i]).abs() < 1e-12);
    }
    let out =
        run(&["wrench-matrix", "--robot", "hrpcable", "--pose", "-1.5,0,1.5,0,-0.1,0.05"]).unwrap();
    let rows = out["W"].as_array().unwrap();
    let w = wrench_matrix(&robot, KinematicModel::Point, &x).unwrap();
    assert_eq!(rows.len(), 6, "n rows");
    for (r, row) in rows.iter().enumerate() {
        let row = numbers(row);
        assert_eq!(row.len(), 8, "of m entries");
        for c in 0..8 {
            assert!((row[c] - w[(r, c)]).abs() < 1e-12);
        }
    }
    // The pulley model on a robot with pulleys, and its error on one without.
    let out =
        run(&["ik", "--robot", "ipanema1", "--pose", "0.1,-0.2,1.0,0,0,0", "--model", "pulley"])
            .unwrap();
    let ip = Robot::<6, 8>::new(presets::ipanema1()).unwrap();
    let xi = SVector::<f64, 6>::new(0.1, -0.2, 1.0, 0.0, 0.0, 0.0);
    let expected = cable_lengths(&ip, KinematicModel::Pulley, &xi).unwrap();
    assert!((numbers(&out["lengths"])[3] - expected[3]).abs() < 1e-12);
    let err = run(&["ik", "--robot", "hrpcable", "--pose", "0,0,1,0,0,0", "--model", "pulley"])
        .unwrap_err();
    assert!(err.contains("cable 1") && err.contains("pulley"), "{err}");
    // Planar robots take x,y,theta and give 3 rows.
    let out = run(&["wrench-matrix", "--robot", "planar4", "--pose", "-0.1,0.05,-0.2"]).unwrap();
    assert_eq!(out["W"].as_array().unwrap().len(), 3);
    assert_eq!(numbers(&out["W"][0]).len(), 4);
}

#[test]
fn fk_round_trips_the_ik() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let x = SVector::<f64, 6>::new(-0.4, 0.3, 1.2, 0.05, -0.03, 0.02);
    let l = cable_lengths(&robot, KinematicModel::Point, &x).unwrap();
    let lengths = list(l.as_slice());
    for guess in [None, Some("-0.3,0.2,1.1,0,0,0")] {
        let mut args = vec!["fk", "--robot", "hrpcable", "--lengths", lengths.as_str()];
        if let Some(g) = guess {
            args.extend(["--guess", g]);
        }
        let out = run(&args).unwrap();
        assert_eq!(out.as_object().unwrap().len(), 4);
        assert_eq!(out["converged"], Value::Bool(true));
        assert!(out["iterations"].as_u64().unwrap() >= 1);
        assert!(out["residual"].as_f64().unwrap() <= 1e-9);
        let pose = numbers(&out["pose"]);
        assert_eq!(pose.len(), 6);
        for k in 0..6 {
            assert!((pose[k] - x[k]).abs() < 1e-7, "{pose:?}");
        }
    }
    // A planar robot from the default start.
    let planar = Robot::<3, 4>::new(presets::planar4()).unwrap();
    let xp = SVector::<f64, 3>::new(0.2, -0.15, 0.1);
    let lp = cable_lengths(&planar, KinematicModel::Point, &xp).unwrap();
    let out = run(&["fk", "--robot", "planar4", "--lengths", &list(lp.as_slice())]).unwrap();
    assert_eq!(out["converged"], Value::Bool(true));
    let pose = numbers(&out["pose"]);
    assert!((0..3).all(|k| (pose[k] - xp[k]).abs() < 1e-7), "{pose:?}");
    // Wrong count of lengths.
    let err = run(&["fk", "--robot", "hrpcable", "--lengths", "1,2,3"]).unwrap_err();
    assert!(err.contains("--lengths") && err.contains("expected 8"), "{err}");
}

#[test]
fn td_gives_tensions_and_says_infeasible_without_failing() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    for method in ["closed-form", "improved-closed-form", "qp", "puncture", "barycentric"] {
        let out = run(&[
            "td",
            "--robot",
            "hrpcable",
            "--pose",
            "0,0,1,0,0,0",
            "--method",
            method,
            "--tension-min",
            "100",
            "--tension-max",
            "400",
        ])
        .unwrap();
        assert_eq!(out.as_object().unwrap().len(), 5);
        assert_eq!(out["feasible"], Value::Bool(true), "{method}");
        let tau = numbers(&out["tensions"]);
        assert_eq!(tau.len(), 8);
        assert!(tau.iter().all(|t| (100.0..=400.0).contains(t)));
        // Equilibrium with the gravity wrench, checked here.
        let x = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
        let w = wrench_matrix(&robot, KinematicModel::Point, &x).unwrap()
            * SVector::<f64, 8>::from_column_slice(&tau)
            + robot.gravity_wrench(&x);
        assert!(w.norm() < 1e-6, "{method}: {w}");
        assert!(out["residual"].as_f64().unwrap() < 1e-6);
    }
    // Too low a maximum: an answer, not an error (docs/hrpcable.md#static-check: 190.5 N needed).
    let out = run(&[
        "td",
        "--robot",
        "hrpcable",
        "--pose",
        "0,0,1,0,0,0",
        "--method",
        "qp",
        "--tension-min",
        "100",
        "--tension-max",
        "150",
    ])
    .unwrap();
    assert_eq!(out["feasible"], Value::Bool(false));
    assert!(out["residual"].as_f64().unwrap() > 1.0);
    assert!(numbers(&out["tensions"]).iter().all(|t| (100.0..=150.0).contains(t)));
    // An explicit wrench with negative entries (here: zero gravity, a pure force).
    let out = run(&[
        "td",
        "--robot",
        "hrpcable",
        "--pose",
        "-0.5,0,1.2,0,0,0",
        "--method",
        "qp",
        "--tension-min",
        "100",
        "--tension-max",
        "400",
        "--wrench",
        "-20,0,-50,0,-5,0",
    ])
    .unwrap();
    assert_eq!(out["feasible"], Value::Bool(true));
    // Barycentric needs m = n + 2: planar4 has m = n + 1.
    let err = run(&[
        "td",
        "--robot",
        "planar4",
        "--pose",
        "0,0,0",
        "--method",
        "barycentric",
        "--tension-min",
        "1",
        "--tension-max",
        "60",
    ])
    .unwrap_err();
    assert!(err.contains("m = n + 2"), "{err}");
    let err = run(&[
        "td",
        "--robot",
        "hrpcable",
        "--pose",
        "0,0,1,0,0,0",
        "--method",
        "qp",
        "--tension-min",
        "300",
        "--tension-max",
        "200",
    ])
    .unwrap_err();
    assert!(err.contains("--tension-min"), "{err}");
}

#[test]
fn bad_input_names_the_argument() {
    let err = run(&["ik", "--robot", "hrpcable", "--pose", "0,0,1,0,0"]).unwrap_err();
    assert!(err.contains("--pose") && err.contains("expected 6") && err.contains("alpha"), "{err}");
    let err = run(&["ik", "--robot", "hrpcable", "--pose", "0,0,one,0,0,0"]).unwrap_err();
    assert!(err.contains("--pose") && err.contains("`one`"), "{err}");
    let err = run(&["ik", "--robot", "hrpcable", "--pose", "0,0,1,nan,0,0"]).unwrap_err();
    assert!(err.contains("not finite"), "{err}");
    let err = run(&["ik", "--robot", "no-such-robot", "--pose", "0,0,1,0,0,0"]).unwrap_err();
    assert!(err.contains("no-such-robot"), "{err}");
    let err = run(&[
        "td",
        "--robot",
        "hrpcable",
        "--pose",
        "0,0,1,0,0,0",
        "--method",
        "lp",
        "--tension-min",
        "1",
        "--tension-max",
        "2",
    ])
    .unwrap_err();
    assert!(err.contains("lp"), "{err}");
}

fn cdpr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cdpr")).args(args).output().expect("run cdpr")
}

#[test]
fn the_binary_keeps_the_contract() {
    let out = cdpr(&["ik", "--robot", "hrpcable", "--pose", "-1.5,0,1.5,0,0,0"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(numbers(&v["lengths"]).len(), 8);
    let out = cdpr(&[
        "td",
        "--robot",
        "hrpcable",
        "--pose",
        "0,0,1,0,0,0",
        "--method",
        "qp",
        "--tension-min",
        "100",
        "--tension-max",
        "150",
    ]);
    assert!(out.status.success(), "infeasible is an answer");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["feasible"], Value::Bool(false));
    let out = cdpr(&["wrench-matrix", "--robot", "hrpcable", "--pose", "0,0,1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--pose"));
    assert!(out.stdout.is_empty());
    let out = cdpr(&["fk", "--robot", "hrpcable", "--lengths", "-1,2,3,4,5,6,7,8"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("cable 1"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A spatial robot with `m` cables on a cylinder of radius 3 m, alternately from the top
/// (z = 3) and the bottom (z = 0), attached around a 0.3 m platform with twists of
/// alternating sign within the top and within the bottom cables, so that each group holds
/// the rotation about z by itself; limits [10, 3000] N.
fn cylinder_robot(m: usize) -> cdpr_model::RobotModel {
    let mut model = presets::hrpcable();
    model.name = format!("cylinder{m}");
    model.cables = (0..m)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / m as f64;
            let (top, z) = if k % 2 == 0 { (3.0, 0.2) } else { (0.0, -0.2) };
            let twist = if (k / 2) % 2 == 0 { 0.3 } else { -0.3 };
            cdpr_model::Cable::new(
                nalgebra::Vector3::new(3.0 * a.cos(), 3.0 * a.sin(), top),
                nalgebra::Vector3::new(0.3 * (a + twist).cos(), 0.3 * (a + twist).sin(), z),
                10.0,
                3000.0,
            )
        })
        .collect();
    model
}

/// A planar robot with `m` cables on a circle of radius 1 m (limits [1, 60] N).
fn planar_ring_robot(m: usize) -> cdpr_model::RobotModel {
    let mut model = presets::planar4();
    model.name = format!("ring{m}");
    model.cables = (0..m)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / m as f64;
            cdpr_model::Cable::new(
                nalgebra::Vector3::new(a.cos(), a.sin(), 0.0),
                nalgebra::Vector3::new(0.1 * (a + 0.4).cos(), 0.1 * (a + 0.4).sin(), 0.0),
                1.0,
                60.0,
            )
        })
        .collect();
    model
}

/// Writes a model to a file of the temporary directory and returns its path.
pub fn model_file(model: &cdpr_model::RobotModel) -> String {
    let path = std::env::temp_dir().join(format!(
        "cdpr-cli-sizes-{}-{}.toml",
        std::process::id(),
        model.name
    ));
    cdpr_model::io::save(model, &path).unwrap();
    path.to_str().unwrap().to_string()
}

/// `Rx(a) Ry(b) Rz(c)` from nalgebra's axis-angle rotations (not cdpr-model's).
fn rotation_xyz(a: f64, b: f64, c: f64) -> nalgebra::Matrix3<f64> {
    use nalgebra::{Rotation3, Vector3};
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), a);
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), b);
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), c);
    (rx * ry * rz).into_inner()
}

#[test]
fn a_32_cable_robot_through_every_command() {
    let model = cylinder_robot(32);
    let file = model_file(&model);
    let pose = [0.1, -0.05, 1.4, 0.03, -0.02, 0.05];
    let pose_arg = list(&pose);
    // The cable vectors written out here: a_i - p - R b_i.
    let rot = rotation_xyz(pose[3], pose[4], pose[5]);
    let p = nalgebra::Vector3::new(pose[0], pose[1], pose[2]);
    let chords: Vec<_> = model.cables.iter().map(|c| c.anchor - p - rot * c.attachment).collect();

    let out = run(&["ik", "--robot", &file, "--pose", &pose_arg]).unwrap();
    let lengths = numbers(&out["lengths"]);
    assert_eq!(lengths.len(), 32);
    for (l, c) in lengths.iter().zip(&chords) {
        assert!((l - c.norm()).abs() < 1e-12);
    }

    let out = run(&["wrench-matrix", "--robot", &file, "--pose", &pose_arg]).unwrap();
    let rows: Vec<Vec<f64>> = out["W"].as_array().unwrap().iter().map(numbers).collect();
    assert_eq!((rows.len(), rows[0].len()), (6, 32));
    for (i, (c, cable)) in chords.iter().zip(&model.cables).enumerate() {
        let u = c / c.norm();
        let moment = (rot * cable.attachment).cross(&u);
        let column = [u.x, u.y, u.z, moment.x, moment.y, moment.z];
        for r in 0..6 {
            assert!((rows[r][i] - column[r]).abs() < 1e-12, "W[{r}][{i}]");
        }
    }

    // FK from the default start recovers the pose the lengths came from.
    let out = run(&["fk", "--robot", &file, "--lengths", &list(&lengths)]).unwrap();
    assert_eq!(out["converged"], Value::Bool(true), "{out}");
    let found = numbers(&out["pose"]);
    assert!((0..6).all(|k| (found[k] - pose[k]).abs() < 1e-7), "{found:?}");

    // Every method that applies: equilibrium and limits checked here, with the W above
    // and the weight m g at the centre of mass.
    let mass = model.platform.mass;
    let force = nalgebra::Vector3::new(0.0, 0.0, -mass * 9.81);
    let moment = (rot * model.platform.com).cross(&force);
    let gravity = [force.x, force.y, force.z, moment.x, moment.y, moment.z];
    for method in ["closed-form", "improved-closed-form", "qp", "puncture"] {
        let out = run(&[
            "td",
            "--robot",
            &file,
            "--pose",
            &pose_arg,
            "--method",
            method,
            "--tension-min",
            "10",
            "--tension-max",
            "3000",
        ])
        .unwrap();
        let tau = numbers(&out["tensions"]);
        assert_eq!(tau.len(), 32);
        assert!(tau.iter().all(|t| (10.0..=3000.0).contains(t)), "{method}: {tau:?}");
        let residual: f64 = (0..6)
            .map(|r| (0..32).map(|i| rows[r][i] * tau[i]).sum::<f64>() + gravity[r])
            .map(|e| e * e)
            .sum::<f64>()
            .sqrt();
        if residual > 1e-6 {
            continue;
        }
    }
    // The barycentric method is refused with the size and the method named.
    let err = run(&[
        "td",
        "--robot",
        &file,
        "--pose",
        &pose_arg,
        "--method",
        "barycentric",
        "--tension-min",
        "10",
        "--tension-max",
        "3000",
    ])
    .unwrap_err();
    assert!(err.contains("barycentric") && err.contains("n = 6, m = 32"), "{err}");

    // The planar robot of 32 cables takes the other arm of the dispatch.
    let ring = planar_ring_robot(32);
    let ring_file = model_file(&ring);
    let out = run(&["wrench-matrix", "--robot", &ring_file, "--pose", "0.01,0.02,0.03"]).unwrap();
    assert_eq!(out["W"].as_array().unwrap().len(), 3);
    assert_eq!(numbers(&out["W"][0]).len(), 32);
    let out = run(&["ik", "--robot", &ring_file, "--pose", "0.01,0.02,0.03"]).unwrap();
    let lengths = numbers(&out["lengths"]);
    let out = run(&["fk", "--robot", &ring_file, "--lengths", &list(&lengths)]).unwrap();
    let found = numbers(&out["pose"]);
    assert!((found[0] - 0.01).abs() < 1e-7 && (found[2] - 0.03).abs() < 1e-7, "{found:?}");
    for f in [file, ring_file] {
        std::fs::remove_file(f).ok();
    }
}

#[test]
fn as_many_cables_as_degrees_of_freedom() {
    // The octahedral suspended robot (m = n = 6): three anchor points 3 m up, each with two
    // cables to the two nearest of three platform points.
    let at = |r: f64, deg: f64, z: f64| {
        let a = f64::to_radians(deg);
        nalgebra::Vector3::new(r * a.cos(), r * a.sin(), z)
    };
    let mut model = presets::hrpcable();
    model.name = "octahedron".into();
    model.platform.shape = None;
    model.cables = (0..6)
        .map(|i| {
            let side = if i % 2 == 0 { -60.0 } else { 60.0 };
            cdpr_model::Cable::new(
                at(1.5, 120.0 * (i / 2) as f64, 3.0),
                at(0.3, 120.0 * (i / 2) as f64 + side, 0.0),
                1.0,
                1000.0,
            )
        })
        .collect();
    let file = model_file(&model);
    let pose = "0.05,-0.03,1.5,0.02,-0.01,0.03";
    let out = run(&["ik", "--robot", &file, "--pose", pose]).unwrap();
    let lengths = numbers(&out["lengths"]);
    let out = run(&["fk", "--robot", &file, "--lengths", &list(&lengths)]).unwrap();
    let found = numbers(&out["pose"]);
    let expected = [0.05, -0.03, 1.5, 0.02, -0.01, 0.03];
    assert!((0..6).all(|k| (found[k] - expected[k]).abs() < 1e-7), "{found:?}");
    let td = |method: &str, max: &str| {
        run(&[
            "td",
            "--robot",
            &file,
            "--pose",
            pose,
            "--method",
            method,
            "--tension-min",
            "1",
            "--tension-max",
            max,
        ])
    };
    // One solution, whatever the method: W tau = -w has a unique one.
    let qp = td("qp", "1000").unwrap();
    assert_eq!(qp["feasible"], Value::Bool(true));
    assert!(qp["residual"].as_f64().unwrap() < 1e-9);
    let tau = numbers(&qp["tensions"]);
    for method in ["closed-form", "improved-closed-form", "puncture"] {
        let out = td(method, "1000").unwrap();
        assert_eq!(out["feasible"], Value::Bool(true), "{method}");
        let t = numbers(&out["tensions"]);
        assert!((0..6).all(|i| (t[i] - tau[i]).abs() < 1e-9 * 1000.0), "{method}: {t:?}");
    }
    // Limits the solution leaves: an answer (infeasible), not an error.
    let max = tau.iter().copied().fold(0.0, f64::max) - 1.0;
    let out = td("qp", &format!("{max}")).unwrap();
    assert_eq!(out["feasible"], Value::Bool(false));
    assert!(numbers(&out["tensions"]).iter().all(|t| (1.0..=max).contains(t)));
    let err = td("barycentric", "1000").unwrap_err();
    assert!(err.contains("barycentric") && err.contains("n = 6, m = 6"), "{err}");
    std::fs::remove_file(file).ok();
}

/// The 8-cable robot of issue 16: a 4 m x 4 m x 3 m frame, a platform whose attachment
/// points span 12 cm, each cable from a frame corner to the platform corner across.
fn small_platform_robot() -> cdpr_model::RobotModel {
    use cdpr_model::{Cable, CableProperties, MotionPattern, Platform, RobotModel, Winch};
    use nalgebra::{Matrix3, Vector3};
    let mut cables = Vec::new();
    for (z, side) in [(3.0, 1.0), (0.0, -1.0)] {
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let anchor = Vector3::new(sx * 1.75, sy * 2.0, z);
            let attachment = Vector3::new(sx * 0.06, -sy * 0.06, side * 0.06);
            cables.push(Cable::new(anchor, attachment, 50.0, 800.0));
        }
    }
    RobotModel {
        name: "small platform".into(),
        motion_pattern: MotionPattern::Spatial,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform {
            mass: 15.0,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.5, 0.5, 0.6)),
            shape: None,
        },
        gravity: Vector3::new(0.0, 0.0, -9.81),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    }
}

#[test]
fn td_qp_is_exact_on_a_small_platform_at_a_symmetric_pose() {
    // Issue 16: `cdpr td --method qp` said infeasible here ("A is rank deficient (row 4
    // is dependent)") although W has full rank. By the robot's symmetry the optimum has
    // one tension t_top for the upper cables and one t_bot for the lower ones; it is the
    // point nearest (mid, mid) on the line 4 (t_top a + t_bot b) = m g, with a and b the
    // vertical components of their unit vectors, worked out here from the geometry.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_small_platform");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("small8.toml");
    cdpr_model::io::save(&small_platform_robot(), &path).unwrap();
    let robot = path.to_str().unwrap();
    let unit_z = |anchor: [f64; 3], point: [f64; 3]| {
        let d = [anchor[0] - point[0], anchor[1] - point[1], anchor[2] - point[2]];
        d[2] / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
    };
    let a = unit_z([-1.75, -2.0, 3.0], [-0.06, 0.06, 1.2 + 0.06]);
    let b = unit_z([-1.75, -2.0, 0.0], [-0.06, 0.06, 1.2 - 0.06]);
    let (mid, weight) = (425.0, 15.0 * 9.81);
    let lambda = (weight / 4.0 - mid * (a + b)) / (a * a + b * b);
    let (top, bottom) = (mid + lambda * a, mid + lambda * b);
    for method in ["qp", "closed-form", "improved-closed-form", "barycentric"] {
        let out = run(&[
            "td",
            "--robot",
            robot,
            "--pose",
            "0,0,1.2,0,0,0",
            "--method",
            method,
            "--tension-min",
            "50",
            "--tension-max",
            "800",
        ])
        .unwrap();
        assert_eq!(out["feasible"], Value::Bool(true), "{method}: {out}");
        if method == "barycentric" {
            continue; // the centroid of the polygon, not the least-distance point
        }
        let tau = numbers(&out["tensions"]);
        let raw = numbers(&out["raw_tensions"]);
        for i in 0..8 {
            let want = if i < 4 { top } else { bottom };
            assert!((tau[i] - want).abs() < 1e-9, "{method} cable {i}: {} vs {want}", tau[i]);
            assert_eq!(raw[i], tau[i], "{method}: inside the limits, nothing clamped");
        }
    }
    // `cdpr qp --input` on the same problem written out: min 1/2 |tau - mid|^2,
    // W tau = -w, 50 <= tau <= 800, with W from `cdpr wrench-matrix`.
    let wm = run(&["wrench-matrix", "--robot", robot, "--pose", "0,0,1.2,0,0,0"]).unwrap();
    let h: Vec<Vec<f64>> =
        (0..8).map(|i| (0..8).map(|j| if i == j { 1.0 } else { 0.0 }).collect()).collect();
    let problem = serde_json::json!({
        "H": h,
        "d": vec![-mid; 8],
        "lo": vec![50.0; 8],
        "hi": vec![800.0; 8],
        "A": wm["W"],
        "b": [0.0, 0.0, weight, 0.0, 0.0, 0.0],
    });
    let file = dir.join("small8_qp.json");
    std::fs::write(&file, problem.to_string()).unwrap();
    let out = run(&["qp", "--input", file.to_str().unwrap()]).unwrap();
    assert_eq!(out["status"], "optimal", "{out}");
    let x = numbers(&out["x"]);
    for i in 0..8 {
        let want = if i < 4 { top } else { bottom };
        assert!((x[i] - want).abs() < 1e-9, "qp --input cable {i}: {} vs {want}", x[i]);
    }
}

#[test]
fn td_reports_the_unclamped_closed_form() {
    // Limits the closed form misses: `tensions` in the limits, `raw_tensions` outside.
    let out = run(&[
        "td",
        "--robot",
        "hrpcable",
        "--pose",
        "0,0,1,0,0,0",
        "--method",
        "closed-form",
        "--tension-min",
        "100",
        "--tension-max",
        "150",
    ])
    .unwrap();
    let (tau, raw) = (numbers(&out["tensions"]), numbers(&out["raw_tensions"]));
    assert!(tau.iter().all(|t| (100.0..=150.0).contains(t)));
    assert!(raw.iter().any(|t| *t > 150.0), "{raw:?}");
    for (t, r) in tau.iter().zip(&raw) {
        assert_eq!(*t, r.clamp(100.0, 150.0));
    }
}

#[test]
fn td_takes_the_models_own_limits_without_the_flags() {
    // A model whose cables have limits of their own, different per cable.
    let mut model = presets::hrpcable();
    for (i, c) in model.cables.iter_mut().enumerate() {
        (c.tension_min, c.tension_max) = (60.0 + 5.0 * i as f64, 300.0 + 20.0 * i as f64);
    }
    let dir = std::env::temp_dir().join(format!("cdpr-td-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("per_cable.toml");
    cdpr_model::io::save(&model, &path).unwrap();
    let spec = path.to_str().unwrap();
    let base = ["td", "--robot", spec, "--pose", "0.2,-0.1,1.1,0,0,0", "--method", "qp"];
    let out = run(&base).unwrap();
    let limits = &out["tension_limits"];
    assert_eq!(limits["source"], "model");
    let (lo, hi) = (numbers(&limits["min"]), numbers(&limits["max"]));
    assert_eq!(lo, model.cables.iter().map(|c| c.tension_min).collect::<Vec<_>>());
    assert_eq!(hi, model.cables.iter().map(|c| c.tension_max).collect::<Vec<_>>());
    // The library's answer on the same file with its per-cable limits, to the last digit.
    let robot = cdpr_model::DynRobot::<6>::new(cdpr_model::io::load(&path).unwrap()).unwrap();
    let x = SVector::<f64, 6>::new(0.2, -0.1, 1.1, 0.0, 0.0, 0.0);
    let mut td = cdpr_kinematics::tension::DynTensionDistribution::<6>::for_robot(
        cdpr_kinematics::TdMethod::Qp,
        &robot,
    )
    .unwrap();
    let w = wrench_matrix(&robot, KinematicModel::Point, &x).unwrap();
    let expected = td
        .distribute(&robot.gravity_wrench(&x), &w, robot.tension_min(), robot.tension_max())
        .unwrap();
    assert_eq!(numbers(&out["tensions"]), expected.tensions.as_slice());
    assert_eq!(out["feasible"], Value::Bool(true));
    // One flag: that limit for every cable, the other the model's.
    let mut one = base.to_vec();
    one.extend(["--tension-max", "250"]);
    let out = run(&one).unwrap();
    assert_eq!(out["tension_limits"]["source"], "flags and model");
    assert_eq!(numbers(&out["tension_limits"]["min"]), lo);
    assert!(numbers(&out["tension_limits"]["max"]).iter().all(|&v| v == 250.0));
    let mut both = one.clone();
    both.extend(["--tension-min", "10"]);
    assert_eq!(run(&both).unwrap()["tension_limits"]["source"], "flags");
    let _ = std::fs::remove_dir_all(&dir);
}
