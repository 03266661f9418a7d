//! Simple controllers for tests, bring-up and examples.

use cdpr_kinematics::control::{
    ControlError, Controller, ControllerInput, ControllerOutput, SolveStatus,
};
use nalgebra::SVector;

/// Commands constant tensions (for example the equilibrium distribution at a hover pose)
/// and, as feedforward twist, the reference twist at the next instant. No feedback: the
/// platform is held by the tension loop alone.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstantTensions<const N: usize, const M: usize> {
    tensions: SVector<f64, M>,
    period: f64,
}

impl<const N: usize, const M: usize> ConstantTensions<N, M> {
    /// Constant `tensions`, sampled every `period` seconds.
    pub fn new(tensions: SVector<f64, M>, period: f64) -> Self {
        ConstantTensions { tensions, period }
    }

    /// Changes the tensions (for step responses).
    pub fn set_tensions(&mut self, tensions: SVector<f64, M>) {
        self.tensions = tensions;
    }
}

impl<const N: usize, const M: usize> Controller<N, M> for ConstantTensions<N, M> {
    fn period(&self) -> f64 {
        self.period
    }
    fn reference_len(&self) -> usize {
        1
    }
    fn step(
        &mut self,
        input: &ControllerInput<'_, N, M>,
    ) -> Result<ControllerOutput<N, M>, ControlError> {
        let twist = input.reference.first().map_or(SVector::zeros(), |r| r.twist);
        Ok(ControllerOutput {
            tensions: self.tensions,
            predicted_twist: twist,
            status: SolveStatus::NotApplicable,
            iterations: 0,
            kkt_residual: 0.0,
            limits_active: false,
            wrench_error: 0.0,
        })
    }
    fn safe_hold(&self) -> SVector<f64, M> {
        self.tensions
    }
    fn reset(&mut self) {}
    fn name(&self) -> &'static str {
        "constant"
    }
}
