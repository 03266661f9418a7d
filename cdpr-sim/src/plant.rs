//! The simulated plant: rigid platform, elastic unilateral cables, velocity-controlled
//! winches, load pins and encoders, with events and fault injection.
//!
//! # Model
//!
//! - **Platform**: the rigid-body dynamics of `cdpr-model`
//!   (`M(x) tdot + C(x, t) t = g(x) + W(x) tau + w_ext`, [`Robot::dynamics`]) on the plant's
//!   own copy of the model, so that a payload changes the plant and not the controller.
//! - **Cables**: massless, elastic, unilateral. The free (unstretched) length comes from the
//!   drum angle, `l0_i = l0_ref_i - (r_d / N_g) (q_i - q_ref_i)`, the stiffness is
//!   `k_i = EA / l0_i` and the damping coefficient `c_i = D / l0_i` (`D` the model's specific
//!   damping). The tension is `max(0, k_i (l_i - l0_i) + c_i (ldot_i - l0dot_i))` when
//!   `l_i > l0_i` (taut), 0 when slack.
//! - **Winches**: the drive's velocity loop is a first-order lag with time constant
//!   [`MotorConfig::time_constant`], an acceleration limit and the speed limit; commands take
//!   effect after [`PlantConfig::actuation_delay`] (one EtherCAT cycle by default). An axis
//!   that is not *operation enabled* brakes to rest at the acceleration limit.
//! - **Load pins**: sampled at their own rate, true tension plus a per-pin bias plus seeded
//!   Gaussian noise, held between samples.
//! - **Encoders**: motor angle quantised to [`EncoderConfig::counts_per_revolution`]
//!   (floor, as an incremental count), velocity rounded to its resolution.
//!
//! # Integrator
//!
//! Semi-implicit (symplectic) Euler at a fixed step (default 0.1 ms): the twist is updated
//! with the acceleration at the current state, then the pose with the new twist
//! (`x += h T(psi)^-1 t_new`), the motor velocity with the lag, then the motor angle with the
//! new velocity. Why: it costs one force evaluation per step (RK4 costs four, and the
//! closed loop must simulate 38 s at 10 kHz in well under a second); being symplectic, it
//! keeps the energy of the conservative cable-platform oscillation bounded (error O(h), no
//! drift) where explicit Euler would pump energy in; and it is stable for `omega h < 2`,
//! while the stiffest mode of HRPCable is far below that: `omega_max = 479 rad/s`
//! (76 Hz, `omega h = 0.048` at 0.1 ms) at the pose of the statically feasible region
//! with the shortest cable (1.78 m, at (-2, 0.75, 0.9) m), 452 rad/s at (0, 0, 1) m
//! ([`SimPlant::stiffest_mode`]; the test finds that pose, checks the bound, and checks
//! that the same scheme does blow up at `omega h = 2.2`). The cable damping is evaluated
//! explicitly; its rate `h sum c_i / m` is below 0.1.
//!
//! # Start
//!
//! The platform starts at rest at [`PlantConfig::start_pose`] in static equilibrium: the
//! tensions of [`PlantConfig::start_tensions`] (by default a tension distribution at the
//! start pose) hold gravity, and each `l0_i` is set to `l_i / (1 + tau_i / EA)` so that
//! the elastic cables carry exactly those tensions. Motor angles start at 0.

use cdpr_kinematics::tension::{TdMethod, TensionDistribution};
use cdpr_model::{Robot, RobotModel, solve_spd};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use crate::error::{HwError, Result, non_negative, positive};
use crate::rng::Rng;
use cdpr_hw::hardware::{
    AxisState, Backend, DriveFault, DriveFeedback, GroundTruth, TensionReading, TensionSensors,
    WinchDrives, controlword_towards,
};

/// The winch drives' velocity loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorConfig {
    /// Time constant of the velocity loop's first-order lag (s).
    pub time_constant: f64,
    /// Acceleration limit at the motor (rad/s^2).
    pub acceleration_limit: f64,
    /// Speed limit at the motor (rad/s); `None` takes the model's winch limit.
    pub speed_limit: Option<f64>,
}

impl Default for MotorConfig {
    /// 2 ms lag (a servo velocity loop of ~80 Hz bandwidth), 2e4 rad/s^2 (an AM8061-class
    /// motor with the drum's inertia), the winch's speed limit.
    fn default() -> Self {
        MotorConfig { time_constant: 2e-3, acceleration_limit: 2e4, speed_limit: None }
    }
}

/// The load pins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadPinConfig<const M: usize> {
    /// Sample rate (Hz).
    pub rate: f64,
    /// Standard deviation of the Gaussian noise (N).
    pub noise_std: f64,
    /// Constant bias of each pin (N).
    pub bias: SVector<f64, M>,
}

impl<const M: usize> Default for LoadPinConfig<M> {
    /// 1 kHz, 1 N noise (DESIGN section 7), no bias.
    fn default() -> Self {
        LoadPinConfig { rate: 1000.0, noise_std: 1.0, bias: SVector::zeros() }
    }
}

/// The motor encoders.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncoderConfig {
    /// Counts per motor revolution.
    pub counts_per_revolution: f64,
    /// Resolution of the reported velocity (rad/s); 0 reports it exactly.
    pub velocity_resolution: f64,
}

impl Default for EncoderConfig {
    /// 2^18 counts per revolution (an 18-bit single-turn servo encoder), 1e-3 rad/s.
    fn default() -> Self {
        EncoderConfig { counts_per_revolution: 262_144.0, velocity_resolution: 1e-3 }
    }
}

/// A rigid payload fixed to the platform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    /// When it is added (s).
    pub time: f64,
    /// Its mass (kg).
    pub mass: f64,
    /// Its centre of mass relative to the platform reference point, platform frame (m).
    pub com: Vector3<f64>,
    /// Its inertia about its own centre of mass, platform frame (kg m^2).
    pub inertia: Matrix3<f64>,
}

/// Something that happens to the plant (and not to the controller's model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlantEvent<const N: usize> {
    /// A payload is added to the platform.
    Payload(Payload),
    /// An external wrench (base frame, at the reference point, pattern layout) acts on
    /// the platform during `[start, end)`.
    ExternalWrench {
        /// Start (s).
        start: f64,
        /// End (s).
        end: f64,
        /// The wrench (N, N m).
        wrench: SVector<f64, N>,
    },
}

/// An injected fault.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// The load pin of `cable` stops reporting valid values (wire break) from `time` on.
    LoadPinLost {
        /// 0-based cable index.
        cable: usize,
        /// When (s).
        time: f64,
    },
    /// The load pin of `cable` freezes at its last value from `time` on.
    LoadPinStuck {
        /// 0-based cable index.
        cable: usize,
        /// When (s).
        time: f64,
    },
    /// The encoder of `axis` reads `counts` off during `[time, time + duration)`.
    EncoderGlitch {
        /// 0-based axis index.
        axis: usize,
        /// When (s).
        time: f64,
        /// How long (s).
        duration: f64,
        /// The offset (counts).
        counts: i64,
    },
    /// `payout` metres of `cable` slip off the drum at `time` (the free length grows at
    /// once): the cable goes slack.
    CableSlack {
        /// 0-based cable index.
        cable: usize,
        /// When (s).
        time: f64,
        /// Slipped length (m).
        payout: f64,
    },
    /// The drive of `axis` faults at `time` with error `code` (it brakes to rest).
    DriveFault {
        /// 0-based axis index.
        axis: usize,
        /// When (s).
        time: f64,
        /// CiA-402 error code (0x603F).
        code: u16,
    },
    /// The outer controller produces no result during `[time, time + duration)`: every
    /// sampling instant in it is a missed deadline. Handled by the runner.
    ControllerStall {
        /// When (s).
        time: f64,
        /// How long (s).
        duration: f64,
    },
}

/// Everything that defines a simulated plant.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantConfig<const N: usize, const M: usize> {
    /// The plant's own robot model (the truth; the controller may use another).
    pub model: RobotModel,
    /// Integration step (s), default 1e-4.
    pub step: f64,
    /// Start pose, at rest.
    pub start_pose: SVector<f64, N>,
    /// Start tensions (must balance gravity at the start pose); `None` computes a tension
    /// distribution ([`equilibrium_tensions`]).
    pub start_tensions: Option<SVector<f64, M>>,
    /// The drives' velocity loops.
    pub motor: MotorConfig,
    /// The load pins.
    pub load_pins: LoadPinConfig<M>,
    /// The encoders.
    pub encoder: EncoderConfig,
    /// Delay between a velocity command and its effect (s), default 1e-3.
    pub actuation_delay: f64,
    /// Payloads and external wrenches.
    pub events: Vec<PlantEvent<N>>,
    /// Injected faults.
    pub faults: Vec<Fault>,
    /// Seed of the load pins' noise.
    pub seed: u64,
}

impl<const N: usize, const M: usize> PlantConfig<N, M> {
    /// Defaults for `model` starting at `start_pose`: 0.1 ms step, 1 ms actuation delay,
    /// the default motor, load pins and encoders, no events or faults, seed 1.
    pub fn new(model: RobotModel, start_pose: SVector<f64, N>) -> Self {
        PlantConfig {
            model,
            step: 1e-4,
            start_pose,
            start_tensions: None,
            motor: MotorConfig::default(),
            load_pins: LoadPinConfig::default(),
            encoder: EncoderConfig::default(),
            actuation_delay: 1e-3,
            events: Vec::new(),
            faults: Vec::new(),
            seed: 1,
        }
    }

    /// The same plant without load pin noise and bias (for tuning and checks).
    pub fn noise_free(mut self) -> Self {
        self.load_pins.noise_std = 0.0;
        self.load_pins.bias = SVector::zeros();
        self
    }
}

/// A tension distribution that holds `pose` against gravity and `external_wrench` within
/// the robot's limits: `cdpr-kinematics`' QP method (the tensions closest to the middle
/// of the limits with `W tau + w = 0`). Fails when no such tensions exist.
pub fn equilibrium_tensions<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
    external_wrench: &SVector<f64, N>,
) -> Result<SVector<f64, M>> {
    let infeasible = |reason: String| HwError::InfeasibleStart { reason };
    let w = robot.wrench_matrix(pose);
    let wrench = robot.gravity_wrench(pose) + external_wrench;
    let mut td =
        TensionDistribution::<N, M>::new(TdMethod::Qp).map_err(|e| infeasible(e.to_string()))?;
    let r = td
        .distribute(&wrench, &w, robot.tension_min(), robot.tension_max())
        .map_err(|e| infeasible(e.to_string()))?;
    if !r.feasible {
        return Err(infeasible(format!(
            "no tensions within the limits balance the wrench (tension distribution: {}, residual {:.3e})",
            r.status.as_str(),
            r.residual
        )));
    }
    Ok(r.tensions)
}

/// `tensions` plus a step in the null space of `W` (same platform wrench): the difference
/// of the closed-form distributions around `tau_m` and `tau_m + step`, scaled so that its
/// largest component is `step` (N). For tension-loop step responses.
pub fn null_space_step<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
    tensions: &SVector<f64, M>,
    step: f64,
) -> Result<SVector<f64, M>> {
    let w = robot.wrench_matrix(pose);
    let ones = SVector::<f64, M>::repeat(1.0);
    let y = solve_spd(w * w.transpose(), &(w * ones))
        .map_err(|e| HwError::InfeasibleStart { reason: format!("W W^T is singular: {e}") })?;
    let direction = ones - w.transpose() * y;
    let scale = direction.amax();
    if scale.is_nan() || scale <= 1e-9 {
        return Err(HwError::InfeasibleStart { reason: "W has no null space here".into() });
    }
    Ok(tensions + direction * (step / scale))
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PinState {
    Normal,
    Stuck,
    Lost,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Action<const N: usize> {
    Robot(usize),
    Wrench(SVector<f64, N>),
    PinLost(usize),
    PinStuck(usize),
    Glitch(usize, i64),
    Slack(usize, f64),
    DriveFault(usize, u16),
}

/// Capacity of the actuation-delay queue (commands in flight).
const DELAY_QUEUE: usize = 16;

/// The simulated robot. Implements [`WinchDrives`], [`TensionSensors`] and [`Backend`].
#[derive(Debug, Clone)]
pub struct SimPlant<const N: usize, const M: usize> {
    robots: Vec<Robot<N, M>>,
    // Inverse mass matrix of each robot at the identity orientation (see `acceleration`).
    body_mass_inverse: Vec<SMatrix<f64, N, N>>,
    active: usize,
    rotation: Matrix3<f64>,
    step: f64,
    steps: u64,
    pose: SVector<f64, N>,
    twist: SVector<f64, N>,
    motor_angle: SVector<f64, M>,
    motor_velocity: SVector<f64, M>,
    free_length_ref: SVector<f64, M>,
    payout: SVector<f64, M>,
    length_per_angle: f64,
    axial_stiffness: f64,
    damping: f64,
    // Forces at the current state.
    tensions: SVector<f64, M>,
    cable_wrench: SVector<f64, N>,
    lengths: SVector<f64, M>,
    // Drives.
    target: SVector<f64, M>,
    queue: [(f64, SVector<f64, M>); DELAY_QUEUE],
    queue_head: usize,
    queue_len: usize,
    actuation_delay: f64,
    axis_state: [AxisState; M],
    error_code: [u16; M],
    lag: f64,
    acceleration_limit: f64,
    speed_limit: f64,
    // Sensors.
    pin_period: f64,
    pin_next: u64,
    pin_state: [PinState; M],
    pin_bias: SVector<f64, M>,
    pin_noise: f64,
    reading: TensionReading<M>,
    rng: Rng,
    counts_per_radian: f64,
    velocity_resolution: f64,
    glitch: [i64; M],
    // Events and faults, sorted by time.
    external_wrench: SVector<f64, N>,
    actions: Vec<(f64, Action<N>)>,
    next_action: usize,
    diverged: bool,
}

impl<const N: usize, const M: usize> SimPlant<N, M> {
    /// Builds the plant at rest in static equilibrium at the start pose. Fails naming the
    /// configuration field at fault, or when the start pose cannot be held within the
    /// tension limits.
    pub fn new(config: &PlantConfig<N, M>) -> Result<Self> {
        let robot = Robot::<N, M>::new(config.model.clone())?;
        let step = positive("plant.step", config.step)?;
        let motor = &config.motor;
        let time_constant = positive("plant.motor.time_constant", motor.time_constant)?;
        let acceleration_limit =
            positive("plant.motor.acceleration_limit", motor.acceleration_limit)?;
        let speed_limit = positive(
            "plant.motor.speed_limit",
            motor.speed_limit.unwrap_or(robot.model().winch.motor_speed_limit),
        )?;
        let pin_rate = positive("plant.load_pins.rate", config.load_pins.rate)?;
        let pin_noise = non_negative("plant.load_pins.noise_std", config.load_pins.noise_std)?;
        for b in config.load_pins.bias.iter() {
            if !b.is_finite() {
                return Err(HwError::InvalidConfig {
                    field: "plant.load_pins.bias",
                    value: *b,
                    reason: "must be finite",
                });
            }
        }
        let counts =
            positive("plant.encoder.counts_per_revolution", config.encoder.counts_per_revolution)?;
        let velocity_resolution =
            non_negative("plant.encoder.velocity_resolution", config.encoder.velocity_resolution)?;
        let actuation_delay = non_negative("plant.actuation_delay", config.actuation_delay)?;
        let axial_stiffness = positive(
            "model.cable_properties.axial_stiffness",
            robot.model().cable_properties.axial_stiffness,
        )?;
        for v in config.start_pose.iter() {
            if !v.is_finite() {
                return Err(HwError::InvalidConfig {
                    field: "plant.start_pose",
                    value: *v,
                    reason: "must be finite",
                });
            }
        }
        let x0 = config.start_pose;
        let tau0 = match config.start_tensions {
            Some(t) => {
                let residual = (robot.wrench_matrix(&x0) * t + robot.gravity_wrench(&x0)).norm();
                if residual.is_nan()
                    || residual > 1e-6 * (1.0 + t.norm())
                    || t.iter().any(|v| v.is_nan() || *v <= 0.0)
                {
                    return Err(HwError::InvalidConfig {
                        field: "plant.start_tensions",
                        value: residual,
                        reason: "must be positive and balance gravity at the start pose (W tau + g = 0)",
                    });
                }
                t
            }
            None => equilibrium_tensions(&robot, &x0, &SVector::zeros())?,
        };
        let lengths = robot.lengths(&x0);
        let free_length_ref =
            SVector::from_fn(|i, _| lengths[i] / (1.0 + tau0[i] / axial_stiffness));

        let (robots, actions) = Self::schedule(&robot, config)?;
        let mut body_mass_inverse = Vec::with_capacity(robots.len());
        for r in &robots {
            let inverse = r.mass_matrix(&SVector::zeros()).try_inverse().ok_or_else(|| {
                HwError::Model(cdpr_model::ModelError::new(
                    cdpr_model::ErrorKind::SingularMassMatrix,
                ))
            })?;
            body_mass_inverse.push(inverse);
        }
        let mut plant = SimPlant {
            robots,
            body_mass_inverse,
            active: 0,
            rotation: Matrix3::identity(),
            step,
            steps: 0,
            pose: x0,
            twist: SVector::zeros(),
            motor_angle: SVector::zeros(),
            motor_velocity: SVector::zeros(),
            free_length_ref,
            payout: SVector::zeros(),
            length_per_angle: robot.model().winch.drum_radius / robot.model().winch.gear_ratio,
            axial_stiffness,
            damping: robot.model().cable_properties.damping,
            tensions: SVector::zeros(),
            cable_wrench: SVector::zeros(),
            lengths,
            target: SVector::zeros(),
            queue: [(0.0, SVector::zeros()); DELAY_QUEUE],
            queue_head: 0,
            queue_len: 0,
            actuation_delay,
            axis_state: [AxisState::SwitchOnDisabled; M],
            error_code: [0; M],
            lag: 1.0 - (-step / time_constant).exp(),
            acceleration_limit,
            speed_limit,
            pin_period: 1.0 / pin_rate,
            pin_next: 0,
            pin_state: [PinState::Normal; M],
            pin_bias: config.load_pins.bias,
            pin_noise,
            reading: TensionReading { tensions: SVector::zeros(), valid: [true; M], sequence: 0 },
            rng: Rng::new(config.seed),
            counts_per_radian: counts / core::f64::consts::TAU,
            velocity_resolution,
            glitch: [0; M],
            external_wrench: SVector::zeros(),
            actions,
            next_action: 0,
            diverged: false,
        };
        plant.apply_actions();
        plant.update_forces();
        plant.sample_pins();
        Ok(plant)
    }

    /// Builds the post-payload robots (so that no event allocates) and the sorted action
    /// list.
    #[allow(clippy::type_complexity)]
    fn schedule(
        robot: &Robot<N, M>,
        config: &PlantConfig<N, M>,
    ) -> Result<(Vec<Robot<N, M>>, Vec<(f64, Action<N>)>)> {
        let mut robots = vec![robot.clone()];
        let mut actions: Vec<(f64, Action<N>)> = Vec::new();
        let check_time = |field, t: f64| non_negative(field, t);
        let check_index = |field, i: usize| {
            if i < M {
                Ok(i)
            } else {
                Err(HwError::InvalidConfig {
                    field,
                    value: i as f64,
                    reason: "index beyond the number of cables",
                })
            }
        };
        let mut payloads: Vec<Payload> = config
            .events
            .iter()
            .filter_map(|e| if let PlantEvent::Payload(p) = e { Some(*p) } else { None })
            .collect();
        payloads.sort_by(|a, b| a.time.total_cmp(&b.time));
        let mut model = robot.model().clone();
        for p in &payloads {
            check_time("plant.events.payload.time", p.time)?;
            positive("plant.events.payload.mass", p.mass)?;
            let platform = &mut model.platform;
            let total = platform.mass + p.mass;
            let com = (platform.com * platform.mass + p.com * p.mass) / total;
            let shift = |m: f64, d: Vector3<f64>| {
                (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m
            };
            platform.inertia = platform.inertia
                + shift(platform.mass, platform.com - com)
                + p.inertia
                + shift(p.mass, p.com - com);
            platform.mass = total;
            platform.com = com;
            robots.push(Robot::new(model.clone())?);
            actions.push((p.time, Action::Robot(robots.len() - 1)));
        }
        for e in &config.events {
            if let PlantEvent::ExternalWrench { start, end, wrench } = *e {
                check_time("plant.events.external_wrench.start", start)?;
                if end.is_nan() || end < start {
                    return Err(HwError::InvalidConfig {
                        field: "plant.events.external_wrench.end",
                        value: end,
                        reason: "must not precede the start",
                    });
                }
                if wrench.iter().any(|v| !v.is_finite()) {
                    return Err(HwError::InvalidConfig {
                        field: "plant.events.external_wrench.wrench",
                        value: f64::NAN,
                        reason: "must be finite",
                    });
                }
                actions.push((start, Action::Wrench(wrench)));
                actions.push((end, Action::Wrench(-wrench)));
            }
        }
        for f in &config.faults {
            match *f {
                Fault::LoadPinLost { cable, time } => actions.push((
                    check_time("plant.faults.time", time)?,
                    Action::PinLost(check_index("plant.faults.cable", cable)?),
                )),
                Fault::LoadPinStuck { cable, time } => actions.push((
                    check_time("plant.faults.time", time)?,
                    Action::PinStuck(check_index("plant.faults.cable", cable)?),
                )),
                Fault::EncoderGlitch { axis, time, duration, counts } => {
                    let axis = check_index("plant.faults.axis", axis)?;
                    let time = check_time("plant.faults.time", time)?;
                    let duration = non_negative("plant.faults.duration", duration)?;
                    actions.push((time, Action::Glitch(axis, counts)));
                    actions.push((time + duration, Action::Glitch(axis, -counts)));
                }
                Fault::CableSlack { cable, time, payout } => actions.push((
                    check_time("plant.faults.time", time)?,
                    Action::Slack(
                        check_index("plant.faults.cable", cable)?,
                        non_negative("plant.faults.payout", payout)?,
                    ),
                )),
                Fault::DriveFault { axis, time, code } => actions.push((
                    check_time("plant.faults.time", time)?,
                    Action::DriveFault(check_index("plant.faults.axis", axis)?, code),
                )),
                Fault::ControllerStall { .. } => {}
            }
        }
        // Stable sort: simultaneous actions keep their order of declaration.
        actions.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok((robots, actions))
    }

    /// The simulated time (s).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.step
    }

    /// The integration step (s).
    pub fn step_size(&self) -> f64 {
        self.step
    }

    /// The robot the plant currently simulates (with any payload added).
    pub fn robot(&self) -> &Robot<N, M> {
        &self.robots[self.active]
    }

    /// The true pose.
    pub fn pose(&self) -> &SVector<f64, N> {
        &self.pose
    }

    /// The true twist.
    pub fn twist(&self) -> &SVector<f64, N> {
        &self.twist
    }

    /// The true cable tensions (N) at the current state.
    pub fn tensions(&self) -> &SVector<f64, M> {
        &self.tensions
    }

    /// The true cable lengths (m).
    pub fn lengths(&self) -> &SVector<f64, M> {
        &self.lengths
    }

    /// The true motor angles (rad).
    pub fn motor_angles(&self) -> &SVector<f64, M> {
        &self.motor_angle
    }

    /// The true motor velocities (rad/s).
    pub fn motor_velocities(&self) -> &SVector<f64, M> {
        &self.motor_velocity
    }

    /// The free (unstretched) cable lengths `l0` (m).
    pub fn free_lengths(&self) -> SVector<f64, M> {
        SVector::from_fn(|i, _| self.free_length(i))
    }

    /// Whether the integration produced a non-finite state or a singular mass matrix
    /// (the state is then frozen).
    pub fn diverged(&self) -> bool {
        self.diverged
    }

    /// Overrides the platform state, for tests and studies (forces are recomputed).
    pub fn set_state(&mut self, pose: SVector<f64, N>, twist: SVector<f64, N>) {
        self.pose = pose;
        self.twist = twist;
        self.update_forces();
    }

    /// Total mechanical energy: kinetic `1/2 t^T M t`, elastic `sum 1/2 k_i (l_i - l0_i)^2`
    /// over taut cables, and gravitational `-m g0 . p_com` (J).
    pub fn energy(&self) -> f64 {
        let robot = self.robot();
        let d = robot.dynamics(&self.pose, &self.twist);
        let kinetic = 0.5 * self.twist.dot(&(d.mass * self.twist));
        let mut elastic = 0.0;
        for i in 0..M {
            let l0 = self.free_length(i);
            let s = self.lengths[i] - l0;
            if s > 0.0 {
                elastic += 0.5 * self.axial_stiffness / l0 * s * s;
            }
        }
        let frame = robot.frame(&self.pose);
        let p = &robot.model().platform;
        let com = frame.position + frame.rotation * p.com;
        let gravitational = -p.mass * robot.model().gravity.dot(&com);
        kinetic + elastic + gravitational
    }

    /// The stiffest oscillation mode at the current state: `omega_max` (rad/s), the
    /// square root of the largest eigenvalue of `M^-1 K` with `K` the cable stiffness
    /// matrix `J^T diag(k_i) J` at the motors held still (`J = dl/dt = -W^T` on the twist;
    /// the geometric stiffness of the tensions, `tau_i / l_i`, is orders of magnitude
    /// smaller and neglected).
    pub fn stiffest_mode(&self) -> f64 {
        let robot = self.robot();
        let w = robot.wrench_matrix(&self.pose);
        let k = SVector::<f64, M>::from_fn(|i, _| {
            if self.lengths[i] > self.free_length(i) {
                self.axial_stiffness / self.free_length(i)
            } else {
                0.0
            }
        });
        let stiffness: SMatrix<f64, N, N> =
            w * SMatrix::<f64, M, M>::from_diagonal(&k) * w.transpose();
        let mass = robot.mass_matrix(&self.pose);
        // Symmetric form L^-1 K L^-T with M = L L^T has the eigenvalues of M^-1 K.
        let Some(chol) = mass.cholesky() else { return f64::NAN };
        let l = chol.l();
        let Some(l_inv) = l.try_inverse() else { return f64::NAN };
        let sym = l_inv * stiffness * l_inv.transpose();
        let sym = (sym + sym.transpose()) * 0.5;
        // Dynamic storage: nalgebra's eigen-decomposition needs dimension bounds that a
        // generic const N does not carry (not on the per-step path).
        let dynamic = nalgebra::DMatrix::from_fn(N, N, |r, c| sym[(r, c)]);
        dynamic.symmetric_eigenvalues().max().max(0.0).sqrt()
    }

    fn free_length(&self, i: usize) -> f64 {
        // A winch wound past its cable's end would give l0 <= 0; keep the model defined
        // (the same expression is inlined in `update_forces`).
        (self.free_length_ref[i] - self.length_per_angle * self.motor_angle[i] + self.payout[i])
            .max(1e-3)
    }

    /// Cable tensions and the cable wrench at the current state.
    fn update_forces(&mut self) {
        let robot = &self.robots[self.active];
        let frame = robot.frame(&self.pose);
        self.rotation = frame.rotation;
        let spatial = robot.embed(&self.twist);
        let v = Vector3::new(spatial[0], spatial[1], spatial[2]);
        let omega = Vector3::new(spatial[3], spatial[4], spatial[5]);
        let anchors = robot.anchors();
        let attachments = robot.attachments();
        let mut rotated = SVector::<Vector3<f64>, M>::from_element(Vector3::zeros());
        let mut units = SVector::<Vector3<f64>, M>::from_element(Vector3::zeros());
        for i in 0..M {
            let rb = frame.rotation * attachments[i];
            let cable = anchors[i] - frame.position - rb;
            let length = cable.norm();
            let u = if length > 0.0 { cable * (1.0 / length) } else { Vector3::zeros() };
            rotated[i] = rb;
            units[i] = u;
            self.lengths[i] = length;
            let l0 = (self.free_length_ref[i] - self.length_per_angle * self.motor_angle[i]
                + self.payout[i])
                .max(1e-3);
            let stretch = length - l0;
            self.tensions[i] = if stretch > 0.0 {
                let length_rate = -u.dot(&(v + omega.cross(&rb)));
                let free_rate = -self.length_per_angle * self.motor_velocity[i];
                ((self.axial_stiffness * stretch + self.damping * (length_rate - free_rate)) / l0)
                    .max(0.0)
            } else {
                0.0
            };
        }
        self.cable_wrench = robot.wrench_matrix_from(&rotated, &units) * self.tensions;
    }

    fn sample_pins(&mut self) {
        self.reading.sequence += 1;
        for i in 0..M {
            // Draw for every pin at every sample, so the noise stream does not depend on
            // which faults are injected.
            let noise = self.pin_noise * self.rng.normal();
            match self.pin_state[i] {
                PinState::Normal => {
                    self.reading.tensions[i] = self.tensions[i] + self.pin_bias[i] + noise;
                    self.reading.valid[i] = true;
                }
                PinState::Stuck => {}
                PinState::Lost => {
                    self.reading.tensions[i] = f64::NAN;
                    self.reading.valid[i] = false;
                }
            }
        }
        self.pin_next += 1;
    }

    fn apply_actions(&mut self) {
        let now = self.time() + 0.5 * self.step;
        while self.next_action < self.actions.len() && self.actions[self.next_action].0 < now {
            match self.actions[self.next_action].1 {
                Action::Robot(k) => self.active = k,
                Action::Wrench(w) => self.external_wrench += w,
                Action::PinLost(i) => self.pin_state[i] = PinState::Lost,
                Action::PinStuck(i) => self.pin_state[i] = PinState::Stuck,
                Action::Glitch(i, c) => self.glitch[i] += c,
                Action::Slack(i, p) => self.payout[i] += p,
                Action::DriveFault(i, code) => {
                    self.axis_state[i] = AxisState::Fault;
                    self.error_code[i] = code;
                }
            }
            self.next_action += 1;
        }
    }

    fn apply_commands(&mut self) {
        let now = self.time() + 0.5 * self.step;
        while self.queue_len > 0 && self.queue[self.queue_head].0 < now {
            self.target = self.queue[self.queue_head].1;
            self.queue_head = (self.queue_head + 1) % DELAY_QUEUE;
            self.queue_len -= 1;
        }
    }

    /// Rotates both 3-vector halves of a pattern vector by `r` (`blkdiag(R, R) v`).
    fn rotate(robot: &Robot<N, M>, r: &Matrix3<f64>, v: &SVector<f64, N>) -> SVector<f64, N> {
        let s = robot.embed(v);
        let a = r * Vector3::new(s[0], s[1], s[2]);
        let b = r * Vector3::new(s[3], s[4], s[5]);
        robot.project(&SVector::<f64, 6>::new(a.x, a.y, a.z, b.x, b.y, b.z))
    }

    /// `tdot = M(x)^-1 (W tau + g + w_ext - C t)` at the current state.
    ///
    /// `M(R) = T M_0 T^T` with `T = blkdiag(R, R)` and `M_0` the mass matrix at the
    /// identity orientation (`c = R c_0`, `I_G = R I_0 R^T`, `c^ = R c_0^ R^T` in DESIGN
    /// section 3), so `M^-1 = T M_0^-1 T^T` with `M_0^-1` computed once per payload: this
    /// replaces a 6x6 Cholesky per step by two rotations. The planar projection (rows x, y,
    /// wz) keeps the identity because `Rz` maps those rows onto themselves. Checked against
    /// `Robot::forward_dynamics` in the tests.
    pub fn acceleration(&self) -> SVector<f64, N> {
        let robot = &self.robots[self.active];
        let d = robot.dynamics(&self.pose, &self.twist);
        let rhs = self.cable_wrench + d.gravity + self.external_wrench - d.coriolis;
        let local = Self::rotate(robot, &self.rotation.transpose(), &rhs);
        Self::rotate(robot, &self.rotation, &(self.body_mass_inverse[self.active] * local))
    }

    /// One integration step (see the module docs).
    pub fn step(&mut self) {
        if !self.diverged {
            let acceleration = self.acceleration();
            let twist = self.twist + acceleration * self.step;
            match self.robots[self.active].pose_rate(&self.pose, &twist) {
                Ok(rate) if acceleration.iter().chain(rate.iter()).all(|a| a.is_finite()) => {
                    self.twist = twist;
                    self.pose += rate * self.step;
                }
                _ => self.diverged = true,
            }
        }
        let dv_max = self.acceleration_limit * self.step;
        for i in 0..M {
            let target = if self.axis_state[i].is_enabled() { self.target[i] } else { 0.0 };
            let dv = ((target - self.motor_velocity[i]) * self.lag).clamp(-dv_max, dv_max);
            self.motor_velocity[i] =
                (self.motor_velocity[i] + dv).clamp(-self.speed_limit, self.speed_limit);
            self.motor_angle[i] += self.motor_velocity[i] * self.step;
        }
        self.steps += 1;
        self.apply_actions();
        self.apply_commands();
        self.update_forces();
        if self.time() >= self.pin_next as f64 * self.pin_period - 0.5 * self.step {
            self.sample_pins();
        }
    }

    /// Integrates until the simulated time reaches `time` (to within half a step).
    pub fn advance(&mut self, time: f64) {
        while self.time() < time - 0.5 * self.step {
            self.step();
        }
    }
}

impl<const N: usize, const M: usize> WinchDrives<M> for SimPlant<N, M> {
    fn read_drives(&mut self) -> DriveFeedback<M> {
        let position = SVector::from_fn(|i, _| {
            ((self.motor_angle[i] * self.counts_per_radian).floor() + self.glitch[i] as f64)
                / self.counts_per_radian
        });
        let velocity = if self.velocity_resolution > 0.0 {
            self.motor_velocity
                .map(|v| (v / self.velocity_resolution).round() * self.velocity_resolution)
        } else {
            self.motor_velocity
        };
        DriveFeedback { position, velocity, state: self.axis_state, error_code: self.error_code }
    }

    fn command_velocity(&mut self, velocity: &SVector<f64, M>) {
        // A drive ignores what it cannot execute: non-finite targets become 0.
        let v = velocity.map(|v| if v.is_finite() { v } else { 0.0 });
        if self.actuation_delay <= 0.0 {
            self.target = v;
            return;
        }
        if self.queue_len == DELAY_QUEUE {
            self.target = self.queue[self.queue_head].1;
            self.queue_head = (self.queue_head + 1) % DELAY_QUEUE;
            self.queue_len -= 1;
        }
        let slot = (self.queue_head + self.queue_len) % DELAY_QUEUE;
        self.queue[slot] = (self.time() + self.actuation_delay, v);
        self.queue_len += 1;
    }

    fn enable(&mut self) -> Result<()> {
        // A drive that comes up must not jump to a stale target.
        self.target = SVector::zeros();
        self.queue_len = 0;
        for i in 0..M {
            if self.axis_state[i].is_fault() {
                return Err(HwError::Drive { axis: i, reason: "in fault; reset faults first" });
            }
            for _ in 0..5 {
                if self.axis_state[i].is_enabled() {
                    break;
                }
                self.axis_state[i] = self.axis_state[i]
                    .after_controlword(controlword_towards(self.axis_state[i], true));
            }
            if !self.axis_state[i].is_enabled() {
                return Err(HwError::Drive { axis: i, reason: "did not reach operation enabled" });
            }
        }
        Ok(())
    }

    fn disable(&mut self) {
        for s in &mut self.axis_state {
            *s = s.after_controlword(controlword_towards(*s, false));
        }
    }

    fn fault(&self) -> Option<DriveFault> {
        (0..M)
            .find(|&i| self.axis_state[i].is_fault())
            .map(|axis| DriveFault { axis, code: self.error_code[axis] })
    }

    fn reset_faults(&mut self) {
        for i in 0..M {
            if self.axis_state[i].is_fault() {
                self.axis_state[i] =
                    AxisState::Fault.after_controlword(cdpr_hw::hardware::controlword::FAULT_RESET);
                self.error_code[i] = 0;
            }
        }
    }
}

impl<const N: usize, const M: usize> TensionSensors<M> for SimPlant<N, M> {
    fn read_tensions(&mut self) -> TensionReading<M> {
        self.reading
    }
}

impl<const N: usize, const M: usize> Backend<N, M> for SimPlant<N, M> {
    fn advance_to(&mut self, time: f64) {
        self.advance(time);
    }

    fn ground_truth(&self) -> Option<GroundTruth<N, M>> {
        Some(GroundTruth { pose: self.pose, twist: self.twist, tensions: self.tensions })
    }
}
