//! Issue 16: a simulated plant that diverges ends `cdpr simulate` with exit code 2 and a
//! message naming the time, the cable, the tension and the bound (it used to go on and
//! report tensions of 1e15 N with exit code 0).

use crate::limits::{MEMORY, TIMEOUT, run_limited};

#[test]
fn a_diverging_plant_exits_2_with_the_divergence() {
    let dir = std::env::temp_dir().join(format!("cdpr-plant-divergence-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // A payload of a thousand tonnes on HRPCable at 0.2 s: the cables stretch far past any
    // load they are rated for; the supervisor trips first, the run must still stop.
    let scenario = dir.join("overload.toml");
    std::fs::write(
        &scenario,
        "format = 1\nname = \"overload\"\ntension_min = 100.0\ntension_max = 400.0\n\
         start = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]\ninitial_dwell = 0.5\n\
         [[segments]]\nto = [0.05, 0.0, 1.0, 0.0, 0.0, 0.0]\nduration = 0.5\n\
         [[payloads]]\ntime = 0.2\nmass = 1e6\n",
    )
    .unwrap();
    let out = dir.join("out");
    let args = [
        "simulate",
        "--scenario",
        scenario.to_str().unwrap(),
        "--controller",
        "baseline",
        "--out",
        out.to_str().unwrap(),
    ];
    let output = run_limited(&args, MEMORY, TIMEOUT);
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.starts_with("error: the simulated plant stopped: at t = 0.2"), "{stderr}");
    assert!(
        stderr.contains("the tension of cable") && stderr.contains("beyond the physical bound"),
        "{stderr}"
    );
    assert!(!String::from_utf8_lossy(&output.stdout).contains("mm"), "no tracking table");
    let _ = std::fs::remove_dir_all(&dir);
}
