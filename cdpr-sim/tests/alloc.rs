//! The per-tick path allocates nothing after construction: plant steps, events, faults,
//! estimation, supervisor, tension loop, controller, CSV log.

mod common;

use cdpr_hw::{ConstantTensions, CsvLog, ManualClock, Runner, RunnerConfig};
use cdpr_kinematics::control::Controller;
use cdpr_kinematics::trajectory::Path;
use cdpr_model::MotionPattern;
use cdpr_mpc::Mpc;
use cdpr_sim::{Fault, Payload, PlantConfig, PlantEvent, Simulation, sim_backend};
use common::*;
use nalgebra::{Matrix3, Vector3};

fn scenario() -> Simulation<6, 8> {
    let mut cfg = PlantConfig::new(model(), start());
    cfg.events.push(PlantEvent::Payload(Payload {
        time: 0.1,
        mass: 5.0,
        com: Vector3::zeros(),
        inertia: Matrix3::identity() * 0.1,
    }));
    cfg.events.push(PlantEvent::ExternalWrench {
        start: 0.12,
        end: 0.15,
        wrench: X::new(5.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    });
    cfg.faults.push(Fault::ControllerStall { time: 0.8, duration: 0.1 });
    Simulation::new(cfg, 1.0)
}

fn measure_ticks<C: Controller<6, 8>>(controller: &mut C) -> u64 {
    let scenario = scenario();
    let mut backend = sim_backend(&scenario).unwrap();
    let mut runner = Runner::new(
        robot(),
        RunnerConfig::default(),
        controller.period(),
        controller.reference_len(),
        1.0,
    )
    .unwrap();
    runner.inject_controller_stalls(&cdpr_sim::simulate::controller_stalls(&scenario.plant.faults));
    let log = std::env::temp_dir().join(format!(
        "cdpr-hw-alloc-{}-{}.csv",
        std::process::id(),
        controller.name()
    ));
    runner.log_to_csv(&log).unwrap();
    let path = Path::builder(MotionPattern::Spatial, start())
        .dwell(0.05)
        .segment(X::new(0.01, 0.0, 1.01, 0.0, 0.0, 0.0), 0.3)
        .build()
        .unwrap();
    let mut clock = ManualClock::new();
    runner.start(&mut backend, &mut clock, &start()).unwrap();
    runner.run(&mut backend, controller, &path, &mut clock, 0.02, false);
    let info = allocation_counter::measure(|| {
        // Through the payload, the wrench, the move, a flush of the 1 MiB CSV buffer
        // (about 1.5 kB a row), the stall and the trip.
        runner.run(&mut backend, controller, &path, &mut clock, 1.0, false);
    });
    assert_eq!(runner.supervisor().trip().unwrap().reason.name(), "missed_deadlines");
    let s = runner.finish(controller.name(), 0.0).unwrap();
    assert_eq!(s.records.len(), 1001);
    let _ = std::fs::remove_file(log);
    info.count_total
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

#[test]
fn csv_rows_do_not_allocate() {
    let s = {
        let mut c = ConstantTensions::new(hold_tensions(&start()), 0.01);
        let mut sc = Simulation::new(PlantConfig::new(model(), start()), 0.01);
        sc.timing = cdpr_sim::Timing::Deterministic;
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
