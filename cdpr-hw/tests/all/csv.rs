//! The CSV log on its writer thread: the same bytes as writing the rows directly, no
//! record lost in simulation, records dropped (and counted) rather than a blocked loop in
//! real time, nothing allocated on the loop thread, write errors reported at the end.

use std::io::Write;
use std::sync::{Arc, Condvar, Mutex};

use cdpr_hw::{Backpressure, CsvLog, CsvObserver, HwError, Observer, Record, Tick, TripReason};
use cdpr_kinematics::control::SolveStatus;
use cdpr_model::MotionPattern;

use crate::common::*;

/// A record whose every field depends on `k`, with the odd values a log must keep exactly
/// (NaN, negative zero, tiny and huge numbers).
fn record(k: usize) -> Record<6, 8> {
    let f = k as f64;
    Record {
        time: f * 1e-3,
        desired_pose: X::from_fn(|i, _| f * 0.1 + i as f64),
        estimated_pose: X::from_fn(|i, _| (f + i as f64).sin() * 1e-7),
        true_pose: if k.is_multiple_of(3) { X::repeat(f64::NAN) } else { X::repeat(-0.0) },
        estimated_twist: X::from_fn(|i, _| -(f * i as f64) / 7.0),
        commanded_tensions: T::from_fn(|i, _| 150.0 + f / (i + 1) as f64),
        desired_tensions: T::repeat(1e300 / (f + 1.0)),
        measured_tensions: T::from_fn(|i, _| if i == k % 8 { f64::NAN } else { 149.5 + f }),
        true_tensions: T::repeat(f64::INFINITY),
        motor_positions: T::from_fn(|i, _| f * 1e-5 * i as f64),
        motor_velocities: T::repeat(f64::MIN_POSITIVE),
        motor_commands: T::from_fn(|i, _| (i as f64 - 3.5) * f),
        controller_update: k.is_multiple_of(10),
        qp_iterations: k % 7,
        qp_status: [None, Some(SolveStatus::Optimal), Some(SolveStatus::Infeasible)][k % 3],
        controller_time: f * 1e-6,
        fk_iterations: k % 4,
        fk_residual: f * 1e-12,
        translation_error: f64::NAN,
        orientation_error: f * 1e-4,
        estimated_translation_error: 3e-3,
        estimated_orientation_error: 4e-3,
        trip: (k > 900).then_some(TripReason::SlackCable { cable: 2, tension: 3.0 }),
    }
}

fn tick(k: usize, logged: bool) -> Tick<6, 8> {
    Tick {
        record: record(k),
        logged,
        tension_valid: [true; 8],
        control: None,
        estimation_error: None,
    }
}

/// A writer that blocks while its gate is closed, as a stalled disk does.
#[derive(Clone)]
struct Gated {
    bytes: Arc<Mutex<Vec<u8>>>,
    open: Arc<(Mutex<bool>, Condvar)>,
    fail_after: Option<usize>,
}

impl Gated {
    fn new() -> Self {
        Gated {
            bytes: Arc::new(Mutex::new(Vec::new())),
            open: Arc::new((Mutex::new(true), Condvar::new())),
            fail_after: None,
        }
    }
    fn set(&self, open: bool) {
        *self.open.0.lock().unwrap() = open;
        self.open.1.notify_all();
    }
    fn text(&self) -> String {
        String::from_utf8(self.bytes.lock().unwrap().clone()).unwrap()
    }
}

impl Write for Gated {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let mut open = self.open.0.lock().unwrap();
        while !*open {
            open = self.open.1.wait(open).unwrap();
        }
        let mut bytes = self.bytes.lock().unwrap();
        if self.fail_after.is_some_and(|n| bytes.len() + buf.len() > n) {
            return Err(std::io::Error::other("disk full"));
        }
        bytes.extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The rows `CsvLog` writes for `records`, directly on this thread.
fn direct(records: impl Iterator<Item = Record<6, 8>>) -> Vec<u8> {
    let mut log = CsvLog::new(Vec::new(), MotionPattern::Spatial, 8).unwrap();
    for r in records {
        log.write(&r).unwrap();
    }
    log.finish().unwrap()
}

#[test]
fn the_writer_thread_writes_the_bytes_of_a_direct_log() {
    // Small buffers, so that they go round many times.
    let mut csv =
        CsvObserver::with_buffers(Vec::new(), MotionPattern::Spatial, Backpressure::Wait, 7, 3)
            .unwrap();
    for k in 0..1000 {
        csv.observe(&tick(k, k % 4 != 1));
    }
    let done = csv.finish().unwrap();
    assert_eq!((done.rows, done.dropped), (750, 0));
    assert_eq!(done.writer, direct((0..1000).filter(|k| k % 4 != 1).map(record)));
}

#[test]
fn in_simulation_the_loop_waits_for_a_slow_writer_and_loses_nothing() {
    let out = Gated::new();
    let mut csv =
        CsvObserver::with_buffers(out.clone(), MotionPattern::Spatial, Backpressure::Wait, 4, 2)
            .unwrap();
    out.set(false);
    let opener = {
        let out = out.clone();
        std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_millis(50));
            out.set(true);
        })
    };
    // Beyond the 8 records the two buffers hold: the loop waits for the gate.
    for k in 0..40 {
        csv.observe(&tick(k, true));
    }
    opener.join().unwrap();
    let done = csv.finish().unwrap();
    assert_eq!((done.rows, done.dropped), (40, 0));
    assert_eq!(out.text().into_bytes(), direct((0..40).map(record)));
}

#[test]
fn in_real_time_a_stalled_writer_costs_records_not_time_nor_allocations() {
    let out = Gated::new();
    let mut csv =
        CsvObserver::with_buffers(out.clone(), MotionPattern::Spatial, Backpressure::Drop, 4, 2)
            .unwrap();
    out.set(false);
    let ticks: Vec<Tick<6, 8>> = (0..20).map(|k| tick(k, true)).collect();
    // With the writer blocked on its first row, the loop still returns from every tick:
    // the two buffers keep 8 records, the other 12 are dropped.
    let info = allocation_counter::measure(|| {
        for t in &ticks {
            csv.observe(t);
        }
    });
    assert_eq!(info.count_total, 0);
    assert_eq!(csv.dropped(), 12);
    out.set(true);
    let done = csv.finish().unwrap();
    assert_eq!((done.rows, done.dropped), (8, 12));
    assert_eq!(out.text().into_bytes(), direct((0..8).map(record)));
}

#[test]
fn in_steady_state_the_loop_thread_allocates_nothing() {
    let ticks: Vec<Tick<6, 8>> = (0..5000).map(|k| tick(k, true)).collect();
    for backpressure in [Backpressure::Wait, Backpressure::Drop] {
        let mut csv =
            CsvObserver::new(std::io::sink(), MotionPattern::Spatial, backpressure).unwrap();
        let info = allocation_counter::measure(|| {
            for t in &ticks {
                csv.observe(t);
            }
        });
        assert_eq!(info.count_total, 0, "{backpressure:?}");
        let done = csv.finish().unwrap();
        assert_eq!(done.rows + done.dropped, 5000);
        if backpressure == Backpressure::Wait {
            assert_eq!(done.dropped, 0);
        }
    }
}

#[test]
fn a_write_error_is_reported_at_the_end_and_the_loop_never_starves() {
    let mut out = Gated::new();
    out.fail_after = Some(20_000);
    let mut csv =
        CsvObserver::with_buffers(out.clone(), MotionPattern::Spatial, Backpressure::Wait, 4, 2)
            .unwrap();
    // Far more than the buffers hold: after the error the writer keeps returning them.
    for k in 0..200 {
        csv.observe(&tick(k, true));
    }
    match csv.finish() {
        Err(HwError::Log(e)) => assert_eq!(e.to_string(), "disk full"),
        Err(e) => panic!("{e}"),
        Ok(done) => panic!("{} rows written to a full disk", done.rows),
    }
}

#[test]
fn an_observer_dropped_unfinished_still_writes_its_records() {
    let out = Gated::new();
    {
        let mut csv = CsvObserver::with_buffers(
            out.clone(),
            MotionPattern::Spatial,
            Backpressure::Wait,
            64,
            2,
        )
        .unwrap();
        for k in 0..10 {
            csv.observe(&tick(k, true));
        }
    }
    assert_eq!(out.text().into_bytes(), direct((0..10).map(record)));
    let e = CsvObserver::<6, 8, _>::with_buffers(
        Vec::new(),
        MotionPattern::Spatial,
        Backpressure::Wait,
        0,
        2,
    )
    .unwrap_err();
    assert!(e.to_string().contains("csv.batch"), "{e}");
}
