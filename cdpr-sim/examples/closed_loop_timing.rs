//! Times the closed loop of the paper's pick-and-place ([docs](https://github.com/cdpr-rs/cdpr/blob/main/docs/experiments.md#pick-and-place-path), 38 s of simulated
//! time): MPC at 100 Hz, tension loop at 1 kHz, plant at 10 kHz, FK from the encoders, the
//! supervisor, all at the default settings.
//!
//! ```text
//! cargo run --release -p cdpr-sim --example closed_loop_timing
//! ```
//!
//! Prints the median wall time over several runs without a log, with the in-memory
//! records, and with the CSV log, and the cost of the parts measured in the same process.

use std::time::Instant;

use cdpr_kinematics::trajectory::WaypointPath;
use cdpr_model::{MotionPattern, presets};
use cdpr_mpc::Mpc;
use cdpr_sim::{PlantSettings, SimPlant, SimulationSettings, Timing, simulate};
use nalgebra::SVector;

fn pose(x: f64, z: f64) -> SVector<f64, 6> {
    SVector::<f64, 6>::new(x, 0.0, z, 0.0, 0.0, 0.0)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = WaypointPath::builder(MotionPattern::Spatial, pose(0.0, 1.0))
        .dwell(2.0)
        .segment(pose(-1.5, 1.5), 6.0)
        .dwell(2.0)
        .segment(pose(-1.5, 0.9), 4.0)
        .dwell(2.0)
        .segment(pose(-1.5, 1.5), 4.0)
        .dwell(2.0)
        .segment(pose(1.5, 1.5), 8.0)
        .dwell(2.0)
        .segment(pose(1.5, 0.9), 4.0)
        .dwell(2.0)
        .build()?;
    let model = presets::hrpcable();
    let duration = 38.0;
    let runs = 5;
    let log = std::env::temp_dir().join("cdpr_sim_closed_loop_timing.csv");

    let mut variants: Vec<(&str, Vec<f64>)> =
        vec![("no log", vec![]), ("records in memory", vec![]), ("CSV log, 1 kHz", vec![])];
    let mut last = None;
    for _ in 0..runs {
        for (k, (_, times)) in variants.iter_mut().enumerate() {
            let mut scenario = SimulationSettings::new(
                PlantSettings::new(model.clone(), pose(0.0, 1.0)),
                duration,
            )
            .timing(Timing::Wall)
            .keep_records(k == 1);
            scenario.log_path = (k == 2).then(|| log.clone());
            let mut mpc = Mpc::hrpcable()?;
            let summary = simulate(&scenario, &path, &mut mpc)?;
            times.push(summary.wall_time);
            last = Some(summary);
        }
    }
    let s = last.unwrap();
    println!(
        "closed loop, {duration} s simulated (MPC 100 Hz + tension loop 1 kHz + plant 10 kHz), median of {runs}:"
    );
    for (name, times) in &variants {
        println!("  {name:<20} {:.3} s wall", median(times.clone()));
    }
    let tracking = s.tracking.unwrap();
    println!(
        "  tracking (true vs desired): max {:.2} mm, rms {:.2} mm, max orientation {:.3} deg; trip: {:?}",
        tracking.max_translation * 1e3,
        tracking.rms_translation * 1e3,
        tracking.max_orientation.to_degrees(),
        s.trip
    );
    println!(
        "  MPC compute: median {:.1} us, p99 {:.1} us over {} steps",
        s.controller_time.median * 1e6,
        s.controller_time.p99 * 1e6,
        s.controller_time.steps
    );

    // The plant alone, in the same process: 380k steps at hover.
    let mut times = Vec::new();
    for _ in 0..runs {
        let mut plant = SimPlant::<6, 8>::new(&PlantSettings::new(model.clone(), pose(0.0, 1.0)))?;
        let t0 = Instant::now();
        plant.advance(duration);
        times.push(t0.elapsed().as_secs_f64());
        std::hint::black_box(plant.pose());
    }
    let plant_time = median(times);
    println!(
        "  plant alone: {:.3} s for {} steps = {:.3} us/step",
        plant_time,
        (duration / 1e-4) as u64,
        plant_time / (duration / 1e-4) * 1e6
    );
    let _ = std::fs::remove_file(&log);
    Ok(())
}
