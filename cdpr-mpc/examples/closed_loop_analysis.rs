//! Checks a tuning before running it: the closed-loop eigenvalues of the MPC on HRPCable's
//! rigid model at P6 (1.5, 0, 0.9) m, with the paper's cost on the face where cables 1 and
//! 4 sit at their lower bound, and with the default internal-force regularisation.
//!
//! ```sh
//! cargo run --release -p cdpr-mpc --example closed_loop_analysis
//! ```

use cdpr_model::Robot;
use cdpr_mpc::analysis::{ActiveSet, BoundSide, closed_loop_eigenvalues};
use cdpr_mpc::{MpcSettings, Regularisation};
use nalgebra::SVector;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let robot = Robot::<6, 8>::new(cdpr_model::presets::hrpcable())?;
    let p6 = SVector::<f64, 6>::new(1.5, 0.0, 0.9, 0.0, 0.0, 0.0);
    let face = ActiveSet::Cables(vec![(0, BoundSide::Lower), (3, BoundSide::Lower)]);
    let cases = [
        (
            "paper cost, cables 1 and 4 at tau_min",
            MpcSettings::paper().regularisation(Regularisation::Paper),
            face,
        ),
        ("internal force (default), its own active set", MpcSettings::paper(), ActiveSet::Solved),
    ];
    for hp in [6, 10] {
        for (name, settings, active) in &cases {
            let settings = settings.clone().horizons(hp, 3);
            let a = closed_loop_eigenvalues(&robot, &settings, &p6, active)?;
            println!(
                "hp = {hp:2}, {name}: spectral radius {:.4} at {:.2} Hz ({}), sigma_min of the free cables {:.3}",
                a.spectral_radius,
                a.dominant_frequency_hz,
                if a.spectral_radius < 1.0 { "stable" } else { "UNSTABLE" },
                a.free_wrench_sigma_min
            );
        }
    }
    Ok(())
}
