//! Defaults that scale with the robot (issue 16): the MPC's weights and the baseline's
//! bandwidth give HRPCable's former values on HRPCable, and scale as their rules say on
//! robots scaled in length, mass, inertia or tension range. The expected ratios are worked
//! out by hand from the rules in `docs/mpc.md`, not by calling the rules.

use cdpr_model::{Robot, RobotModel, presets};
use cdpr_mpc::baseline::{bandwidth, fastest_cable_mode};
use cdpr_mpc::settings::{
    PAPER_POSE_WEIGHTS, PAPER_TENSION_STEP_WEIGHT, PAPER_TENSION_WEIGHT, PAPER_TWIST_WEIGHTS,
    RobotScales,
};
use cdpr_mpc::{ComputedTorqueSettings, Mpc, MpcSettings, StateWeights};
use nalgebra::{Matrix3, SVector, Vector3};

use crate::common::pose;

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

fn weights<const N: usize, const M: usize>(
    s: &MpcSettings<N, M>,
) -> (SVector<f64, N>, SVector<f64, N>) {
    match &s.state_weights {
        StateWeights::Repeated { pose, twist } => (*pose, *twist),
        StateWeights::PerStep(_) => panic!("for_robot repeats its weights"),
    }
}

fn robot(model: RobotModel) -> Robot<6, 8> {
    Robot::new(model).unwrap()
}

/// HRPCable with every length (frame and platform) times `k`.
fn scaled_lengths(k: f64) -> RobotModel {
    let mut m = presets::hrpcable();
    for c in &mut m.cables {
        c.anchor *= k;
        c.attachment *= k;
    }
    m.platform.shape = None;
    m
}

#[test]
fn robot_scales_of_hrpcable_are_the_documented_numbers() {
    // Typed in from docs/hrpcable.md: the anchor box's z extent (a_5 z - a_2 z), the
    // platform's mass and inertia, the nominal limits.
    let s = RobotScales::of(&robot(presets::hrpcable()));
    assert!(close(s.length, 2.7777, 1e-12), "{}", s.length);
    assert!(close(s.mass, 23.0305, 1e-12));
    assert!(close(s.tension_range, 300.0, 1e-12));
    for rho in s.gyration_radius {
        assert!(close(rho, (4.0f64 / 23.0305).sqrt(), 1e-12), "{rho}");
    }
    assert_eq!(s, RobotScales::HRPCABLE);
}

#[test]
fn for_robot_gives_the_paper_weights_on_hrpcable() {
    let s = MpcSettings::<6, 8>::for_robot(&robot(presets::hrpcable()));
    let paper = MpcSettings::<6, 8>::paper();
    let (pose_w, twist_w) = weights(&s);
    for i in 0..6 {
        assert!(close(pose_w[i], PAPER_POSE_WEIGHTS[i], 1e-12), "pose {i}");
        assert!(close(twist_w[i], PAPER_TWIST_WEIGHTS[i], 1e-12), "twist {i}");
    }
    for i in 0..8 {
        assert!(close(s.tension_weights[i], PAPER_TENSION_WEIGHT, 1e-12));
    }
    assert!(close(s.tension_step_weight, PAPER_TENSION_STEP_WEIGHT, 1e-12));
    assert!(close(s.internal_force_weight, 0.3, 1e-12));
    // Every ratio is exactly 1 on HRPCable: the settings are the paper's to the bit, so
    // that the experiments' tables do not move.
    assert_eq!(s, paper);
}

#[test]
fn weights_scale_with_length_mass_inertia_and_tension_range() {
    let base = MpcSettings::<6, 8>::for_robot(&robot(presets::hrpcable()));
    let (p0, t0) = weights(&base);

    // Twice the lengths (same mass and inertia): L doubles, rho stays. Pose weights / 4
    // (translation and, with rho fixed, rotation); V^2 = L R / m doubles, twists / 2.
    let s = MpcSettings::<6, 8>::for_robot(&robot(scaled_lengths(2.0)));
    let (p, t) = weights(&s);
    for i in 0..6 {
        assert!(close(p[i], p0[i] / 4.0, 1e-12), "pose {i}: {} vs {}", p[i], p0[i]);
        assert!(close(t[i], t0[i] / 2.0, 1e-12), "twist {i}");
    }
    assert!(close(s.tension_step_weight, base.tension_step_weight, 1e-12));

    // Twice the mass and the inertia: rho stays, L stays; V^2 halves, twists x 2.
    let mut m = presets::hrpcable();
    m.platform.mass *= 2.0;
    m.platform.inertia *= 2.0;
    let s = MpcSettings::<6, 8>::for_robot(&robot(m));
    let (p, t) = weights(&s);
    for i in 0..6 {
        assert!(close(p[i], p0[i], 1e-12));
        assert!(close(t[i], t0[i] * 2.0, 1e-12));
    }

    // Four times the inertia alone: rho doubles; the rotational rows x 4, the rest stays.
    let mut m = presets::hrpcable();
    m.platform.inertia *= 4.0;
    let (p, t) = weights(&MpcSettings::<6, 8>::for_robot(&robot(m)));
    for i in 0..6 {
        let k = if i < 3 { 1.0 } else { 4.0 };
        assert!(close(p[i], p0[i] * k, 1e-12), "pose {i}");
        assert!(close(t[i], t0[i] * k, 1e-12), "twist {i}");
    }

    // Twice the tension range, [200, 800] N: tension weights / 4; V^2 doubles, twists / 2.
    let mut m = presets::hrpcable();
    m.set_tension_limits(200.0, 800.0);
    let s = MpcSettings::<6, 8>::for_robot(&robot(m));
    let (p, t) = weights(&s);
    for i in 0..6 {
        assert!(close(p[i], p0[i], 1e-12));
        assert!(close(t[i], t0[i] / 2.0, 1e-12));
    }
    assert!(close(s.tension_step_weight, PAPER_TENSION_STEP_WEIGHT / 4.0, 1e-12));
    assert!(close(s.tension_weights[3], PAPER_TENSION_WEIGHT / 4.0, 1e-12));
    assert!(close(s.internal_force_weight, 0.3 / 4.0, 1e-12));
}

#[test]
fn the_dynamics_horizon_scales_as_the_rule_says() {
    // Under the rule T_h ~ sqrt(L m / R): four times the lengths (same mass) doubles it
    // at the scaled pose. Independent of the rule's constants.
    let base = robot(presets::hrpcable());
    let big = robot(scaled_lengths(4.0));
    let t0 = MpcSettings::for_robot(&base).dynamics_horizon_time(&base, &pose(0.0, 0.0, 1.0));
    let t1 = MpcSettings::for_robot(&big).dynamics_horizon_time(&big, &pose(0.0, 0.0, 4.0));
    let (t0, t1) = (t0.unwrap(), t1.unwrap());
    // The inertia is kept, so the rotational acceleration map changes differently; the
    // weakest direction of HRPCable is translational (the bound holds loosely).
    assert!(t1 > 1.5 * t0 && t1 < 2.5 * t0, "{t0} -> {t1}");
}

#[test]
fn other_patterns_get_their_rows_and_build_an_mpc() {
    // The planar preset (KNTU planar): rows x, y and the rotation about z; the rotational
    // weight from its I_zz = 0.1 kg m^2 and 5 kg, the tension range 60 N.
    let planar = Robot::<3, 4>::new(presets::planar4()).unwrap();
    let s = MpcSettings::<3, 4>::for_robot(&planar);
    let scales = RobotScales::of(&planar);
    assert!(close(scales.length, 2.1, 1e-12), "{}", scales.length);
    assert!(close(scales.gyration_radius[2], (0.1f64 / 5.0).sqrt(), 1e-12));
    let (p, _) = weights(&s);
    let h = RobotScales::HRPCABLE;
    let expected_x = 2e7 * (h.length / 2.1).powi(2);
    assert!(close(p[0], expected_x, 1e-12));
    let rho = (0.1f64 / 5.0).sqrt() / h.gyration_radius[2];
    assert!(close(p[2], 2e7 * (h.length / 2.1).powi(2) * rho * rho, 1e-12));
    let range: f64 = 60.0 - 0.001;
    assert!(close(s.tension_step_weight, 0.3 * (300.0 / range).powi(2), 1e-12));
    Mpc::new(planar, s).unwrap();

    let ipanema = Robot::<6, 8>::new(presets::ipanema1()).unwrap();
    let s = MpcSettings::<6, 8>::for_robot(&ipanema);
    let (p, t) = weights(&s);
    assert!(p.iter().chain(t.iter()).all(|w| w.is_finite() && *w > 0.0));
    Mpc::new(ipanema, s).unwrap();
}

#[test]
fn baseline_bandwidth_of_hrpcable_is_the_former_default() {
    let r = robot(presets::hrpcable());
    let start = pose(0.0, 0.0, 1.0);
    let mode = fastest_cable_mode(&r, &start).unwrap();
    // The sample time binds on HRPCable: the mode is far above ten times 10 rad/s.
    assert!(mode > 200.0 && mode < 2000.0, "{mode}");
    assert_eq!(bandwidth(&r, &start, 0.01), 10.0);
    assert_eq!(
        ComputedTorqueSettings::for_robot(&r, &start, 0.01),
        ComputedTorqueSettings::default()
    );
    // Half the sample time, twice the bandwidth while the cables allow it.
    assert!(close(bandwidth(&r, &start, 0.005), 20.0, 1e-12));
}

/// A point platform of mass `mass` in the middle of six cables along +-x, +-y, +-z, each
/// of length `l`: `W K W^T = diag(2 EA / l)`, so every mode is `sqrt(2 EA / (l mass))`.
fn six_axis_robot(mass: f64, l: f64, axial_stiffness: f64) -> Robot<3, 6> {
    let mut m = presets::hrpcable();
    m.motion_pattern = cdpr_model::MotionPattern::Translational;
    m.cables.truncate(6);
    let dirs =
        [Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y(), Vector3::z(), -Vector3::z()];
    for (c, d) in m.cables.iter_mut().zip(dirs) {
        c.anchor = d * l;
        c.attachment = Vector3::zeros();
        c.pulley = None;
    }
    m.platform.mass = mass;
    m.platform.inertia = Matrix3::identity(); // unused by a translational robot
    m.platform.shape = None;
    m.cable_properties.axial_stiffness = axial_stiffness;
    Robot::new(m).unwrap()
}

#[test]
fn fastest_mode_matches_the_springs_in_closed_form_and_bounds_the_bandwidth() {
    let origin = SVector::<f64, 3>::zeros();
    let r = six_axis_robot(10.0, 2.0, 1e6);
    let expected = (2.0 * 1e6 / (2.0 * 10.0f64)).sqrt();
    assert!(close(fastest_cable_mode(&r, &origin).unwrap(), expected, 1e-12));
    // Four times the mass: half the mode.
    let heavy = six_axis_robot(40.0, 2.0, 1e6);
    assert!(close(fastest_cable_mode(&heavy, &origin).unwrap(), expected / 2.0, 1e-12));
    // Soft cables: the mode binds, omega_n = mode / 10 below 0.1 / dt.
    let soft = six_axis_robot(10.0, 2.0, 100.0);
    let soft_mode = (2.0 * 100.0 / (2.0 * 10.0f64)).sqrt();
    assert!(close(bandwidth(&soft, &origin, 0.01), soft_mode / 10.0, 1e-12));
    let s = ComputedTorqueSettings::<3, 6>::for_robot(&soft, &origin, 0.01);
    let w = soft_mode / 10.0;
    assert!(close(s.kp[0], 3.0 * w * w, 1e-12) && close(s.ki[2], w * w * w, 1e-12));
}
