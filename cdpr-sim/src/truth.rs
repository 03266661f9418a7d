//! The true state of the robot, which only a simulation (or a log recorded from one)
//! knows.
//!
//! A machine's [`Backend`](cdpr_hw::Backend) has drives and sensors, nothing more; the
//! simulated backends also implement [`TruthSource`], and the loop of
//! [`simulate`](crate::simulate()) fills each tick's true pose, tensions and errors from it
//! ([`Tick::set_truth`](cdpr_hw::Tick::set_truth)). The limit decorators of `cdpr-hw`
//! pass the truth of what they wrap through.

use cdpr_hw::{AccelerationLimiter, VelocityLimiter};
use nalgebra::SVector;

use crate::error::Divergence;

/// The true state at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundTruth<const N: usize, const M: usize> {
    /// The true pose vector.
    pub pose: SVector<f64, N>,
    /// The true twist (NaN when unknown, as in a recorded log).
    pub twist: SVector<f64, N>,
    /// The true cable tensions (N).
    pub tensions: SVector<f64, M>,
}

/// A backend that knows the true state.
pub trait TruthSource<const N: usize, const M: usize> {
    /// The true state now, or `None` when it is not known at this instant.
    fn ground_truth(&self) -> Option<GroundTruth<N, M>>;

    /// How the backend diverged, if it did: the run ends there with
    /// [`SimError::Diverged`](crate::SimError::Diverged) ([`run_with_truth`](crate::run_with_truth)).
    /// A backend that cannot diverge (a recorded log) keeps the default, `None`.
    fn divergence(&self) -> Option<Divergence> {
        None
    }
}

impl<D: TruthSource<N, M>, const N: usize, const M: usize> TruthSource<N, M>
    for VelocityLimiter<D, M>
{
    fn ground_truth(&self) -> Option<GroundTruth<N, M>> {
        self.inner().ground_truth()
    }
    fn divergence(&self) -> Option<Divergence> {
        self.inner().divergence()
    }
}

impl<D: TruthSource<N, M>, const N: usize, const M: usize> TruthSource<N, M>
    for AccelerationLimiter<D, M>
{
    fn ground_truth(&self) -> Option<GroundTruth<N, M>> {
        self.inner().ground_truth()
    }
    fn divergence(&self) -> Option<Divergence> {
        self.inner().divergence()
    }
}

impl<T: TruthSource<N, M> + ?Sized, const N: usize, const M: usize> TruthSource<N, M> for &mut T {
    fn ground_truth(&self) -> Option<GroundTruth<N, M>> {
        (**self).ground_truth()
    }
    fn divergence(&self) -> Option<Divergence> {
        (**self).divergence()
    }
}
