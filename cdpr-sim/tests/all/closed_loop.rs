//! The runner with the simulated plant: tuning, estimation, determinism, replay, real-time
//! bookkeeping, and the MPC in the loop.

use crate::common::*;
use cdpr_hw::tension::TUNED_SETTLING_TIME;
use cdpr_hw::{
    ConstantTensions, EstimatorSettings, ManualClock, PoseEstimator, RunMode, RunSettings, Runner,
    RunnerSettings,
};
use cdpr_kinematics::control::{ControlError, Controller, ControllerInput, ControllerOutput};
use cdpr_kinematics::equilibrium::null_space_step;
use cdpr_kinematics::trajectory::{Reference, WaypointPath};
use cdpr_model::MotionPattern;
use cdpr_mpc::Mpc;
use cdpr_sim::{
    EncoderSettings, PlantSettings, ReplayBackend, SimPlant, SimulationSettings, Timing, simulate,
};
use nalgebra::SMatrix;

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("cdpr-hw-test-{}-{name}", std::process::id()))
}

#[test]
fn hover_with_equilibrium_tensions_stays() {
    let x = start();
    // Noise-free: the plant starts in equilibrium, the tension loop sees zero error, and
    // the platform must not move.
    let mut c = ConstantTensions::new(hold_tensions(&x), 0.01);
    let scenario = SimulationSettings::new(PlantSettings::new(model(), x).noise_free(), 2.0)
        .timing(Timing::Deterministic);
    let s = simulate(&scenario, &Hover(x), &mut c).unwrap();
    assert!(s.trip.is_none(), "{:?}", s.trip);
    let t = s.tracking.unwrap();
    assert!(t.max_translation < 1e-6 && t.max_orientation < 1e-6, "{t:?}");
    assert_eq!(s.limit_violations, 0);
    assert_eq!(s.controller_steps, 201);

    // With 1 N of load pin noise, constant tensions hold the platform only through the
    // geometric stiffness of the tensions (about sum tau_i / l_i = 480 N/m): it wanders by
    // a fraction of a millimetre, and nothing trips.
    let mut c = ConstantTensions::new(hold_tensions(&x), 0.01);
    let scenario = SimulationSettings::new(PlantSettings::new(model(), x), 2.0);
    let s = simulate(&scenario, &Hover(x), &mut c).unwrap();
    assert!(s.trip.is_none(), "{:?}", s.trip);
    let t = s.tracking.unwrap();
    assert!(t.max_translation < 2e-3 && t.max_orientation < 0.5f64.to_radians(), "{t:?}");
    assert!((s.measured_tension.min - hold_tensions(&x).min()).abs() < 6.0);
}

/// Settling time (2 % of the largest step component) of the true tensions after a
/// null-space step at `at`.
fn settling_time(records: &[cdpr_hw::Record<6, 8>], before: &T, after: &T, at: f64) -> f64 {
    let delta = (after - before).amax();
    let mut settled = at;
    for r in records.iter().filter(|r| r.time >= at) {
        if (r.true_tensions - after).amax() > 0.02 * delta {
            settled = r.time;
        }
    }
    settled - at
}

#[test]
fn tension_step_settles_within_the_documented_time() {
    let x = start();
    let before = hold_tensions(&x);
    let after = null_space_step(&robot(), &x, &before, 30.0).unwrap().unwrap();
    // The step is internal force only: the platform wrench does not change.
    let w = robot().wrench_matrix(&x);
    assert!((w * (after - before)).norm() < 1e-9);
    assert!(((after - before).amax() - 30.0).abs() < 1e-9);
    let mut scenario = SimulationSettings::new(PlantSettings::new(model(), x).noise_free(), 0.5)
        .timing(Timing::Deterministic);
    let mut c = Step { before, after, at: 0.1 };
    let s = simulate(&scenario, &Hover(x), &mut c).unwrap();
    let ts = settling_time(&s.records, &before, &after, 0.1);
    assert!(ts <= TUNED_SETTLING_TIME, "settled in {ts} s, documented {TUNED_SETTLING_TIME} s");
    // The documented figure is a measurement, not a loose bound.
    assert!(ts >= 0.8 * TUNED_SETTLING_TIME, "settled in {ts} s, far faster than documented");
    // And the loop's gain matters: the starting proposal's gains (docs/tension-loop.md#starting-proposal) are slower.
    scenario.runner.tension_loop.proportional = 0.04;
    scenario.runner.tension_loop.integral = 0.75;
    let slow = simulate(&scenario, &Hover(x), &mut Step { before, after, at: 0.1 }).unwrap();
    assert!(settling_time(&slow.records, &before, &after, 0.1) > 1.5 * ts);
}

/// `dl/dx` by central differences of the lengths.
fn length_jacobian(x: &X) -> SMatrix<f64, 8, 6> {
    let robot = robot();
    let mut j = SMatrix::<f64, 8, 6>::zeros();
    for k in 0..6 {
        let (mut xp, mut xm) = (*x, *x);
        xp[k] += 1e-7;
        xm[k] -= 1e-7;
        j.set_column(k, &((robot.lengths(&xp) - robot.lengths(&xm)) / 2e-7));
    }
    j
}

/// The linearised worst case of the FK error for length errors of at most `dl` per
/// cable: `sum_i |J^+_ki| dl` for each coordinate k.
fn quantisation_bound(x: &X, dl: f64) -> X {
    let j = length_jacobian(x);
    let pinv = (j.transpose() * j).try_inverse().unwrap() * j.transpose();
    X::from_fn(|k, _| (0..8).map(|i| pinv[(k, i)].abs()).sum::<f64>() * dl)
}

#[test]
fn fk_estimation_error_under_encoder_quantisation_stays_within_its_bound() {
    let robot = robot();
    let cpr = 4096.0; // a coarse encoder, so that the quantisation dominates FK tolerances
    let count = std::f64::consts::TAU / cpr;
    let winch = robot.model().winch;
    let per_rad = winch.drum_radius / winch.gear_ratio;
    // Both readings (home and now) are floored, so a length is off by less than a count.
    let dl = per_rad * count;
    let quantise = |q: f64| (q / count).floor() * count;
    let home = start();
    let mut est =
        PoseEstimator::new(&robot, &EstimatorSettings::default().elastic_compensation(false));
    let q_home = T::from_fn(|i, _| 0.3 + 0.1 * i as f64); // arbitrary encoder offsets
    let q_home_read = q_home.map(quantise);
    est.calibrate(&robot, &home, &q_home_read, &T::zeros()).unwrap();
    let l_home = robot.lengths(&home);
    let mut worst_ratio: f64 = 0.0;
    for x in [
        X::new(0.001, 0.0, 1.0, 0.0, 0.0, 0.0),
        X::new(0.2, -0.1, 1.05, 0.02, -0.01, 0.03),
        X::new(-1.5, 0.0, 1.5, 0.0, 0.0, 0.0),
        X::new(1.5, 0.0, 0.9, 0.0, 0.0, 0.0),
    ] {
        let l = robot.lengths(&x);
        // The winch: l = l_ref - (r_d / N_g) (q - q_ref).
        let q = q_home + (l_home - l) / per_rad;
        let q_read = q.map(quantise);
        let mut e = est.estimate(&robot, &q_read, &T::zeros(), &T::zeros());
        // Warm start from far away the first time: iterate until stationary.
        for _ in 0..3 {
            e = est.estimate(&robot, &q_read, &T::zeros(), &T::zeros());
        }
        assert!(e.converged(), "{:?}", e.status);
        let err = e.pose - x;
        let bound = quantisation_bound(&x, dl);
        for k in 0..6 {
            assert!(
                err[k].abs() <= 1.02 * bound[k] + 1e-12,
                "pose {x:?}, coordinate {k}: {} > bound {}",
                err[k],
                bound[k]
            );
            worst_ratio = worst_ratio.max(err[k].abs() / bound[k]);
        }
    }
    // The bound is not vacuous: the errors use a good part of it.
    assert!(
        worst_ratio > 0.05,
        "errors far below the bound ({worst_ratio}): quantisation not exercised"
    );

    // End to end: the plant's coarse encoders, noise-free load pins, elastic compensation.
    let cfg = PlantSettings::new(model(), home)
        .noise_free()
        .encoder(EncoderSettings::default().counts_per_revolution(cpr).velocity_resolution(None));
    let mut c = ConstantTensions::new(hold_tensions(&home), 0.01);
    let scenario = SimulationSettings::new(cfg, 0.5).timing(Timing::Deterministic);
    let s = simulate(&scenario, &Hover(home), &mut c).unwrap();
    let bound = quantisation_bound(&home, dl);
    for r in &s.records {
        let err = r.estimated_pose - r.true_pose;
        for k in 0..6 {
            assert!(
                err[k].abs() <= 1.05 * bound[k] + 1e-9,
                "t = {}: coordinate {k} error {} > {}",
                r.time,
                err[k],
                bound[k]
            );
        }
    }
}

fn fault_scenario(seed: u64, log: Option<std::path::PathBuf>) -> SimulationSettings<6, 8> {
    let cfg = PlantSettings::new(model(), start()).seed(seed).event(
        cdpr_sim::PlantEvent::ExternalWrench {
            start: 0.1,
            end: 0.2,
            wrench: X::new(0.0, 20.0, -30.0, 0.0, 0.0, 2.0),
        },
    );
    let mut s = SimulationSettings::new(cfg, 0.3).timing(Timing::Deterministic);
    s.log_path = log;
    s
}

#[test]
fn the_same_seed_gives_an_identical_log() {
    let paths = [temp("seed-a.csv"), temp("seed-b.csv"), temp("seed-c.csv")];
    for (k, seed) in [(0, 7), (1, 7), (2, 8)] {
        let mut mpc = Mpc::hrpcable().unwrap();
        simulate(&fault_scenario(seed, Some(paths[k].clone())), &Hover(start()), &mut mpc).unwrap();
    }
    let a = std::fs::read(&paths[0]).unwrap();
    let b = std::fs::read(&paths[1]).unwrap();
    let c = std::fs::read(&paths[2]).unwrap();
    assert_eq!(a.iter().filter(|&&ch| ch == b'\n').count(), 302, "header + 301 ticks");
    assert!(a == b, "same seed, different logs");
    assert!(a != c, "different seeds, same log: the noise is not seeded");
    for p in paths {
        let _ = std::fs::remove_file(p);
    }
}

#[test]
fn replaying_a_log_reproduces_the_commands() {
    let path = temp("replay.csv");
    let mut mpc = Mpc::hrpcable().unwrap();
    let scenario = fault_scenario(11, Some(path.clone()));
    let original = simulate(&scenario, &Hover(start()), &mut mpc).unwrap();
    let mut replay = ReplayBackend::<6, 8>::from_csv(&path, MotionPattern::Spatial).unwrap();
    assert_eq!(replay.frames().len(), original.records.len());
    let mut runner = Runner::new(robot(), RunnerSettings::default(), 0.01, 6).unwrap();
    let mut mpc = Mpc::hrpcable().unwrap();
    let mut clock = ManualClock::new();
    runner.start(&mut replay, &mut clock, &start()).unwrap();
    runner.run(&mut replay, &mut mpc, &Hover(start()), &mut clock, 0.3, false, &mut ());
    let commands = replay.commands();
    assert_eq!(commands.len(), original.records.len());
    for (k, (time, cmd)) in commands.iter().enumerate() {
        assert_eq!(*time, original.records[k].time);
        assert_eq!(*cmd, original.records[k].motor_commands, "tick {k}");
    }
    // A replay with a tampered tension must differ from there on.
    let mut frames = replay.frames().to_vec();
    frames[100].measured_tensions[0] += 5.0;
    let mut tampered = ReplayBackend::new(frames).unwrap();
    let mut runner = Runner::new(robot(), RunnerSettings::default(), 0.01, 6).unwrap();
    let mut mpc = Mpc::hrpcable().unwrap();
    runner.start(&mut tampered, &mut clock, &start()).unwrap();
    runner.run(&mut tampered, &mut mpc, &Hover(start()), &mut clock, 0.3, false, &mut ());
    assert_eq!(tampered.commands()[99].1, original.records[99].motor_commands);
    assert_ne!(tampered.commands()[100].1, original.records[100].motor_commands);
    let _ = std::fs::remove_file(path);
}

/// Spends `cost` seconds of the shared manual clock per step.
struct Slow {
    inner: ConstantTensions<6, 8>,
    clock: ManualClock,
    cost: f64,
}

impl Controller<6, 8> for Slow {
    fn period(&self) -> f64 {
        self.inner.period()
    }
    fn reference_len(&self) -> usize {
        1
    }
    fn step(
        &mut self,
        input: &ControllerInput<'_, 6, 8>,
    ) -> Result<ControllerOutput<6, 8>, ControlError> {
        self.clock.advance(self.cost);
        self.inner.step(input)
    }
    fn safe_hold(&self) -> T {
        self.inner.safe_hold()
    }
    fn reset(&mut self) {}
    fn name(&self) -> &'static str {
        "slow"
    }
}

fn realtime_run(latency: f64, cost: f64) -> cdpr_hw::RunSummary<6, 8> {
    let mut plant = SimPlant::<6, 8>::new(&PlantSettings::new(model(), start())).unwrap();
    let settings = RunnerSettings::default().mode(RunMode::RealTime);
    let mut runner = Runner::new(robot(), settings, 0.01, 1).unwrap();
    let mut clock = ManualClock::new();
    clock.advance(5.0); // an arbitrary origin
    clock.set_wake_latency(latency);
    let mut c = Slow {
        inner: ConstantTensions::new(hold_tensions(&start()), 0.01),
        clock: clock.clone(),
        cost,
    };
    let run = RunSettings::new(0.2);
    cdpr_hw::run(&mut runner, &mut plant, &mut c, &Hover(start()), &mut clock, &start(), &run)
        .unwrap()
}

#[test]
fn real_time_mode_measures_latency_jitter_and_overruns_without_real_time() {
    let s = realtime_run(50e-6, 0.0);
    assert_eq!(s.timing.ticks, 201);
    assert!((s.timing.max_wake_latency - 50e-6).abs() < 1e-12);
    assert!((s.timing.mean_wake_latency - 50e-6).abs() < 1e-12);
    assert!(s.timing.max_period_jitter < 1e-12, "a constant latency is no jitter");
    assert_eq!(s.timing.overruns, 0);
    assert!(s.trip.is_none());

    // A controller step of 2.5 ms ends after the deadlines of its tick (1 ms) and of the
    // next (2 ms); the third tick is on time again: two consecutive misses every
    // controller period, below the limit of 3. Wake-ups come at 0, 2.5, 2.5, 3 ms: the
    // largest period error is 1.5 ms.
    let s = realtime_run(0.0, 2.5e-3);
    // 21 controller steps in 0.2 s; after the last one (the last tick) no tick follows.
    assert_eq!(s.timing.overruns, 2 * 21 - 1);
    assert!((s.timing.max_period_jitter - 1.5e-3).abs() < 1e-9, "{}", s.timing.max_period_jitter);
    assert!(s.trip.is_none(), "{:?}", s.trip);
    assert!((s.controller_time.median - 2.5e-3).abs() < 1e-12);

    // A 3.5 ms step misses three deadlines in a row: the supervisor trips.
    let s = realtime_run(0.0, 3.5e-3);
    let trip = s.trip.expect("missed deadlines must trip");
    assert_eq!(trip.reason.name(), "missed_deadlines");
    assert!(trip.time < 0.01);
}

fn pick_path() -> WaypointPath<6> {
    let p = |x: f64, z: f64| X::new(x, 0.0, z, 0.0, 0.0, 0.0);
    WaypointPath::builder(MotionPattern::Spatial, p(0.0, 1.0))
        .dwell(0.5)
        .segment(p(-0.3, 1.1), 2.0)
        .dwell(1.0)
        .build()
        .unwrap()
}

#[test]
fn mpc_in_the_loop_tracks_a_move_within_the_papers_bound() {
    let path = pick_path();
    let mut mpc = Mpc::hrpcable().unwrap();
    let scenario = SimulationSettings::new(PlantSettings::new(model(), start()), path.duration())
        .timing(Timing::Deterministic);
    let s = simulate(&scenario, &path, &mut mpc).unwrap();
    assert!(s.trip.is_none(), "{:?}", s.trip);
    let t = s.tracking.unwrap();
    // The paper's nominal bounds (4.5 mm, 0.3 deg), on a gentler move than its path.
    assert!(t.max_translation < 4.5e-3, "max translation error {} mm", t.max_translation * 1e3);
    assert!(
        t.max_orientation < 0.3f64.to_radians(),
        "max orientation error {} deg",
        t.max_orientation.to_degrees()
    );
    // It moved: the platform reached the end of the path.
    let end = s.records.last().unwrap();
    assert!((end.true_pose[0] + 0.3).abs() < 4.5e-3);
    // The estimate follows the truth to well under the tracking error.
    assert!(s.estimation_error.unwrap().max_translation < 1e-4);
    assert_eq!(s.limit_violations, 0);
    assert!(s.commanded_tension.min >= 100.0 && s.commanded_tension.max <= 400.0);
    assert_eq!(s.controller_steps as usize, s.controller_time.steps);
}

#[test]
fn runner_rejects_a_controller_period_that_is_not_a_whole_number_of_ticks() {
    let e = Runner::<6, 8>::new(robot(), RunnerSettings::default(), 0.0105, 1).unwrap_err();
    assert!(e.to_string().contains("controller.period"), "{e}");
    let mut cfg = RunnerSettings::default();
    cfg.tension_loop.rate = -1.0;
    assert!(
        Runner::<6, 8>::new(robot(), cfg, 0.01, 1)
            .unwrap_err()
            .to_string()
            .contains("tension_loop.rate")
    );
}
