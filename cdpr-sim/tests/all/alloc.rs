//! The per-tick path allocates nothing after construction: plant steps, events, faults,
//! estimation, supervisor, tension loop, controller, CSV log.

use crate::common::*;
use cdpr_hw::safe_stop::SafeStopSettings;
use cdpr_hw::{ConstantTensions, CsvLog, ManualClock, Observers, Runner, RunnerSettings};
use cdpr_kinematics::control::Controller;
use cdpr_kinematics::trajectory::WaypointPath;
use cdpr_model::MotionPattern;
use cdpr_mpc::{Mpc, MpcSettings, OffsetFree};
use cdpr_sim::{
    Fault, Payload, PlantEvent, PlantSettings, SimulationSettings, StallingController,
    run_with_truth, sim_backend,
};
use nalgebra::{Matrix3, Vector3};

fn scenario() -> SimulationSettings<6, 8> {
    scenario_with(Fault::ControllerStall { time: 0.8, duration: 0.1 })
}

fn scenario_with(fault: Fault) -> SimulationSettings<6, 8> {
    let plant = PlantSettings::new(model(), start())
        .event(PlantEvent::Payload(Payload {
            time: 0.1,
            mass: 5.0,
            com: Vector3::zeros(),
            inertia: Matrix3::identity() * 0.1,
        }))
        .event(PlantEvent::ExternalWrench {
            start: 0.12,
            end: 0.15,
            wrench: X::new(5.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        })
        .fault(fault);
    SimulationSettings::new(plant, 1.0)
}

fn measure_ticks<C: Controller<6, 8>>(controller: &mut C) -> u64 {
    let (count, reason, _) = measure_run(controller, scenario(), RunnerSettings::default());
    assert_eq!(reason, "missed_deadlines");
    count
}

/// The allocations of the measured second of a run with `scenario`, the trip's reason and
/// whether the drives were disabled.
fn measure_run<C: Controller<6, 8>>(
    controller: &mut C,
    scenario: SimulationSettings<6, 8>,
    settings: RunnerSettings,
) -> (u64, &'static str, bool) {
    let mut backend = sim_backend(&scenario).unwrap();
    let mut controller = StallingController::new(controller, &scenario.plant.faults);
    let mut runner =
        Runner::new(robot(), settings, controller.period(), controller.reference_len()).unwrap();
    // One file per run: the tests run in parallel.
    static RUNS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let run = RUNS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let log = std::env::temp_dir().join(format!(
        "cdpr-hw-alloc-{}-{}-{run}.csv",
        std::process::id(),
        controller.name()
    ));
    let mut observers = Observers::new(&runner, 1.0, true, Some(&log)).unwrap();
    let path = WaypointPath::builder(MotionPattern::Spatial, start())
        .dwell(0.05)
        .segment(X::new(0.01, 0.0, 1.01, 0.0, 0.0, 0.0), 0.3)
        .build()
        .unwrap();
    let mut clock = ManualClock::new();
    runner.start(&mut backend, &mut clock, &start()).unwrap();
    let (b, c, o) = (&mut backend, &mut controller, &mut observers);
    run_with_truth(&mut runner, b, c, &path, &mut clock, 0.02, false, o).unwrap();
    let info = allocation_counter::measure(|| {
        // Through the payload, the wrench, the move, the hand-over of several batches of
        // records to the CSV writer thread (waiting for an empty one when the writer is
        // behind), the stall and the trip.
        run_with_truth(&mut runner, b, c, &path, &mut clock, 1.0, false, o).unwrap();
    });
    let reason = runner.supervisor().trip().unwrap().reason.name();
    let s = observers.finish(&runner, controller.name(), 0.0).unwrap();
    assert_eq!(s.records.len(), 1001);
    assert_eq!(s.dropped_records, 0);
    let text = std::fs::read_to_string(&log).unwrap();
    assert_eq!(text.lines().count(), 1 + 1001, "header and every record");
    let _ = std::fs::remove_file(log);
    (info.count_total, reason, runner.drives_disabled())
}

#[test]
fn the_counter_counts() {
    let info = allocation_counter::measure(|| {
        std::hint::black_box(vec![1u8; 10]);
    });
    assert_eq!(info.count_total, 1);
}

#[test]
fn runner_ticks_do_not_allocate() {
    let mut c = ConstantTensions::new(hold_tensions(&start()), 0.01);
    assert_eq!(measure_ticks(&mut c), 0);
}

#[test]
fn runner_ticks_with_the_mpc_do_not_allocate() {
    let mut mpc = Mpc::hrpcable().unwrap();
    assert_eq!(measure_ticks(&mut mpc), 0);
}

/// The offset-free option's observer and the internal-force regularisation (the default)
/// through the payload, the move, the stall, the trip and the controlled stop.
#[test]
fn runner_ticks_with_the_offset_free_mpc_do_not_allocate() {
    let settings = MpcSettings::paper().offset_free(Some(OffsetFree::default()));
    let mut mpc = Mpc::new(robot(), settings).unwrap();
    assert_eq!(measure_ticks(&mut mpc), 0);
}

/// A drive fault: the faulted axis on its quick-stop ramp, the coordinated stop of the
/// others and the supervisor's monitoring of it.
#[test]
fn the_coordinated_stop_after_a_drive_fault_does_not_allocate() {
    let mut mpc = Mpc::hrpcable().unwrap();
    let fault = Fault::DriveFault { axis: 2, time: 0.3, code: 0x7500 };
    let (count, reason, _) = measure_run(&mut mpc, scenario_with(fault), RunnerSettings::default());
    assert_eq!(reason, "drive_fault");
    assert_eq!(count, 0);
}

/// A stop the supervisor finds failing (a standstill speed that the tension loop's
/// corrections in the controlled hold exceed): the escalation and the drive disable.
#[test]
fn the_escalation_to_a_drive_disable_does_not_allocate() {
    let mut mpc = Mpc::hrpcable().unwrap();
    let fault = Fault::ControllerStall { time: 0.5, duration: 0.1 };
    let settings = RunnerSettings::default()
        .safe_stop(SafeStopSettings::default().standstill_speed(Some(1e-300)));
    let (count, reason, disabled) = measure_run(&mut mpc, scenario_with(fault), settings);
    assert_eq!(reason, "missed_deadlines");
    assert!(disabled, "the stop was escalated");
    assert_eq!(count, 0);
}

#[test]
fn csv_rows_do_not_allocate() {
    let s = {
        let mut c = ConstantTensions::new(hold_tensions(&start()), 0.01);
        let sc = SimulationSettings::new(PlantSettings::new(model(), start()), 0.01)
            .timing(cdpr_sim::Timing::Deterministic);
        cdpr_sim::simulate(&sc, &Hover(start()), &mut c).unwrap()
    };
    let mut log = CsvLog::new(Vec::with_capacity(1 << 16), MotionPattern::Spatial, 8).unwrap();
    let info = allocation_counter::measure(|| {
        for r in &s.records {
            log.write(r).unwrap();
        }
    });
    assert_eq!(info.count_total, 0);
    assert_eq!(log.rows(), 11);
}
