//! The winch drives: a velocity loop per axis (first-order lag with acceleration and speed
//! limits), the actuation delay, and the CiA-402 state of each axis.

use cdpr_hw::HwError;
use cdpr_hw::error::{non_negative, positive};
use cdpr_hw::hardware::{AxisState, DriveFault, controlword, controlword_towards};
use nalgebra::SVector;

/// The winch drives' velocity loop.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct MotorSettings {
    /// Time constant of the velocity loop's first-order lag (s).
    pub time_constant: f64,
    /// Acceleration limit at the motor (rad/s^2).
    pub acceleration_limit: f64,
    /// Speed limit at the motor (rad/s); `None` takes the model's winch limit.
    pub speed_limit: Option<f64>,
    /// The drive's own quick-stop deceleration at the motor (rad/s^2): a drive in Fault
    /// no longer follows the master's commands; its fault reaction (CiA-402 object 0x605E,
    /// "slow down on quick-stop ramp") decelerates the motor at this rate to rest, then
    /// disables it with the brake holding. `None`: derived from the model,
    /// [`cdpr_hw::safe_stop::drive_quick_stop_deceleration`] at the start pose (the same
    /// rate the runner's safe stop assumes for a faulted drive).
    pub quick_stop_deceleration: Option<f64>,
}

impl Default for MotorSettings {
    /// 2 ms lag (a servo velocity loop of ~80 Hz bandwidth), 2e4 rad/s^2 (an AM8061-class
    /// motor with the drum's inertia), the winch's speed limit.
    fn default() -> Self {
        MotorSettings {
            time_constant: 2e-3,
            acceleration_limit: 2e4,
            speed_limit: None,
            quick_stop_deceleration: None,
        }
    }
}

impl MotorSettings {
    /// Sets the time constant of the velocity loop's lag (s).
    pub fn time_constant(mut self, seconds: f64) -> Self {
        self.time_constant = seconds;
        self
    }
    /// Sets the acceleration limit at the motor (rad/s^2).
    pub fn acceleration_limit(mut self, limit: f64) -> Self {
        self.acceleration_limit = limit;
        self
    }
    /// Sets the speed limit at the motor (rad/s); `None` takes the winch's.
    pub fn speed_limit(mut self, limit: Option<f64>) -> Self {
        self.speed_limit = limit;
        self
    }
    /// Sets the drive's quick-stop deceleration at the motor (rad/s^2; `None`: from the
    /// model).
    pub fn quick_stop_deceleration(mut self, deceleration: Option<f64>) -> Self {
        self.quick_stop_deceleration = deceleration;
        self
    }
}

/// Commands in flight: enough for 16 command periods of actuation delay.
const DELAY_QUEUE: usize = 16;

/// Motor angles and velocities, targets in flight, axis states.
#[derive(Debug, Clone)]
pub(crate) struct Drives<const M: usize> {
    pub(crate) angle: SVector<f64, M>,
    pub(crate) velocity: SVector<f64, M>,
    target: SVector<f64, M>,
    /// `(time it acts, target)`, a ring buffer from `head`.
    queue: [(f64, SVector<f64, M>); DELAY_QUEUE],
    head: usize,
    len: usize,
    delay: f64,
    pub(crate) state: [AxisState; M],
    pub(crate) error_code: [u16; M],
    /// `1 - exp(-h / tau)`: the lag's share of the velocity error closed per step.
    lag: f64,
    acceleration_limit: f64,
    speed_limit: f64,
    /// The quick-stop deceleration of an axis in its fault reaction (rad/s^2).
    quick_stop_deceleration: f64,
}

impl<const M: usize> Drives<M> {
    /// Drives at rest in *switch on disabled*, stepped every `step` seconds, with the
    /// winch's `default_speed_limit` and `default_quick_stop` (rad/s^2) unless `motor`
    /// sets them. Fails naming the setting.
    pub(crate) fn new(
        motor: &MotorSettings,
        actuation_delay: f64,
        step: f64,
        default_speed_limit: f64,
        default_quick_stop: f64,
    ) -> Result<Self, HwError> {
        let time_constant = positive("plant.motor.time_constant", motor.time_constant)?;
        let acceleration_limit =
            positive("plant.motor.acceleration_limit", motor.acceleration_limit)?;
        let speed_limit =
            positive("plant.motor.speed_limit", motor.speed_limit.unwrap_or(default_speed_limit))?;
        let delay = non_negative("plant.actuation_delay", actuation_delay)?;
        let quick_stop_deceleration = positive(
            "plant.motor.quick_stop_deceleration",
            motor.quick_stop_deceleration.unwrap_or(default_quick_stop),
        )?;
        Ok(Drives {
            quick_stop_deceleration,
            angle: SVector::zeros(),
            velocity: SVector::zeros(),
            target: SVector::zeros(),
            queue: [(0.0, SVector::zeros()); DELAY_QUEUE],
            head: 0,
            len: 0,
            delay,
            state: [AxisState::SwitchOnDisabled; M],
            error_code: [0; M],
            lag: 1.0 - (-step / time_constant).exp(),
            acceleration_limit,
            speed_limit,
        })
    }

    /// One step of `h` seconds: each velocity moves towards its target (zero on an axis
    /// that is not enabled: it brakes) by the lag, within the acceleration and speed
    /// limits; then the angle moves with the new velocity.
    pub(crate) fn step(&mut self, h: f64) {
        let dv_max = self.acceleration_limit * h;
        for i in 0..M {
            if self.state[i] == AxisState::FaultReactionActive {
                // The fault reaction ignores the master: its own quick-stop ramp to rest,
                // then disabled (Fault), the brake holding.
                let dv = self.quick_stop_deceleration * h;
                let v = self.velocity[i];
                self.velocity[i] = if v.abs() <= dv { 0.0 } else { v - dv * v.signum() };
                if self.velocity[i] == 0.0 {
                    self.state[i] = AxisState::Fault;
                }
                self.angle[i] += self.velocity[i] * h;
                continue;
            }
            let target = if self.state[i].is_enabled() { self.target[i] } else { 0.0 };
            let dv = ((target - self.velocity[i]) * self.lag).clamp(-dv_max, dv_max);
            self.velocity[i] = (self.velocity[i] + dv).clamp(-self.speed_limit, self.speed_limit);
            self.angle[i] += self.velocity[i] * h;
        }
    }

    /// A velocity command sent at `time`: it acts after the actuation delay. A drive
    /// ignores what it cannot execute: non-finite targets become 0. With the queue full,
    /// the oldest command acts at once.
    pub(crate) fn command(&mut self, time: f64, velocity: &SVector<f64, M>) {
        let v = velocity.map(|v| if v.is_finite() { v } else { 0.0 });
        if self.delay <= 0.0 {
            self.target = v;
            return;
        }
        if self.len == DELAY_QUEUE {
            self.pop();
        }
        let slot = (self.head + self.len) % DELAY_QUEUE;
        self.queue[slot] = (time + self.delay, v);
        self.len += 1;
    }

    fn pop(&mut self) {
        self.target = self.queue[self.head].1;
        self.head = (self.head + 1) % DELAY_QUEUE;
        self.len -= 1;
    }

    /// Makes the commands due before `now` the targets.
    pub(crate) fn apply_due(&mut self, now: f64) {
        while self.len > 0 && self.queue[self.head].0 < now {
            self.pop();
        }
    }

    /// The axis faults with `code`: an enabled axis enters its fault reaction (its own
    /// quick-stop ramp to rest, then Fault with the brake), any other goes to Fault.
    pub(crate) fn fault_axis(&mut self, i: usize, code: u16) {
        self.error_code[i] = code;
        self.state[i] = if self.state[i].is_enabled() {
            AxisState::FaultReactionActive
        } else {
            AxisState::Fault
        };
    }

    /// Drives every axis to *operation enabled* through the CiA-402 state machine.
    pub(crate) fn enable(&mut self) -> Result<(), HwError> {
        // A drive that comes up must not jump to a stale target.
        self.target = SVector::zeros();
        self.len = 0;
        for i in 0..M {
            if self.state[i].is_fault() {
                return Err(HwError::Drive { axis: i, reason: "in fault; reset faults first" });
            }
            for _ in 0..5 {
                if self.state[i].is_enabled() {
                    break;
                }
                self.state[i] =
                    self.state[i].after_controlword(controlword_towards(self.state[i], true));
            }
            if !self.state[i].is_enabled() {
                return Err(HwError::Drive { axis: i, reason: "did not reach operation enabled" });
            }
        }
        Ok(())
    }

    /// Drives every axis to *switch on disabled*.
    pub(crate) fn disable(&mut self) {
        for s in &mut self.state {
            *s = s.after_controlword(controlword_towards(*s, false));
        }
    }

    /// The first faulted axis.
    pub(crate) fn fault(&self) -> Option<DriveFault> {
        (0..M)
            .find(|&i| self.state[i].is_fault())
            .map(|axis| DriveFault { axis, code: self.error_code[axis] })
    }

    /// A fault reset to every faulted axis.
    pub(crate) fn reset_faults(&mut self) {
        for i in 0..M {
            if self.state[i].is_fault() {
                self.state[i] = AxisState::Fault.after_controlword(controlword::FAULT_RESET);
                self.error_code[i] = 0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const H: f64 = 1e-4;

    fn drives(delay: f64) -> Drives<2> {
        let mut d = Drives::new(&MotorSettings::default(), delay, H, 600.0, 1e3).unwrap();
        d.enable().unwrap();
        d
    }

    /// `n` steps from `t0`, applying due commands as the plant does.
    fn run(d: &mut Drives<2>, t0: f64, n: usize) -> f64 {
        let mut t = t0;
        for _ in 0..n {
            d.step(H);
            t += H;
            d.apply_due(t + 0.5 * H);
        }
        t
    }

    #[test]
    fn the_velocity_loop_is_a_first_order_lag() {
        let mut d = drives(0.0);
        d.command(0.0, &SVector::from([10.0, -4.0]));
        let tau = MotorSettings::default().time_constant;
        let mut angle = 0.0;
        for k in 1..=50 {
            d.step(H);
            let t = k as f64 * H;
            // The discrete lag is exact at the steps: v_k = v_target (1 - exp(-k h / tau)).
            assert!((d.velocity[0] - 10.0 * (1.0 - (-t / tau).exp())).abs() < 1e-9);
            assert!((d.velocity[1] + 4.0 * (1.0 - (-t / tau).exp())).abs() < 1e-9);
            angle += d.velocity[0] * H;
            assert!((d.angle[0] - angle).abs() < 1e-15, "the angle follows the new velocity");
        }
    }

    #[test]
    fn acceleration_and_speed_are_limited_and_a_disabled_axis_brakes() {
        let mut d = drives(0.0);
        d.command(0.0, &SVector::from([600.0, 1e4]));
        run(&mut d, 0.0, 50);
        // 600 rad/s from rest would need 3e5 rad/s^2 at first: 2e4 rad/s^2 for 5 ms.
        assert!((d.velocity[0] - 2e4 * 50.0 * H).abs() < 1e-9, "{}", d.velocity[0]);
        run(&mut d, 0.0, 3000);
        assert_eq!(d.velocity[1], 600.0, "held at the speed limit");
        d.disable();
        let v0 = d.velocity[1];
        run(&mut d, 0.0, 10);
        assert!((d.velocity[1] - (v0 - 2e4 * 10.0 * H)).abs() < 1e-9, "brakes at the limit");
    }

    #[test]
    fn commands_act_after_the_delay_and_a_full_queue_drops_none() {
        let mut d = drives(1e-3);
        d.command(0.0, &SVector::from([10.0, 10.0]));
        let t = run(&mut d, 0.0, 9);
        assert_eq!(d.velocity[0], 0.0, "moved at {t} s, before the 1 ms delay");
        run(&mut d, t, 2);
        assert!(d.velocity[0] > 0.0, "the command acts once the delay is over");
        // 17 commands in flight at once: the oldest acts at once, in order.
        let mut d = drives(1.0);
        for k in 1..=17 {
            d.command(0.0, &SVector::from([k as f64, 0.0]));
        }
        assert_eq!(d.target[0], 1.0, "the first command made room for the 17th");
        d.apply_due(2.0);
        assert_eq!(d.target[0], 17.0, "the last one sent is the last to act");
        d.command(3.0, &SVector::from([f64::NAN, f64::INFINITY]));
        d.apply_due(5.0);
        assert_eq!(d.target, SVector::<f64, 2>::zeros(), "non-finite targets become 0");
    }

    #[test]
    fn the_cia402_state_machine_enables_faults_and_resets() {
        let mut d = Drives::<2>::new(&MotorSettings::default(), 0.0, H, 600.0, 1e3).unwrap();
        assert_eq!(d.state, [AxisState::SwitchOnDisabled; 2]);
        d.command(0.0, &SVector::from([5.0, 5.0]));
        d.enable().unwrap();
        assert_eq!(d.state, [AxisState::OperationEnabled; 2]);
        assert_eq!(d.target, SVector::<f64, 2>::zeros(), "enabling drops a stale target");
        d.fault_axis(1, 0x7500);
        assert_eq!(d.fault(), Some(DriveFault { axis: 1, code: 0x7500 }));
        let e = d.enable().unwrap_err();
        assert!(matches!(e, HwError::Drive { axis: 1, .. }), "{e}");
        d.reset_faults();
        assert_eq!(d.fault(), None);
        d.enable().unwrap();
        assert!(d.state.iter().all(|s| s.is_enabled()));
    }

    #[test]
    fn a_faulted_axis_ignores_the_master_and_ramps_down_on_its_quick_stop() {
        let mut d = drives(0.0);
        d.command(0.0, &SVector::from([10.0, 10.0]));
        let t = run(&mut d, 0.0, 300);
        let v0 = d.velocity[0];
        assert!((v0 - 10.0).abs() < 1e-3, "{v0}");
        d.fault_axis(0, 0x7500);
        assert_eq!(d.state[0], AxisState::FaultReactionActive);
        // The master keeps commanding 10 rad/s: the faulted axis decelerates at 1e3 rad/s^2
        // (the test's quick-stop rate) all the same, the other follows the master.
        let t = run(&mut d, t, 50);
        assert!((d.velocity[0] - (v0 - 1e3 * 50.0 * H)).abs() < 1e-9, "{}", d.velocity[0]);
        assert_eq!(d.state[0], AxisState::FaultReactionActive);
        run(&mut d, t, 60);
        assert_eq!(d.velocity[0], 0.0);
        assert_eq!(d.state[0], AxisState::Fault, "at rest the reaction disables the axis");
        assert!((d.velocity[1] - 10.0).abs() < 1e-3);
    }

    #[test]
    fn bad_settings_name_their_field() {
        let bad = MotorSettings::default().time_constant(0.0);
        let e = Drives::<2>::new(&bad, 0.0, H, 600.0, 1e3).unwrap_err();
        assert!(e.to_string().contains("plant.motor.time_constant"), "{e}");
        let e = Drives::<2>::new(&MotorSettings::default(), -1e-3, H, 600.0, 1e3).unwrap_err();
        assert!(e.to_string().contains("plant.actuation_delay"), "{e}");
    }
}
