//! Whatever the controller outputs (NaN, infinities, huge values, errors), nothing outside
//! the limits reaches the drives: tension set-points within [tau_min, tau_max], motor
//! velocities finite, within the speed limit and within the acceleration limit.

use crate::common::*;
use cdpr_hw::{
    AccelerationLimiter, Backend, DriveFault, DriveFeedback, ManualClock, Observers, Runner,
    RunnerSettings, TensionReading, TensionSensors, VelocityLimiter, WinchDrives,
};
use cdpr_sim::{GroundTruth, PlantSettings, SimPlant, TruthSource, run_with_truth};
use nalgebra::SVector;
use proptest::prelude::*;

/// Records what reaches the drives.
struct Monitor {
    plant: SimPlant<6, 8>,
    last: T,
    max_speed: f64,
    max_step: f64,
    all_finite: bool,
    count: usize,
    disabled: bool,
}

impl WinchDrives<8> for Monitor {
    fn read_drives(&mut self) -> DriveFeedback<8> {
        self.plant.read_drives()
    }
    fn command_velocity(&mut self, v: &T) {
        self.all_finite &= v.iter().all(|x| x.is_finite());
        self.max_speed = self.max_speed.max(v.amax());
        self.max_step = self.max_step.max((v - self.last).amax());
        self.last = *v;
        self.count += 1;
        self.plant.command_velocity(v);
    }
    fn enable(&mut self) -> cdpr_hw::Result<()> {
        self.plant.enable()
    }
    fn disable(&mut self) {
        // A disabled drive drops its set-point: the next command is measured from rest, as
        // the acceleration limiter (which resets on disable too) sees it.
        self.last = T::zeros();
        self.disabled = true;
        self.plant.disable()
    }
    fn fault(&self) -> Option<DriveFault> {
        self.plant.fault()
    }
    fn reset_faults(&mut self) {
        self.plant.reset_faults()
    }
}

impl TensionSensors<8> for Monitor {
    fn read_tensions(&mut self) -> TensionReading<8> {
        self.plant.read_tensions()
    }
}

impl Backend<6, 8> for Monitor {
    fn advance_to(&mut self, time: f64) {
        self.plant.advance_to(time)
    }
}

impl TruthSource<6, 8> for Monitor {
    fn ground_truth(&self) -> Option<GroundTruth<6, 8>> {
        self.plant.ground_truth()
    }
}

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => 50.0..450.0f64,
        1 => -1e12..1e12f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MAX),
    ]
}

fn entry() -> impl Strategy<Value = Option<(T, X)>> {
    prop_oneof![
        6 => (proptest::array::uniform8(value()), proptest::array::uniform6(prop_oneof![4 => -1.0..1.0f64, 1 => value()]))
            .prop_map(|(t, x)| Some((SVector::from(t), SVector::from(x)))),
        1 => Just(None),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn nothing_outside_the_limits_reaches_the_drives(script in proptest::collection::vec(entry(), 1..12)) {
        let cfg = PlantSettings::new(model(), start());
        let speed = model().winch.motor_speed_limit;
        let accel = cfg.motor.acceleration_limit;
        let monitor = Monitor {
            plant: SimPlant::new(&cfg).unwrap(),
            last: T::zeros(),
            max_speed: 0.0,
            max_step: 0.0,
            all_finite: true,
            count: 0,
            disabled: false,
        };
        let mut backend = VelocityLimiter::new(
            AccelerationLimiter::new(monitor, T::repeat(accel), 1e-3).unwrap(),
            T::repeat(speed),
        )
        .unwrap();
        let hold = hold_tensions(&start());
        let mut c = Scripted { script, next: 0, hold };
        let mut runner = Runner::new(robot(), RunnerSettings::default(), 0.01, 2).unwrap();
        let mut observers = Observers::new(&runner, 0.1, true, None).unwrap();
        let mut clock = ManualClock::new();
        runner.start(&mut backend, &mut clock, &start()).unwrap();
        let (b, o) = (&mut backend, &mut observers);
        run_with_truth(&mut runner, b, &mut c, &Hover(start()), &mut clock, 0.1, false, o).unwrap();
        let s = observers.finish(&runner, "scripted", 0.0).unwrap();
        let m = backend.inner().inner();
        prop_assert_eq!(m.count, 101);
        prop_assert!(m.all_finite);
        prop_assert!(m.max_speed <= speed);
        prop_assert!(m.max_step <= accel * 1e-3 * (1.0 + 1e-12));
        // Drives are disabled only by an escalation of a failed stop.
        prop_assert_eq!(m.disabled, runner.drives_disabled());
        for r in &s.records {
            for i in 0..8 {
                let t = r.desired_tensions[i];
                prop_assert!((100.0..=400.0).contains(&t), "set-point {} at {}", t, r.time);
                prop_assert!(r.motor_commands[i].is_finite() && r.motor_commands[i].abs() <= speed);
            }
        }
    }
}
