//! The internal-force regularisation, the offset-free option, the timing contract of the
//! MPC and the closed-loop analysis.

use crate::common::*;
use cdpr_kinematics::trajectory::TrajectorySample;
use cdpr_mpc::analysis::{ActiveSet, BoundSide, closed_loop_eigenvalues};
use cdpr_mpc::prediction::Linearisation;
use cdpr_mpc::{Controller, ControllerInput, Mpc, MpcSettings, OffsetFree, Regularisation};

/// The timing contract: a reference that is the frozen model's own rollout from the state
/// under constant tensions `tau*` (sample `j` at `time + (j + 1) dt`), with `z = tau*` and
/// the internal force pulled towards `tau*`, costs nothing at `U = tau*`: the MPC commands
/// exactly `tau*` and predicts the reference's first twist. A reference read one sample
/// off would not be met by constant tensions.
#[test]
fn the_mpc_meets_a_reference_timed_by_the_contract() {
    let robot = hrpcable();
    let x = V6::new(0.2, -0.1, 1.1, 0.02, -0.03, 0.05);
    let t = V6::new(0.1, 0.05, -0.05, 0.02, 0.0, -0.03);
    let tau = V8::from_fn(|i, _| 150.0 + 10.0 * i as f64);
    let settings =
        MpcSettings::<6, 8>::paper().regularisation(Regularisation::InternalForceTowards(tau));
    let mut mpc = Mpc::new(robot.clone(), settings).unwrap();
    let lin = Linearisation::new(&robot, mpc.period(), &x, &t).unwrap();
    let (mut xk, mut tk) = (x, t);
    let reference: Vec<TrajectorySample<6>> = (1..=mpc.reference_len())
        .map(|k| {
            (xk, tk) = lin.step(&xk, &tk, &tau);
            TrajectorySample { time: k as f64 * 0.01, pose: xk, twist: tk, twist_rate: V6::zeros() }
        })
        .collect();
    let input = ControllerInput {
        time: 0.0,
        pose: x,
        twist: t,
        reference: &reference,
        measured_tensions: tau,
    };
    let out = mpc.step(&input).unwrap();
    assert!((out.tensions - tau).amax() < 1e-6, "{}", out.tensions - tau);
    assert!((out.predicted_twist - reference[0].twist).amax() < 1e-9);
    // Shifted by one sample, the same reference is not met by tau*.
    let mut mpc = Mpc::new(robot, mpc.settings().clone()).unwrap();
    let shifted = ControllerInput { reference: &reference[1..], ..input };
    let mut longer = reference[1..].to_vec();
    longer.push(*reference.last().unwrap());
    let shifted = ControllerInput { reference: &longer, ..shifted };
    let off = mpc.step(&shifted).unwrap();
    assert!((off.tensions - tau).amax() > 1.0);
}

/// The internal-force regularisation leaves the wrench alone: at a hover it holds the
/// platform with no steady offset, where the paper's `U^T K_U U` leaves one.
#[test]
fn internal_force_regularisation_does_not_bias_the_wrench() {
    let robot = hrpcable();
    let pose = V6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let internal =
        closed_loop_eigenvalues(&robot, &MpcSettings::paper(), &pose, &ActiveSet::Solved).unwrap();
    let paper = closed_loop_eigenvalues(
        &robot,
        &MpcSettings::paper().regularisation(Regularisation::Paper),
        &pose,
        &ActiveSet::Solved,
    )
    .unwrap();
    let offset = |p: &V6| (p - pose).fixed_rows::<3>(0).norm();
    assert!(offset(&internal.pose) < 1e-6, "{}", offset(&internal.pose));
    assert!(offset(&paper.pose) > 1e-4, "{}", offset(&paper.pose));
    // Both hover stably at the centre.
    assert!(internal.spectral_radius < 1.0 && paper.spectral_radius < 1.0);
}

/// The analysis on a face with cables 1 and 4 at their lower bound (HRPCable's P6 with the
/// paper's cost): the paper's cost is unstable there with `hp = 6`, as measured in
/// simulation (a 2.5-2.7 Hz limit cycle); the internal-force regularisation at the same
/// pose, with its own active set, is stable.
#[test]
fn the_p6_limit_cycle_is_an_unstable_equilibrium_of_the_papers_cost() {
    let robot = hrpcable();
    let p6 = V6::new(1.5, 0.0, 0.9, 0.0, 0.0, 0.0);
    let face = ActiveSet::Cables(vec![(0, BoundSide::Lower), (3, BoundSide::Lower)]);
    let paper = closed_loop_eigenvalues(
        &robot,
        &MpcSettings::paper().regularisation(Regularisation::Paper),
        &p6,
        &face,
    )
    .unwrap();
    eprintln!(
        "paper at P6: radius {:.4} at {:.2} Hz, sigma_min {:.3}",
        paper.spectral_radius, paper.dominant_frequency_hz, paper.free_wrench_sigma_min
    );
    assert!(paper.spectral_radius > 1.0, "{}", paper.spectral_radius);
    let internal =
        closed_loop_eigenvalues(&robot, &MpcSettings::paper(), &p6, &ActiveSet::Solved).unwrap();
    eprintln!(
        "internal force at P6: radius {:.4} at {:.2} Hz, active {:?}",
        internal.spectral_radius, internal.dominant_frequency_hz, internal.active
    );
    assert!(internal.spectral_radius < 1.0, "{}", internal.spectral_radius);
}

/// The offset-free option learns a constant disturbance acceleration from the prediction
/// error, at the rate `1 - L` per step, on the frozen model.
#[test]
fn the_observer_converges_at_its_documented_rate() {
    let robot = hrpcable();
    let gain = 0.3;
    let settings = MpcSettings::<6, 8>::paper().offset_free(Some(OffsetFree { gain }));
    let mut mpc = Mpc::new(robot.clone(), settings).unwrap();
    let pose = V6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let hold = TrajectorySample { time: 0.0, pose, twist: V6::zeros(), twist_rate: V6::zeros() };
    let reference = vec![hold; mpc.reference_len()];
    let disturbance = V6::new(0.0, 0.0, -4.9, 0.0, 0.0, 0.0); // half a g down: a payload
    let (mut x, mut t) = (pose, V6::zeros());
    let mut tau = V8::repeat(150.0);
    let mut previous_error = f64::INFINITY;
    for k in 0..30 {
        let input = ControllerInput {
            time: k as f64 * 0.01,
            pose: x,
            twist: t,
            reference: &reference,
            measured_tensions: tau,
        };
        let out = mpc.step(&input).unwrap();
        if k >= 2 {
            let error = (mpc.disturbance_estimate() - disturbance).norm();
            assert!(
                error <= (1.0 - gain) * previous_error + 1e-6,
                "step {k}: {error} after {previous_error}"
            );
            previous_error = error;
        } else if k == 1 {
            previous_error = (mpc.disturbance_estimate() - disturbance).norm();
        }
        tau = out.tensions;
        // The plant: the frozen model at this state plus the disturbance.
        let mut lin = Linearisation::new(&robot, 0.01, &x, &t).unwrap();
        lin.add_disturbance(&disturbance);
        (x, t) = lin.step(&x, &t, &tau);
    }
    assert!(previous_error < 0.01 * disturbance.norm(), "{previous_error}");
    assert!((x - pose).fixed_rows::<3>(0).norm() < 1e-3, "offset left: {}", (x - pose).norm());
}
