//! Shared helpers of the integration tests.

use cdpr_kinematics::control::{
    ControlError, Controller, ControllerInput, ControllerOutput, SolveStatus,
};
use cdpr_kinematics::trajectory::{Reference, TrajectorySample};
use cdpr_model::{Robot, RobotModel, presets};
use cdpr_sim::resting_tensions;
use nalgebra::SVector;

pub type X = SVector<f64, 6>;
pub type T = SVector<f64, 8>;

pub fn model() -> RobotModel {
    presets::hrpcable()
}

pub fn robot() -> Robot<6, 8> {
    Robot::new(model()).unwrap()
}

pub fn start() -> X {
    X::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
}

pub fn hold_tensions(x: &X) -> T {
    resting_tensions(&robot(), x).unwrap()
}

/// Holds one pose.
pub struct Hover(pub X);

impl Reference<6> for Hover {
    fn sample(&self, time: f64) -> TrajectorySample<6> {
        TrajectorySample {
            time,
            pose: self.0,
            twist: SVector::zeros(),
            twist_rate: SVector::zeros(),
        }
    }
    fn duration(&self) -> f64 {
        0.0
    }
}

pub fn output(tensions: T) -> ControllerOutput<6, 8> {
    ControllerOutput {
        tensions,
        predicted_twist: SVector::zeros(),
        status: SolveStatus::NotApplicable,
        iterations: 0,
        kkt_residual: 0.0,
        limits_active: false,
        wrench_error: 0.0,
    }
}

/// `before` until `at`, then `after`.
pub struct Step {
    pub before: T,
    pub after: T,
    pub at: f64,
}

impl Controller<6, 8> for Step {
    fn period(&self) -> f64 {
        0.01
    }
    fn reference_len(&self) -> usize {
        1
    }
    fn step(
        &mut self,
        input: &ControllerInput<'_, 6, 8>,
    ) -> Result<ControllerOutput<6, 8>, ControlError> {
        Ok(output(if input.time >= self.at - 1e-9 { self.after } else { self.before }))
    }
    fn safe_hold(&self) -> T {
        self.before
    }
    fn reset(&mut self) {}
    fn name(&self) -> &'static str {
        "step"
    }
}

/// Plays a script of outputs (an `Err` for `None`), cycling; the twist of each entry too.
pub struct Scripted {
    pub script: Vec<Option<(T, X)>>,
    pub next: usize,
    pub hold: T,
}

impl Controller<6, 8> for Scripted {
    fn period(&self) -> f64 {
        0.01
    }
    fn reference_len(&self) -> usize {
        2
    }
    fn step(
        &mut self,
        _input: &ControllerInput<'_, 6, 8>,
    ) -> Result<ControllerOutput<6, 8>, ControlError> {
        let entry = self.script[self.next % self.script.len()];
        self.next += 1;
        match entry {
            Some((tensions, twist)) => {
                Ok(ControllerOutput { predicted_twist: twist, ..output(tensions) })
            }
            None => Err(ControlError::InvalidReference { reason: "scripted failure" }),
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
