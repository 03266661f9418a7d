//! The limit decorators around a backend in the loop: whatever the tension set-points ask,
//! what reaches the drives stays within the speed and acceleration limits, and the
//! decorators pass the backend's sensors and cycle through.

use cdpr_hw::{
    AccelerationLimiter, Backend, ManualClock, RunSettings, Runner, RunnerSettings, TensionSensors,
    VelocityLimiter, WinchDrives,
};

use crate::common::*;

#[test]
fn decorated_commands_stay_within_both_limits_in_the_loop() {
    let (speed, accel) = (3.0, 1000.0);
    let ideal = Ideal::new(T::repeat(150.0));
    let mut backend = VelocityLimiter::new(
        AccelerationLimiter::new(ideal, T::repeat(accel), 1e-3).unwrap(),
        T::repeat(speed),
    )
    .unwrap();
    // Set-points far from the measured tensions: the tension loop asks for its full speed.
    let script = vec![Answer::Tensions(T::repeat(390.0)), Answer::Tensions(T::repeat(110.0))];
    let mut c = Scripted::new(script, T::repeat(150.0));
    let mut r = Runner::new(robot(), RunnerSettings::default(), 0.01, 2).unwrap();
    let run = RunSettings::new(0.05);
    let s = cdpr_hw::run(
        &mut r,
        &mut backend,
        &mut c,
        &Hover(home()),
        &mut ManualClock::new(),
        &home(),
        &run,
    )
    .unwrap();
    assert!(s.trip.is_none(), "{:?}", s.trip);
    let sent = &backend.inner().inner().commands;
    assert_eq!(sent.len(), 51);
    let mut last = T::zeros();
    let mut reached = false;
    for v in sent {
        assert!(v.amax() <= speed, "{v:?}");
        assert!((v - last).amax() <= accel * 1e-3 * (1.0 + 1e-12), "{v:?} after {last:?}");
        reached |= v.amax() == speed;
        last = *v;
    }
    assert!(reached, "the loop asked for more than the speed limit");
    // The runner logs what it asked for, the drives got the limited command.
    assert!(s.records.iter().any(|rec| rec.motor_commands.amax() > speed));
    assert!(backend.limited() > 0 && backend.inner().limited() > 0);
}

#[test]
fn decorators_forward_the_backend() {
    let mut ideal = Ideal::new(T::repeat(150.0));
    ideal.drive_fault = Some((0.5, 1, 0x7500));
    let mut backend = VelocityLimiter::new(
        AccelerationLimiter::new(ideal, T::repeat(1e4), 1e-3).unwrap(),
        T::repeat(10.0),
    )
    .unwrap();
    backend.enable().unwrap();
    backend.command_velocity(&T::repeat(5.0));
    Backend::<6, 8>::advance_to(&mut backend, 0.1);
    assert_eq!(backend.read_drives().velocity, T::repeat(5.0));
    assert!((backend.read_tensions().tensions - T::repeat(150.0 + 2500.0 * 0.5)).amax() < 1e-6);
    Backend::<6, 8>::advance_to(&mut backend, 0.5);
    assert_eq!(backend.fault().map(|f| (f.axis, f.code)), Some((1, 0x7500)));
    backend.reset_faults();
    assert_eq!(backend.fault(), None);
    backend.disable();
    assert!(backend.read_drives().state.iter().all(|s| !s.is_enabled()));
    // Zero and negative limits are refused, naming the decorator.
    let e = VelocityLimiter::new(Ideal::new(T::zeros()), T::repeat(0.0)).unwrap_err();
    assert!(e.to_string().contains("velocity_limiter.limit"), "{e}");
    let e = AccelerationLimiter::new(Ideal::new(T::zeros()), T::repeat(1.0), -1e-3).unwrap_err();
    assert!(e.to_string().contains("acceleration_limiter.period"), "{e}");
}
