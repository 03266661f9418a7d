//! The simulated plant against independent truths: energy conservation, the stiffness
//! of the cables, cdpr-model's forward dynamics, closed-form motor responses.

use crate::common::*;
use cdpr_hw::{TensionSensors, WinchDrives};
use cdpr_model::{Robot, RobotModel};
use cdpr_sim::{
    EncoderSettings, Fault, Payload, PlantEvent, PlantSettings, SimPlant, resting_tensions,
};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// `dl/dx` by central differences of cdpr-model's lengths (independent of W).
fn length_jacobian(robot: &Robot<6, 8>, x: &X) -> SMatrix<f64, 8, 6> {
    let mut j = SMatrix::<f64, 8, 6>::zeros();
    let h = 1e-7;
    for k in 0..6 {
        let mut xp = *x;
        let mut xm = *x;
        xp[k] += h;
        xm[k] -= h;
        j.set_column(k, &((robot.lengths(&xp) - robot.lengths(&xm)) / (2.0 * h)));
    }
    j
}

/// The static deflection `K^-1 dw` of the elastic cables at `x` (motors held), with
/// `K = J^T diag(EA / l0) J` in pose coordinates (at zero angles the wrench is the
/// generalised force).
fn predicted_deflection(plant: &SimPlant<6, 8>, x: &X, dw: &X) -> X {
    let robot = plant.robot();
    let j = length_jacobian(robot, x);
    let ea = robot.model().cable_properties.axial_stiffness;
    let k = SVector::<f64, 8>::from_fn(|i, _| ea / plant.free_lengths()[i]);
    let stiffness = j.transpose() * SMatrix::<f64, 8, 8>::from_diagonal(&k) * j;
    stiffness.lu().solve(dw).unwrap()
}

fn conservative(model: &mut RobotModel) {
    model.gravity = Vector3::zeros();
    model.cable_properties.damping = 0.0;
}

/// Largest deviation of the energy from its start over `duration`, and the mean energy
/// deviation over the first and the last tenth of the run.
fn energy_error(step: f64, duration: f64) -> (f64, f64, f64, f64) {
    let mut m = model();
    conservative(&mut m);
    let mut cfg = PlantSettings::new(m, start());
    cfg.step = Some(step);
    let mut plant = SimPlant::<6, 8>::new(&cfg).unwrap();
    let e_static = plant.energy();
    // A small push: the oscillation stays well inside the cables' stretch (0.3 mm), so
    // every cable stays taut.
    plant.set_state(
        start() + X::new(2e-6, -1e-6, 3e-6, 1e-5, 0.0, -1e-5),
        X::new(0.004, -0.003, 0.006, 0.01, -0.008, 0.012),
    );
    let e0 = plant.energy();
    let n = (duration / step).round() as usize;
    let (mut max_dev, mut first, mut last) = (0.0_f64, 0.0, 0.0);
    let tenth = n / 10;
    for k in 0..n {
        plant.step();
        let d = plant.energy() - e0;
        max_dev = max_dev.max(d.abs());
        if k < tenth {
            first += d / tenth as f64;
        } else if k >= n - tenth {
            last += d / tenth as f64;
        }
        assert!(plant.tensions().min() > 0.0, "a cable went slack at step {k}");
    }
    (max_dev, e0 - e_static, first, last)
}

#[test]
fn energy_is_conserved_to_first_order_without_gravity_and_damping() {
    let (err_h, oscillation, first, last) = energy_error(1e-4, 0.3);
    let (err_h2, _, _, _) = energy_error(5e-5, 0.3);
    // Semi-implicit Euler is first order and symplectic: the energy error is O(h) and
    // bounded (it oscillates, no drift).
    let ratio = err_h / err_h2;
    assert!((1.6..2.5).contains(&ratio), "error ratio h : h/2 = {ratio} (first order expects 2)");
    assert!(
        err_h < 0.05 * oscillation,
        "energy error {err_h} J of an oscillation energy of {oscillation} J"
    );
    assert!(
        (last - first).abs() < 0.2 * err_h,
        "energy drifts: mean deviation {first} J at the start, {last} J at the end"
    );
}

/// The pose of the statically feasible box with the shortest cable.
fn shortest_cable_pose() -> (X, f64) {
    let robot = robot();
    let mut best = (start(), f64::INFINITY);
    for ix in -8..=8 {
        for iy in -4..=4 {
            for iz in 0..=8 {
                let x = X::new(
                    0.25 * ix as f64,
                    0.25 * iy as f64,
                    0.5 + 0.2 * iz as f64,
                    0.0,
                    0.0,
                    0.0,
                );
                if resting_tensions(&robot, &x).is_ok() {
                    let l = robot.lengths(&x).min();
                    if l < best.1 {
                        best = (x, l);
                    }
                }
            }
        }
    }
    best
}

#[test]
fn integrator_is_stable_at_the_shortest_cable_and_the_bound_is_sharp() {
    let (x, shortest) = shortest_cable_pose();
    assert!(shortest < 2.6, "the search should reach short cables, got {shortest} m at {x:?}");
    let plant = SimPlant::<6, 8>::new(&PlantSettings::new(model(), x)).unwrap();
    let omega = plant.stiffest_mode();
    // A single cable on the platform mass bounds the stiffest mode from below.
    let single = (model().cable_properties.axial_stiffness / shortest / 23.0305).sqrt();
    assert!(omega > single, "omega_max {omega} below the single-cable bound {single}");
    let h = plant.step_size();
    assert!(omega * h < 0.5, "omega_max h = {} (symplectic Euler needs < 2)", omega * h);

    // Full model (gravity, damping) at the default step: a push decays.
    let mut plant = SimPlant::<6, 8>::new(&PlantSettings::new(model(), x)).unwrap();
    let e_rest = plant.energy();
    plant.set_state(x, X::new(0.005, 0.0, -0.005, 0.01, 0.0, 0.0));
    let e0 = plant.energy() - e_rest;
    plant.advance(0.5);
    let e1 = plant.energy() - e_rest;
    assert!(!plant.diverged() && e1 < 0.01 * e0, "energy above rest: {e0} J -> {e1} J");

    // Beyond the stability limit the same scheme must blow up: the analysis is sharp.
    // (Undamped; gravity stays, it does not change the stiffness.)
    let mut m = model();
    m.cable_properties.damping = 0.0;
    let cfg = PlantSettings::new(m, x);
    let undamped = SimPlant::<6, 8>::new(&cfg).unwrap();
    let cfg = cfg.unchecked_step(2.2 / undamped.stiffest_mode());
    let mut plant = SimPlant::<6, 8>::new(&cfg).unwrap();
    let e_rest = plant.energy();
    plant.set_state(
        x + X::new(1e-6, 0.0, 1e-6, 0.0, 0.0, 0.0),
        X::new(1e-4, 0.0, 1e-4, 0.0, 0.0, 0.0),
    );
    let e0 = plant.energy() - e_rest;
    for _ in 0..400 {
        plant.step();
    }
    let e1 = plant.energy() - e_rest;
    assert!(
        plant.diverged() || !e1.is_finite() || e1 > 100.0 * e0,
        "no blow-up at omega h = 2.2: {e0} -> {e1}"
    );
}

#[test]
fn plant_acceleration_matches_cdpr_model_forward_dynamics() {
    // With an off-centre, anisotropic payload so that c != 0 and H is not isotropic.
    let payload = Payload {
        time: 0.0,
        mass: 7.0,
        com: Vector3::new(0.1, -0.05, 0.2),
        inertia: Matrix3::new(0.3, 0.02, 0.0, 0.02, 0.5, -0.01, 0.0, -0.01, 0.4),
    };
    let mut cfg = PlantSettings::new(model(), start());
    cfg.events.push(PlantEvent::Payload(payload));
    cfg.events.push(PlantEvent::ExternalWrench {
        start: 0.0,
        end: 1.0,
        wrench: X::new(3.0, -2.0, 1.0, 0.5, 0.2, -0.3),
    });
    let mut plant = SimPlant::<6, 8>::new(&cfg).unwrap();
    assert!((plant.robot().model().platform.mass - 30.0305).abs() < 1e-12);
    let mut rng = cdpr_sim::Rng::new(3);
    for _ in 0..20 {
        let dx = X::from_fn(|k, _| (rng.uniform() - 0.5) * if k < 3 { 2e-4 } else { 0.4 });
        let tw = X::from_fn(|_, _| rng.uniform() - 0.5);
        plant.set_state(start() + dx, tw);
        let a = plant.acceleration();
        let expected = plant
            .robot()
            .forward_dynamics(
                plant.pose(),
                plant.twist(),
                plant.tensions(),
                &X::new(3.0, -2.0, 1.0, 0.5, 0.2, -0.3),
            )
            .unwrap();
        assert!((a - expected).amax() < 1e-9 * (1.0 + expected.amax()), "{a:?} vs {expected:?}");
    }
}

#[test]
fn hover_at_the_equilibrium_tensions_stays() {
    for x in
        [start(), X::new(-1.5, 0.0, 1.5, 0.0, 0.0, 0.0), X::new(0.3, -0.2, 1.1, 0.05, -0.03, 0.1)]
    {
        let tau = hold_tensions(&x);
        let mut plant = SimPlant::<6, 8>::new(&PlantSettings::new(model(), x)).unwrap();
        // The elastic cables carry the distribution exactly.
        assert!((plant.tensions() - tau).amax() < 1e-6, "{:?} vs {tau:?}", plant.tensions());
        plant.advance(1.0);
        assert!((plant.pose() - x).amax() < 1e-9, "drifted to {:?}", plant.pose());
        assert!(plant.twist().amax() < 1e-8);
    }
}

#[test]
fn positive_motor_velocity_raises_the_tension_of_a_taut_cable() {
    for (v, raises) in [(2.0, true), (-2.0, false)] {
        let mut cfg = PlantSettings::new(model(), start());
        cfg.actuation_delay = 0.0;
        let mut plant = SimPlant::<6, 8>::new(&cfg).unwrap();
        plant.enable().unwrap();
        let before = plant.tensions()[3];
        let mut cmd = T::zeros();
        cmd[3] = v;
        plant.command_velocity(&cmd);
        plant.advance(0.01);
        let after = plant.tensions()[3];
        assert_eq!(after > before, raises, "v = {v}: {before} -> {after}");
        // The free length moved by -(r_d / N_g) q, about 0.003 * 2 rad/s * 8 ms.
        assert!((after - before).abs() > 10.0);
    }
}

#[test]
fn payload_and_external_wrench_deflect_by_the_cable_stiffness() {
    let g = 9.81;
    let cases = [(Some(11.5), X::zeros()), (None, X::new(40.0, -25.0, -60.0, 8.0, -5.0, 6.0))];
    for (mass, wrench) in cases {
        let mut cfg = PlantSettings::new(model(), start());
        match mass {
            Some(m) => cfg.events.push(PlantEvent::Payload(Payload {
                time: 0.05,
                mass: m,
                com: Vector3::zeros(),
                inertia: Matrix3::identity() * 0.1,
            })),
            None => cfg.events.push(PlantEvent::ExternalWrench { start: 0.05, end: 10.0, wrench }),
        }
        let mut plant = SimPlant::<6, 8>::new(&cfg).unwrap();
        let dw = match mass {
            Some(m) => X::new(0.0, 0.0, -m * g, 0.0, 0.0, 0.0),
            None => wrench,
        };
        let predicted = predicted_deflection(&plant, &start(), &dw);
        plant.advance(0.04);
        assert!((plant.pose() - start()).amax() < 1e-12, "moved before the event");
        plant.advance(2.0);
        let moved = plant.pose() - start();
        assert!(
            (moved - predicted).norm() < 0.02 * predicted.norm(),
            "deflection {moved:?} vs stiffness prediction {predicted:?}"
        );
        assert!(plant.twist().amax() < 1e-5, "not at rest: {:?}", plant.twist());
    }
}

#[test]
fn motor_velocity_loop_is_a_first_order_lag_with_limits_and_delay() {
    let mut cfg = PlantSettings::new(model(), start());
    cfg.actuation_delay = 0.0;
    let mut plant = SimPlant::<6, 8>::new(&cfg).unwrap();
    plant.enable().unwrap();
    plant.command_velocity(&T::repeat(10.0));
    let tc = cfg.motor.time_constant;
    for k in 1..=50 {
        plant.step();
        let t = k as f64 * plant.step_size();
        let expected = 10.0 * (1.0 - (-t / tc).exp());
        assert!((plant.motor_velocities()[0] - expected).abs() < 1e-9, "t = {t}");
    }
    // Acceleration limit: 600 rad/s from rest would need 3e5 rad/s^2 at once.
    let mut plant = SimPlant::<6, 8>::new(&cfg).unwrap();
    plant.enable().unwrap();
    plant.command_velocity(&T::repeat(600.0));
    plant.advance(0.005);
    assert!((plant.motor_velocities()[0] - cfg.motor.acceleration_limit * 0.005).abs() < 1e-6);
    // Speed limit, paying out (winding in at full speed for 0.2 s would stretch the cables
    // far past their physical bound: the plant would stop with a divergence).
    let mut plant = SimPlant::<6, 8>::new(&cfg).unwrap();
    plant.enable().unwrap();
    plant.command_velocity(&T::repeat(-1e4));
    plant.advance(0.2);
    assert!(!plant.diverged(), "{:?}", plant.divergence());
    assert!((plant.motor_velocities()[0] + model().winch.motor_speed_limit).abs() < 1e-9);
    // Actuation delay and disabled drives.
    cfg.actuation_delay = 1e-3;
    let mut plant = SimPlant::<6, 8>::new(&cfg).unwrap();
    plant.command_velocity(&T::repeat(10.0));
    plant.advance(0.01);
    assert_eq!(plant.motor_velocities()[0], 0.0, "a disabled drive must not move");
    plant.enable().unwrap();
    plant.advance(0.0105);
    assert_eq!(plant.motor_velocities()[0], 0.0, "a stale target must not act after enabling");
    plant.command_velocity(&T::repeat(10.0));
    plant.advance(0.0114);
    assert_eq!(plant.motor_velocities()[0], 0.0, "moved before the delay");
    plant.advance(0.0117);
    assert!(plant.motor_velocities()[0] > 0.0);
}

#[test]
fn load_pins_have_their_rate_bias_and_noise() {
    let mut cfg = PlantSettings::new(model(), start());
    cfg.load_pins.rate = 500.0;
    cfg.load_pins.noise_std = 2.0;
    cfg.load_pins.bias = T::from_fn(|i, _| i as f64);
    let mut plant = SimPlant::<6, 8>::new(&cfg).unwrap();
    let truth = *plant.tensions();
    let n = 4000;
    let mut sum = T::zeros();
    let mut sum2 = T::zeros();
    let first = plant.read_tensions().sequence;
    for k in 1..=n {
        plant.advance(k as f64 * 2e-3);
        let r = plant.read_tensions();
        assert_eq!(r.sequence, first + k as u64, "one new sample every 2 ms");
        let e = r.tensions - truth;
        sum += e;
        sum2 += e.component_mul(&e);
    }
    for i in 0..8 {
        let mean = sum[i] / n as f64;
        let std = (sum2[i] / n as f64 - mean * mean).sqrt();
        // Standard errors: 2 / sqrt(4000) = 0.032 N for the mean, ~1.1 % for the std.
        assert!((mean - i as f64).abs() < 0.16, "pin {i}: bias {mean}");
        assert!((std - 2.0).abs() < 0.12, "pin {i}: noise std {std}");
    }
}

#[test]
fn encoders_quantise_by_floor_and_glitch_by_counts() {
    let mut cfg = PlantSettings::new(model(), start());
    cfg.encoder =
        EncoderSettings::default().counts_per_revolution(4096.0).velocity_resolution(None);
    cfg.faults.push(Fault::EncoderGlitch { axis: 2, time: 0.05, duration: 0.01, counts: 1000 });
    cfg.actuation_delay = 0.0;
    let mut plant = SimPlant::<6, 8>::new(&cfg).unwrap();
    plant.enable().unwrap();
    plant.command_velocity(&T::from_fn(|i, _| 0.37 * (i as f64 - 3.5)));
    let count = std::f64::consts::TAU / 4096.0;
    for k in 1..=100 {
        plant.advance(k as f64 * 1e-3);
        let fb = plant.read_drives();
        for i in 0..8 {
            let q = plant.motor_angles()[i];
            let glitch =
                if i == 2 && (0.05..0.06 - 1e-9).contains(&plant.time()) { 1000.0 } else { 0.0 };
            let expected = ((q / count).floor() + glitch) * count;
            assert!((fb.position[i] - expected).abs() < 1e-12, "axis {i} at {}", plant.time());
            assert!(
                fb.position[i] <= q + glitch * count + 1e-15
                    && fb.position[i] > q + (glitch - 1.0) * count
            );
        }
    }
}

#[test]
fn a_slack_cable_carries_nothing() {
    let mut cfg = PlantSettings::new(model(), start());
    cfg.faults.push(Fault::CableSlack { cable: 0, time: 0.01, payout: 0.01 });
    let mut plant = SimPlant::<6, 8>::new(&cfg).unwrap();
    assert!(plant.tensions()[0] > 100.0);
    plant.advance(0.02);
    assert_eq!(plant.tensions()[0], 0.0);
    plant.advance(0.3);
    assert!(!plant.diverged() && plant.pose().iter().all(|v| v.is_finite()));
    // The other seven cables still hold the platform (it sags, it does not fall).
    assert!((plant.pose() - start()).fixed_rows::<3>(0).norm() < 0.05);
}

#[test]
fn invalid_configurations_name_the_field() {
    let cases: Vec<(PlantSettings<6, 8>, &str)> = vec![
        (
            {
                let mut c = PlantSettings::new(model(), start());
                c.step = Some(0.0);
                c
            },
            "plant.step",
        ),
        (
            {
                let mut c = PlantSettings::new(model(), start());
                c.motor.time_constant = f64::NAN;
                c
            },
            "plant.motor.time_constant",
        ),
        (
            {
                let mut c = PlantSettings::new(model(), start());
                c.load_pins.noise_std = -1.0;
                c
            },
            "plant.load_pins.noise_std",
        ),
        (
            {
                let mut c = PlantSettings::new(model(), start());
                c.faults.push(Fault::LoadPinLost { cable: 8, time: 0.0 });
                c
            },
            "plant.faults.cable",
        ),
        (
            {
                let mut c = PlantSettings::new(model(), start());
                c.start_tensions = Some(T::repeat(150.0));
                c
            },
            "plant.start_tensions",
        ),
        (
            {
                let mut c = PlantSettings::new(model(), start());
                c.start_pose[0] = f64::INFINITY;
                c
            },
            "plant.start_pose",
        ),
    ];
    for (cfg, field) in cases {
        let e = SimPlant::<6, 8>::new(&cfg).unwrap_err();
        assert!(e.to_string().contains(field), "{e} should name {field}");
    }
    // A start pose that no tensions within the limits can hold.
    let e =
        SimPlant::<6, 8>::new(&PlantSettings::new(model(), X::new(0.0, 0.0, 2.9, 0.0, 0.0, 0.0)))
            .unwrap_err();
    assert!(e.to_string().contains("not statically feasible"), "{e}");
}

/// Issue 16: the start check takes the exact tension distribution. On an 8-cable robot
/// with a 12 cm platform in a 4 m frame, at its symmetric pose (a degenerate vertex for
/// the QP), the resting tensions exist and hold the platform: `sum tau_i u_i + m g = 0`
/// and no moment, from the cable directions worked out here.
#[test]
fn start_check_finds_the_tensions_of_a_small_symmetric_platform() {
    use cdpr_model::{Cable, CableProperties, MotionPattern, Platform, Winch};
    let mut cables = Vec::new();
    for (z, side) in [(3.0, 1.0), (0.0, -1.0)] {
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let anchor = Vector3::new(sx * 1.75, sy * 2.0, z);
            let attachment = Vector3::new(sx * 0.06, -sy * 0.06, side * 0.06);
            cables.push(Cable::new(anchor, attachment, 50.0, 800.0));
        }
    }
    let model = RobotModel {
        name: "small platform".into(),
        motion_pattern: MotionPattern::Spatial,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform {
            mass: 15.0,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.5, 0.5, 0.6)),
            shape: None,
        },
        gravity: Vector3::new(0.0, 0.0, -9.81),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    };
    let robot = Robot::<6, 8>::new(model.clone()).unwrap();
    let x = SVector::<f64, 6>::new(0.0, 0.0, 1.2, 0.0, 0.0, 0.0);
    let tau = resting_tensions(&robot, &x).expect("the start pose is statically feasible");
    let p = Vector3::new(0.0, 0.0, 1.2);
    let (mut force, mut moment) = (model.platform.mass * model.gravity, Vector3::zeros());
    for (i, c) in model.cables.iter().enumerate() {
        assert!((50.0..=800.0).contains(&tau[i]), "cable {i}: {}", tau[i]);
        let pull = tau[i] * (c.anchor - p - c.attachment).normalize();
        force += pull;
        moment += c.attachment.cross(&pull);
    }
    assert!(force.norm() < 1e-9 && moment.norm() < 1e-9, "{force} {moment}");
}
