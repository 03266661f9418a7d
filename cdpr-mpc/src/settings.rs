//! Settings of the MPC, their builder and their validation.
//!
//! [`MpcSettings::paper`] gives the paper's values for a 6-DOF robot ([docs](https://github.com/cdpr-rs/cdpr/blob/main/docs/mpc.md#paper-parameters)):
//! `hp = 6`, `hc = 3`, `K_U = 3.3e-3 I`, `k_du = 0.3`,
//! `K_Y = diag(2e7, 2e7, 3.3e7, 2e7, 2e7, 2e7, 1.2e-3, 0.6e-3, 0.6e-3, 0.6e-3, 1.3e-3, 0.6e-3)`
//! for every predicted state, and `dt = 10 ms` (the paper does not state dt; 10 ms is the
//! value with which the paper's weights track well). Every other field is set with a builder
//! method; [`crate::Mpc::new`] validates the whole set against the robot.

use alloc::vec::Vec;
use cdpr_model::{ModelError, Robot};
use cdpr_qp::Method;
use nalgebra::SVector;

/// The paper's pose weights (the first six entries of its `K_Y` diagonal).
pub const PAPER_POSE_WEIGHTS: [f64; 6] = [2e7, 2e7, 3.3e7, 2e7, 2e7, 2e7];
/// The paper's twist weights (the last six entries of its `K_Y` diagonal).
pub const PAPER_TWIST_WEIGHTS: [f64; 6] = [1.2e-3, 0.6e-3, 0.6e-3, 0.6e-3, 1.3e-3, 0.6e-3];
/// The paper's tension weight `K_U = 3.3e-3 I`.
pub const PAPER_TENSION_WEIGHT: f64 = 3.3e-3;
/// The paper's tension-variation weight `k_du`.
pub const PAPER_TENSION_STEP_WEIGHT: f64 = 0.3;
/// The paper's prediction horizon.
pub const PAPER_PREDICTION_HORIZON: usize = 6;
/// The paper's control horizon.
pub const PAPER_CONTROL_HORIZON: usize = 3;
/// The default sampling time (s), see the module docs.
pub const DEFAULT_SAMPLING_TIME: f64 = 0.01;
/// The largest condensed QP an MPC builds: `hc m` variables. Its dense Hessian is then at
/// most 2 MiB and one factorisation about 4.5e7 flops (some milliseconds), so that one
/// controller step stays within a sampling period of tens of milliseconds and the
/// settings cannot ask for gigabytes (the paper's `hc m` is 24).
pub const MAX_QP_VARIABLES: usize = 512;
/// The longest prediction horizon `hp`: the condensing sums run over `hp` for each of the
/// `hc^2` blocks, at most some 10^9 operations at construction with [`MAX_QP_VARIABLES`]
/// (about a second; the paper's `hp` is 6).
pub const MAX_PREDICTION_HORIZON: usize = 1000;

/// The diagonal of `K_Y`, the weight of the predicted state error `Y_d - Y`.
///
/// A state is `y = [x; t]`; its weight is the pair (pose weights, twist weights).
#[derive(Debug, Clone, PartialEq)]
pub enum StateWeights<const N: usize> {
    /// The same diagonal for every predicted state `y_1 .. y_hp` (the paper's choice).
    Repeated {
        /// Weights of the pose entries `x`.
        pose: SVector<f64, N>,
        /// Weights of the twist entries `t`.
        twist: SVector<f64, N>,
    },
    /// One diagonal per predicted state; entry `k` weighs `y_(k+1)`. Must hold `hp` entries.
    PerStep(Vec<(SVector<f64, N>, SVector<f64, N>)>),
}

impl<const N: usize> StateWeights<N> {
    /// The (pose, twist) weights of predicted state `k` (0-based: `y_(k+1)`).
    pub fn step(&self, k: usize) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
        match self {
            StateWeights::Repeated { pose, twist } => Some((*pose, *twist)),
            StateWeights::PerStep(v) => v.get(k).copied(),
        }
    }
}

/// Which tensions `tau_prev` the first tension step `du_0 = tau_0 - tau_prev` refers to
/// (the vector `z` of the paper, eq. 9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PreviousTensions {
    /// The measured cable tensions (the paper's main choice).
    #[default]
    Measured,
    /// The MPC's own last command `tau_d(t - dt)` (the paper's alternative). The measured
    /// tensions are used before the first command.
    LastCommand,
}

/// Settings of [`crate::Mpc`]. Start from [`MpcSettings::paper`] (6-DOF robots) or
/// [`MpcSettings::new`], change fields with the builder methods, and let
/// [`crate::Mpc::new`] validate them.
///
/// ```
/// use cdpr_mpc::{MpcSettings, PreviousTensions};
/// let s = MpcSettings::<6, 8>::paper()
///     .horizons(20, 5)
///     .sampling_time(0.005)
///     .previous_tensions(PreviousTensions::LastCommand);
/// assert_eq!(s.prediction_horizon, 20);
/// assert_eq!(s.tension_step_weight, 0.3);
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MpcSettings<const N: usize, const M: usize> {
    /// Sampling time `dt` (s), > 0.
    pub dt: f64,
    /// Prediction horizon `hp` (number of predicted states), >= 1.
    pub prediction_horizon: usize,
    /// Control horizon `hc` (number of free tension vectors), `1 <= hc <= hp`.
    pub control_horizon: usize,
    /// `K_Y`.
    pub state_weights: StateWeights<N>,
    /// Diagonal of the per-step block of `K_U` (per cable, repeated over the control horizon).
    pub tension_weights: SVector<f64, M>,
    /// `k_du`, the weight of the tension steps (`K_D = k_du I`).
    pub tension_step_weight: f64,
    /// Per-cable tension limits `(tau_min, tau_max)` (N); `None` takes the robot's.
    /// They must lie within the robot's limits.
    pub tension_limits: Option<(SVector<f64, M>, SVector<f64, M>)>,
    /// The origin `z` of the first tension step.
    pub previous_tensions: PreviousTensions,
    /// The box-QP algorithm.
    pub qp_method: Method,
    /// QP iteration limit; `None` takes `cdpr-qp`'s default (`10 hc m + 100`).
    pub qp_max_iterations: Option<usize>,
}

impl<const M: usize> MpcSettings<6, M> {
    /// The [paper's settings](https://github.com/cdpr-rs/cdpr/blob/main/docs/mpc.md#paper-parameters) with `dt = 10 ms`, the robot's own limits,
    /// `z` = measured tensions and the default (primal active-set) QP method.
    pub fn paper() -> Self {
        Self::new(
            SVector::from_column_slice(&PAPER_POSE_WEIGHTS),
            SVector::from_column_slice(&PAPER_TWIST_WEIGHTS),
        )
    }
}

impl<const M: usize> Default for MpcSettings<6, M> {
    /// [`MpcSettings::paper`].
    fn default() -> Self {
        Self::paper()
    }
}

impl<const N: usize, const M: usize> MpcSettings<N, M> {
    /// The paper's horizons, `K_U`, `k_du` and `dt`, with these repeated `K_Y` weights.
    pub fn new(pose_weights: SVector<f64, N>, twist_weights: SVector<f64, N>) -> Self {
        MpcSettings {
            dt: DEFAULT_SAMPLING_TIME,
            prediction_horizon: PAPER_PREDICTION_HORIZON,
            control_horizon: PAPER_CONTROL_HORIZON,
            state_weights: StateWeights::Repeated { pose: pose_weights, twist: twist_weights },
            tension_weights: SVector::repeat(PAPER_TENSION_WEIGHT),
            tension_step_weight: PAPER_TENSION_STEP_WEIGHT,
            tension_limits: None,
            previous_tensions: PreviousTensions::Measured,
            qp_method: Method::ActiveSet,
            qp_max_iterations: None,
        }
    }

    /// Sets the sampling time `dt` (s).
    pub fn sampling_time(mut self, dt: f64) -> Self {
        self.dt = dt;
        self
    }

    /// Sets the prediction horizon `hp` and the control horizon `hc`. A per-step `K_Y`
    /// must then hold `hp` entries.
    pub fn horizons(mut self, prediction: usize, control: usize) -> Self {
        self.prediction_horizon = prediction;
        self.control_horizon = control;
        self
    }

    /// Sets `K_Y` to the same diagonal for every predicted state.
    pub fn state_weights(mut self, pose: SVector<f64, N>, twist: SVector<f64, N>) -> Self {
        self.state_weights = StateWeights::Repeated { pose, twist };
        self
    }

    /// Sets `K_Y` to one diagonal per predicted state (`hp` entries).
    pub fn state_weights_per_step(
        mut self,
        weights: Vec<(SVector<f64, N>, SVector<f64, N>)>,
    ) -> Self {
        self.state_weights = StateWeights::PerStep(weights);
        self
    }

    /// Sets `K_U` to `weight I`.
    pub fn tension_weight(mut self, weight: f64) -> Self {
        self.tension_weights = SVector::repeat(weight);
        self
    }

    /// Sets the per-cable diagonal of `K_U`.
    pub fn tension_weights(mut self, weights: SVector<f64, M>) -> Self {
        self.tension_weights = weights;
        self
    }

    /// Sets `k_du`.
    pub fn tension_step_weight(mut self, k_du: f64) -> Self {
        self.tension_step_weight = k_du;
        self
    }

    /// Sets per-cable tension limits (within the robot's).
    pub fn tension_limits(mut self, min: SVector<f64, M>, max: SVector<f64, M>) -> Self {
        self.tension_limits = Some((min, max));
        self
    }

    /// Sets the same tension limits on every cable (within the robot's).
    pub fn uniform_tension_limits(self, min: f64, max: f64) -> Self {
        self.tension_limits(SVector::repeat(min), SVector::repeat(max))
    }

    /// Sets the origin `z` of the first tension step.
    pub fn previous_tensions(mut self, source: PreviousTensions) -> Self {
        self.previous_tensions = source;
        self
    }

    /// Sets the box-QP algorithm.
    pub fn qp_method(mut self, method: Method) -> Self {
        self.qp_method = method;
        self
    }

    /// Sets the QP iteration limit (by default, the solver's own).
    pub fn qp_max_iterations(mut self, iterations: usize) -> Self {
        self.qp_max_iterations = Some(iterations);
        self
    }

    /// The tension limits these settings give with `robot`.
    pub fn limits_for(&self, robot: &Robot<N, M>) -> (SVector<f64, M>, SVector<f64, M>) {
        self.tension_limits.unwrap_or((*robot.tension_min(), *robot.tension_max()))
    }

    /// Checks the settings against `robot`. [`crate::Mpc::new`] calls this.
    pub fn validate(&self, robot: &Robot<N, M>) -> Result<(), SettingsError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(SettingsError::SamplingTime { value: self.dt });
        }
        let (hp, hc) = (self.prediction_horizon, self.control_horizon);
        if hp == 0 || hc == 0 || hc > hp {
            return Err(SettingsError::Horizons { prediction: hp, control: hc });
        }
        if hp > MAX_PREDICTION_HORIZON || hc.saturating_mul(M) > MAX_QP_VARIABLES {
            return Err(SettingsError::HorizonsTooLong { prediction: hp, control: hc, cables: M });
        }
        match &self.state_weights {
            StateWeights::Repeated { pose, twist } => {
                check_weights("state_weights.pose", pose.as_slice(), 0)?;
                check_weights("state_weights.twist", twist.as_slice(), 0)?;
            }
            StateWeights::PerStep(steps) => {
                if steps.len() != hp {
                    return Err(SettingsError::PerStepWeights { expected: hp, got: steps.len() });
                }
                for (k, (pose, twist)) in steps.iter().enumerate() {
                    check_weights("state_weights.pose", pose.as_slice(), k * N)?;
                    check_weights("state_weights.twist", twist.as_slice(), k * N)?;
                }
            }
        }
        check_weights("tension_weights", self.tension_weights.as_slice(), 0)?;
        check_weights("tension_step_weight", &[self.tension_step_weight], 0)?;
        // Q is invertible, so k_du > 0 alone makes Hc positive definite; without it every
        // cable needs its own K_U weight, because E^T K_Y E is singular on the null space of W.
        if self.tension_step_weight <= 0.0
            && let Some(cable) = self.tension_weights.iter().position(|&w| w <= 0.0)
        {
            return Err(SettingsError::NotStrictlyConvex { cable });
        }
        check_tension_limits(robot, self.tension_limits.as_ref())?;
        Ok(())
    }
}

/// Checks per-cable limits against themselves and the robot's rated limits.
pub(crate) fn check_tension_limits<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    limits: Option<&(SVector<f64, M>, SVector<f64, M>)>,
) -> Result<(), SettingsError> {
    let Some((min, max)) = limits else { return Ok(()) };
    for i in 0..M {
        let (lo, hi) = (min[i], max[i]);
        let (rated_lo, rated_hi) = (robot.tension_min()[i], robot.tension_max()[i]);
        let reason = if !(lo.is_finite() && hi.is_finite()) {
            Some(LimitProblem::NonFinite)
        } else if lo < 0.0 {
            Some(LimitProblem::Negative)
        } else if lo >= hi {
            Some(LimitProblem::Crossed)
        } else if lo < rated_lo || hi > rated_hi {
            Some(LimitProblem::OutsideModel { model_min: rated_lo, model_max: rated_hi })
        } else {
            None
        };
        if let Some(reason) = reason {
            return Err(SettingsError::TensionLimits { cable: i, min: lo, max: hi, reason });
        }
    }
    Ok(())
}

fn check_weights(field: &'static str, values: &[f64], offset: usize) -> Result<(), SettingsError> {
    for (i, &value) in values.iter().enumerate() {
        if !(value.is_finite() && value >= 0.0) {
            return Err(SettingsError::Weight { field, index: offset + i, value });
        }
    }
    Ok(())
}

/// What is wrong with a cable's tension limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LimitProblem {
    /// A limit is NaN or infinite.
    NonFinite,
    /// `tau_min < 0`.
    Negative,
    /// `tau_min >= tau_max`.
    Crossed,
    /// The limits leave the robot model's rated range.
    OutsideModel {
        /// The model's minimum for this cable.
        model_min: f64,
        /// The model's maximum for this cable.
        model_max: f64,
    },
}

impl core::fmt::Display for LimitProblem {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LimitProblem::NonFinite => f.write_str("limits must be finite"),
            LimitProblem::Negative => f.write_str("tau_min must be >= 0"),
            LimitProblem::Crossed => f.write_str("tau_min must be < tau_max"),
            LimitProblem::OutsideModel { model_min, model_max } => {
                write!(f, "limits must lie within the model's [{model_min}, {model_max}] N")
            }
        }
    }
}

/// Invalid settings (or a robot that cannot be built), naming the field and value at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SettingsError {
    /// `dt <= 0` or not finite.
    #[error("sampling time dt = {value} s must be positive and finite")]
    SamplingTime {
        /// The value given.
        value: f64,
    },
    /// `hc = 0`, `hp = 0` or `hc > hp`.
    #[error("horizons must satisfy 1 <= hc <= hp, got hp = {prediction}, hc = {control}")]
    Horizons {
        /// `hp`.
        prediction: usize,
        /// `hc`.
        control: usize,
    },
    /// Horizons whose QP or condensing would not fit the bounds [`MAX_QP_VARIABLES`] and
    /// [`MAX_PREDICTION_HORIZON`].
    #[error(
        "horizons hp = {prediction}, hc = {control} are too long: hp must be at most {MAX_PREDICTION_HORIZON} and the QP's hc m = {} variables at most {MAX_QP_VARIABLES} (hc <= {} with m = {cables})",
        control.saturating_mul(*cables),
        MAX_QP_VARIABLES / cables.max(&1)
    )]
    HorizonsTooLong {
        /// `hp`.
        prediction: usize,
        /// `hc`.
        control: usize,
        /// `m`, the cables (tension variables per control step).
        cables: usize,
    },
    /// A weight is negative or not finite.
    #[error("weight `{field}[{index}]` = {value} must be finite and >= 0")]
    Weight {
        /// The settings field (`state_weights.pose`, `tension_weights`, ...).
        field: &'static str,
        /// Index within the field (for per-step weights, `step * n + entry`).
        index: usize,
        /// The value given.
        value: f64,
    },
    /// A per-step `K_Y` whose length is not `hp`.
    #[error("per-step state weights have {got} entries, expected hp = {expected}")]
    PerStepWeights {
        /// `hp`.
        expected: usize,
        /// The number of entries given.
        got: usize,
    },
    /// `k_du = 0` and a cable without tension weight: the QP would not be strictly convex.
    #[error("cost not strictly convex: tension_step_weight = 0 and tension_weights[{cable}] = 0")]
    NotStrictlyConvex {
        /// The cable without weight.
        cable: usize,
    },
    /// Tension limits that are invalid or inconsistent with the robot model.
    #[error("tension limits of cable {} = [{min}, {max}] N: {reason}", cable + 1)]
    TensionLimits {
        /// 0-based cable index (the message counts from 1).
        cable: usize,
        /// The minimum given.
        min: f64,
        /// The maximum given.
        max: f64,
        /// What is wrong.
        reason: LimitProblem,
    },
    /// The robot model is invalid.
    #[error("the robot model is invalid")]
    Model(#[from] ModelError),
    /// The tension distribution method cannot be built (e.g. it does not support `(n, m)`).
    #[error("the tension distribution cannot be built")]
    TensionDistribution(#[source] cdpr_kinematics::KinematicsError),
}
