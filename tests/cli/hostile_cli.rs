//! Issue 17, the commands: hostile numbers and sizes given to `ik`, `wrench-matrix`,
//! `fk`, `td`, `qp` and `workspace`, each run under a memory limit and a timeout. Every
//! one exits with code 2 and a message naming the flag or field (not an abort, not a
//! hang, not a wrong answer with exit code 0), or gives an answer without a `null`.

use std::path::PathBuf;

use crate::limits::{MEMORY, TIMEOUT, run_limited};

/// Runs `cdpr args..` under the limits: asserts exit code 2, nothing on stdout, and
/// returns stderr.
fn refused(args: &[&str]) -> String {
    let output = run_limited(args, MEMORY, TIMEOUT);
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(stderr.starts_with("error: "), "{args:?}: {stderr}");
    assert!(output.stdout.is_empty(), "{args:?} printed an answer");
    stderr
}

/// Runs `cdpr args..` under the limits: asserts success and returns the JSON answer,
/// checked to hold no `null`.
fn answered(args: &[&str]) -> serde_json::Value {
    let output = run_limited(args, MEMORY, TIMEOUT);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{args:?}: {stderr}");
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(!text.contains("null"), "{args:?}: {text}");
    serde_json::from_str(&text).unwrap()
}

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("cdpr-hostile-cli-{}-{name}", std::process::id()))
}

#[test]
fn a_grid_whose_map_does_not_fit_is_refused_with_the_estimate_and_the_limit() {
    // 10^9 points passed the point cap, then asked for 144 GB and aborted.
    let err = refused(&[
        "workspace",
        "--robot",
        "hrpcable",
        "--grid",
        "1000,1000,1000",
        "--bounds",
        "-1,1,-1,1,0,2",
    ]);
    assert!(err.contains("the workspace map of --grid needs about 145.0 GB"), "{err}");
    // The limit is at most the address space given (1 GiB = 1.1 GB, ulimit -v), or less
    // when the machine has less available.
    assert!(err.contains("more than the limit of"), "{err}");
    // 40 MB fits, and the map is evaluated.
    let v = answered(&[
        "workspace",
        "--robot",
        "hrpcable",
        "--grid",
        "1,500,500",
        "--bounds",
        "0,0,-1,1,0,2",
        "--criterion",
        "wrench-closure",
    ]);
    assert_eq!(v["points"], 250_000);
}

#[test]
fn poses_and_lengths_beyond_1e9_are_refused_naming_the_flag() {
    // Printed null lengths, an all-zero W, and "converged" with an infinite residual.
    let cases: [(&[&str], &str); 5] = [
        (&["ik", "--robot", "hrpcable", "--pose", "1e200,0,1,0,0,0"], "--pose: value 1 `1e200`"),
        (&["wrench-matrix", "--robot", "hrpcable", "--pose", "0,0,1,0,0,-1e300"], "value 6"),
        (&["fk", "--robot", "hrpcable", "--lengths", "1e308,1,1,1,1,1,1,1"], "--lengths"),
        (
            &[
                "fk",
                "--robot",
                "hrpcable",
                "--lengths",
                "1,1,1,1,1,1,1,1",
                "--guess",
                "0,0,2e9,0,0,0",
            ],
            "--guess",
        ),
        (
            &[
                "td",
                "--robot",
                "hrpcable",
                "--pose",
                "0,0,1,0,0,0",
                "--method",
                "qp",
                "--tension-min",
                "0",
                "--tension-max",
                "100",
                "--wrench",
                "0,0,-1e12,0,0,0",
            ],
            "--wrench",
        ),
    ];
    for (args, needle) in cases {
        let err = refused(args);
        assert!(err.contains(needle) && err.contains("out of range [-1e9, 1e9]"), "{err}");
    }
    // At the edge of the range the answers are numbers.
    let v = answered(&["ik", "--robot", "hrpcable", "--pose", "1e9,0,1,0,0,0"]);
    let l = v["lengths"][0].as_f64().unwrap();
    assert!((l - 1e9).abs() < 10.0, "{l}");
    let v =
        answered(&["fk", "--robot", "hrpcable", "--lengths", "1e9,1e9,1e9,1e9,1e9,1e9,1e9,1e9"]);
    assert!(v["residual"].as_f64().unwrap().is_finite());
}

#[test]
fn tension_limits_beyond_1e9_n_are_refused_and_below_them_the_residual_is_small() {
    // Said feasible with a 9,818 N residual.
    let td = |max: &str| {
        let base = ["td", "--robot", "hrpcable", "--pose", "0,0,1,0,0,0", "--method", "qp"];
        let mut args = base.to_vec();
        args.extend(["--tension-min", "0", "--tension-max", max]);
        args.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let args = td("1e20");
    let err = refused(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(err.contains("--tension-max: 1e20 must be a finite tension in [0, 1e9] N"), "{err}");
    let args = td("1e9");
    let v = answered(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(v["feasible"], true);
    // The platform weighs some hundreds of newtons: a residual under a millinewton is
    // an equilibrium, where 9,818 N was not.
    assert!(v["residual"].as_f64().unwrap() < 1e-3, "{v}");
}

#[test]
fn a_qp_whose_solution_overflows_is_refused() {
    // Printed "optimal" with x = null (inf).
    let path = temp("overflow.json");
    std::fs::write(&path, r#"{"H":[[1e-300]],"d":[1e10]}"#).unwrap();
    let err = refused(&["qp", "--input", path.to_str().unwrap()]);
    assert!(err.contains("the solution overflows: `x[0]` = -inf"), "{err}");
    // Scaled, the same problem has its answer.
    std::fs::write(&path, r#"{"H":[[1e-3]],"d":[1e-3]}"#).unwrap();
    let v = answered(&["qp", "--input", path.to_str().unwrap()]);
    assert_eq!(v["status"], "optimal");
    assert!((v["x"][0].as_f64().unwrap() + 1.0).abs() < 1e-12, "{v}");
    let _ = std::fs::remove_file(&path);
}
