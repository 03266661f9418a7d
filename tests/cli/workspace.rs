//! `cdpr workspace`: the JSON contract, hyphenated values, bad input, outputs, and the
//! planar robot through the same command.

use std::path::PathBuf;
use std::process::Command;

use cdpr_model::{Cable, CableProperties, MotionPattern, Platform, Robot, RobotModel, Winch};
use nalgebra::{DMatrix, Matrix3, SVector, Vector3};
use serde_json::Value;

/// `cdpr workspace ARGV` in this process: Ok(stdout JSON) or Err(the printed error).
fn run(argv: &[&str]) -> Result<Value, String> {
    let args: Vec<&str> = std::iter::once("workspace").chain(argv.iter().copied()).collect();
    let out = crate::run_cdpr(&args)?;
    serde_json::from_str(&out).map_err(|e| format!("not JSON: {out}: {e}"))
}

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("cdpr-cli-workspace-{}-{name}", std::process::id()))
}

#[test]
fn hrpcable_vertical_line_at_reduced_limits() {
    // 30 cells of 5 cm over z in [0.5, 2.0] at x = y = 0: feasible from below 0.5 m up to
    // 1.2-1.35 m (docs/hrpcable.md#static-check), so 15 to 17 of the centres 0.525 ... 1.975.
    let v = run(&[
        "--robot",
        "hrpcable",
        "--tension-min",
        "100",
        "--tension-max",
        "260",
        "--grid",
        "1,1,30",
        "--bounds",
        "0,0,0,0,0.5,2.0",
    ])
    .unwrap();
    let obj = v.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
    keys.sort();
    assert_eq!(keys, ["inside", "points", "tension_limits", "volume"]);
    assert_eq!(v["tension_limits"]["source"], "flags");
    assert_eq!(v["points"], 30);
    let inside = v["inside"].as_u64().unwrap();
    assert!((14..=17).contains(&inside), "{inside}");
    // One axis of non-zero width: the "volume" is the length of the inside part.
    assert!((v["volume"].as_f64().unwrap() - inside as f64 * 0.05).abs() < 1e-12);
    // The nominal limits reach higher.
    let nominal = run(&[
        "--robot",
        "hrpcable",
        "--tension-min",
        "100",
        "--tension-max",
        "400",
        "--grid",
        "1,1,30",
        "--bounds",
        "0,0,0,0,0.5,2.0",
    ])
    .unwrap();
    assert!(nominal["inside"].as_u64().unwrap() > inside);
}

#[test]
fn values_may_start_with_a_minus_sign() {
    let v = run(&[
        "--robot",
        "hrpcable",
        "--grid",
        "4,3,2",
        "--bounds",
        "-1.5,1.5,-0.5,0.5,0.8,1.2",
        "--orientation",
        "-0.05,0.02,-0.1",
    ])
    .unwrap();
    assert_eq!(v["points"], 24);
    let volume = v["volume"].as_f64().unwrap();
    let cell = (3.0 / 4.0) * (1.0 / 3.0) * (0.4 / 2.0);
    assert!((volume - v["inside"].as_f64().unwrap() * cell).abs() < 1e-12);
    assert!(v["inside"].as_u64().unwrap() > 0, "the centre region is feasible at [100, 400] N");
}

#[test]
fn bad_input_is_an_error_naming_the_field() {
    let base = ["--robot", "hrpcable", "--grid", "2,2,2", "--bounds", "-1,1,-1,1,0.5,1.5"];
    let with = |extra: &[&str], replace: Option<(usize, &str)>| {
        let mut a: Vec<&str> = base.to_vec();
        if let Some((i, v)) = replace {
            a[i] = v;
        }
        a.extend_from_slice(extra);
        run(&a).unwrap_err()
    };
    assert!(with(&[], Some((3, "0,2,2"))).contains("--grid"));
    assert!(with(&[], Some((3, "2,2"))).contains("--grid"));
    assert!(with(&[], Some((5, "-1,1,-1,1,0.5"))).contains("--bounds"));
    assert!(with(&[], Some((5, "-1,1,-1,1,0.5,abc"))).contains("abc"));
    assert!(with(&[], Some((5, "1,-1,-1,1,0.5,1.5"))).contains("axis x"));
    assert!(with(&[], Some((1, "no-such-robot"))).contains("no-such-robot"));
    assert!(with(&["--orientation", "0.1,0.2"], None).contains("--orientation"));
    assert!(with(&["--tension-min", "300", "--tension-max", "200"], None).contains("tension"));
    assert!(with(&["--tension-min", "-5"], None).contains("tension_min"));
    assert!(with(&["--criterion", "magic"], None).contains("magic"));
}

#[test]
fn csv_and_svg_are_written() {
    let (csv, svg) = (temp("map.csv"), temp("map.svg"));
    let v = run(&[
        "--robot",
        "hrpcable",
        "--grid",
        "6,1,4",
        "--bounds",
        "-2,2,0,0,0.4,1.8",
        "--csv",
        csv.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ])
    .unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + 24);
    assert!(lines[0].starts_with("x,y,z,alpha,beta,gamma,inside,wrench_feasible,capacity_margin"));
    let inside = lines[1..].iter().filter(|l| l.split(',').nth(6) == Some("1")).count();
    assert_eq!(inside as u64, v["inside"].as_u64().unwrap());
    // The capacity margin is non-negative exactly at the inside points (to rounding).
    for l in &lines[1..] {
        let f: Vec<&str> = l.split(',').collect();
        let margin: f64 = f[8].parse().unwrap();
        assert!((f[6] == "1") == (margin >= 0.0) || margin.abs() < 1e-6, "{l}");
    }
    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(plot.starts_with("<svg") && plot.contains("x (m)") && plot.contains("z (m)"));
    assert!(plot.contains("HRPCable static workspace, section y = 0.000 m"));
    assert!(plot.contains("capacity margin"));
    let _ = std::fs::remove_file(csv);
    let _ = std::fs::remove_file(svg);
}

#[test]
fn hrpcable_centre_is_in_closure_and_interference_free() {
    for criterion in ["wrench-closure", "interference"] {
        let v = run(&[
            "--robot",
            "hrpcable",
            "--grid",
            "1,1,1",
            "--bounds",
            "0,0,0,0,1,1",
            "--criterion",
            criterion,
        ])
        .unwrap();
        assert_eq!((v["points"].as_u64(), v["inside"].as_u64()), (Some(1), Some(1)), "{criterion}");
        assert_eq!(v["volume"].as_f64(), Some(0.0), "a single point has no extent");
    }
}

/// A planar 4-cable robot: a 2 m square frame, a 0.4 m x 0.1 m platform.
fn planar_model() -> RobotModel {
    let cables = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
        .iter()
        .map(|&(x, y)| {
            Cable::new(Vector3::new(x, y, 0.0), Vector3::new(0.2 * x, 0.05 * y, 0.0), 1.0, 50.0)
        })
        .collect();
    RobotModel {
        name: "planar4".into(),
        motion_pattern: MotionPattern::Planar,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform {
            mass: 1.0,
            com: Vector3::zeros(),
            inertia: Matrix3::identity(),
            shape: None,
        },
        gravity: Vector3::new(0.0, -9.81, 0.0),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    }
}

#[test]
fn planar_robot_through_the_same_command() {
    let path = temp("planar.toml");
    std::fs::write(&path, cdpr_model::io::to_toml_string(&planar_model()).unwrap()).unwrap();
    let spec = path.to_str().unwrap();
    let v = run(&[
        "--robot",
        spec,
        "--grid",
        "11,11,1",
        "--bounds",
        "-0.9,0.9,-0.9,0.9,0,0",
        "--orientation",
        "0.3",
        "--criterion",
        "wrench-closure",
    ])
    .unwrap();
    // Independent count: for m = n + 1 closure means the null vector of W (by cofactors)
    // has entries of one strict sign.
    let robot = Robot::<3, 4>::new(planar_model()).unwrap();
    let mut expected = 0;
    for j in 0..11 {
        for i in 0..11 {
            let c = |k: usize| -0.9 + (k as f64 + 0.5) * 1.8 / 11.0;
            let w = robot.wrench_matrix(&SVector::<f64, 3>::new(c(i), c(j), 0.3));
            let w = DMatrix::from_column_slice(3, 4, w.as_slice());
            let h: Vec<f64> = (0..4)
                .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 } * w.clone().remove_column(k).determinant())
                .collect();
            let s = h.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            expected +=
                (h.iter().all(|&v| v > 1e-9 * s) || h.iter().all(|&v| v < -1e-9 * s)) as u64;
        }
    }
    assert_eq!(v["points"], 121);
    assert_eq!(v["inside"].as_u64().unwrap(), expected);
    assert!(expected > 10 && expected < 121);
    let area = v["volume"].as_f64().unwrap();
    assert!(
        (area - expected as f64 * (1.8f64 / 11.0).powi(2)).abs() < 1e-12,
        "planar volume is an area"
    );
    // z must be a single point, and the orientation is theta.
    assert!(
        run(&["--robot", spec, "--grid", "3,3,2", "--bounds", "-0.5,0.5,-0.5,0.5,0,1"])
            .unwrap_err()
            .contains("nz = 1")
    );
    assert!(
        run(&[
            "--robot",
            spec,
            "--grid",
            "3,3,1",
            "--bounds",
            "-0.5,0.5,-0.5,0.5,0,0",
            "--orientation",
            "0.1,0,0.3"
        ])
        .is_err()
    );
    let _ = std::fs::remove_file(path);
}

/// Through the binary: exit code 0 with the JSON on stdout, 2 with a message on stderr.
#[test]
fn binary_exit_codes() {
    let exe = env!("CARGO_BIN_EXE_cdpr");
    let out = Command::new(exe)
        .args([
            "workspace",
            "--robot",
            "hrpcable",
            "--grid",
            "3,1,3",
            "--bounds",
            "-1.5,1.5,0,0,0.5,1.5",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["points"], 9);
    assert!(out.stderr.is_empty(), "no progress when stderr is not a terminal");
    let out = Command::new(exe)
        .args([
            "workspace",
            "--robot",
            "hrpcable",
            "--grid",
            "3,1",
            "--bounds",
            "-1.5,1.5,0,0,0.5,1.5",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--grid"));
}

#[test]
fn a_32_cable_robot_gets_the_map_of_the_fixed_size_analyzer() {
    use cdpr_kinematics::workspace::{
        Criteria, MetricSelection, OrientationSet, PoseGrid, PositionGrid, WorkspaceAnalyzer,
    };
    // The 32-cable robot of cli_kinematics: cables on a cylinder of radius 3 m.
    let mut model = cdpr_model::presets::hrpcable();
    model.name = "cylinder32".into();
    model.cables = (0..32)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 32.0;
            let (top, z) = if k % 2 == 0 { (3.0, 0.2) } else { (0.0, -0.2) };
            let twist = if (k / 2) % 2 == 0 { 0.3 } else { -0.3 };
            Cable::new(
                Vector3::new(3.0 * a.cos(), 3.0 * a.sin(), top),
                Vector3::new(0.3 * (a + twist).cos(), 0.3 * (a + twist).sin(), z),
                10.0,
                3000.0,
            )
        })
        .collect();
    let path = temp("cylinder32.toml");
    cdpr_model::io::save(&model, &path).unwrap();
    let file = path.to_str().unwrap();
    let bounds = "-2.5,2.5,-2.5,2.5,0.1,2.9";
    for (criterion, criteria) in [
        ("wrench-feasible", Criteria::static_equilibrium()),
        ("wrench-closure", Criteria::wrench_closure()),
    ] {
        let v = run(&[
            "--robot",
            file,
            "--grid",
            "5,5,4",
            "--bounds",
            bounds,
            "--criterion",
            criterion,
        ])
        .unwrap();
        // The same grid through the fixed-size instantiation, Robot<6, 32>.
        let analyzer = WorkspaceAnalyzer::new(
            Robot::<6, 32>::new(model.clone()).unwrap(),
            criteria,
            MetricSelection::default(),
        )
        .unwrap();
        let grid = PoseGrid::new(
            PositionGrid::new([5, 5, 4], [-2.5, 2.5, -2.5, 2.5, 0.1, 2.9]).unwrap(),
            OrientationSet::identity(),
        );
        let map = analyzer.evaluate_grid(&grid, None).unwrap();
        assert_eq!(v["points"], 100);
        assert_eq!(v["inside"].as_u64().unwrap() as usize, map.inside_count, "{criterion}");
        // The middle of the frame is inside.
        let centre = (0..100)
            .find(|&k| (grid.positions.position(k) - Vector3::new(0.0, 0.0, 1.15)).norm() < 1e-9)
            .unwrap();
        assert!(map.inside[centre], "{criterion}");
        // Beyond the drawing points every cable pulls towards -x: nothing is inside.
        let v = run(&[
            "--robot",
            file,
            "--grid",
            "2,2,2",
            "--bounds",
            "3.5,4.5,-0.5,0.5,1,2",
            "--criterion",
            criterion,
        ])
        .unwrap();
        assert_eq!(v["inside"], 0, "{criterion}");
    }
    std::fs::remove_file(path).ok();
}
