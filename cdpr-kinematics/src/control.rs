//! The interface every outer-loop controller implements: what it sees at a sampling
//! instant ([`ControllerInput`]), what it returns ([`ControllerOutput`]) and how it fails
//! ([`ControlError`]).
//!
//! It sits here, next to [`Reference`](crate::trajectory::Reference), so that the crates
//! that *run* controllers (the real-time runner of `cdpr-hw`, the simulator of `cdpr-sim`)
//! and the crates that *implement* them (the MPC and baselines of `cdpr-mpc`, or a user's
//! own) depend on the interface only, never on each other.

use nalgebra::SVector;

use crate::trajectory::TrajectorySample;

/// What the controller sees at one sampling instant.
#[derive(Debug, Clone, Copy)]
pub struct ControllerInput<'a, const N: usize, const M: usize> {
    /// Time of this sampling instant (s).
    pub time: f64,
    /// Estimated pose vector.
    pub pose: SVector<f64, N>,
    /// Estimated twist.
    pub twist: SVector<f64, N>,
    /// The reference at the next [`Controller::reference_len`] sampling instants,
    /// `time + dt, time + 2 dt, ...` (the MPC's `Y_d`); the baselines read the first.
    pub reference: &'a [TrajectorySample<N>],
    /// The measured cable tensions (N).
    pub measured_tensions: SVector<f64, M>,
}

/// The status of the optimisation behind a command, when there is one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveStatus {
    /// Solved to optimality.
    Optimal,
    /// The iteration limit was hit: the command is the best feasible iterate.
    MaxIterations,
    /// The requested problem was infeasible: the command is the best available.
    Infeasible,
    /// No optimisation was involved.
    NotApplicable,
}

/// What the controller returns at one sampling instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerOutput<const N: usize, const M: usize> {
    /// Desired cable tensions `tau_d` (N), always finite and within the limits.
    pub tensions: SVector<f64, M>,
    /// Predicted twist at the next sampling instant, for the inner loop's feedforward
    /// (`t_MPC`; the baselines give the reference twist).
    pub predicted_twist: SVector<f64, N>,
    /// Status of the optimisation.
    pub status: SolveStatus,
    /// Iterations of the optimisation (0 when none).
    pub iterations: usize,
    /// KKT residual of the optimisation (0 when none).
    pub kkt_residual: f64,
    /// Whether any tension limit is active (or was clamped to).
    pub limits_active: bool,
    /// `|W tau - w_requested|` for controllers that request a wrench, else 0.
    pub wrench_error: f64,
}

/// Why a controller step gave no command.
///
/// Every variant but [`ControlError::DeadlineMissed`] is a failure: the caller then uses
/// [`Controller::safe_hold`] (and a supervisor counts it towards its limit of consecutive
/// failures). [`ControlError::DeadlineMissed`] is not a failure but the absence of a
/// result in this sampling period.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// The state is not finite.
    #[error("non-finite state: {field}")]
    NonFiniteState {
        /// Which part of the state.
        field: &'static str,
    },
    /// The reference is not finite or too short.
    #[error("invalid reference: {reason}")]
    InvalidReference {
        /// Why.
        reason: &'static str,
    },
    /// The model could not be evaluated at the state (the Euler singularity, a mass
    /// matrix that is not positive definite). Carries numbers only: the per-tick failure
    /// allocates nothing.
    #[error(transparent)]
    Singularity(#[from] cdpr_model::SingularityError),
    /// The model is invalid for this controller (for controllers that build or check one
    /// while stepping).
    #[error(transparent)]
    Model(#[from] cdpr_model::ModelError),
    /// The QP solver rejected its problem or failed to factorise it.
    #[error(transparent)]
    Qp(#[from] cdpr_qp::QpError),
    /// The tension distribution rejected its input.
    #[error(transparent)]
    TensionDistribution(#[from] crate::KinematicsError),
    /// A solver returned a non-finite result.
    #[error("non-finite {what}")]
    NonFiniteOutput {
        /// What was not finite (for example `QP solution`).
        what: &'static str,
    },
    /// No result in this sampling period (the computation overran it, or was never
    /// scheduled): not a failure of the controller.
    ///
    /// A runner treats it as a missed deadline: it holds the last command, and counts and
    /// times no controller step. A decorator uses it to stall the controller it wraps
    /// (the simulator's injected controller stalls).
    #[error("no result in this sampling period (missed deadline)")]
    DeadlineMissed,
}

/// An outer-loop controller: from the estimated state and the reference to desired
/// cable tensions. `step` must not allocate.
///
/// `step` returns [`ControlError::DeadlineMissed`] when it has no result for this
/// sampling instant; the caller then keeps applying the previous command. Any other error
/// is a failure, answered by [`Controller::safe_hold`].
pub trait Controller<const N: usize, const M: usize> {
    /// The sampling period (s).
    fn period(&self) -> f64;
    /// How many future reference samples [`ControllerInput::reference`] must hold.
    fn reference_len(&self) -> usize;
    /// One sampling instant.
    fn step(
        &mut self,
        input: &ControllerInput<'_, N, M>,
    ) -> Result<ControllerOutput<N, M>, ControlError>;
    /// The last valid command, clamped to the limits; what to apply when `step` fails.
    fn safe_hold(&self) -> SVector<f64, M>;
    /// Forget the internal state (integrators, warm starts, last command).
    fn reset(&mut self);
    /// A short name for logs and tables (`mpc`, `baseline`).
    fn name(&self) -> &'static str;
}

/// A borrowed controller is a controller, so that a decorator can wrap one it does not own.
impl<C: Controller<N, M> + ?Sized, const N: usize, const M: usize> Controller<N, M> for &mut C {
    fn period(&self) -> f64 {
        (**self).period()
    }
    fn reference_len(&self) -> usize {
        (**self).reference_len()
    }
    fn step(
        &mut self,
        input: &ControllerInput<'_, N, M>,
    ) -> Result<ControllerOutput<N, M>, ControlError> {
        (**self).step(input)
    }
    fn safe_hold(&self) -> SVector<f64, M> {
        (**self).safe_hold()
    }
    fn reset(&mut self) {
        (**self).reset()
    }
    fn name(&self) -> &'static str {
        (**self).name()
    }
}
