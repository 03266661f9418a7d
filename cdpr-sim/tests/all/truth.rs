//! Ground truth from the simulator's side: the plant, a replayed log and the limit
//! decorators around them know it, a run without it logs NaN as on a machine, and a
//! replay of a simulated log reproduces the statistics of the true pose exactly.

use cdpr_hw::{ConstantTensions, ManualClock, Observers, RunSettings, Runner, RunnerSettings};
use cdpr_mpc::Mpc;
use cdpr_sim::{
    PlantEvent, PlantSettings, ReplayBackend, SimPlant, SimulationSettings, Timing, TruthSource,
    run_with_truth, sim_backend, simulate,
};

use crate::common::*;

fn settings() -> SimulationSettings<6, 8> {
    let plant = PlantSettings::new(model(), start()).seed(5).event(PlantEvent::ExternalWrench {
        start: 0.05,
        end: 0.15,
        wrench: X::new(10.0, -5.0, 20.0, 0.0, 1.0, 0.0),
    });
    SimulationSettings::new(plant, 0.2).timing(Timing::Deterministic)
}

#[test]
fn the_plant_and_its_decorators_know_the_true_state() {
    let mut backend = sim_backend(&settings()).unwrap();
    cdpr_hw::Backend::<6, 8>::advance_to(&mut backend, 0.1);
    let plant: &SimPlant<6, 8> = backend.inner().inner();
    let truth = backend.ground_truth().unwrap();
    assert_eq!(truth.pose, *plant.pose());
    assert_eq!(truth.twist, *plant.twist());
    assert_eq!(truth.tensions, *plant.tensions());
    assert_eq!(Some(truth), plant.ground_truth());
    assert!(truth.pose != start(), "the wrench moved the platform");
}

#[test]
fn without_truth_a_run_logs_nan_and_with_it_the_errors_against_it() {
    let sim = settings();
    let with =
        simulate(&sim, &Hover(start()), &mut ConstantTensions::new(hold_tensions(&start()), 0.01))
            .unwrap();
    // The same decorated plant run as a machine: drives and sensors only.
    let mut plant = sim_backend(&sim).unwrap();
    let mut runner = Runner::new(robot(), RunnerSettings::default(), 0.01, 1).unwrap();
    let mut c = ConstantTensions::new(hold_tensions(&start()), 0.01);
    let run = RunSettings::new(0.2);
    let without = cdpr_hw::run(
        &mut runner,
        &mut plant,
        &mut c,
        &Hover(start()),
        &mut ManualClock::new(),
        &start(),
        &run,
    )
    .unwrap();
    assert!(without.tracking.is_none() && without.estimation_error.is_none());
    assert!(with.tracking.is_some() && with.estimation_error.is_some());
    assert_eq!(with.estimated_tracking, without.estimated_tracking, "the loop is the same");
    for (a, b) in with.records.iter().zip(&without.records) {
        assert!(b.true_pose.iter().chain(b.true_tensions.iter()).all(|v| v.is_nan()));
        assert!(b.translation_error.is_nan() && b.orientation_error.is_nan());
        assert_eq!(a.motor_commands, b.motor_commands);
        let (t, o) = cdpr_hw::pose_error(&robot(), &a.true_pose, &a.desired_pose);
        assert_eq!((a.translation_error, a.orientation_error), (t, o));
    }
    let t = with.tracking.unwrap();
    assert!(t.max_translation > 1e-5, "the wrench pushed the platform off: {t:?}");
}

#[test]
fn a_replayed_log_gives_the_truth_statistics_of_the_original_run() {
    let sim = settings();
    let mut mpc = Mpc::hrpcable().unwrap();
    let original = simulate(&sim, &Hover(start()), &mut mpc).unwrap();
    let mut replay = ReplayBackend::from_records(&original.records).unwrap();
    let mut runner = Runner::new(robot(), RunnerSettings::default(), 0.01, 6).unwrap();
    let mut observers = Observers::new(&runner, 0.2, true, None).unwrap();
    let mut mpc = Mpc::hrpcable().unwrap();
    let mut clock = ManualClock::new();
    runner.start(&mut replay, &mut clock, &start()).unwrap();
    let hover = Hover(start());
    run_with_truth(
        &mut runner,
        &mut replay,
        &mut mpc,
        &hover,
        &mut clock,
        0.2,
        false,
        &mut observers,
    )
    .unwrap();
    let replayed = observers.finish(&runner, "mpc", 0.0).unwrap();
    assert_eq!(replayed.tracking, original.tracking);
    assert_eq!(replayed.estimation_error, original.estimation_error);
    assert_eq!(replayed.estimated_tracking, original.estimated_tracking);
    // A log without the true pose (from a machine): no truth, as for hardware.
    let mut frames = replay.frames().to_vec();
    for f in &mut frames {
        f.true_pose = X::repeat(f64::NAN);
    }
    let blind = ReplayBackend::new(frames).unwrap();
    assert_eq!(blind.ground_truth(), None);
}
