//! Issue 16: a plant that cannot silently blow up. The integration step comes from the
//! robot's stiffest mode (checked against a closed form), a step above the stability bound
//! is refused, and a plant that diverges stops the run with a typed error.

use crate::common::*;
use cdpr_hw::{ConstantTensions, RunnerSettings};
use cdpr_model::{Cable, CableProperties, MotionPattern, Platform, Robot, RobotModel, Winch};
use cdpr_sim::{
    DivergedQuantity, Payload, PlantEvent, PlantSettings, SimError, SimPlant, SimulationSettings,
    Timing, resting_tensions, simulate, stable_step_bound,
};
use nalgebra::{Matrix3, SVector, Vector3};

/// A 1 m cube frame, 8 crossed cables, a 5 cm, 0.3 kg platform on 6 mm steel ropes
/// (`EA = 3.1e6 N`): short, stiff cables and a light platform.
pub fn stiff_model() -> RobotModel {
    let mut cables = Vec::new();
    for (z, side) in [(1.0, 1.0), (0.0, -1.0)] {
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let anchor = Vector3::new(sx * 0.5, sy * 0.5, z);
            let attachment = Vector3::new(sx * 0.025, -sy * 0.025, side * 0.025);
            cables.push(Cable::new(anchor, attachment, 5.0, 100.0));
        }
    }
    let inertia = 0.3 * 0.05 * 0.05 / 6.0;
    RobotModel {
        name: "stiff small platform".into(),
        motion_pattern: MotionPattern::Spatial,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform {
            mass: 0.3,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::repeat(inertia)),
            shape: None,
        },
        gravity: Vector3::new(0.0, 0.0, -9.81),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    }
}

pub fn stiff_start() -> X {
    X::new(0.0, 0.0, 0.5, 0.0, 0.0, 0.0)
}

/// The tensions that hold the stiff robot at its start: the exact tension distribution
/// (`resting_tensions`, which the plant also takes by default). W has rank 5 there (no
/// cable has a moment about y) and the QP method used to call it singular (issue 16);
/// checked positive and balancing.
pub fn stiff_tensions(model: &RobotModel) -> T {
    let robot = Robot::<6, 8>::new(model.clone()).unwrap();
    let tau = resting_tensions(&robot, &stiff_start()).unwrap();
    let w = robot.wrench_matrix(&stiff_start());
    let g = robot.gravity_wrench(&stiff_start());
    assert!(tau.min() > 5.0 && (w * tau + g).norm() < 1e-9, "{tau:?}");
    tau
}

/// The stiff robot at its start, with the plant's own start tensions.
fn stiff_settings(model: RobotModel) -> PlantSettings<6, 8> {
    PlantSettings::new(model, stiff_start())
}

#[test]
fn the_fixed_step_of_old_diverges_on_the_stiff_robot_and_is_now_refused() {
    let cfg = stiff_settings(stiff_model());
    let plant = SimPlant::new(&cfg).unwrap();
    let bound = plant.stability_bound();
    assert!(bound < 1e-4, "the bound {bound} s should be below the former fixed 0.1 ms");

    // The former fixed step, forced past the checks: it blows up within 2 ms, and the
    // plant says so instead of going on with tensions of 1e15 N.
    let mut old = SimPlant::new(&cfg.clone().unchecked_step(1e-4)).unwrap();
    old.set_state(stiff_start() + X::new(1e-6, 0.0, 0.0, 0.0, 0.0, 0.0), X::zeros());
    old.advance(0.01);
    let d = old.divergence().expect("0.1 ms diverges on this robot");
    assert!(d.time < 2e-3, "diverged only at {} s", d.time);
    assert!(old.time() < 2e-3, "time stops at the divergence");
    match d.quantity {
        DivergedQuantity::Tension { cable } => {
            assert!(d.value > d.bound && d.bound == 1000.0, "{d:?}");
            assert_eq!(old.tensions()[cable], d.value, "the state that failed the check");
        }
        q => assert!(!d.value.is_finite(), "{q:?} = {}", d.value),
    }
    println!("the former 0.1 ms step: {d:?}");

    // Asked for with the checks on, the same step is refused up front, naming the field,
    // the value and the bound.
    let e = SimPlant::new(&cfg.clone().step(1e-4)).unwrap_err();
    match e {
        SimError::StepAboveStabilityBound { field, value, bound: b, .. } => {
            assert_eq!((field, value), ("plant.step", 1e-4));
            assert_eq!(b, bound);
        }
        e => panic!("{e}"),
    }
    let text = SimPlant::new(&cfg.step(1e-4)).unwrap_err().to_string();
    assert!(text.contains("plant.step = 1e-4") && text.contains("stability bound"), "{text}");
}

#[test]
fn the_derived_step_holds_the_stiff_robot_with_finite_in_bound_tensions() {
    let cfg = stiff_settings(stiff_model());
    let mut plant = SimPlant::new(&cfg).unwrap();
    let h = plant.step_size();
    assert_eq!(h, 0.5 * plant.stability_bound(), "half the bound, below the 0.1 ms cap");
    println!(
        "stiff robot: omega_max {} rad/s, bound {} s, step {h} s",
        plant.stiffest_mode(),
        plant.stability_bound()
    );
    // A push that excites the stiff modes: 1 cm/s and 0.1 rad/s.
    plant.set_state(stiff_start(), X::new(0.01, -0.01, 0.01, 0.1, -0.1, 0.1));
    let limit = stiff_model().cables.iter().map(|c| c.tension_max).fold(0.0, f64::max);
    for k in 1..=200 {
        plant.advance(k as f64 * 1e-3);
        assert!(!plant.diverged(), "{:?}", plant.divergence());
        let t = plant.tensions();
        assert!(t.iter().all(|t| t.is_finite() && *t <= limit), "{k} ms: {t:?}");
    }
    // The push has decayed: the platform rests within a micrometre of the start.
    assert!((plant.pose() - stiff_start()).fixed_rows::<3>(0).norm() < 1e-6, "{}", plant.pose());

    // The closed loop on it through `simulate`: constant resting tensions, 0.2 s hold.
    let mut controller = ConstantTensions::<6, 8>::new(stiff_tensions(&stiff_model()), 0.01);
    let run = SimulationSettings::new(cfg, 0.2).timing(Timing::Deterministic);
    let s = simulate(&run, &Hover(stiff_start()), &mut controller).unwrap();
    for r in &s.records {
        let t = r.true_tensions;
        assert!(t.iter().all(|t| t.is_finite() && *t <= 10.0 * limit), "{} s: {t:?}", r.time);
    }
}

/// A point mass between three pairs of colinear cables (translational, no gravity): each
/// axis is a mass between two springs, `omega^2 = 2 EA / (l0 m)`.
#[test]
fn the_step_comes_from_the_closed_form_mode_of_a_point_mass_between_two_springs() {
    let half = 0.4;
    let mut cables = Vec::new();
    for axis in 0..3 {
        for sign in [1.0, -1.0] {
            let mut anchor = Vector3::zeros();
            anchor[axis] = sign * half;
            cables.push(Cable::new(anchor, Vector3::zeros(), 10.0, 200.0));
        }
    }
    let model = RobotModel {
        name: "point mass".into(),
        motion_pattern: MotionPattern::Translational,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform {
            mass: 2.0,
            com: Vector3::zeros(),
            inertia: Matrix3::identity(),
            shape: None,
        },
        gravity: Vector3::zeros(),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    };
    let ea = model.cable_properties.axial_stiffness;
    let beta = model.cable_properties.damping / ea;
    // Pretensions differing by axis, so that one axis is the stiffest.
    let tensions = SVector::<f64, 6>::from([50.0, 50.0, 150.0, 150.0, 100.0, 100.0]);
    let cfg = PlantSettings::<3, 6>::new(model, SVector::zeros()).start_tensions(tensions);
    let plant = SimPlant::new(&cfg).unwrap();
    let l0 = plant.free_lengths();
    // The y pair carries the most: the most stretched, its free length the shortest.
    let omega_squared = (0..3).map(|a| 2.0 * ea / (l0[2 * a] * 2.0)).fold(0.0, f64::max);
    assert_eq!(omega_squared, 2.0 * ea / (l0[2] * 2.0));
    let omega = plant.stiffest_mode();
    assert!((omega * omega - omega_squared).abs() < 1e-9 * omega_squared, "{omega}");
    let bound = 2.0
        / (0.5 * beta * omega_squared
            + (omega_squared + 0.25 * (beta * omega_squared).powi(2)).sqrt());
    assert!((plant.stability_bound() - bound).abs() < 1e-9 * bound);
    assert_eq!(stable_step_bound(omega_squared, beta * omega_squared), bound);
    assert_eq!(plant.step_size(), (0.5 * plant.stability_bound()).min(1e-4));

    // Heavier by 1e6: the mode is 1e3 times slower, the step the 0.1 ms cap.
    let mut heavy = cfg.model.clone();
    heavy.platform.mass *= 1e6;
    let plant = SimPlant::new(
        &PlantSettings::<3, 6>::new(heavy, SVector::zeros()).start_tensions(tensions),
    )
    .unwrap();
    assert_eq!(plant.step_size(), 1e-4);
}

#[test]
fn hrpcable_keeps_the_former_fixed_step_of_0_1_ms() {
    for x in [start(), X::new(-2.0, 0.75, 0.9, 0.0, 0.0, 0.0)] {
        let plant = SimPlant::<6, 8>::new(&PlantSettings::new(model(), x)).unwrap();
        assert_eq!(plant.step_size(), 1e-4, "at {x:?}: the cap, the runs stay identical");
        assert!(plant.stability_bound() > 2e-3, "{}", plant.stability_bound());
        println!(
            "HRPCable at {x:?}: omega_max {} rad/s, bound {} s",
            plant.stiffest_mode(),
            plant.stability_bound()
        );
    }
}

#[test]
fn a_platform_too_light_to_simulate_is_refused_up_front() {
    let mut light = stiff_model();
    light.platform.mass = 1e-6;
    light.platform.inertia *= 1e-6 / 0.3;
    let e = SimPlant::<6, 8>::new(&stiff_settings(light)).unwrap_err();
    match &e {
        SimError::StepTooSmall { step, limit, .. } => assert!(step < limit && *limit == 1e-7),
        e => panic!("{e}"),
    }
    assert!(e.to_string().contains("below the limit 1e-7 s"), "{e}");
}

#[test]
fn an_external_wrench_of_1e12_n_stops_simulate_with_the_divergence() {
    let push = PlantEvent::ExternalWrench {
        start: 0.05,
        end: 1.0,
        wrench: X::new(0.0, 0.0, -1e12, 0.0, 0.0, 0.0),
    };
    let cfg = PlantSettings::<6, 8>::new(model(), start()).event(push);
    let run = SimulationSettings::new(cfg, 0.3).timing(Timing::Deterministic);
    let e = simulate(&run, &Hover(start()), &mut constant()).unwrap_err();
    let SimError::Diverged { divergence: d, trip } = &e else { panic!("{e}") };
    assert_eq!(*trip, None, "1e12 N stretches the cables past the bound within a tick");
    assert!((0.05..0.06).contains(&d.time), "{d:?}");
    assert!(matches!(d.quantity, DivergedQuantity::Tension { .. }), "{d:?}");
    let limit = model().cables.iter().map(|c| c.tension_max).fold(0.0, f64::max);
    assert_eq!(d.bound, 10.0 * limit);
    assert!(d.value > d.bound && d.value.is_finite());
    let text = e.to_string();
    assert!(
        text.contains("beyond the physical bound") && text.contains("tension of cable"),
        "{text}"
    );
}

#[test]
fn a_plant_that_diverges_after_a_trip_still_ends_the_run() {
    // A payload of a thousand tonnes: the supervisor trips on the tensions first, then the
    // cables stretch past the physical bound while the safe stop holds.
    let payload =
        Payload { time: 0.1, mass: 1e6, com: Vector3::zeros(), inertia: Matrix3::zeros() };
    let cfg = PlantSettings::<6, 8>::new(model(), start()).event(PlantEvent::Payload(payload));
    let run = SimulationSettings::new(cfg, 1.0)
        .timing(Timing::Deterministic)
        .runner(RunnerSettings::default());
    let e = simulate(&run, &Hover(start()), &mut constant()).unwrap_err();
    let text = e.to_string();
    let SimError::Diverged { divergence: d, trip } = e else { panic!("{e}") };
    assert!(d.time > 0.1 && matches!(d.quantity, DivergedQuantity::Tension { .. }), "{d:?}");
    let trip = trip.expect("the supervisor trips on the tensions before the plant diverges");
    assert!((0.1..d.time).contains(&trip.time), "{trip:?} {d:?}");
    assert!(text.contains("after the supervisor tripped at t = 0.1"), "{text}");
}

fn constant() -> ConstantTensions<6, 8> {
    ConstantTensions::new(hold_tensions(&start()), 0.01)
}

/// Found by the divergence check (issue 16): on HRPCable with limits 65.8..200 N and a
/// target low in a corner (outside the static workspace), the MPC trips the supervisor at
/// 0.54 s on an out-of-range tension, at 2.07 m/s. The coordinated ramp that follows used
/// the model's deceleration, 0.52 m/s^2: a stop of 3.96 s and 4.1 m along the motion,
/// while the static workspace ends 0.7 m along it. The winches drove the platform out of
/// it and the true tensions climbed to 2 kN by 1.22 s (100 kN before the divergence
/// check). The stop now ends half way to the workspace's edge (6 m/s^2 here): the true
/// tensions stay below 600 N. What remains above the limits is the internal force the
/// ramp gathers without tension feedback (the readings are not trusted after this trip).
#[test]
fn the_safe_state_after_a_trip_holds_the_tensions() {
    use cdpr_sim::experiments::{ControllerKind, ExperimentSettings, run_fixed};
    let scenario = cdpr_sim::Scenario {
        format: 1,
        name: "corner".into(),
        tension_min: Some(65.76118219048317),
        tension_max: Some(200.0),
        start: vec![0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        initial_dwell: 0.2,
        segments: vec![cdpr_sim::scenario::Segment {
            to: vec![-0.7465821296021877, -0.9787154669522947, 0.3, 0.0, 0.0, 0.0],
            duration: 1.0,
            dwell: 0.3,
        }],
        payloads: vec![],
        faults: vec![],
        quick_end: None,
    };
    let options = ExperimentSettings::default().seed(0);
    let run = run_fixed::<6, 8>(&model(), &scenario, ControllerKind::Mpc, &options);
    let (_, summary) = run.unwrap_or_else(|e| panic!("{e}"));
    let trip = summary.trip.expect("the MPC trips on the way to the corner");
    let after = summary.records.iter().filter(|r| r.time >= trip.time);
    let (lowest, highest) = after
        .flat_map(|r| r.true_tensions.iter().copied())
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let end = summary.records.last().unwrap();
    println!(
        "trip {trip:?}; true tensions after it {lowest:.1}..{highest:.1} N; at the end {:.3?} m, {:.1?} N",
        end.true_pose.fixed_rows::<3>(0).as_slice(),
        end.true_tensions.as_slice()
    );
    assert!(highest <= 2000.0, "true tensions up to {highest} N");
}
