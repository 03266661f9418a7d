//! Every injected fault trips the supervisor with the right reason, the safe state holds,
//! and nothing goes out until an explicit reset.

use crate::common::*;
use cdpr_hw::{
    ConstantTensions, ManualClock, Recorder, RunSettings, RunSummary, Runner, RunnerSettings,
    Signal, TripReason,
};
use cdpr_mpc::Controller;
use cdpr_sim::{
    Fault, PlantEvent, PlantSettings, ReplayBackend, SimPlant, SimulationSettings,
    StallingController, Timing, run_with_truth, simulate,
};

fn run<C: Controller<6, 8>>(
    faults: Vec<Fault>,
    events: Vec<PlantEvent<6>>,
    controller: &mut C,
    runner: RunnerSettings,
) -> RunSummary<6, 8> {
    let mut cfg = PlantSettings::new(model(), start());
    cfg.faults = faults;
    cfg.events = events;
    let scenario = SimulationSettings::new(cfg, 0.4).timing(Timing::Deterministic).runner(runner);
    simulate(&scenario, &Hover(start()), controller).unwrap()
}

fn constant() -> ConstantTensions<6, 8> {
    ConstantTensions::new(hold_tensions(&start()), 0.01)
}

/// After the trip: the safe stop's commands (zero for a coordinated ramp from rest), no
/// controller step, the reason logged, and (unless the fault itself moves it) the platform
/// held where it was.
fn check_safe_state(s: &RunSummary<6, 8>, held: bool) {
    let trip = s.trip.unwrap();
    let at = s.records.iter().position(|r| r.trip.is_some()).unwrap();
    assert!((s.records[at].time - trip.time).abs() < 1e-12);
    let pose_at_trip = s.records[at].true_pose;
    for (k, r) in s.records[at..].iter().enumerate() {
        if s.records[at]
            .trip
            .is_some_and(|t| cdpr_hw::StopMode::for_trip(&t) == cdpr_hw::StopMode::Ramp)
        {
            // From (nearly) rest: the ramp of the estimate's noise-level twist, well below
            // the standstill speed of a hundredth of the speed limit.
            assert!(r.motor_commands.amax() < 0.5, "the ramp from rest moved at {}", r.time);
        }
        // (A trip found in the controller's own output happens during its step.)
        assert!(k == 0 || !r.controller_update, "the controller ran after the trip");
        assert_eq!(r.trip, Some(trip.reason));
        if held {
            let moved = (r.true_pose - pose_at_trip).fixed_rows::<3>(0).norm();
            assert!(moved < 1e-3, "the hold let the platform move {moved} m by {}", r.time);
        }
    }
    for r in &s.records[..at] {
        assert!(r.trip.is_none());
    }
}

#[test]
fn every_plant_fault_trips_with_its_reason() {
    let cases: Vec<(Fault, &str, f64, f64, bool)> = vec![
        (Fault::LoadPinLost { cable: 2, time: 0.1 }, "tension_sensor_lost", 0.1, 0.1, true),
        // 50 identical new samples at 1 kHz.
        (Fault::LoadPinStuck { cable: 5, time: 0.1 }, "tension_sensor_stuck", 0.148, 0.152, true),
        (
            Fault::EncoderGlitch { axis: 4, time: 0.1, duration: 0.005, counts: 1 << 16 },
            "encoder_jump",
            0.1,
            0.1,
            true,
        ),
        (Fault::CableSlack { cable: 1, time: 0.1, payout: 0.02 }, "slack_cable", 0.1, 0.101, false),
        (Fault::DriveFault { axis: 6, time: 0.1, code: 0x7500 }, "drive_fault", 0.1, 0.1, true),
        // Controller instants at 0.10, 0.11, 0.12: the third consecutive miss trips.
        (Fault::ControllerStall { time: 0.1, duration: 0.2 }, "missed_deadlines", 0.12, 0.12, true),
    ];
    for (fault, reason, earliest, latest, held) in cases {
        let s = run(vec![fault], vec![], &mut constant(), RunnerSettings::default());
        let trip = s.trip.unwrap_or_else(|| panic!("{fault:?} did not trip"));
        assert_eq!(trip.reason.name(), reason, "{fault:?}: {:?}", trip.reason);
        assert!(
            trip.time >= earliest - 1e-9 && trip.time <= latest + 1e-9,
            "{fault:?} tripped at {}",
            trip.time
        );
        check_safe_state(&s, held);
        match (fault, trip.reason) {
            (Fault::LoadPinLost { cable, .. }, TripReason::TensionSensorLost { cable: c }) => {
                assert_eq!(cable, c)
            }
            (Fault::LoadPinStuck { cable, .. }, TripReason::TensionSensorStuck { cable: c }) => {
                assert_eq!(cable, c)
            }
            (Fault::EncoderGlitch { axis, .. }, TripReason::EncoderJump { axis: a, jump }) => {
                assert_eq!(axis, a);
                assert!((jump - std::f64::consts::TAU / 4.0).abs() < 0.01, "jump {jump}");
            }
            (Fault::CableSlack { cable, .. }, TripReason::SlackCable { cable: c, tension }) => {
                assert_eq!(cable, c);
                assert!(tension < 5.0);
            }
            (Fault::DriveFault { axis, code, .. }, TripReason::DriveFault { axis: a, code: k }) => {
                assert_eq!((axis, code), (a, k));
            }
            (Fault::ControllerStall { .. }, TripReason::MissedDeadlines { consecutive }) => {
                assert_eq!(consecutive, 3)
            }
            (f, r) => panic!("{f:?} gave {r:?}"),
        }
    }
}

#[test]
fn no_fault_no_trip() {
    let s = run(vec![], vec![], &mut constant(), RunnerSettings::default());
    assert!(s.trip.is_none(), "{:?}", s.trip);
    assert!(s.records.iter().any(|r| r.motor_commands != T::zeros()));
}

#[test]
fn an_overloaded_load_pin_trips_on_the_measured_tension_range() {
    // A pin reading 250 N high (a mis-calibrated or overloaded pin): above tau_max + margin.
    let mut cfg = PlantSettings::new(model(), start());
    cfg.load_pins.bias[3] = 250.0;
    let scenario = SimulationSettings::new(cfg, 0.1).timing(Timing::Deterministic);
    let s = simulate(&scenario, &Hover(start()), &mut constant()).unwrap();
    let trip = s.trip.expect("an overload must trip");
    match trip.reason {
        TripReason::TensionOutOfRange { cable, tension } => {
            assert_eq!(cable, 3);
            assert!(tension > 440.0, "{tension}");
        }
        r => panic!("tripped on {r:?}"),
    }
    assert_eq!(trip.time, 0.0);
    check_safe_state(&s, true);
    // 60 N is out of range too (below tau_min - margin), while 20 N would be slack.
    let mut cfg = PlantSettings::new(model(), start());
    cfg.load_pins.bias[3] = -(hold_tensions(&start())[3] - 50.0);
    let scenario = SimulationSettings::new(cfg, 0.05).timing(Timing::Deterministic);
    let s = simulate(&scenario, &Hover(start()), &mut constant()).unwrap();
    assert!(
        matches!(s.trip.unwrap().reason, TripReason::TensionOutOfRange { cable: 3, .. }),
        "{:?}",
        s.trip
    );
}

#[test]
fn inconsistent_encoders_trip_on_the_fk() {
    // Record a healthy hover, then let encoder 1 drift at 20 rad/s (6 cm/s of cable): too
    // slow for the jump check, inconsistent with the other seven cables.
    let s = run(vec![], vec![], &mut constant(), RunnerSettings::default());
    let mut replay = ReplayBackend::from_records(&s.records).unwrap();
    let mut frames = replay.frames().to_vec();
    for f in &mut frames {
        if f.time > 0.1 {
            f.motor_positions[0] += 20.0 * (f.time - 0.1);
            f.motor_velocities[0] += 20.0;
        }
    }
    replay = ReplayBackend::new(frames).unwrap();
    let mut runner = Runner::new(robot(), RunnerSettings::default(), 0.01, 1).unwrap();
    let mut clock = ManualClock::new();
    let mut c = constant();
    let run = RunSettings::new(0.4);
    let s =
        cdpr_hw::run(&mut runner, &mut replay, &mut c, &Hover(start()), &mut clock, &start(), &run)
            .unwrap();
    let trip = s.trip.expect("drifting encoder must trip");
    match trip.reason {
        TripReason::FkNotConverged { residual, .. } => assert!(residual > 1e-3),
        r => panic!("tripped on {r:?}"),
    }
    // 1 mm of least-squares residual needs a few mm of drift: tens of milliseconds.
    assert!(trip.time > 0.11 && trip.time < 0.2, "{}", trip.time);
}

#[test]
fn controller_faults_trip_or_are_clamped() {
    let hold = hold_tensions(&start());
    let mut nan = hold;
    nan[3] = f64::NAN;
    let mut c = Scripted {
        script: vec![Some((hold, X::zeros())), Some((hold, X::zeros())), Some((nan, X::zeros()))],
        next: 0,
        hold,
    };
    let s = run(vec![], vec![], &mut c, RunnerSettings::default());
    let trip = s.trip.unwrap();
    assert_eq!(trip.reason, TripReason::NonFinite { signal: Signal::CommandedTension, index: 3 });
    assert!((trip.time - 0.02).abs() < 1e-9);
    check_safe_state(&s, true);

    let mut bad_twist = X::zeros();
    bad_twist[4] = f64::INFINITY;
    let mut c = Scripted { script: vec![Some((hold, bad_twist))], next: 0, hold };
    let s = run(vec![], vec![], &mut c, RunnerSettings::default());
    assert_eq!(
        s.trip.unwrap().reason,
        TripReason::NonFinite { signal: Signal::PredictedTwist, index: 4 }
    );

    let mut c = Scripted { script: vec![None], next: 0, hold };
    let s = run(vec![], vec![], &mut c, RunnerSettings::default());
    let trip = s.trip.unwrap();
    assert_eq!(trip.reason, TripReason::ControllerFailed { consecutive: 3 });
    assert!((trip.time - 0.02).abs() < 1e-9);
    // Before the trip the safe hold of the controller was applied.
    assert_eq!(s.records[5].desired_tensions, hold);

    // Out of the limits: clamped and counted, no trip.
    let mut high = hold;
    high[0] = 520.0;
    high[1] = -3.0;
    let mut c = Scripted { script: vec![Some((high, X::zeros()))], next: 0, hold };
    let s = run(vec![], vec![], &mut c, RunnerSettings::default());
    assert!(s.trip.is_none(), "{:?}", s.trip);
    assert_eq!(s.limit_violations, s.controller_steps);
    assert_eq!(s.commanded_tension.max, 520.0);
    assert_eq!(s.commanded_tension.min, -3.0);
    assert_eq!(s.applied_tension.max.max(400.0), 400.0);
    assert!(
        s.records.iter().all(|r| r.desired_tensions[0] == 400.0 && r.desired_tensions[1] == 100.0)
    );
    // ... and tripping when asked to.
    let mut cfg = RunnerSettings::default();
    cfg.supervisor.trip_on_command_clamp = true;
    let mut c = Scripted { script: vec![Some((high, X::zeros()))], next: 0, hold };
    let s = run(vec![], vec![], &mut c, cfg);
    assert_eq!(s.trip.unwrap().reason, TripReason::CommandOutOfLimits { cable: 0, tension: 520.0 });
}

#[test]
fn nothing_goes_out_until_an_explicit_reset() {
    let cfg = PlantSettings::new(model(), start())
        .fault(Fault::ControllerStall { time: 0.05, duration: 0.05 });
    let mut plant = SimPlant::<6, 8>::new(&cfg).unwrap();
    let mut runner = Runner::new(robot(), RunnerSettings::default(), 0.01, 1).unwrap();
    let mut clock = ManualClock::new();
    let mut c = StallingController::new(constant(), &cfg.faults);
    let mut records = Recorder::for_run(&runner, 0.5);
    let hover = Hover(start());
    runner.start(&mut plant, &mut clock, &start()).unwrap();
    run_with_truth(&mut runner, &mut plant, &mut c, &hover, &mut clock, 0.2, false, &mut records)
        .unwrap();
    assert_eq!(runner.supervisor().trip().unwrap().reason.name(), "missed_deadlines");
    // The stall is long over, yet the hold stays: the controlled stop holds the pose, the
    // controller does not run.
    let last = records.records().last().unwrap();
    assert!(!last.controller_update && last.trip.is_some());
    assert!(last.motor_commands.amax() < 6.0, "{}", last.motor_commands);
    let tripped_at = runner.supervisor().trip().unwrap().time;
    runner.reset_supervisor();
    run_with_truth(&mut runner, &mut plant, &mut c, &hover, &mut clock, 0.4, false, &mut records)
        .unwrap();
    assert!(runner.supervisor().trip().is_none(), "{:?}", runner.supervisor().trip());
    assert!(tripped_at < 0.1);
    let after_reset: Vec<_> = records.records().iter().filter(|r| r.time > 0.2).collect();
    assert!(after_reset.iter().any(|r| r.motor_commands != T::zeros()), "commands resumed");
    assert!(after_reset.iter().any(|r| r.controller_update), "the controller ran again");
}
