//! Injected controller stalls, as a decorator around a controller.
//!
//! A [`StallingController`] behaves like the controller it wraps, except in its stall
//! intervals, where every step returns [`ControlError::DeadlineMissed`] without calling
//! the wrapped controller: the runner then holds the last command and counts a missed
//! deadline, as it would for a real controller overrunning its period. The runner knows
//! nothing of the fault list; [`simulate`](crate::simulate()) builds the decorator from
//! the [`Fault::ControllerStall`]s of the simulation.

use cdpr_kinematics::control::{ControlError, Controller, ControllerInput, ControllerOutput};
use nalgebra::SVector;

use crate::plant::Fault;

/// A controller that has no result during its stall intervals. See the module docs.
#[derive(Debug, Clone)]
pub struct StallingController<C> {
    inner: C,
    stalls: Vec<(f64, f64)>,
}

impl<C> StallingController<C> {
    /// Wraps `inner`, stalling it during the `[time, time + duration)` of every
    /// [`Fault::ControllerStall`] in `faults` (the other faults are the plant's).
    pub fn new(inner: C, faults: &[Fault]) -> Self {
        let stalls = faults
            .iter()
            .filter_map(|f| match *f {
                Fault::ControllerStall { time, duration } => Some((time, time + duration)),
                _ => None,
            })
            .collect();
        StallingController { inner, stalls }
    }

    /// The `[start, end)` stall intervals (s).
    pub fn stalls(&self) -> &[(f64, f64)] {
        &self.stalls
    }

    /// Whether a sampling instant at `time` falls in a stall. The ends are moved 1e-12 s
    /// earlier so that an instant computed as `k * period` is not lost to rounding at
    /// either end.
    pub fn stalled(&self, time: f64) -> bool {
        self.stalls.iter().any(|&(a, b)| time >= a - 1e-12 && time < b - 1e-12)
    }

    /// The wrapped controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// Unwraps.
    pub fn into_inner(self) -> C {
        self.inner
    }
}

impl<C: Controller<N, M>, const N: usize, const M: usize> Controller<N, M>
    for StallingController<C>
{
    fn period(&self) -> f64 {
        self.inner.period()
    }
    fn reference_len(&self) -> usize {
        self.inner.reference_len()
    }
    fn step(
        &mut self,
        input: &ControllerInput<'_, N, M>,
    ) -> Result<ControllerOutput<N, M>, ControlError> {
        if self.stalled(input.time) {
            return Err(ControlError::DeadlineMissed);
        }
        self.inner.step(input)
    }
    fn safe_hold(&self) -> SVector<f64, M> {
        self.inner.safe_hold()
    }
    fn reset(&mut self) {
        self.inner.reset()
    }
    fn name(&self) -> &'static str {
        self.inner.name()
    }
}
