//! Tunes the inner tension loop on the simulated HRPCable: a +30 N tension step in the
//! null space of `W` (the platform stays put, only the internal force changes) at the
//! start pose (0, 0, 1) m, noise-free load pins, for a grid of gains. Prints the 2 %
//! settling time and the overshoot of the true tensions.
//!
//! ```text
//! cargo run --release -p cdpr-sim --example tension_tuning
//! ```

use cdpr_hw::TensionLoopSettings;
use cdpr_kinematics::control::{
    ControlError, Controller, ControllerInput, ControllerOutput, SolveStatus,
};
use cdpr_kinematics::equilibrium::null_space_step;
use cdpr_kinematics::trajectory::{Reference, TrajectorySample};
use cdpr_model::{Robot, presets};
use cdpr_sim::{PlantSettings, SimulationSettings, Timing, resting_tensions, simulate};
use nalgebra::SVector;

struct Hover(SVector<f64, 6>);
impl Reference<6> for Hover {
    fn sample(&self, time: f64) -> TrajectorySample<6> {
        TrajectorySample {
            time,
            pose: self.0,
            twist: SVector::zeros(),
            twist_rate: SVector::zeros(),
        }
    }
    fn duration(&self) -> f64 {
        0.0
    }
}

/// `before` until `at`, then `after`.
struct Step {
    before: SVector<f64, 8>,
    after: SVector<f64, 8>,
    at: f64,
}
impl Controller<6, 8> for Step {
    fn period(&self) -> f64 {
        0.01
    }
    fn reference_len(&self) -> usize {
        1
    }
    fn step(
        &mut self,
        input: &ControllerInput<'_, 6, 8>,
    ) -> Result<ControllerOutput<6, 8>, ControlError> {
        let tensions = if input.time >= self.at - 1e-9 { self.after } else { self.before };
        Ok(ControllerOutput {
            tensions,
            predicted_twist: SVector::zeros(),
            status: SolveStatus::NotApplicable,
            iterations: 0,
            kkt_residual: 0.0,
            limits_active: false,
            wrench_error: 0.0,
        })
    }
    fn safe_hold(&self) -> SVector<f64, 8> {
        self.before
    }
    fn reset(&mut self) {}
    fn name(&self) -> &'static str {
        "step"
    }
}

/// Settling times (2 % and 5 % bands of the largest step component) and overshoot
/// (fraction).
fn step_response(
    start: SVector<f64, 6>,
    p: f64,
    i: f64,
) -> Result<(f64, f64, f64), Box<dyn std::error::Error>> {
    let model = presets::hrpcable();
    let robot = Robot::<6, 8>::new(model.clone())?;
    let before = resting_tensions(&robot, &start)?;
    let after = null_space_step(&robot, &start, &before, 30.0)?.ok_or("no null space here")?;
    let at = 0.1;
    let mut scenario = SimulationSettings::new(PlantSettings::new(model, start).noise_free(), 0.6)
        .timing(Timing::Deterministic);
    scenario.runner.tension_loop = TensionLoopSettings::default().proportional(p).integral(i);
    let mut controller = Step { before, after, at };
    let s = simulate(&scenario, &Hover(start), &mut controller)?;
    let delta = (after - before).amax();
    let mut settled = at;
    let mut settled5 = at;
    let mut overshoot: f64 = 0.0;
    for r in &s.records {
        if r.time < at {
            continue;
        }
        let e = (r.true_tensions - after).amax();
        if e > 0.02 * delta {
            settled = r.time;
        }
        if e > 0.05 * delta {
            settled5 = r.time;
        }
        let signed = (r.true_tensions - after).component_mul(&(after - before).map(f64::signum));
        overshoot = overshoot.max(signed.max() / delta);
    }
    Ok((settled - at, settled5 - at, overshoot))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let gains: Vec<(f64, f64)> = if args.len() >= 2 {
        args.chunks(2).map(|c| (c[0], c[1])).collect()
    } else {
        let mut g = Vec::new();
        for p in [0.02, 0.04, 0.08, 0.12, 0.16, 0.2] {
            for i in [0.0, 0.75, 3.0] {
                g.push((p, i));
            }
        }
        g
    };
    // The start pose of the experiments, and the pose of the pick-and-place with the
    // shortest (stiffest) cable, 2.58 m.
    let poses = [
        ("(0, 0, 1)", SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0)),
        ("(1.5, 0, 0.9)", SVector::<f64, 6>::new(1.5, 0.0, 0.9, 0.0, 0.0, 0.0)),
    ];
    println!(
        "null-space tension step of +30 N (largest cable): settling times (2 %, 5 %) and overshoot"
    );
    print!("{:>6} {:>6}", "P", "I");
    for (name, _) in &poses {
        print!(" | {name:>14}: t_2% (ms) t_5% (ms) overshoot");
    }
    println!();
    for (p, i) in gains {
        print!("{p:>6} {i:>6}");
        for (_, x) in &poses {
            let (ts, ts5, os) = step_response(*x, p, i)?;
            print!(" | {:>25.0} {:>9.0} {:>8.1}%", ts * 1e3, ts5 * 1e3, os * 100.0);
        }
        println!();
    }
    Ok(())
}
