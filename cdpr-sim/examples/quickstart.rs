//! The README's example: a scenario with the MPC, a payload step and a controller stall.
//!
//! ```text
//! cargo run --release -p cdpr-sim --example quickstart
//! ```

use cdpr_kinematics::trajectory::WaypointPath;
use cdpr_model::{MotionPattern, presets};
use cdpr_mpc::Mpc;
use cdpr_sim::{Fault, Payload, PlantEvent, PlantSettings, SimulationSettings, simulate};
use nalgebra::{Matrix3, SVector, Vector3};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let p = |x: f64, z: f64| SVector::<f64, 6>::new(x, 0.0, z, 0.0, 0.0, 0.0);
    let path = WaypointPath::builder(MotionPattern::Spatial, p(0.0, 1.0))
        .dwell(1.0)
        .segment(p(-0.5, 1.2), 3.0)
        .dwell(1.0)
        .build()?;

    let plant = PlantSettings::new(presets::hrpcable(), p(0.0, 1.0))
        .seed(42)
        // 11.5 kg added to the plant only (the MPC keeps the nominal model) at t = 2 s.
        .event(PlantEvent::Payload(Payload {
            time: 2.0,
            mass: 11.5,
            com: Vector3::zeros(),
            inertia: Matrix3::identity() * 0.5,
        }))
        .fault(Fault::ControllerStall { time: 4.5, duration: 0.1 });

    let scenario = SimulationSettings::new(plant, 5.0).log_path("target/cdpr-sim-example.csv");

    let mut mpc = Mpc::hrpcable()?;
    let summary = simulate(&scenario, &path, &mut mpc)?;
    let t = summary.tracking.unwrap();
    println!(
        "max error {:.2} mm, {:.3} deg",
        t.max_translation * 1e3,
        t.max_orientation.to_degrees()
    );
    println!("MPC median {:.1} us, trip {:?}", summary.controller_time.median * 1e6, summary.trip);
    Ok(())
}
