//! The computed-torque baseline: sign conventions, orientation error, closed-loop tracking
//! and the paper's failure mode.

use crate::common::*;
use cdpr_kinematics::TdMethod;
use cdpr_kinematics::trajectory::TrajectorySample;
use cdpr_model::Robot;
use cdpr_model::pose::{euler_xyz_from_rotation, rotation_from_euler_xyz};
use cdpr_mpc::{
    ComputedTorque, ComputedTorqueSettings, Controller, ControllerInput, LimitHandling,
    SettingsError, SolveStatus,
};
use cdpr_qp::{Feasibility, FeasibilityResult};
use nalgebra::{Rotation3, Vector3};

fn input<'a>(
    x: V6,
    t: V6,
    reference: &'a [cdpr_kinematics::trajectory::TrajectorySample<6>],
    tau: V8,
) -> ControllerInput<'a, 6, 8> {
    ControllerInput { time: 0.0, pose: x, twist: t, reference, measured_tensions: tau }
}

/// The reference sample at `dt` of a path through `(x, t)` at 0 with constant twist rate
/// `accel`, as the timing contract hands it (`reference[0]` at `time + dt`): the pose solves
/// `x_1 = x + P(x_1, t + accel dt / 2) dt`.
fn next_sample(robot: &Robot<6, 8>, x: V6, t: V6, accel: V6, dt: f64) -> TrajectorySample<6> {
    let twist = t + accel * dt;
    let mid = t + accel * (0.5 * dt);
    let mut pose = x + robot.pose_rate(&x, &mid).unwrap() * dt;
    for _ in 0..20 {
        pose = x + robot.pose_rate(&pose, &mid).unwrap() * dt;
    }
    TrajectorySample { time: dt, pose, twist, twist_rate: accel }
}

/// The timing contract: with the state on the reference at `time` (and `reference[0]` at
/// `time + dt`) the error is zero, and the tensions make the model accelerate exactly as
/// the reference asks: `W tau = w_d = M tdot_d + C t - g`. A baseline that compared the
/// state with `reference[0]` directly would see an error of `dt t_d` and miss.
#[test]
fn tensions_produce_the_reference_acceleration() {
    let robot = hrpcable();
    for method in [TdMethod::ClosedForm, TdMethod::ImprovedClosedForm, TdMethod::Qp] {
        let mut ct =
            ComputedTorque::new(robot.clone(), ComputedTorqueSettings::default().method(method))
                .unwrap();
        let x = V6::new(0.3, -0.2, 1.1, 0.05, -0.04, 0.1);
        let t = V6::new(0.1, 0.05, -0.1, 0.1, -0.05, 0.2);
        let accel = V6::new(0.5, -0.3, 0.2, 0.4, 0.1, -0.2);
        let s = next_sample(&robot, x, t, accel, ct.period());
        let out = ct.step(&input(x, t, &[s], V8::repeat(150.0))).unwrap();
        let e = ct.report().unwrap().pose_error;
        assert!(e.norm() < 1e-9, "{method}: pose error {e} with the state on the reference");
        assert_eq!(out.status, SolveStatus::Optimal, "{method}");
        assert!(out.wrench_error < 1e-6, "{method}: {}", out.wrench_error);
        let tdot = robot.forward_dynamics(&x, &t, &out.tensions, &V6::zeros()).unwrap();
        assert!((tdot - accel).norm() < 1e-6, "{method}: {tdot} vs {accel}");
        assert!(ct.report().unwrap().feasible);
        // The feedforward twist is the model's prediction at time + dt, the reference's.
        assert!((out.predicted_twist - s.twist).norm() < 1e-6, "{method}");
    }
}

/// The orientation error is the rotation vector of `R_d R^T` in the base frame.
#[test]
fn orientation_error_is_the_base_frame_rotation_vector() {
    let ct = ComputedTorque::new(hrpcable(), ComputedTorqueSettings::default()).unwrap();
    let mut rng = Rng::new(7);
    for _ in 0..50 {
        let psi = rng.v6([-0.5; 6], [0.5; 6]).fixed_rows::<3>(0).into_owned();
        let v = Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let r = rotation_from_euler_xyz(&psi);
        let rd = Rotation3::from_scaled_axis(v).matrix() * r;
        let psi_d = euler_xyz_from_rotation(&rd);
        let x = V6::new(0.1, 0.2, 1.0, psi.x, psi.y, psi.z);
        let xd = V6::new(0.15, 0.1, 1.3, psi_d.x, psi_d.y, psi_d.z);
        let e = ct.pose_error(&x, &xd);
        assert!((e.fixed_rows::<3>(0) - Vector3::new(0.05, -0.1, 0.3)).norm() < 1e-12);
        assert!((e.fixed_rows::<3>(3) - v).norm() < 1e-9, "{e} vs {v}");
    }
}

/// Closed loop on the model with a feasible reference: a 5 cm step and a 5 degree rotation
/// about a skew axis are corrected, and the wrench is always produced.
#[test]
fn tracks_a_feasible_reference() {
    let robot = hrpcable();
    let mut ct =
        ComputedTorque::new(robot.clone(), ComputedTorqueSettings::with_bandwidth(4.0)).unwrap();
    let axis = Vector3::new(1.0, 1.0, 1.0).normalize();
    let psi0 =
        euler_xyz_from_rotation(Rotation3::from_scaled_axis(axis * 5f64.to_radians()).matrix());
    let (mut x, mut t) = (V6::new(0.0, 0.0, 1.0, psi0.x, psi0.y, psi0.z), V6::zeros());
    let target = pose(0.05, 0.0, 1.05);
    let reference = [sample(0.0, target, V6::zeros())];
    let mut tau = V8::repeat(150.0);
    for i in 0..600 {
        let out = ct.step(&input(x, t, &reference, tau)).unwrap();
        assert!(
            out.wrench_error < 1e-6 && ct.report().unwrap().feasible,
            "step {i}: {:?}",
            ct.report()
        );
        tau = out.tensions;
        integrate(&robot, &mut x, &mut t, &tau, 0.01, 4);
    }
    let e = ct.pose_error(&x, &target);
    assert!(e.fixed_rows::<3>(0).norm() < 1e-3, "position error {}", e.fixed_rows::<3>(0).norm());
    assert!(
        e.fixed_rows::<3>(3).norm() < 0.1f64.to_radians(),
        "orientation error {}",
        e.fixed_rows::<3>(3).norm()
    );
}

/// The paper's failure mode: holding the platform at z = 1.5 m needs more than 260 N. The
/// clamped baseline stays within the limits but loses the wrench it asks for; without the
/// clamp it produces the wrench with tensions above 260 N.
#[test]
fn needs_more_than_tau_max_exceeds_or_loses_the_wrench() {
    let robot = hrpcable();
    let x = pose(0.0, 0.0, 1.5);
    // Independent proof: no tensions in [100, 260] hold the platform there.
    let w = robot.wrench_matrix(&x);
    let g = robot.gravity_wrench(&x);
    let mut feas = Feasibility::new(8, 6);
    let r = feas.check(w.as_slice(), (-g).as_slice(), &[100.0; 8], &[260.0; 8]).unwrap();
    assert!(matches!(r, FeasibilityResult::Infeasible(_)));

    let reference = [sample(0.0, x, V6::zeros())];
    for method in [TdMethod::ClosedForm, TdMethod::ImprovedClosedForm, TdMethod::Qp] {
        let settings =
            ComputedTorqueSettings::default().method(method).uniform_tension_limits(100.0, 260.0);
        let mut clamped = ComputedTorque::new(robot.clone(), settings).unwrap();
        let out = clamped.step(&input(x, V6::zeros(), &reference, V8::repeat(180.0))).unwrap();
        let report = *clamped.report().unwrap();
        assert!(out.tensions.iter().all(|&v| (100.0..=260.0).contains(&v)), "{method}");
        assert!(!report.feasible && out.status == SolveStatus::Infeasible, "{method}");
        assert!(
            out.wrench_error > 1.0,
            "{method}: the clamped wrench error is only {}",
            out.wrench_error
        );
        assert!((report.requested_wrench + g).norm() < 1e-9, "at rest with zero error w_d = -g");
        assert!(out.limits_active);
    }
    // The closed form needs no clamp in the wider box: it asks for more than 260 N.
    let settings = ComputedTorqueSettings::default()
        .method(TdMethod::ClosedForm)
        .uniform_tension_limits(100.0, 260.0)
        .limit_handling(LimitHandling::Unclamped);
    let mut unclamped = ComputedTorque::new(robot.clone(), settings).unwrap();
    let out = unclamped.step(&input(x, V6::zeros(), &reference, V8::repeat(180.0))).unwrap();
    let report = *unclamped.report().unwrap();
    assert!(out.tensions.amax() > 260.0, "max tension {}", out.tensions.amax());
    assert!(report.limit_excess > 0.0 && !report.feasible);
    assert!(out.wrench_error < 1e-6, "the wrench is produced: error {}", out.wrench_error);
    // safe_hold is always within the limits.
    assert!(unclamped.safe_hold().iter().all(|&v| (100.0..=260.0).contains(&v)));
}

#[test]
fn bad_input_and_settings_are_typed_errors() {
    let robot = hrpcable();
    let mut ct = ComputedTorque::new(robot.clone(), ComputedTorqueSettings::default()).unwrap();
    assert_eq!(ct.safe_hold(), V8::repeat(100.0));
    let x = pose(0.0, 0.0, 1.0);
    let mut bad = x;
    bad[0] = f64::NAN;
    assert!(
        ct.step(&input(bad, V6::zeros(), &[sample(0.0, x, V6::zeros())], V8::repeat(150.0)))
            .is_err()
    );
    assert!(ct.step(&input(x, V6::zeros(), &[], V8::repeat(150.0))).is_err());
    let good =
        ct.step(&input(x, V6::zeros(), &[sample(0.0, x, V6::zeros())], V8::repeat(150.0))).unwrap();
    assert_eq!(ct.safe_hold(), good.tensions);
    assert!(matches!(
        ComputedTorque::new(robot.clone(), ComputedTorqueSettings::default().sampling_time(0.0)),
        Err(SettingsError::SamplingTime { .. })
    ));
    let mut kp = V6::repeat(1.0);
    kp[1] = -1.0;
    assert!(matches!(
        ComputedTorque::new(
            robot.clone(),
            ComputedTorqueSettings::default().gains(kp, V6::repeat(1.0), V6::zeros())
        ),
        Err(SettingsError::Weight { field: "kp", index: 1, .. })
    ));
    assert!(matches!(
        ComputedTorque::new(
            robot,
            ComputedTorqueSettings::default().uniform_tension_limits(100.0, 450.0)
        ),
        Err(SettingsError::TensionLimits { .. })
    ));
}

#[test]
fn baseline_steps_do_not_allocate() {
    let robot = hrpcable();
    for method in [TdMethod::ImprovedClosedForm, TdMethod::Qp] {
        let mut ct =
            ComputedTorque::new(robot.clone(), ComputedTorqueSettings::default().method(method))
                .unwrap();
        let mut reference = [sample(0.0, pose(0.0, 0.0, 1.0), V6::zeros())];
        let (mut x, mut t, mut tau) = (pose(0.0, 0.0, 1.0), V6::zeros(), V8::repeat(150.0));
        let info = allocation_counter::measure(|| {
            for i in 0..1000 {
                reference[0].pose[0] = 0.2 * (i as f64 * 0.01).sin();
                let out = ct.step(&input(x, t, &reference, tau)).unwrap();
                tau = out.tensions;
                integrate(&robot, &mut x, &mut t, &tau, 0.01, 1);
            }
        });
        assert_eq!(info.count_total, 0, "{method}: {} allocations", info.count_total);
    }
}
