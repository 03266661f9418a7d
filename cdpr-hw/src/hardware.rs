//! The hardware interface: winch drives, tension sensors, a clock.
//!
//! The traits are shaped after a CiA-402 servo drive in **cyclic synchronous velocity**
//! mode (CSV, mode of operation 9), the mode an EtherCAT backend will use. One call of
//! [`WinchDrives::read_drives`] and one of [`WinchDrives::command_velocity`] per cycle map to
//! one exchange of process data (PDOs):
//!
//! | trait item | CiA-402 object | direction |
//! |---|---|---|
//! | [`DriveFeedback::position`] | 0x6064 position actual value (increments, scaled by the encoder resolution to rad at the motor) | TxPDO |
//! | [`DriveFeedback::velocity`] | 0x606C velocity actual value (scaled to rad/s at the motor) | TxPDO |
//! | [`DriveFeedback::state`] | 0x6041 statusword, decoded by [`AxisState::from_statusword`] | TxPDO |
//! | [`DriveFeedback::error_code`] | 0x603F error code | TxPDO / SDO |
//! | [`WinchDrives::command_velocity`] | 0x60FF target velocity (rad/s scaled to drive units) | RxPDO |
//! | [`WinchDrives::enable`] | 0x6040 controlword: shutdown 0x06, switch on 0x07, enable operation 0x0F ([`controlword_towards`]) | RxPDO |
//! | [`WinchDrives::disable`] | 0x6040 controlword: disable voltage 0x00 (or quick stop 0x02) | RxPDO |
//! | [`WinchDrives::reset_faults`] | 0x6040 controlword: fault reset, rising edge of bit 7 (0x80) | RxPDO |
//! | [`WinchDrives::fault`] | statusword bit 3 (fault) with 0x603F | TxPDO |
//!
//! Modes of operation 0x6060 must be set to [`MODE_CYCLIC_SYNC_VELOCITY`] before enabling.
//! The target velocity only acts in the state *operation enabled*; in every other state a
//! drive holds (or coasts) and the backend must not pretend otherwise.
//!
//! The motor angle q is positive when the drum winds cable in ([the winch convention](https://github.com/cdpr-rs/cdpr/blob/main/docs/conventions.md#winch)), so a
//! positive velocity command raises the tension of a taut cable. A backend whose drives
//! count the other way sets the polarity (0x607E) or negates in its scaling.
//!
//! Everything per cycle is fixed-size (`SVector<f64, M>`, `[T; M]`): no allocation.

use nalgebra::SVector;

/// Mode of operation 0x6060 for cyclic synchronous velocity.
pub const MODE_CYCLIC_SYNC_VELOCITY: i8 = 9;

/// Controlword 0x6040 commands of the CiA-402 device control state machine.
pub mod controlword {
    /// Shutdown: to *ready to switch on*.
    pub const SHUTDOWN: u16 = 0x0006;
    /// Switch on: to *switched on*.
    pub const SWITCH_ON: u16 = 0x0007;
    /// Enable operation: to *operation enabled*.
    pub const ENABLE_OPERATION: u16 = 0x000F;
    /// Disable voltage: to *switch on disabled*.
    pub const DISABLE_VOLTAGE: u16 = 0x0000;
    /// Quick stop: from *operation enabled* to *quick stop active*.
    pub const QUICK_STOP: u16 = 0x0002;
    /// Disable operation: from *operation enabled* to *switched on*.
    pub const DISABLE_OPERATION: u16 = 0x0007;
    /// Fault reset (acts on the rising edge of bit 7).
    pub const FAULT_RESET: u16 = 0x0080;
}

/// The state of one axis in the CiA-402 device control state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AxisState {
    /// Not ready to switch on (drive booting).
    NotReadyToSwitchOn,
    /// Switch on disabled (power stage off; the state after boot or disable voltage).
    SwitchOnDisabled,
    /// Ready to switch on.
    ReadyToSwitchOn,
    /// Switched on (power stage on, no torque).
    SwitchedOn,
    /// Operation enabled: the target velocity is followed.
    OperationEnabled,
    /// Quick stop active: decelerating to rest.
    QuickStopActive,
    /// Fault reaction active: the drive is braking after a fault.
    FaultReactionActive,
    /// Fault: stopped, power stage off, waiting for a fault reset.
    Fault,
}

impl AxisState {
    /// Decodes the statusword 0x6041 (bits 0-3, 5 and 6, as in CiA-402 table
    /// "state coding").
    pub fn from_statusword(statusword: u16) -> Self {
        let low = statusword & 0x4F;
        let with_quick_stop = statusword & 0x6F;
        match (low, with_quick_stop) {
            (0x0F, _) => AxisState::FaultReactionActive,
            (0x08, _) => AxisState::Fault,
            (0x40, _) => AxisState::SwitchOnDisabled,
            (_, 0x21) => AxisState::ReadyToSwitchOn,
            (_, 0x23) => AxisState::SwitchedOn,
            (_, 0x27) => AxisState::OperationEnabled,
            (_, 0x07) => AxisState::QuickStopActive,
            _ => AxisState::NotReadyToSwitchOn,
        }
    }

    /// The canonical statusword of this state (other bits zero).
    pub fn statusword(self) -> u16 {
        match self {
            AxisState::NotReadyToSwitchOn => 0x00,
            AxisState::SwitchOnDisabled => 0x40,
            AxisState::ReadyToSwitchOn => 0x21,
            AxisState::SwitchedOn => 0x23,
            AxisState::OperationEnabled => 0x27,
            AxisState::QuickStopActive => 0x07,
            AxisState::FaultReactionActive => 0x0F,
            AxisState::Fault => 0x08,
        }
    }

    /// The device side of the state machine: the state after receiving `controlword`.
    /// Faults are entered by the device itself, not by a controlword.
    pub fn after_controlword(self, controlword: u16) -> Self {
        use AxisState::*;
        let cw = controlword & 0x8F;
        match self {
            NotReadyToSwitchOn => SwitchOnDisabled,
            Fault if cw & 0x80 != 0 => SwitchOnDisabled,
            Fault | FaultReactionActive => self,
            _ if cw & 0x02 == 0 => SwitchOnDisabled, // disable voltage
            SwitchOnDisabled if cw & 0x87 == 0x06 => ReadyToSwitchOn,
            ReadyToSwitchOn | SwitchedOn | OperationEnabled if cw & 0x87 == 0x06 => ReadyToSwitchOn,
            ReadyToSwitchOn if cw & 0x8F == 0x07 => SwitchedOn,
            ReadyToSwitchOn | SwitchedOn if cw & 0x8F == 0x0F => OperationEnabled,
            OperationEnabled if cw & 0x8F == 0x07 => SwitchedOn,
            OperationEnabled if cw & 0x86 == 0x02 => QuickStopActive,
            ReadyToSwitchOn | SwitchedOn if cw & 0x86 == 0x02 => SwitchOnDisabled,
            QuickStopActive if cw & 0x8F == 0x0F => OperationEnabled,
            s => s,
        }
    }

    /// Whether the target velocity is followed.
    pub fn is_enabled(self) -> bool {
        self == AxisState::OperationEnabled
    }

    /// Whether the axis is faulted (fault or fault reaction).
    pub fn is_fault(self) -> bool {
        matches!(self, AxisState::Fault | AxisState::FaultReactionActive)
    }
}

/// The master side of the state machine: the controlword that moves an axis in `state`
/// one transition towards *operation enabled* (`enable = true`) or *switch on disabled*.
pub fn controlword_towards(state: AxisState, enable: bool) -> u16 {
    use AxisState::*;
    if !enable {
        return controlword::DISABLE_VOLTAGE;
    }
    match state {
        Fault => controlword::FAULT_RESET,
        FaultReactionActive => controlword::DISABLE_VOLTAGE,
        NotReadyToSwitchOn | SwitchOnDisabled => controlword::SHUTDOWN,
        ReadyToSwitchOn => controlword::SWITCH_ON,
        SwitchedOn | OperationEnabled | QuickStopActive => controlword::ENABLE_OPERATION,
    }
}

/// A drive fault: which axis, and its CiA-402 error code (0x603F).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct DriveFault {
    /// 0-based axis (cable) index.
    pub axis: usize,
    /// Error code 0x603F (0 when the drive reports none).
    pub code: u16,
}

/// What the drives report in one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveFeedback<const M: usize> {
    /// Motor angles q (rad at the motor), positive winding cable in (0x6064 scaled).
    pub position: SVector<f64, M>,
    /// Motor velocities (rad/s at the motor) (0x606C scaled).
    pub velocity: SVector<f64, M>,
    /// Decoded statusword of each axis.
    pub state: [AxisState; M],
    /// Error code 0x603F of each axis (0 = none).
    pub error_code: [u16; M],
}

impl<const M: usize> DriveFeedback<M> {
    /// The first faulted axis, if any.
    pub fn fault(&self) -> Option<DriveFault> {
        (0..M)
            .find(|&i| self.state[i].is_fault())
            .map(|axis| DriveFault { axis, code: self.error_code[axis] })
    }
}

/// One reading of the tension sensors (load pins).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TensionReading<const M: usize> {
    /// Tensions (N). Undefined (NaN) where `valid` is false.
    pub tensions: SVector<f64, M>,
    /// Whether each sensor reports a valid value (for example no wire break, ADC in range).
    pub valid: [bool; M],
    /// Increments with every new sample, so that a reader running faster than the sensors
    /// can tell a repeated sample from a frozen sensor.
    pub sequence: u64,
}

/// Winch drives in cyclic synchronous velocity mode. See the module docs for the
/// mapping to CiA-402 objects.
pub trait WinchDrives<const M: usize> {
    /// Reads positions, velocities, states and error codes (one process-data input).
    fn read_drives(&mut self) -> DriveFeedback<M>;
    /// Sets the target velocities (rad/s at the motor) for the next cycle. Axes that are not
    /// *operation enabled* ignore it.
    fn command_velocity(&mut self, velocity: &SVector<f64, M>);
    /// Drives every axis to *operation enabled*. Fails naming the first axis that does not
    /// get there (for example one in fault).
    fn enable(&mut self) -> crate::Result<()>;
    /// Drives every axis to *switch on disabled* (power stage off; brakes hold).
    fn disable(&mut self);
    /// The first faulted axis, if any.
    fn fault(&self) -> Option<DriveFault>;
    /// Sends a fault reset to every faulted axis.
    fn reset_faults(&mut self);
}

/// Cable tension sensors (load pins on the pulleys).
pub trait TensionSensors<const M: usize> {
    /// The latest sample of every sensor.
    fn read_tensions(&mut self) -> TensionReading<M>;
}

/// A monotonic clock, in seconds from an arbitrary origin.
///
/// Behind a trait so that the real-time runner can be tested without real time
/// ([`ManualClock`]).
pub trait Clock {
    /// The current time (s).
    fn now(&mut self) -> f64;
    /// Blocks until `time` (returns at once if it has passed).
    fn wait_until(&mut self, time: f64);
}

/// Everything the runner needs from a robot: drives, tension sensors, and a way to bring
/// the backend to the next cycle.
///
/// Only what a real machine has: a simulator's knowledge of the true state stays on the
/// simulator's side (`cdpr_sim::TruthSource`).
pub trait Backend<const N: usize, const M: usize>: WinchDrives<M> + TensionSensors<M> {
    /// Brings the backend to `time` (s from the start of the run): a simulator integrates up
    /// to it, a replay selects the record, hardware exchanges its process data.
    fn advance_to(&mut self, time: f64);
}

/// A monotonic wall clock (`std::time::Instant`); `wait_until` sleeps, then spins the last
/// 200 us for a precise wake-up.
#[derive(Debug, Clone, Copy)]
pub struct MonotonicClock {
    origin: std::time::Instant,
}

impl MonotonicClock {
    /// A clock whose origin is now.
    pub fn new() -> Self {
        MonotonicClock { origin: std::time::Instant::now() }
    }
}

impl Default for MonotonicClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for MonotonicClock {
    fn now(&mut self) -> f64 {
        self.origin.elapsed().as_secs_f64()
    }
    fn wait_until(&mut self, time: f64) {
        loop {
            let left = time - self.now();
            if left <= 0.0 {
                return;
            }
            if left > 2e-4 {
                std::thread::sleep(std::time::Duration::from_secs_f64(left - 2e-4));
            } else {
                std::hint::spin_loop();
            }
        }
    }
}

/// A clock that only moves when told: for deterministic logs and for testing the
/// real-time bookkeeping without real time.
///
/// `now()` returns the current value; `wait_until(t)` jumps to `max(now, t)` plus the
/// configured wake-up latency. Clones share the same time, so a test controller can
/// "spend" time with [`ManualClock::advance`].
#[derive(Debug, Clone, Default)]
pub struct ManualClock {
    state: std::rc::Rc<std::cell::Cell<(f64, f64)>>,
}

impl ManualClock {
    /// A clock at 0 with no wake-up latency.
    pub fn new() -> Self {
        Self::default()
    }
    /// Sets the wake-up latency added by every `wait_until` (s).
    pub fn set_wake_latency(&self, latency: f64) {
        let (t, _) = self.state.get();
        self.state.set((t, latency));
    }
    /// Moves the time forward by `dt` (s).
    pub fn advance(&self, dt: f64) {
        let (t, l) = self.state.get();
        self.state.set((t + dt, l));
    }
    /// The current time (s), without `&mut`.
    pub fn time(&self) -> f64 {
        self.state.get().0
    }
}

impl Clock for ManualClock {
    fn now(&mut self) -> f64 {
        self.time()
    }
    fn wait_until(&mut self, time: f64) {
        let (t, l) = self.state.get();
        self.state.set((t.max(time) + l, l));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [AxisState; 8] = [
        AxisState::NotReadyToSwitchOn,
        AxisState::SwitchOnDisabled,
        AxisState::ReadyToSwitchOn,
        AxisState::SwitchedOn,
        AxisState::OperationEnabled,
        AxisState::QuickStopActive,
        AxisState::FaultReactionActive,
        AxisState::Fault,
    ];

    #[test]
    fn statusword_round_trip_and_noise_bits_ignored() {
        for s in ALL {
            assert_eq!(AxisState::from_statusword(s.statusword()), s);
            // Bits 4 (voltage enabled), 7 (warning), 9 (remote), 10 (target reached) and
            // the manufacturer bits do not change the state.
            let noisy = s.statusword() | 0x0010 | 0x0080 | 0x0200 | 0x0400 | 0xC000;
            assert_eq!(AxisState::from_statusword(noisy), s, "{s:?}");
        }
        // CiA-402 examples: 0x0237 = operation enabled (remote, voltage enabled),
        // 0x0250 = switch on disabled, 0x0218 = fault.
        assert_eq!(AxisState::from_statusword(0x0237), AxisState::OperationEnabled);
        assert_eq!(AxisState::from_statusword(0x0250), AxisState::SwitchOnDisabled);
        assert_eq!(AxisState::from_statusword(0x0218), AxisState::Fault);
    }

    #[test]
    fn master_sequence_reaches_operation_enabled_from_every_state() {
        for start in ALL {
            let mut s =
                if start == AxisState::FaultReactionActive { AxisState::Fault } else { start };
            let mut steps = 0;
            while s != AxisState::OperationEnabled {
                s = s.after_controlword(controlword_towards(s, true));
                steps += 1;
                assert!(steps <= 5, "stuck from {start:?} at {s:?}");
            }
            let off = s.after_controlword(controlword_towards(s, false));
            assert_eq!(off, AxisState::SwitchOnDisabled);
        }
        // Standard path: 3 controlwords from switch on disabled.
        let mut s = AxisState::SwitchOnDisabled;
        let mut words = Vec::new();
        while s != AxisState::OperationEnabled {
            let cw = controlword_towards(s, true);
            words.push(cw);
            s = s.after_controlword(cw);
        }
        assert_eq!(words, vec![0x06, 0x07, 0x0F]);
        assert_eq!(
            AxisState::OperationEnabled.after_controlword(controlword::QUICK_STOP),
            AxisState::QuickStopActive
        );
        // A fault is left only by a fault reset.
        assert_eq!(
            AxisState::Fault.after_controlword(controlword::ENABLE_OPERATION),
            AxisState::Fault
        );
    }

    #[test]
    fn manual_clock_shares_time_and_adds_latency() {
        let mut c = ManualClock::new();
        let other = c.clone();
        other.advance(0.5);
        assert_eq!(c.now(), 0.5);
        c.set_wake_latency(1e-4);
        c.wait_until(1.0);
        assert!((other.time() - 1.0001).abs() < 1e-15);
        c.wait_until(0.2); // in the past: only the latency
        assert!((c.now() - 1.0002).abs() < 1e-15);
    }
}
