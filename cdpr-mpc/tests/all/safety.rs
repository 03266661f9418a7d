//! The safety contract: commands always finite and within the limits, typed errors for bad
//! input and settings, the iteration limit flagged, no allocation per step.

use crate::common::*;
use cdpr_model::SingularityError;
use cdpr_mpc::{
    ControlError, Controller, ControllerInput, LimitProblem, Mpc, MpcSettings, PreviousTensions,
    SettingsError, SolveStatus,
};
use cdpr_qp::Method;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    /// Random poses, twists, references (far outside the workspace too), limits (260 N
    /// included) and tau_prev (outside the limits too): tau_d is finite and within the limits.
    #[test]
    fn commands_are_finite_and_within_limits(
        x in prop::array::uniform6(-1.0f64..1.0),
        t in prop::array::uniform6(-1.0f64..1.0),
        xd in prop::array::uniform6(-1.0f64..1.0),
        far in 0.0f64..4.0,
        min in 0.0f64..150.0,
        span in prop::sample::select(vec![10.0, 100.0, 160.0, 250.0]),
        tau_prev in prop::array::uniform8(-100.0f64..600.0),
        method in prop::sample::select(vec![Method::ActiveSet, Method::PrimalDualActiveSet]),
        horizons in prop::sample::select(vec![(6usize, 3usize), (6, 6), (10, 2)]),
    ) {
        let max = if span == 160.0 { 260.0 } else { (min + span).min(400.0) };
        let min = min.min(max - 10.0);
        let robot = hrpcable_limits(0.0, 400.0);
        let settings = MpcSettings::<6, 8>::paper()
            .horizons(horizons.0, horizons.1)
            .uniform_tension_limits(min, max)
            .qp_method(method);
        let mut mpc = Mpc::new(robot, settings).unwrap();
        let pose = V6::new(1.8 * x[0], 0.9 * x[1], 1.3 + 0.8 * x[2], 0.3 * x[3], 0.3 * x[4], 0.3 * x[5]);
        let twist = V6::from_fn(|i, _| t[i]);
        let target = V6::new((1.0 + far) * xd[0], (1.0 + far) * xd[1], 1.3 + (1.0 + far) * xd[2], xd[3], xd[4], xd[5]);
        let reference: Vec<_> = (0..horizons.0).map(|k| sample(k as f64, target, V6::from_fn(|i, _| xd[i]))).collect();
        let tau_prev = V8::from_fn(|i, _| tau_prev[i]);
        for _ in 0..3 {
            let out = mpc.solve_step(&pose, &twist, &reference, &tau_prev).unwrap();
            for &v in out.tensions.iter() {
                prop_assert!(v.is_finite() && v >= min && v <= max, "tension {} outside [{}, {}]", v, min, max);
            }
            prop_assert!(out.predicted_twist.iter().all(|v| v.is_finite()));
            prop_assert!(out.status == SolveStatus::Optimal || out.status == SolveStatus::MaxIterations);
        }
    }
}

#[test]
fn iteration_limit_is_flagged_and_the_iterate_is_feasible() {
    let robot = hrpcable_limits(100.0, 260.0);
    let settings = MpcSettings::<6, 8>::paper().qp_max_iterations(1);
    let mut mpc = Mpc::new(robot, settings).unwrap();
    // Far from the warm start (tau_prev = 100 everywhere) with many bounds to change.
    let target = pose(-1.5, 0.0, 1.5);
    let out = mpc.solve_step(&target, &V6::zeros(), &hold(target, 6), &V8::repeat(100.0)).unwrap();
    assert_eq!(out.status, SolveStatus::MaxIterations);
    assert!(out.tensions.iter().all(|&v| (100.0..=260.0).contains(&v)));
    // Without the limit the same problem is solved to optimality, with more iterations.
    let mut full = Mpc::new(hrpcable_limits(100.0, 260.0), MpcSettings::paper()).unwrap();
    let best =
        full.solve_step(&target, &V6::zeros(), &hold(target, 6), &V8::repeat(100.0)).unwrap();
    assert_eq!(best.status, SolveStatus::Optimal);
    assert!(best.iterations > 1);
    assert!(mpc.diagnostics().objective >= full.diagnostics().objective);
}

#[test]
fn non_finite_input_is_an_error_and_safe_hold_gives_the_last_command() {
    let mut mpc = Mpc::hrpcable().unwrap();
    let x0 = pose(0.0, 0.0, 1.0);
    // Before any command, the hold is the lowest admissible tensions.
    assert_eq!(mpc.safe_hold(), V8::repeat(100.0));
    let good = mpc.solve_step(&x0, &V6::zeros(), &hold(x0, 6), &V8::repeat(150.0)).unwrap();
    let mut bad_pose = x0;
    bad_pose[2] = f64::NAN;
    assert_eq!(
        mpc.solve_step(&bad_pose, &V6::zeros(), &hold(x0, 6), &V8::repeat(150.0)).unwrap_err(),
        ControlError::NonFiniteState { field: "pose" }
    );
    let mut bad_twist = V6::zeros();
    bad_twist[4] = f64::INFINITY;
    assert!(matches!(
        mpc.solve_step(&x0, &bad_twist, &hold(x0, 6), &V8::repeat(150.0)),
        Err(ControlError::NonFiniteState { field: "twist" })
    ));
    let mut reference = hold(x0, 6);
    reference[5].pose[0] = f64::NAN;
    assert!(matches!(
        mpc.solve_step(&x0, &V6::zeros(), &reference, &V8::repeat(150.0)),
        Err(ControlError::InvalidReference { .. })
    ));
    assert!(matches!(
        mpc.solve_step(&x0, &V6::zeros(), &hold(x0, 5), &V8::repeat(150.0)),
        Err(ControlError::InvalidReference { .. })
    ));
    let mut tau = V8::repeat(150.0);
    tau[3] = f64::NAN;
    assert!(matches!(
        mpc.solve_step(&x0, &V6::zeros(), &hold(x0, 6), &tau),
        Err(ControlError::NonFiniteState { .. })
    ));
    // Euler singularity: cos(beta) = 0.
    let singular = V6::new(0.0, 0.0, 1.0, 0.0, core::f64::consts::FRAC_PI_2, 0.0);
    assert!(matches!(
        mpc.solve_step(&singular, &V6::zeros(), &hold(x0, 6), &V8::repeat(150.0)),
        Err(ControlError::Singularity(SingularityError::EulerAngles { .. }))
    ));
    assert_eq!(mpc.safe_hold(), good.tensions);
    mpc.reset();
    assert_eq!(mpc.safe_hold(), V8::repeat(100.0));
}

#[test]
fn previous_tensions_choice_selects_z() {
    let x0 = pose(0.0, 0.0, 1.0);
    let reference = hold(x0, 6);
    let measured = V8::repeat(150.0);
    let input = ControllerInput {
        time: 0.0,
        pose: x0,
        twist: V6::zeros(),
        reference: &reference,
        measured_tensions: measured,
    };
    let mut by_measured = Mpc::hrpcable().unwrap();
    let robot = hrpcable();
    let mut by_command =
        Mpc::new(robot, MpcSettings::paper().previous_tensions(PreviousTensions::LastCommand))
            .unwrap();
    // The first step has no last command: both use the measured tensions.
    let a = by_measured.step(&input).unwrap();
    let b = by_command.step(&input).unwrap();
    assert_eq!(a.tensions, b.tensions);
    // Then the z differ (150 N measured vs the first command), and so do the commands,
    // each matching solve_step with its own z.
    let a2 = by_measured.step(&input).unwrap();
    let b2 = by_command.step(&input).unwrap();
    assert!((a2.tensions - b2.tensions).amax() > 1e-3);
    let mut check = Mpc::hrpcable().unwrap();
    check.solve_step(&x0, &V6::zeros(), &reference, &measured).unwrap();
    let b2_check = check.solve_step(&x0, &V6::zeros(), &reference, &b.tensions).unwrap();
    assert!((b2_check.tensions - b2.tensions).amax() < 1e-9);
}

#[test]
fn invalid_settings_are_typed_errors() {
    let robot = hrpcable();
    let err = |s: MpcSettings<6, 8>| Mpc::new(robot.clone(), s).unwrap_err();
    let paper = MpcSettings::<6, 8>::paper;
    assert_eq!(err(paper().horizons(6, 0)), SettingsError::Horizons { prediction: 6, control: 0 });
    assert_eq!(err(paper().horizons(3, 4)), SettingsError::Horizons { prediction: 3, control: 4 });
    assert_eq!(err(paper().horizons(0, 0)), SettingsError::Horizons { prediction: 0, control: 0 });
    assert_eq!(err(paper().sampling_time(0.0)), SettingsError::SamplingTime { value: 0.0 });
    assert_eq!(err(paper().sampling_time(-0.01)), SettingsError::SamplingTime { value: -0.01 });
    assert!(matches!(err(paper().sampling_time(f64::NAN)), SettingsError::SamplingTime { .. }));
    let mut w = V6::repeat(1.0);
    w[2] = -1.0;
    assert_eq!(
        err(paper().state_weights(w, V6::repeat(1e-3))),
        SettingsError::Weight { field: "state_weights.pose", index: 2, value: -1.0 }
    );
    let mut ku = V8::repeat(1e-3);
    ku[7] = f64::INFINITY;
    assert!(matches!(
        err(paper().tension_weights(ku)),
        SettingsError::Weight { field: "tension_weights", index: 7, .. }
    ));
    assert!(matches!(
        err(paper().tension_step_weight(-0.3)),
        SettingsError::Weight { field: "tension_step_weight", .. }
    ));
    assert!(matches!(
        err(paper().state_weights_per_step(vec![(V6::repeat(1.0), V6::repeat(1.0)); 5])),
        SettingsError::PerStepWeights { expected: 6, got: 5 }
    ));
    assert_eq!(
        err(paper().tension_step_weight(0.0).tension_weight(0.0)),
        SettingsError::NotStrictlyConvex { cable: 0 }
    );
    // Limits outside the model's [100, 400], crossed, negative or non-finite.
    assert!(matches!(
        err(paper().uniform_tension_limits(50.0, 300.0)),
        SettingsError::TensionLimits { cable: 0, reason: LimitProblem::OutsideModel { .. }, .. }
    ));
    assert!(matches!(
        err(paper().uniform_tension_limits(100.0, 500.0)),
        SettingsError::TensionLimits { reason: LimitProblem::OutsideModel { .. }, .. }
    ));
    assert!(matches!(
        err(paper().uniform_tension_limits(300.0, 200.0)),
        SettingsError::TensionLimits { reason: LimitProblem::Crossed, .. }
    ));
    let mut lo = V8::repeat(100.0);
    lo[4] = f64::NAN;
    assert!(matches!(
        err(paper().tension_limits(lo, V8::repeat(260.0))),
        SettingsError::TensionLimits { cable: 4, reason: LimitProblem::NonFinite, .. }
    ));
    let loose = hrpcable_limits(0.0, 400.0);
    assert!(matches!(
        Mpc::new(loose, paper().uniform_tension_limits(-1.0, 200.0)).unwrap_err(),
        SettingsError::TensionLimits { reason: LimitProblem::Negative, .. }
    ));
    // Messages name the field and value.
    let msg = err(paper().horizons(3, 4)).to_string();
    assert!(msg.contains("hp = 3") && msg.contains("hc = 4"), "{msg}");
    // Valid narrower limits are accepted and used.
    let mpc = Mpc::new(robot.clone(), paper().uniform_tension_limits(100.0, 260.0)).unwrap();
    assert_eq!(mpc.tension_limits().1, &V8::repeat(260.0));
    assert_eq!(mpc.period(), 0.01);
}

/// 1000 closed-loop steps allocate nothing (construction and the first window excluded).
#[test]
fn steps_do_not_allocate() {
    for &(hp, hc, method) in &[
        (6, 3, Method::ActiveSet),
        (20, 5, Method::PrimalDualActiveSet),
        (50, 10, Method::ActiveSet),
    ] {
        let robot = hrpcable_limits(100.0, 260.0);
        let mut mpc =
            Mpc::new(robot.clone(), MpcSettings::paper().horizons(hp, hc).qp_method(method))
                .unwrap();
        let mut window = hold(pose(0.0, 0.0, 1.0), hp);
        let (mut x, mut t, mut tau) = (pose(0.0, 0.0, 1.0), V6::zeros(), V8::repeat(150.0));
        let mut worst = 0.0f64;
        let info = allocation_counter::measure(|| {
            for i in 0..1000 {
                let time = i as f64 * 0.01;
                for (k, s) in window.iter_mut().enumerate() {
                    // Up and sideways, into the region the 260 N limit cannot hold.
                    let tk = time + (k + 1) as f64 * 0.01;
                    s.pose[0] = -1.5 * (tk / 10.0).min(1.0);
                    s.pose[2] = 1.0 + 0.5 * (tk / 10.0).min(1.0);
                }
                let input = ControllerInput {
                    time,
                    pose: x,
                    twist: t,
                    reference: &window,
                    measured_tensions: tau,
                };
                let out = mpc.step(&input).unwrap();
                tau = out.tensions;
                worst = worst.max(tau.amax());
                integrate(&robot, &mut x, &mut t, &tau, 0.01, 1);
                if let Some(traj) = mpc.predicted_trajectory() {
                    worst = worst.max(traj.last().unwrap().0[0].abs() * 0.0);
                }
            }
        });
        assert_eq!(info.count_total, 0, "hp {hp} hc {hc}: {} allocations", info.count_total);
        assert!(worst <= 260.0);
    }
}
