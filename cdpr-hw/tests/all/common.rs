//! The ideal backend and the test controllers.

use cdpr_hw::{
    AxisState, Backend, DriveFault, DriveFeedback, HwError, TensionReading, TensionSensors,
    WinchDrives,
};
use cdpr_kinematics::control::{
    ControlError, Controller, ControllerInput, ControllerOutput, SolveStatus,
};
use cdpr_kinematics::trajectory::{Reference, TrajectorySample};
use cdpr_model::{Robot, presets};
use nalgebra::SVector;

pub type X = SVector<f64, 6>;
pub type T = SVector<f64, 8>;

pub fn robot() -> Robot<6, 8> {
    Robot::new(presets::hrpcable()).unwrap()
}

pub fn home() -> X {
    X::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
}

/// An ideal robot: the platform never moves, each drive follows its velocity command at
/// once, and each cable's tension is `base + stiffness q` (a spring wound by its motor).
/// The load pins add a dither of `dither` N on every other sample, as real pins show some
/// noise (the supervisor calls a pin that repeats its value stuck). Faults come from a
/// script.
#[derive(Debug, Clone)]
pub struct Ideal {
    pub base: T,
    pub stiffness: f64,
    pub dither: f64,
    pub q: T,
    pub v: T,
    time: f64,
    sequence: u64,
    state: [AxisState; 8],
    error_code: [u16; 8],
    /// `(time, cable)`: the pin stops reporting valid values from then on.
    pub pin_lost: Option<(f64, usize)>,
    /// `(time, axis, code)`: the drive faults from then on.
    pub drive_fault: Option<(f64, usize, u16)>,
    /// Every command received.
    pub commands: Vec<T>,
}

impl Ideal {
    pub fn new(base: T) -> Self {
        Ideal {
            base,
            stiffness: 2500.0,
            dither: 1e-9,
            q: T::zeros(),
            v: T::zeros(),
            time: 0.0,
            sequence: 0,
            state: [AxisState::SwitchOnDisabled; 8],
            error_code: [0; 8],
            pin_lost: None,
            drive_fault: None,
            commands: Vec::with_capacity(100_000),
        }
    }

    /// The true tensions (without the dither).
    pub fn tensions(&self) -> T {
        self.base + self.q * self.stiffness
    }
}

impl WinchDrives<8> for Ideal {
    fn read_drives(&mut self) -> DriveFeedback<8> {
        DriveFeedback {
            position: self.q,
            velocity: self.v,
            state: self.state,
            error_code: self.error_code,
        }
    }
    fn command_velocity(&mut self, velocity: &T) {
        if self.commands.len() < self.commands.capacity() {
            self.commands.push(*velocity);
        }
        for i in 0..8 {
            self.v[i] = if self.state[i].is_enabled() { velocity[i] } else { 0.0 };
        }
    }
    fn enable(&mut self) -> cdpr_hw::Result<()> {
        for (axis, s) in self.state.iter_mut().enumerate() {
            if s.is_fault() {
                return Err(HwError::Drive { axis, reason: "in fault" });
            }
            *s = AxisState::OperationEnabled;
        }
        Ok(())
    }
    fn disable(&mut self) {
        self.state = [AxisState::SwitchOnDisabled; 8];
    }
    fn fault(&self) -> Option<DriveFault> {
        (0..8)
            .find(|&i| self.state[i].is_fault())
            .map(|axis| DriveFault { axis, code: self.error_code[axis] })
    }
    fn reset_faults(&mut self) {
        for i in 0..8 {
            if self.state[i].is_fault() {
                self.state[i] = AxisState::SwitchOnDisabled;
                self.error_code[i] = 0;
            }
        }
    }
}

impl TensionSensors<8> for Ideal {
    fn read_tensions(&mut self) -> TensionReading<8> {
        let dither = self.dither * (self.sequence % 2) as f64;
        let mut reading = TensionReading {
            tensions: self.tensions().add_scalar(dither),
            valid: [true; 8],
            sequence: self.sequence,
        };
        if let Some((at, cable)) = self.pin_lost
            && self.time >= at - 1e-12
        {
            reading.tensions[cable] = f64::NAN;
            reading.valid[cable] = false;
        }
        reading
    }
}

impl Backend<6, 8> for Ideal {
    fn advance_to(&mut self, time: f64) {
        self.q += self.v * (time - self.time);
        self.time = time;
        self.sequence += 1;
        if let Some((at, axis, code)) = self.drive_fault
            && time >= at - 1e-12
            && !self.state[axis].is_fault()
        {
            self.state[axis] = AxisState::Fault;
            self.error_code[axis] = code;
            self.v[axis] = 0.0;
        }
    }
}

/// Holds one pose.
pub struct Hover(pub X);

impl Reference<6> for Hover {
    fn sample(&self, time: f64) -> TrajectorySample<6> {
        TrajectorySample { time, pose: self.0, twist: X::zeros(), twist_rate: X::zeros() }
    }
    fn duration(&self) -> f64 {
        0.0
    }
}

pub fn output(tensions: T) -> ControllerOutput<6, 8> {
    ControllerOutput {
        tensions,
        predicted_twist: X::zeros(),
        status: SolveStatus::NotApplicable,
        iterations: 0,
        kkt_residual: 0.0,
        limits_active: false,
        wrench_error: 0.0,
    }
}

/// What a scripted step returns.
#[derive(Debug, Clone, Copy)]
pub enum Answer {
    Tensions(T),
    /// `wrench_error` reported with these tensions.
    Lossy(T, f64),
    Fail,
    Missed,
}

/// Plays `script` one answer per step (the last one repeats), and records what it saw.
pub struct Scripted {
    pub script: Vec<Answer>,
    pub hold: T,
    pub period: f64,
    pub reference_len: usize,
    /// `(time, reference sample times)` of every step.
    pub seen: Vec<(f64, Vec<f64>)>,
}

impl Scripted {
    pub fn new(script: Vec<Answer>, hold: T) -> Self {
        Scripted { script, hold, period: 0.01, reference_len: 2, seen: Vec::new() }
    }
}

impl Controller<6, 8> for Scripted {
    fn period(&self) -> f64 {
        self.period
    }
    fn reference_len(&self) -> usize {
        self.reference_len
    }
    fn step(
        &mut self,
        input: &ControllerInput<'_, 6, 8>,
    ) -> Result<ControllerOutput<6, 8>, ControlError> {
        let k = self.seen.len().min(self.script.len() - 1);
        self.seen.push((input.time, input.reference.iter().map(|r| r.time).collect()));
        match self.script[k] {
            Answer::Tensions(t) => Ok(output(t)),
            Answer::Lossy(t, e) => Ok(ControllerOutput { wrench_error: e, ..output(t) }),
            Answer::Fail => Err(ControlError::InvalidReference { reason: "scripted failure" }),
            Answer::Missed => Err(ControlError::DeadlineMissed),
        }
    }
    fn safe_hold(&self) -> T {
        self.hold
    }
    fn reset(&mut self) {}
    fn name(&self) -> &'static str {
        "scripted"
    }
}
