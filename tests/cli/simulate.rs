//! `cdpr simulate --json` keeps the summary.json contract.

use std::process::Command;

#[test]
fn simulate_json_has_the_summary_fields() {
    let out_dir = std::env::temp_dir().join(format!("cdpr-sim-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_cdpr"))
        .args([
            "simulate",
            "--robot",
            "hrpcable",
            "--scenario",
            "payload",
            "--controller",
            "mpc",
            "--quick",
            "--json",
            "--out",
        ])
        .arg(&out_dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let run = &v["runs"][0];
    for key in [
        "scenario",
        "controller",
        "tension_min_limit",
        "tension_max_limit",
        "max_translation_error_mm",
        "rms_translation_error_mm",
        "max_orientation_error_deg",
        "commanded_tension_min",
        "commanded_tension_max",
        "measured_tension_min",
        "measured_tension_max",
        "limit_violations",
        "controller_time_median_us",
        "controller_time_p99_us",
        "simulated_s",
        "wall_s",
        "max_translation_error_after_payload_mm",
        "max_orientation_error_after_payload_deg",
    ] {
        assert!(!run[key].is_null(), "missing {key}");
    }
    assert_eq!(run["scenario"], "payload");
    assert_eq!(run["controller"], "mpc");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["runs"][0]["scenario"], "payload");
    assert!(out_dir.join("payload_mpc.csv").exists());
    assert!(out_dir.join("payload_mpc_pose.svg").exists());
    // About 20 MB of records and figures: left behind, every run would add them to the disk.
    let _ = std::fs::remove_dir_all(&out_dir);
}

#[test]
fn simulate_bad_scenario_exits_2() {
    let out = Command::new(env!("CARGO_BIN_EXE_cdpr"))
        .args(["simulate", "--scenario", "nowhere", "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown scenario"));
}

#[test]
fn simulate_names_the_sizes_it_was_compiled_for() {
    // HRPCable with every cable drawn twice and once more: 24 cables, a size the fixed-size
    // simulator is not compiled for (the kinematics commands take it).
    let mut model = cdpr_model::presets::hrpcable();
    let cables = model.cables.clone();
    model.cables.extend_from_slice(&cables);
    model.cables.extend_from_slice(&cables);
    let dir = std::env::temp_dir().join(format!("cdpr-sim-size-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("hrpcable24.toml");
    cdpr_model::io::save(&model, &file).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_cdpr"))
        .args(["simulate", "--scenario", "nominal", "--quick", "--json", "--robot"])
        .arg(&file)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("n = 6, m = 24") && err.contains("simulation"), "{err}");
    assert!(err.contains("StandardSizes") && err.contains("(6, 16)"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_demo_runs_any_robot_with_the_models_limits() {
    let out_dir = std::env::temp_dir().join(format!("cdpr-demo-{}", std::process::id()));
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_cdpr"))
            .args(["simulate", "--robot", "planar4", "--scenario", "demo", "--quick", "--json"])
            .args(extra)
            .arg("--out")
            .arg(&out_dir)
            .output()
            .unwrap()
    };
    let out = run(&[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let report = &v["runs"][0];
    assert_eq!(report["scenario"], "demo");
    assert_eq!(report["tension_limits_source"], "model");
    let model = cdpr_model::presets::planar4();
    let lowest = model.cables.iter().map(|c| c.tension_min).fold(f64::INFINITY, f64::min);
    assert_eq!(report["tension_min_limit"].as_f64().unwrap(), lowest);
    assert!(report["supervisor_trip"].is_null(), "{report}");
    // A flag overrides the model's limit, and is checked.
    let out = run(&["--tension-max", "1e12"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--tension-max") && err.contains("1000000000000"), "{err}");
    let _ = std::fs::remove_dir_all(&out_dir);
}
