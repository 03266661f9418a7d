//! The supervisor in the loop: a lost load pin and a drive fault trip with their reason,
//! the safe state (zero velocity, no controller step) holds until an explicit reset, and
//! the run resumes after it.

use cdpr_hw::{ConstantTensions, ManualClock, Recorder, Runner, RunnerSettings, TripReason};

use crate::common::*;

fn run_with(backend: &mut Ideal, duration: f64) -> (Runner<6, 8>, Recorder<6, 8>) {
    let mut c = ConstantTensions::new(T::repeat(150.0), 0.01);
    let mut r = Runner::new(robot(), RunnerSettings::default(), 0.01, 1).unwrap();
    let mut clock = ManualClock::new();
    let mut records = Recorder::for_run(&r, duration);
    r.start(backend, &mut clock, &home()).unwrap();
    r.run(backend, &mut c, &Hover(home()), &mut clock, duration, false, &mut records);
    (r, records)
}

/// From the trip on: the reason logged, no controller step, and the safe stop's
/// coordinated ramp from rest: (numerically) zero velocity sent.
fn check_safe_state(records: &Recorder<6, 8>, commands: &[T], at: f64, reason: TripReason) {
    let k = records.records().iter().position(|r| r.trip.is_some()).unwrap();
    assert!(
        (records.records()[k].time - at).abs() < 1e-12,
        "tripped at {}",
        records.records()[k].time
    );
    for (j, r) in records.records()[k..].iter().enumerate() {
        assert_eq!(r.trip, Some(reason));
        assert!(r.motor_commands.amax() < 1e-6, "{}", r.motor_commands);
        assert!(commands[k + j].amax() < 1e-6, "a command reached the drives after the trip");
        assert!(!r.controller_update || j == 0);
    }
    assert!(records.records()[..k].iter().all(|r| r.trip.is_none()));
}

#[test]
fn a_lost_load_pin_trips_and_the_hold_stays_until_reset() {
    let mut backend = Ideal::new(T::repeat(150.0));
    backend.pin_lost = Some((0.05, 4));
    let (mut r, records) = run_with(&mut backend, 0.1);
    let reason = TripReason::TensionSensorLost { cable: 4 };
    assert_eq!(r.supervisor().trip().unwrap().reason, reason);
    check_safe_state(&records, &backend.commands, 0.05, reason);
    // The pin comes back; the trip stays until an explicit reset, then the loop resumes.
    backend.pin_lost = None;
    let mut c = ConstantTensions::new(T::repeat(160.0), 0.01);
    let mut clock = ManualClock::new();
    let mut after = Recorder::for_run(&r, 0.2);
    r.run(&mut backend, &mut c, &Hover(home()), &mut clock, 0.15, false, &mut after);
    assert!(after.records().iter().all(|rec| rec.trip.is_some()), "no reset, no resume");
    r.reset_supervisor();
    r.run(&mut backend, &mut c, &Hover(home()), &mut clock, 0.2, false, &mut after);
    assert!(r.supervisor().trip().is_none(), "{:?}", r.supervisor().trip());
    let resumed: Vec<_> = after.records().iter().filter(|rec| rec.time > 0.15 + 1e-9).collect();
    assert!(resumed.iter().any(|rec| rec.controller_update));
    assert!(resumed.iter().any(|rec| rec.motor_commands != T::zeros()));
}

#[test]
fn a_drive_fault_trips_with_its_axis_and_code() {
    let mut backend = Ideal::new(T::repeat(150.0));
    backend.drive_fault = Some((0.03, 6, 0x2310));
    let (r, records) = run_with(&mut backend, 0.06);
    let reason = TripReason::DriveFault { axis: 6, code: 0x2310 };
    assert_eq!(r.supervisor().trip().unwrap().reason, reason);
    check_safe_state(&records, &backend.commands, 0.03, reason);
}

#[test]
fn homing_needs_a_valid_tension_on_every_cable() {
    let mut backend = Ideal::new(T::repeat(150.0));
    backend.pin_lost = Some((0.0, 2));
    let mut r = Runner::new(robot(), RunnerSettings::default(), 0.01, 1).unwrap();
    let e = r.start(&mut backend, &mut ManualClock::new(), &home()).unwrap_err();
    assert!(matches!(e, cdpr_hw::HwError::Homing { cable: 2, .. }), "{e}");
    assert!(e.to_string().contains("cable 3"), "cables count from 1 in messages: {e}");
}
