//! The runner's steps on the ideal backend: when the controller runs and what it sees, a
//! step with no result (a missed deadline), the tension loop against its closed form, and
//! the statistics and records of a run without ground truth.

use cdpr_hw::{
    ConstantTensions, ControlStep, ManualClock, Observers, Recorder, RunSettings, Runner,
    RunnerSettings, Statistics, TensionLoopSettings, TripReason,
};

use crate::common::*;

fn base() -> T {
    T::repeat(150.0)
}

fn runner(settings: RunnerSettings) -> Runner<6, 8> {
    Runner::new(robot(), settings, 0.01, 2).unwrap()
}

#[test]
fn the_controller_runs_every_period_with_the_reference_ahead_of_it() {
    let mut backend = Ideal::new(base());
    let mut c = Scripted::new(vec![Answer::Tensions(base())], base());
    let mut r = runner(RunnerSettings::default());
    let run = RunSettings::new(0.1);
    let mut clock = ManualClock::new();
    let s = cdpr_hw::run(&mut r, &mut backend, &mut c, &Hover(home()), &mut clock, &home(), &run)
        .unwrap();
    // Ticks at 0, 1, ..., 100 ms; the controller at 0, 10, ..., 100 ms.
    assert_eq!(s.ticks, 101);
    assert_eq!(r.tick_count(0.1), 101);
    assert_eq!(s.controller_steps, 11);
    assert_eq!(c.seen.len(), 11);
    for (k, (time, window)) in c.seen.iter().enumerate() {
        let t = k as f64 * 0.01;
        assert!((time - t).abs() < 1e-12, "step {k} at {time}");
        // The MPC's Y_d: the reference at the next sampling instants.
        assert_eq!(window.len(), 2);
        assert!((window[0] - (t + 0.01)).abs() < 1e-12 && (window[1] - (t + 0.02)).abs() < 1e-12);
    }
    let updates: Vec<usize> =
        (0..s.records.len()).filter(|&k| s.records[k].controller_update).collect();
    assert_eq!(updates, (0..=100).step_by(10).collect::<Vec<_>>());
    assert_eq!(s.controller, "scripted");
    assert!(s.trip.is_none(), "{:?}", s.trip);
}

#[test]
fn a_step_without_result_holds_the_command_and_counts_a_missed_deadline() {
    let low = base();
    let high = T::repeat(200.0);
    let script = vec![
        Answer::Tensions(high),
        Answer::Missed,
        Answer::Missed,
        Answer::Tensions(low),
        Answer::Missed,
        Answer::Missed,
        Answer::Missed,
    ];
    let mut backend = Ideal::new(base());
    let mut c = Scripted::new(script, low);
    let mut r = runner(RunnerSettings::default());
    let mut clock = ManualClock::new();
    let mut records = Recorder::for_run(&r, 0.1);
    let mut stats = Statistics::for_run(&r, 0.1);
    r.start(&mut backend, &mut clock, &home()).unwrap();
    let mut steps = Vec::new();
    while r.ticks() < r.tick_count(0.1) {
        let tick = r.tick(&mut backend, &mut c, &Hover(home()), &mut clock);
        if let Some(step) = tick.control {
            steps.push(step);
        }
        cdpr_hw::Observer::observe(&mut (&mut records, &mut stats), &tick);
    }
    // Steps at 0..60 ms: command, two misses (held: 200 N), command, three misses.
    assert!(matches!(steps[0], ControlStep::Command { .. }));
    assert_eq!(steps[1], ControlStep::Missed);
    assert_eq!(steps[2], ControlStep::Missed);
    let at = |ms: usize| records.records()[ms];
    assert_eq!(at(25).desired_tensions, high, "the last command holds through a miss");
    assert!(!at(10).controller_update && !at(20).controller_update, "a miss is no step");
    assert_eq!(at(35).desired_tensions, low);
    // Two misses in a row are tolerated, three trip (the supervisor's default).
    let trip = r.supervisor().trip().expect("three missed deadlines in a row trip");
    assert_eq!(trip.reason, TripReason::MissedDeadlines { consecutive: 3 });
    assert!((trip.time - 0.06).abs() < 1e-12, "{}", trip.time);
    assert_eq!(r.timing().missed_deadlines, 5);
    // Only the two steps that returned were counted and timed.
    let s = stats.summary(&r, "scripted", 0.0, Vec::new(), None, 0);
    assert_eq!(s.controller_steps, 2);
    assert_eq!(s.controller_time.steps, 2);
    assert_eq!(s.timing.missed_deadlines, 5);
    // And the supervisor never counted a miss as a controller failure.
    assert!(!matches!(trip.reason, TripReason::ControllerFailed { .. }));
}

#[test]
fn a_failure_applies_the_safe_hold_at_once_and_the_third_in_a_row_trips() {
    let hold = T::repeat(120.0);
    let script = vec![Answer::Tensions(base()), Answer::Fail, Answer::Fail, Answer::Fail];
    let mut backend = Ideal::new(base());
    let mut c = Scripted::new(script, hold);
    let mut r = runner(RunnerSettings::default());
    let mut clock = ManualClock::new();
    let run = RunSettings::new(0.1);
    let s = cdpr_hw::run(&mut r, &mut backend, &mut c, &Hover(home()), &mut clock, &home(), &run)
        .unwrap();
    let trip = s.trip.unwrap();
    assert_eq!(trip.reason, TripReason::ControllerFailed { consecutive: 3 });
    assert!((trip.time - 0.03).abs() < 1e-12);
    // Failed steps are steps: counted and timed.
    assert_eq!(s.controller_steps, 4);
    assert_eq!(s.records[5].desired_tensions, base());
    assert_eq!(s.records[15].desired_tensions, hold);
    assert_eq!(s.records[25].desired_tensions, hold);
    // Once tripped, the controlled stop from rest holds the pose with the tension loop:
    // the controller's set-point is no longer applied, the drives stay enabled and within
    // their speed limit, and nothing escalates.
    assert!(s.records[31..].iter().all(|r| r.desired_tensions != hold));
    assert!(s.records[31..].iter().all(|r| r.motor_commands.iter().all(|v| v.is_finite())));
    assert!(!r.drives_disabled(), "{:?}", r.supervisor().escalation());
    assert_eq!(r.safe_stop().mode(), Some(cdpr_hw::StopMode::Controlled));
}

#[test]
fn the_tension_loop_closes_on_an_ideal_winch_at_its_closed_form_rate() {
    // P only: e_{n+1} = (1 - P k dt) e_n for a cable of stiffness k (N/rad) wound by a
    // drive that follows its command at once.
    let (p, k, dt) = (0.08, 2500.0, 1e-3);
    let settings = RunnerSettings::default().tension_loop(
        TensionLoopSettings::default().proportional(p).integral(0.0).feedforward(false),
    );
    let step = T::repeat(180.0);
    let mut backend = Ideal::new(base());
    let mut c = ConstantTensions::new(step, 0.01);
    let mut r = Runner::new(robot(), settings, 0.01, 1).unwrap();
    let mut clock = ManualClock::new();
    let run = RunSettings::new(0.05);
    let s = cdpr_hw::run(&mut r, &mut backend, &mut c, &Hover(home()), &mut clock, &home(), &run)
        .unwrap();
    assert!(s.trip.is_none(), "{:?}", s.trip);
    let ratio: f64 = 1.0 - p * k * dt;
    for (n, rec) in s.records.iter().enumerate() {
        // The step is applied at tick 0; its error is first measured at tick 0.
        let expected = 180.0 - 30.0 * ratio.powi(n as i32);
        for i in 0..8 {
            assert!(
                (rec.measured_tensions[i] - expected).abs() < 1e-6,
                "tick {n}, cable {i}: {} vs {expected}",
                rec.measured_tensions[i]
            );
        }
    }
}

#[test]
fn a_run_without_truth_logs_nan_and_reports_no_true_tracking() {
    let mut backend = Ideal::new(base());
    let high = T::from_fn(|i, _| if i == 0 { 450.0 } else { 150.0 });
    let script = vec![
        Answer::Tensions(base()),
        Answer::Lossy(high, 12.5),
        Answer::Tensions(T::from_fn(|i, _| if i == 7 { 90.0 } else { 150.0 })),
        Answer::Tensions(base()),
    ];
    let mut c = Scripted::new(script, base());
    let mut r = runner(RunnerSettings::default());
    let mut clock = ManualClock::new();
    let log = std::env::temp_dir().join(format!("cdpr-hw-no-truth-{}.csv", std::process::id()));
    let run = RunSettings::new(0.05).log_path(&log);
    let s = cdpr_hw::run(&mut r, &mut backend, &mut c, &Hover(home()), &mut clock, &home(), &run)
        .unwrap();
    assert!(s.tracking.is_none() && s.estimation_error.is_none());
    assert_eq!(s.estimated_tracking.samples, 51);
    assert!(s.records.iter().all(|r| r.true_pose.iter().all(|v| v.is_nan())));
    assert!(s.records.iter().all(|r| r.translation_error.is_nan()));
    // Two of the six steps left the limits (clamped and counted), one lost its wrench.
    assert_eq!(s.limit_violations, 2);
    assert_eq!((s.commanded_tension.min, s.commanded_tension.max), (90.0, 450.0));
    assert_eq!((s.applied_tension.min, s.applied_tension.max), (100.0, 400.0));
    assert_eq!(s.max_wrench_error, 12.5);
    let text = std::fs::read_to_string(&log).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "xt_px").unwrap();
    for line in text.lines().skip(1) {
        assert_eq!(line.split(',').nth(col), Some("NaN"));
    }
    assert_eq!(text.lines().count(), 1 + 51);
    assert_eq!(s.log_path.as_deref(), Some(log.as_path()));
    let _ = std::fs::remove_file(log);
}

#[test]
fn observers_see_every_tick_and_log_only_the_logged_ones() {
    let mut backend = Ideal::new(base());
    let mut c = ConstantTensions::new(base(), 0.01);
    let mut r = runner(RunnerSettings::default().log_every(10));
    let mut clock = ManualClock::new();
    let mut observers = Observers::new(&r, 0.1, true, None).unwrap();
    r.start(&mut backend, &mut clock, &home()).unwrap();
    r.run(&mut backend, &mut c, &Hover(home()), &mut clock, 0.1, false, &mut observers);
    let s = observers.finish(&r, "constant", 0.0).unwrap();
    assert_eq!(s.ticks, 101);
    assert_eq!(s.estimated_tracking.samples, 101, "statistics over every tick");
    let times: Vec<f64> = s.records.iter().map(|r| (r.time * 1e3).round()).collect();
    assert_eq!(times, (0..=100).step_by(10).map(f64::from).collect::<Vec<_>>());
    assert!(
        Runner::<6, 8>::new(robot(), RunnerSettings::default().log_every(0), 0.01, 1)
            .unwrap_err()
            .to_string()
            .contains("runner.log_every")
    );
    let e = Observers::new(&r, -1.0, true, None).unwrap_err();
    assert!(e.to_string().contains("duration"), "{e}");
}
