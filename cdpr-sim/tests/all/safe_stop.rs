//! The safe stop after a trip, on the MPC-controlled HRPCable moving along x: a lost load
//! pin and a drive fault (coordinated ramp of all winches) and a controller stall
//! (controlled stop with the tension loop), each injected at the instant of the path's
//! peak speed, 0.1, 0.5 and 1 m/s. From the trip to the end of the run the true tensions
//! stay within `[tau_min / 2, 1.25 tau_max]`, and the platform is at rest within the stated
//! stop time `|v| / a + 0.5 s` (`a` the model's deceleration of the safe stop).

use crate::common::*;
use cdpr_hw::safe_stop::model_deceleration;
use cdpr_kinematics::trajectory::WaypointPath;
use cdpr_model::MotionPattern;
use cdpr_mpc::{Mpc, MpcSettings};
use cdpr_sim::{Fault, PlantSettings, SimulationSettings, Timing, simulate};

/// The stop-time allowance beyond `|v| / a`: the drives' and the cables' settling.
const SETTLE: f64 = 0.5;

/// A quintic move along x through the centre whose peak speed is `speed`, and when it
/// reaches it.
fn path_at_speed(speed: f64) -> (WaypointPath<6>, f64) {
    let distance: f64 = if speed >= 0.5 { 2.0 } else { 0.4 };
    // The quintic blend's peak speed is 15/8 of the mean.
    let duration = 1.875 * distance / speed;
    let from = X::new(-distance / 2.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let to = X::new(distance / 2.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let dwell = 0.5;
    let path = WaypointPath::builder(MotionPattern::Spatial, from)
        .dwell(dwell)
        .segment(to, duration)
        .dwell(5.0)
        .build()
        .unwrap();
    (path, dwell + duration / 2.0)
}

fn stop_run(fault: impl Fn(f64) -> Fault, speed: f64) -> (f64, f64, f64, f64, String) {
    let (path, peak) = path_at_speed(speed);
    let start = path_start(&path);
    let mut plant = PlantSettings::<6, 8>::new(model(), start);
    plant.faults = vec![fault(peak)];
    let a = model_deceleration(&robot(), &start);
    let stop_time = speed / a + SETTLE;
    let duration = peak + stop_time + 0.5;
    let sim = SimulationSettings::new(plant, duration).timing(Timing::Deterministic);
    let mut mpc = Mpc::new(robot(), MpcSettings::paper()).unwrap();
    let s = simulate(&sim, &path, &mut mpc).unwrap();
    let trip = s.trip.unwrap_or_else(|| panic!("no trip at {speed} m/s"));
    let after: Vec<_> = s.records.iter().filter(|r| r.time >= trip.time).collect();
    let (lo, hi) = after
        .iter()
        .flat_map(|r| r.true_tensions.iter().copied())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    // At rest: the platform moves less than a millimetre over the last 0.3 s, which all
    // lie after the stated stop time.
    let rest_from = trip.time + stop_time;
    let tail: Vec<_> = s.records.iter().filter(|r| r.time >= rest_from).collect();
    let first = tail.first().unwrap().true_pose;
    let moved =
        tail.iter().map(|r| (r.true_pose - first).fixed_rows::<3>(0).norm()).fold(0.0f64, f64::max);
    (lo, hi, moved, stop_time, trip.reason.name().to_string())
}

fn path_start(path: &WaypointPath<6>) -> X {
    use cdpr_kinematics::trajectory::Reference;
    path.sample(0.0).pose
}

fn check(name: &str, fault: impl Fn(f64) -> Fault + Copy, reason: &str) {
    let (tau_min, tau_max) = (100.0, 400.0);
    for speed in [0.1, 0.5, 1.0] {
        let (lo, hi, moved, stop_time, tripped) = stop_run(fault, speed);
        eprintln!(
            "{name} at {speed} m/s: true tensions {lo:.1}..{hi:.1} N from the trip, at rest within {stop_time:.2} s (moved {:.3} mm after)",
            moved * 1e3
        );
        assert_eq!(tripped, reason, "{name} at {speed} m/s");
        assert!(
            lo >= 0.5 * tau_min && hi <= 1.25 * tau_max,
            "{name} at {speed} m/s: true tensions {lo:.1}..{hi:.1} N after the trip"
        );
        assert!(
            moved < 1e-3,
            "{name} at {speed} m/s: still moving ({:.2} mm) {stop_time:.2} s after the trip",
            moved * 1e3
        );
    }
}

#[test]
fn a_lost_load_pin_stops_the_platform_with_a_coordinated_ramp() {
    check("lost load pin", |t| Fault::LoadPinLost { cable: 2, time: t }, "tension_sensor_lost");
}

/// The faulted drive follows no command: it stops on its own quick-stop ramp
/// (`cdpr_hw::safe_stop::drive_quick_stop_deceleration`) and the others are ramped along
/// the platform's motion, corrected to match it, with the tension loop correcting the
/// internal force.
#[test]
fn a_drive_fault_stops_the_platform_with_a_coordinated_ramp() {
    check("drive fault", |t| Fault::DriveFault { axis: 5, time: t, code: 0x7500 }, "drive_fault");
}

#[test]
fn a_controller_stall_stops_the_platform_along_a_controlled_stop() {
    check(
        "controller stall",
        |t| Fault::ControllerStall { time: t, duration: 100.0 },
        "missed_deadlines",
    );
}
