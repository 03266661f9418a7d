//! Defaults from the robot (issue 16): the experiments engine's runner settings are the
//! former defaults on HRPCable, and a small planar robot starts without an alarm.

use cdpr_hw::{Runner, RunnerSettings};
use cdpr_model::{Robot, presets};
use cdpr_sim::Scenario;
use cdpr_sim::experiments::{ControllerKind, ExperimentSettings, run_fixed, runner_settings};
use nalgebra::SVector;

#[test]
fn runner_settings_of_hrpcable_are_the_former_defaults_nominal_and_reduced() {
    let rated = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    assert_eq!(runner_settings(&rated, &rated, 1.0), RunnerSettings::default());
    let runner = Runner::new(rated.clone(), runner_settings(&rated, &rated, 1.0), 0.01, 1).unwrap();
    assert_eq!(runner.supervisor().tension_margins(), &SVector::<f64, 8>::repeat(40.0));
    assert_eq!(runner.supervisor().slack_thresholds(), &SVector::<f64, 8>::repeat(20.0));
    // The reduced limits keep the rated cables' thresholds.
    let mut model = presets::hrpcable();
    model.set_tension_limits(100.0, 260.0);
    let reduced = Robot::<6, 8>::new(model).unwrap();
    let settings = runner_settings(&rated, &reduced, 1.0);
    assert_eq!(settings.tension_loop, RunnerSettings::default().tension_loop);
    let runner = Runner::new(reduced, settings, 0.01, 1).unwrap();
    assert_eq!(runner.supervisor().tension_margins(), &SVector::<f64, 8>::repeat(40.0));
    assert_eq!(runner.supervisor().slack_thresholds(), &SVector::<f64, 8>::repeat(20.0));
}

/// A hold at the KNTU planar robot's centre with light cables, [0.5, 12] N.
fn planar_hold() -> Scenario {
    let mut s = Scenario::nominal();
    s.name = "planar_hold".into();
    s.tension_min = Some(0.5);
    s.tension_max = Some(12.0);
    s.start = vec![0.0, 0.0, 0.0];
    s.initial_dwell = 0.3;
    s.segments.clear();
    s.quick_end = None;
    s
}

#[test]
fn a_small_planar_robot_starts_without_an_alarm() {
    // Formerly a trip at t = 0: the start tensions lie below the absolute 20 N slack
    // threshold. Now the thresholds come from the robot's [0.5, 12] N and the 1 N noise:
    // 11.15 N margin, slack below -9.5 N.
    let mut model = presets::planar4();
    model.set_tension_limits(0.5, 12.0);
    let options = ExperimentSettings::default();
    for kind in [ControllerKind::Mpc, ControllerKind::Baseline] {
        let (r, summary) = run_fixed::<3, 4>(&model, &planar_hold(), kind, &options).unwrap();
        let first = summary.records.first().unwrap();
        assert!(
            first.measured_tensions.max() < 20.0,
            "the case the old threshold tripped on: {:?}",
            first.measured_tensions
        );
        assert!(r.supervisor_trip.is_none(), "{}: {:?}", r.controller, r.supervisor_trip);
    }
}
