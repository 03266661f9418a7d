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
// `ComplexField` for powf and ceil without std (libm).
use nalgebra::{ComplexField, SVector};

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

/// How the MPC's tension term `K_U` regularises the tensions.
///
/// The tracking term sees the tensions only through the wrench `W tau`: along the null
/// space of `W` (the internal force of a redundant robot) it is blind, and the
/// regularisation alone decides the tensions there. See `docs/mpc.md` (regularisation)
/// for the stability argument.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Regularisation<const M: usize> {
    /// The paper's `U^T K_U U`: every tension is pulled towards zero, in the range of `W`
    /// too. It biases the wrench (a steady offset) and drives cables onto their lower
    /// bounds, where the remaining cables can form a nearly singular wrench matrix and the
    /// closed loop can lose stability (the P6 limit cycle of HRPCable with `hp dt = 60 ms`).
    Paper,
    /// `k_N sum_k (tau_k - tau_ref)^T N (tau_k - tau_ref)` with `N = I - W^+ W` the
    /// projector on the null space of `W` and `k_N` the
    /// [internal-force weight](MpcSettings::internal_force_weight): only the internal force
    /// is pulled, towards the reference tension. The wrench is left to the tracking term (no bias), and no cable
    /// is pulled onto a bound. The default.
    #[default]
    InternalForce,
    /// As [`Regularisation::InternalForce`] with an explicit reference tension per cable
    /// (N; within the limits). [`Regularisation::InternalForce`] takes the middle of the
    /// limits, the tensions farthest from both.
    InternalForceTowards(SVector<f64, M>),
}

/// The offset-free option: a constant disturbance acceleration `d` estimated from the
/// prediction error of the twist and added to the prediction's constant term (and so to
/// the predicted twist the inner loop's feedforward uses).
///
/// ```text
/// d_k = d_(k-1) + L (t_k - t^_k) / dt,     t^_k = t_(k-1) + Bt tau_(k-1) + vt + dt d_(k-1)
/// ```
///
/// On the frozen model with a constant disturbance the estimation error obeys
/// `e_k = (1 - L) e_(k-1)`: the observer converges for `0 < L < 2`, monotonically for
/// `L <= 1`, in about `dt / L` seconds. Smaller gains filter the twist estimate's noise
/// more. The estimate is driven by the prediction error with the applied tensions, not by
/// the tracking error, so a saturated command does not wind it up; it is also kept within
/// the acceleration the tension range can produce at the current pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffsetFree {
    /// Observer gain `L`, `0 < L < 2`.
    pub gain: f64,
}

impl Default for OffsetFree {
    /// [`DEFAULT_OBSERVER_GAIN`].
    fn default() -> Self {
        OffsetFree { gain: DEFAULT_OBSERVER_GAIN }
    }
}

/// The default weight `k_N` of the internal-force regularisation.
///
/// The tracking term is blind to the internal force, so along the null space of `W` the
/// first command balances `k_du |tau_0 - z|^2` against `k_N |N (tau_0 - tau_ref)|^2`: it
/// keeps `k_du / (k_du + k_N)` of the measured tensions `z` and takes the rest from the
/// reference. With the paper's `k_du = 0.3`, `k_N = 0.3` passes half of the load pins'
/// noise into the commands (against 99 % with the paper's `K_U = 3.3e-3`) and holds the
/// internal force near the reference; unlike `K_U`, it does not bias the wrench however
/// large it is. Larger weights filter more noise but, on HRPCable, cost tracking accuracy
/// at the stiff poses (nominal pick-and-place, seed 1: 0.33 mm at `k_N = 3.3e-3`, 0.78 mm
/// at 0.3, 1.26 mm at 0.5, 2.49 mm at 1; the reduced run's commanded total variation 594,
/// 426, 402 and 372 N/s).
pub const DEFAULT_INTERNAL_FORCE_WEIGHT: f64 = 0.3;

/// The longest prediction horizon [`MpcSettings::horizon_from_dynamics`] chooses (steps):
/// near a singular pose `T_h` grows without bound, and the condensing cost with it.
pub const MAX_DYNAMICS_HORIZON: usize = 100;

/// The default observer gain `L` of [`OffsetFree`]: an estimation time constant of about
/// `dt / L`, three sampling periods, well inside the horizon the dynamics ask for (nine
/// periods on HRPCable), so that the prediction carries an up-to-date disturbance over
/// most of it. Measured on HRPCable's quick payload run with the dynamics horizon (seed
/// 1): 5.71 mm after the 11.5 kg payload at `L = 0.1`, 4.19 mm at 0.2, 3.39 mm at 0.3,
/// 2.57 mm at 0.5; the commanded total variation stays within 2 % over that range.
pub const DEFAULT_OBSERVER_GAIN: f64 = 0.3;

/// The physical scales of a robot that its default weights and gains are normalised by
/// ([`RobotScales::of`]; `docs/mpc.md`, weights for any robot).
///
/// ```
/// use cdpr_model::{Robot, presets};
/// use cdpr_mpc::settings::RobotScales;
/// let robot = Robot::<6, 8>::new(presets::hrpcable())?;
/// let scales = RobotScales::of(&robot);
/// assert_eq!(scales, RobotScales::HRPCABLE);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotScales {
    /// The platform's mass `m` (kg).
    pub mass: f64,
    /// The frame's length scale `L` (m): the smallest extent of the box of the cable
    /// anchors, flat directions (a planar robot's z, a suspended robot's anchor height)
    /// left out ([`RobotModel::anchor_box_smallest_extent`](cdpr_model::RobotModel::anchor_box_smallest_extent)).
    pub length: f64,
    /// The tension range `R` (N): the mean of `tau_max - tau_min` over the cables.
    pub tension_range: f64,
    /// The platform's radius of gyration about each axis of its frame, `rho_a =
    /// sqrt(I_aa / m)` with `I` the inertia about the reference point (m); the length that
    /// turns an angle into a displacement of the platform's mass.
    pub gyration_radius: [f64; 3],
}

impl RobotScales {
    /// HRPCable's scales, from its data (`docs/hrpcable.md`): `m` = 23.0305 kg; `L` =
    /// 3.0206 - 0.2429 = 2.7777 m, the height between the highest drawing point (a_5) and
    /// the lowest (a_2), the smallest extent of the anchor box (x 8.2964 m, y 3.5843 m);
    /// `R` = 400 - 100 = 300 N; `rho` = sqrt(4 / 23.0305) = 0.4168 m about every axis
    /// (inertia diag(4, 4, 4) kg m^2, centre of mass at the reference point). Written as
    /// these numbers, not read from the preset, so that a change of the preset shows in
    /// the test `robot_scales_of_hrpcable_are_the_documented_numbers`.
    pub const HRPCABLE: RobotScales = RobotScales {
        mass: 23.0305,
        length: 3.0206 - 0.2429,
        tension_range: 400.0 - 100.0,
        gyration_radius: [HRPCABLE_GYRATION_RADIUS; 3],
    };

    /// The scales of `robot` (see the fields). The tension range is that of the limits
    /// `robot` carries. An axis without inertia (a point-mass model) takes the platform's
    /// size instead, the largest distance of an attachment point from the reference
    /// point; a platform without size either takes `L` times HRPCable's ratio `rho / L`,
    /// so that every scale is positive and finite for any valid robot.
    pub fn of<const N: usize, const M: usize>(robot: &Robot<N, M>) -> Self {
        let model = robot.model();
        let mass = model.platform.mass;
        let length = robot.model().anchor_box_smallest_extent();
        let tension_range =
            (0..M).map(|i| robot.tension_max()[i] - robot.tension_min()[i]).sum::<f64>() / M as f64;
        let com = model.platform.com;
        // The inertia about the reference point (parallel axes), the one the pose's
        // rotation turns about.
        let inertia = model.platform.inertia
            + (nalgebra::Matrix3::identity() * com.norm_squared() - com * com.transpose()) * mass;
        let size = robot.attachments().iter().map(|b| b.norm()).fold(0.0, f64::max);
        let fallback = if size > 0.0 && size.is_finite() {
            size
        } else {
            length * (HRPCABLE_GYRATION_RADIUS / RobotScales::HRPCABLE.length)
        };
        let gyration_radius = core::array::from_fn(|a| {
            let rho = ComplexField::sqrt(inertia[(a, a)] / mass);
            if rho.is_finite() && rho > 0.0 { rho } else { fallback }
        });
        RobotScales { mass, length, tension_range, gyration_radius }
    }
}

/// HRPCable's radius of gyration, `sqrt(4 kg m^2 / 23.0305 kg)` (m).
const HRPCABLE_GYRATION_RADIUS: f64 = 0.416_752_594_571_355_4;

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
    /// How the tensions are regularised (default: the internal force only, towards the
    /// middle of the limits).
    pub regularisation: Regularisation<M>,
    /// `k_N`, the weight of the internal-force regularisation (unused by
    /// [`Regularisation::Paper`], which weighs with `K_U`).
    pub internal_force_weight: f64,
    /// The offset-free option (disturbance observer); `None`: off (the paper's MPC).
    pub offset_free: Option<OffsetFree>,
}

impl<const M: usize> MpcSettings<6, M> {
    /// The [paper's settings](https://github.com/cdpr-rs/cdpr/blob/main/docs/mpc.md#paper-parameters)
    /// with `dt = 10 ms`, the robot's own limits, `z` = measured tensions, the default (primal
    /// active-set) QP method and the default internal-force regularisation; add
    /// `.regularisation(Regularisation::Paper)` for the paper's exact cost `U^T K_U U`.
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
            regularisation: Regularisation::InternalForce,
            internal_force_weight: DEFAULT_INTERNAL_FORCE_WEIGHT,
            offset_free: None,
        }
    }

    /// The paper's settings scaled to `robot` (`docs/mpc.md`, weights for any robot): the
    /// paper's weights, tuned on HRPCable, normalised by the robot's [scales](RobotScales)
    /// so that the cost is the same function of dimensionless errors on every robot.
    ///
    /// With `L` the frame's length scale, `R` the tension range, `m` the mass, `rho_a` the
    /// radius of gyration about axis `a`, `V = sqrt(L R / m)` the speed a full-range
    /// tension gives the mass over `L`, and `_H` HRPCable's values ([`RobotScales::HRPCABLE`]):
    ///
    /// ```text
    /// position  k_x = paper_x (L_H / L)^2          twist, translation  k_v = paper_v (V_H / V)^2
    /// angle     k_a = paper_a (L_H / L)^2 (rho_a / rho_a,H)^2
    /// angular   k_w = paper_w (V_H / V)^2 (rho_a / rho_a,H)^2
    /// K_U, k_du, k_N = paper (R_H / R)^2
    /// ```
    ///
    /// A pose error of one length scale (an angle turning the mass by one length scale)
    /// and a tension change of one tension range then weigh against each other as on
    /// HRPCable. The rows are those of the robot's motion pattern (a planar robot keeps
    /// `x`, `y` and the rotation about `z`). Everything else is [`MpcSettings::new`]'s.
    /// On HRPCable every ratio is exactly 1 and the weights are the paper's (test
    /// `for_robot_gives_the_paper_weights_on_hrpcable`). The dynamics horizon scales with
    /// `sqrt(L m / R)` under this rule ([`MpcSettings::dynamics_horizon_time`]).
    pub fn for_robot(robot: &Robot<N, M>) -> Self {
        let scales = RobotScales::of(robot);
        let hrpcable = RobotScales::HRPCABLE;
        let rows = robot.motion_pattern().spatial_indices();
        // Ratios, each exactly 1 on HRPCable, so that its weights stay the paper's to the bit.
        let length = hrpcable.length / scales.length;
        let range = hrpcable.tension_range / scales.tension_range;
        // (V_H / V)^2 = (L_H / L) (R_H / R) (m / m_H).
        let speed = length * range * (scales.mass / hrpcable.mass);
        let rotation = |spatial: usize| -> f64 {
            if spatial < 3 {
                1.0
            } else {
                let ratio =
                    scales.gyration_radius[spatial - 3] / hrpcable.gyration_radius[spatial - 3];
                ratio * ratio
            }
        };
        let pose = SVector::<f64, N>::from_fn(|r, _| {
            PAPER_POSE_WEIGHTS[rows[r]] * (length * length) * rotation(rows[r])
        });
        let twist = SVector::<f64, N>::from_fn(|r, _| {
            PAPER_TWIST_WEIGHTS[rows[r]] * speed * rotation(rows[r])
        });
        let tension = range * range;
        Self::new(pose, twist)
            .tension_weight(PAPER_TENSION_WEIGHT * tension)
            .tension_step_weight(PAPER_TENSION_STEP_WEIGHT * tension)
            .internal_force_weight(DEFAULT_INTERNAL_FORCE_WEIGHT * tension)
    }

    /// Sets `k_N`, the weight of the internal-force regularisation.
    pub fn internal_force_weight(mut self, weight: f64) -> Self {
        self.internal_force_weight = weight;
        self
    }

    /// Sets how `K_U` acts ([`Regularisation::Paper`] for the paper's exact cost).
    pub fn regularisation(mut self, regularisation: Regularisation<M>) -> Self {
        self.regularisation = regularisation;
        self
    }

    /// Sets the offset-free option (`None`: off).
    pub fn offset_free(mut self, offset_free: Option<OffsetFree>) -> Self {
        self.offset_free = offset_free;
        self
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

    /// The prediction horizon time the robot's dynamics ask for at `pose` (s):
    ///
    /// ```text
    /// T_h = (4 k_du / (k_x b_min^2))^(1/4),     b_min = sigma_min(M(x)^-1 W(x))
    /// ```
    ///
    /// `b_min` is the acceleration one newton of tension gives in the platform's weakest
    /// direction (mass, inertia and cable geometry), `k_x` the smallest pose weight of the
    /// first predicted state and `k_du` the tension-step weight. A tension step `du`, held,
    /// moves the platform by `b du T^2 / 2` in `T`; `T_h` is the time after which that
    /// displacement's tracking cost `k_x (b du T^2 / 2)^2` equals the step's own cost
    /// `k_du du^2`. A horizon shorter than `T_h` sees what a tension change costs but
    /// hardly what it achieves in the weakest direction, and the closed loop there is
    /// poorly damped or unstable (`docs/mpc.md`, default horizon). HRPCable at its centre:
    /// 83 ms. `None` when the model cannot be evaluated at `pose` or the weights are zero.
    pub fn dynamics_horizon_time(
        &self,
        robot: &Robot<N, M>,
        pose: &SVector<f64, N>,
    ) -> Option<f64> {
        let (pose_weights, _) = self.state_weights.step(0)?;
        let k_x = pose_weights.min();
        let w = robot.wrench_matrix(pose);
        let mass = robot.mass_matrix(pose);
        let chol = mass.cholesky()?;
        let acceleration = chol.solve(&w);
        let acceleration_map = nalgebra::DMatrix::<f64>::from_fn(N, M, |r, c| acceleration[(r, c)]);
        if !acceleration_map.iter().all(|v| v.is_finite()) {
            return None;
        }
        let b_min = acceleration_map.singular_values().min();
        let time = ComplexField::powf(4.0 * self.tension_step_weight / (k_x * b_min * b_min), 0.25);
        (time.is_finite() && time > 0.0).then_some(time)
    }

    /// Sets the prediction horizon to cover [`MpcSettings::dynamics_horizon_time`] at
    /// `pose` with the current sampling time: `hp = max(hc, ceil(T_h / dt))` (HRPCable
    /// at 10 ms: 9). Left unchanged when `T_h` cannot be evaluated or `K_Y` is given per
    /// step (its length fixes `hp`). Allocates; at construction.
    pub fn horizon_from_dynamics(mut self, robot: &Robot<N, M>, pose: &SVector<f64, N>) -> Self {
        if matches!(self.state_weights, StateWeights::PerStep(_))
            || self.dt.is_nan()
            || self.dt <= 0.0
        {
            return self;
        }
        if let Some(time) = self.dynamics_horizon_time(robot, pose) {
            // Rounded up, so that the horizon covers T_h; 1e-9 absorbs the rounding of
            // an exact multiple of dt.
            let steps = ComplexField::ceil(time / self.dt - 1e-9);
            if steps.is_finite() && steps <= MAX_DYNAMICS_HORIZON as f64 {
                self.prediction_horizon = (steps as usize).max(self.control_horizon).max(1);
            } else {
                self.prediction_horizon = MAX_DYNAMICS_HORIZON.max(self.control_horizon);
            }
        }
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
        check_weights("internal_force_weight", &[self.internal_force_weight], 0)?;
        // Q is invertible, so k_du > 0 alone makes Hc positive definite; without it every
        // cable needs its own K_U weight, because E^T K_Y E is singular on the null space of W.
        if self.tension_step_weight <= 0.0
            && let Some(cable) = self.tension_weights.iter().position(|&w| w <= 0.0)
        {
            return Err(SettingsError::NotStrictlyConvex { cable });
        }
        check_tension_limits(robot, self.tension_limits.as_ref())?;
        if let Regularisation::InternalForceTowards(reference) = &self.regularisation {
            let (lo, hi) = self.limits_for(robot);
            if let Some(cable) = (0..M).find(|&i| {
                !(reference[i].is_finite() && reference[i] >= lo[i] && reference[i] <= hi[i])
            }) {
                return Err(SettingsError::ReferenceTension { cable, value: reference[cable] });
            }
        }
        if let Some(of) = &self.offset_free
            && !(of.gain.is_finite() && of.gain > 0.0 && of.gain < 2.0)
        {
            return Err(SettingsError::ObserverGain { value: of.gain });
        }
        Ok(())
    }

    /// The reference tension of the internal-force regularisation with `robot`'s limits
    /// (`None` for [`Regularisation::Paper`]).
    pub fn reference_tension(&self, robot: &Robot<N, M>) -> Option<SVector<f64, M>> {
        match self.regularisation {
            Regularisation::Paper => None,
            Regularisation::InternalForce => {
                let (lo, hi) = self.limits_for(robot);
                Some((lo + hi) * 0.5)
            }
            Regularisation::InternalForceTowards(reference) => Some(reference),
        }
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
    /// A reference tension of the internal-force regularisation outside the limits.
    #[error("regularisation reference tension of cable {} = {value} N must lie within its limits", cable + 1)]
    ReferenceTension {
        /// 0-based cable index.
        cable: usize,
        /// The value given.
        value: f64,
    },
    /// An observer gain of the offset-free option outside `(0, 2)`.
    #[error("offset_free.gain = {value} must lie in (0, 2) for the observer to converge")]
    ObserverGain {
        /// The value given.
        value: f64,
    },
    /// The robot model is invalid.
    #[error("the robot model is invalid")]
    Model(#[from] ModelError),
    /// The tension distribution method cannot be built (e.g. it does not support `(n, m)`).
    #[error("the tension distribution cannot be built")]
    TensionDistribution(#[source] cdpr_kinematics::KinematicsError),
}
