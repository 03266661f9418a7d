//! The simulated plant: rigid platform, elastic unilateral cables, velocity-controlled
//! winches, load pins and encoders, with events and fault injection.
//!
//! [`SimPlant`] composes parts that are each tested alone: the platform (`body`: state,
//! payload robots, integrator step), the cables (`cables`: tension law, free lengths,
//! payout), the drives ([`drives`]: velocity loops, delay queue, CiA-402 states), the
//! sensors ([`sensors`]: load pins, encoders) and the schedule of events and faults
//! ([`events`]).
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
//!   [`MotorSettings::time_constant`], an acceleration limit and the speed limit; commands take
//!   effect after [`PlantSettings::actuation_delay`] (one EtherCAT cycle by default). An axis
//!   that is not *operation enabled* brakes to rest at the acceleration limit.
//! - **Load pins**: sampled at their own rate, true tension plus a per-pin bias plus seeded
//!   Gaussian noise, held between samples.
//! - **Encoders**: motor angle quantised to [`EncoderSettings::counts_per_revolution`]
//!   (floor, as an incremental count), velocity rounded to its resolution.
//!
//! # Integrator
//!
//! Semi-implicit (symplectic) Euler at a fixed step: the twist is updated with the
//! acceleration at the current state, then the pose with the new twist
//! (`x += h T(psi)^-1 t_new`), the motor velocity with the lag, then the motor angle with the
//! new velocity. Why: it costs one force evaluation per step (RK4 costs four, and the
//! closed loop must simulate 38 s at 10 kHz in well under a second); being symplectic, it
//! keeps the energy of the conservative cable-platform oscillation bounded (error O(h), no
//! drift) where explicit Euler would pump energy in.
//!
//! # Step and stability
//!
//! The step comes from the robot. With the cable damping evaluated explicitly, the scheme
//! is stable on a mode of angular frequency `omega` and damping rate `gamma` for
//! `h < 2 / (gamma / 2 + sqrt(omega^2 + gamma^2 / 4))` ([`stable_step_bound`]; `2 / omega`
//! undamped). The cable damping `D / l0_i` is proportional to the stiffness `EA / l0_i`, so
//! `gamma = (D / EA) omega^2` and the stiffest mode sets the bound: `omega_max^2` is the
//! largest eigenvalue of `M^-1 W diag(EA / l0_i) W^T`. [`SimPlant::new`] evaluates it at
//! the start pose with every cable counted taut, and takes [`STEP_SAFETY_FACTOR`] (1/2)
//! times the bound, at most [`MAX_STEP`] (0.1 ms). A user step ([`PlantSettings::step`])
//! above the bound is refused ([`SimError::StepAboveStabilityBound`]); a needed step below
//! [`MIN_STEP`] too ([`SimError::StepTooSmall`]: more than 1e4 sub-steps per 1 ms tick).
//!
//! The cables shorten as the platform moves, so the bound moves too. Rather than a
//! shortest cable length fixed beforehand (the model does not say how close to an anchor a
//! run goes, and a floor of a few millimetres would make every robot crawl), each
//! [`SimPlant::advance`] (one per tick of a run) re-evaluates the bound at the current
//! state, allocation-free (a trace bound first, the eigenvalues by Jacobi rotations only
//! when that is not enough), and stops the plant with a [`Divergence`] of the step when the
//! step is above it. The factor 1/2 leaves room for a cable to shorten to about half its
//! start length first. HRPCable's bound is 2.9 ms at (0, 0, 1) m (`omega_max = 452 rad/s`)
//! and 2.6 ms at the pose of the statically feasible region with the shortest cable
//! (479 rad/s, 1.78 m at (-2, 0.75, 0.9) m, [`SimPlant::stiffest_mode`]), far above 0.1 ms:
//! its step is the cap and its runs are those of the former fixed step. On a 1 m frame with
//! a 0.3 kg, 5 cm platform on 6 mm steel ropes the damping term binds
//! (`omega_max = 1.42e4 rad/s`, bound 5.0 us) and the step is 2.5 us; at 0.1 ms that robot
//! diverged within 0.5 ms.
//!
//! # Divergence
//!
//! After each step the plant checks its state: a non-finite acceleration, pose rate or
//! cable length, the Euler-angle singularity, or a tension beyond [`TENSION_BOUND_FACTOR`]
//! (10) times the largest tension limit of the model records a [`Divergence`] (time,
//! quantity, value, bound) and freezes the plant there.
//! [`crate::run_with_truth`] and [`crate::simulate()`] end the run with
//! [`SimError::Diverged`], so that a run never reports the figures of a plant that blew up.
//!
//! # Start
//!
//! The platform starts at rest at [`PlantSettings::start_pose`] in static equilibrium: the
//! tensions of [`PlantSettings::start_tensions`] (by default a tension distribution at the
//! start pose) hold gravity, and each `l0_i` is set to `l_i / (1 + tau_i / EA)` so that
//! the elastic cables carry exactly those tensions. Motor angles start at 0.

mod body;
mod cables;
pub mod drives;
pub mod events;
pub mod sensors;
mod stability;

pub use drives::MotorSettings;
pub use events::{Fault, Payload, PlantEvent};
pub use sensors::{EncoderSettings, LoadPinSettings};
pub use stability::{
    MAX_STEP, MIN_STEP, STEP_SAFETY_FACTOR, TENSION_BOUND_FACTOR, stable_step_bound,
};

use cdpr_hw::error::{finite, non_negative, positive};
use cdpr_hw::hardware::{
    Backend, DriveFault, DriveFeedback, TensionReading, TensionSensors, WinchDrives,
};
use cdpr_kinematics::equilibrium::equilibrium_tensions;
use cdpr_model::{Robot, RobotModel};
use nalgebra::SVector;

use crate::error::{DivergedQuantity, Divergence, HwError, Result, SimError};
use crate::truth::{GroundTruth, TruthSource};
use body::Body;
use cables::Cables;
use drives::Drives;
use events::{Action, Schedule};
use sensors::{Encoders, LoadPins};
use stability::stiffest_mode_squared;

/// Everything that defines a simulated plant.
///
/// ```
/// use cdpr_sim::{Fault, MotorSettings, PlantSettings};
/// use nalgebra::SVector;
///
/// let start = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
/// let plant = PlantSettings::<6, 8>::new(cdpr_model::presets::hrpcable(), start)
///     .seed(42)
///     .motor(MotorSettings::default().time_constant(1e-3))
///     .fault(Fault::LoadPinLost { cable: 2, time: 1.5 });
/// assert_eq!((plant.seed, plant.faults.len()), (42, 1));
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PlantSettings<const N: usize, const M: usize> {
    /// The plant's own robot model (the truth; the controller may use another).
    pub model: RobotModel,
    /// The user's integration step (s); `None` (the default) derives it from the robot:
    /// [`STEP_SAFETY_FACTOR`] times the stability bound at the start pose, at most
    /// [`MAX_STEP`] ([`SimPlant::new`]).
    pub step: Option<f64>,
    /// Whether [`SimPlant::new`] refuses a user step above the stability bound and the
    /// plant stops when the state outgrows its step (default true; false only for studies
    /// of the integrator itself, see [`PlantSettings::unchecked_step`]).
    pub check_step: bool,
    /// Start pose, at rest.
    pub start_pose: SVector<f64, N>,
    /// Start tensions (must balance gravity at the start pose); `None` computes a tension
    /// distribution ([`resting_tensions`]).
    pub start_tensions: Option<SVector<f64, M>>,
    /// The drives' velocity loops.
    pub motor: MotorSettings,
    /// The load pins.
    pub load_pins: LoadPinSettings<M>,
    /// The encoders.
    pub encoder: EncoderSettings,
    /// Delay between a velocity command and its effect (s), default 1e-3.
    pub actuation_delay: f64,
    /// Payloads and external wrenches.
    pub events: Vec<PlantEvent<N>>,
    /// Injected faults.
    pub faults: Vec<Fault>,
    /// Seed of the load pins' noise.
    pub seed: u64,
}

impl<const N: usize, const M: usize> PlantSettings<N, M> {
    /// Defaults for `model` starting at `start_pose`: the step from the robot, 1 ms actuation
    /// delay, the default motor with the model's acceleration limit
    /// (`Winch::motor_acceleration_limit`), the default load pins and encoders, no events or
    /// faults, seed 1.
    pub fn new(model: RobotModel, start_pose: SVector<f64, N>) -> Self {
        let acceleration_limit = model.winch.motor_acceleration_limit;
        PlantSettings {
            model,
            step: None,
            check_step: true,
            start_pose,
            start_tensions: None,
            // The model's motor limit (a file's, or the documented default); the rotor's
            // inertia needs no term here: a velocity-controlled drive follows its command
            // whatever the cable pulls (the lag and the acceleration limit model its loop).
            motor: MotorSettings::default().acceleration_limit(acceleration_limit),
            load_pins: LoadPinSettings::default(),
            encoder: EncoderSettings::default(),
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
    /// Sets the integration step (s), instead of the one derived from the robot.
    /// [`SimPlant::new`] refuses it above the stability bound.
    pub fn step(mut self, step: f64) -> Self {
        self.step = Some(step);
        self
    }
    /// Sets the integration step (s) without the stability checks: neither
    /// [`SimPlant::new`] nor the run compare it with the bound, so that a study of the
    /// integrator can run it beyond. The divergence checks stay: a run that blows up still
    /// stops with [`SimError::Diverged`].
    pub fn unchecked_step(mut self, step: f64) -> Self {
        self.step = Some(step);
        self.check_step = false;
        self
    }
    /// Sets the start tensions (they must balance gravity at the start pose).
    pub fn start_tensions(mut self, tensions: SVector<f64, M>) -> Self {
        self.start_tensions = Some(tensions);
        self
    }
    /// Sets the drives' velocity loops.
    pub fn motor(mut self, motor: MotorSettings) -> Self {
        self.motor = motor;
        self
    }
    /// Sets the load pins.
    pub fn load_pins(mut self, load_pins: LoadPinSettings<M>) -> Self {
        self.load_pins = load_pins;
        self
    }
    /// Sets the encoders.
    pub fn encoder(mut self, encoder: EncoderSettings) -> Self {
        self.encoder = encoder;
        self
    }
    /// Sets the delay between a velocity command and its effect (s).
    pub fn actuation_delay(mut self, delay: f64) -> Self {
        self.actuation_delay = delay;
        self
    }
    /// Adds a payload or an external wrench.
    pub fn event(mut self, event: PlantEvent<N>) -> Self {
        self.events.push(event);
        self
    }
    /// Adds a fault.
    pub fn fault(mut self, fault: Fault) -> Self {
        self.faults.push(fault);
        self
    }
    /// Sets the seed of the load pins' noise.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
}

/// The tensions that hold `pose` against gravity at rest: the tension distribution of
/// [`equilibrium_tensions`], or the error the plant reports when there are none.
pub fn resting_tensions<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
) -> Result<SVector<f64, M>> {
    let r =
        equilibrium_tensions(robot, pose, &SVector::zeros()).map_err(SimError::StartTensions)?;
    if !r.feasible {
        return Err(SimError::InfeasibleStart { status: r.status, residual: r.residual });
    }
    Ok(r.tensions)
}

/// The simulated robot. Implements [`WinchDrives`], [`TensionSensors`], [`Backend`] and
/// [`TruthSource`].
#[derive(Debug, Clone)]
pub struct SimPlant<const N: usize, const M: usize> {
    body: Body<N, M>,
    cables: Cables<N, M>,
    drives: Drives<M>,
    pins: LoadPins<M>,
    encoders: Encoders<M>,
    schedule: Schedule<N>,
    step: f64,
    steps: u64,
    /// Whether the run checks the step against the bound at each [`SimPlant::advance`].
    check_step: bool,
    /// `beta = D / EA` (s): a mode's damping rate is `beta omega^2` (see `stability`).
    damping_time: f64,
    /// [`TENSION_BOUND_FACTOR`] times the largest tension limit (N).
    tension_bound: f64,
    /// The first divergence; the state is frozen from then on.
    divergence: Option<Divergence>,
}

impl<const N: usize, const M: usize> SimPlant<N, M> {
    /// Builds the plant at rest in static equilibrium at the start pose. Fails naming the
    /// setting at fault, or when the start pose cannot be held within the tension limits.
    ///
    /// The integration step: the user's ([`PlantSettings::step`]), refused with
    /// [`SimError::StepAboveStabilityBound`] above the stability bound at the start pose;
    /// or, by default, [`STEP_SAFETY_FACTOR`] times that bound, at most [`MAX_STEP`],
    /// refused with [`SimError::StepTooSmall`] below [`MIN_STEP`]. The bound is
    /// [`stable_step_bound`] of the stiffest mode at the start pose, every cable counted
    /// taut (a slack cable may tighten within a step), with the damping rate of that mode
    /// (see [`SimPlant::stability_bound`]).
    pub fn new(settings: &PlantSettings<N, M>) -> Result<Self> {
        let robot = Robot::<N, M>::new(settings.model.clone())?;
        if let Some(step) = settings.step {
            positive("plant.step", step)?;
        }
        let winch = &robot.model().winch;
        let pins = LoadPins::new(&settings.load_pins, settings.seed)?;
        let encoders = Encoders::new(&settings.encoder)?;
        let cable = &robot.model().cable_properties;
        let axial_stiffness =
            positive("model.cable_properties.axial_stiffness", cable.axial_stiffness)?;
        finite("plant.start_pose", settings.start_pose.iter())?;
        let x0 = settings.start_pose;
        let tau0 = match settings.start_tensions {
            Some(t) => {
                let residual = (robot.wrench_matrix(&x0) * t + robot.gravity_wrench(&x0)).norm();
                if residual.is_nan()
                    || residual > 1e-6 * (1.0 + t.norm())
                    || t.iter().any(|v| v.is_nan() || *v <= 0.0)
                {
                    return Err(HwError::InvalidSetting {
                        field: "plant.start_tensions",
                        value: residual,
                        reason: "must be positive and balance gravity at the start pose (W tau + g = 0)",
                    }
                    .into());
                }
                t
            }
            None => resting_tensions(&robot, &x0)?,
        };
        // Free lengths that make the elastic cables carry exactly the start tensions.
        let lengths = robot.lengths(&x0);
        let free_length_ref =
            SVector::from_fn(|i, _| lengths[i] / (1.0 + tau0[i] / axial_stiffness));
        let damping_time =
            non_negative("model.cable_properties.damping", cable.damping)? / axial_stiffness;
        let cables = Cables::new(
            free_length_ref,
            winch.drum_radius / winch.gear_ratio,
            axial_stiffness,
            cable.damping,
        );
        let (robots, schedule) = Schedule::new(&robot, &settings.events, &settings.faults)?;
        let body = Body::new(robots, x0)?;
        let stiffness = SVector::from_fn(|i, _| axial_stiffness / free_length_ref[i]);
        let omega_squared = stiffest_mode_squared(&robot, &x0, &stiffness, None);
        let bound = stable_step_bound(omega_squared, damping_time * omega_squared);
        if bound.is_nan() {
            // The mass matrix at the start pose is not positive definite.
            return Err(
                cdpr_model::ModelError::new(cdpr_model::ErrorKind::SingularMassMatrix).into()
            );
        }
        let omega = omega_squared.sqrt();
        let step = match settings.step {
            Some(step) if settings.check_step && step > bound => {
                return Err(SimError::StepAboveStabilityBound {
                    field: "plant.step",
                    value: step,
                    bound,
                    omega,
                });
            }
            Some(step) => step,
            None => {
                let step = (STEP_SAFETY_FACTOR * bound).min(MAX_STEP);
                if step < MIN_STEP {
                    return Err(SimError::StepTooSmall { step, limit: MIN_STEP, omega });
                }
                step
            }
        };
        let quick_stop =
            cdpr_hw::safe_stop::drive_quick_stop_deceleration(&robot, &settings.start_pose);
        let drives = Drives::new(
            &settings.motor,
            settings.actuation_delay,
            step,
            winch.motor_speed_limit,
            quick_stop,
        )?;
        let tension_bound = TENSION_BOUND_FACTOR * robot.tension_max().max();
        let mut plant = SimPlant {
            body,
            cables,
            drives,
            pins,
            encoders,
            schedule,
            step,
            steps: 0,
            check_step: settings.check_step,
            damping_time,
            tension_bound,
            divergence: None,
        };
        plant.apply_actions();
        plant.update_forces();
        plant.pins.sample(&plant.cables.tensions);
        Ok(plant)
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
        self.body.robot()
    }

    /// The true pose.
    pub fn pose(&self) -> &SVector<f64, N> {
        &self.body.pose
    }

    /// The true twist.
    pub fn twist(&self) -> &SVector<f64, N> {
        &self.body.twist
    }

    /// The true cable tensions (N) at the current state.
    pub fn tensions(&self) -> &SVector<f64, M> {
        &self.cables.tensions
    }

    /// The true cable lengths (m).
    pub fn lengths(&self) -> &SVector<f64, M> {
        &self.cables.lengths
    }

    /// The true motor angles (rad).
    pub fn motor_angles(&self) -> &SVector<f64, M> {
        &self.drives.angle
    }

    /// The true motor velocities (rad/s).
    pub fn motor_velocities(&self) -> &SVector<f64, M> {
        &self.drives.velocity
    }

    /// The free (unstretched) cable lengths `l0` (m).
    pub fn free_lengths(&self) -> SVector<f64, M> {
        SVector::from_fn(|i, _| self.free_length(i))
    }

    fn free_length(&self, i: usize) -> f64 {
        self.cables.free_length(i, self.drives.angle[i])
    }

    /// Whether the plant diverged ([`SimPlant::divergence`]; the state is then frozen).
    pub fn diverged(&self) -> bool {
        self.divergence.is_some()
    }

    /// The first divergence: a non-finite state, a tension beyond the physical bound
    /// ([`TENSION_BOUND_FACTOR`] times the largest tension limit), or (with the step
    /// checked) a state whose stability bound fell below the step. The plant stops there:
    /// time no longer advances and the state stays the one that failed the check (for a
    /// non-finite acceleration or pose rate, the last finite one).
    pub fn divergence(&self) -> Option<Divergence> {
        self.divergence
    }

    /// The physical bound on the tensions (N): [`TENSION_BOUND_FACTOR`] times the largest
    /// tension limit of the model.
    pub fn tension_bound(&self) -> f64 {
        self.tension_bound
    }

    /// Overrides the platform state, for tests and studies (forces are recomputed).
    pub fn set_state(&mut self, pose: SVector<f64, N>, twist: SVector<f64, N>) {
        self.body.pose = pose;
        self.body.twist = twist;
        self.update_forces();
    }

    /// Total mechanical energy: kinetic `1/2 t^T M t`, elastic `sum 1/2 k_i (l_i - l0_i)^2`
    /// over taut cables, and gravitational `-m g0 . p_com` (J).
    pub fn energy(&self) -> f64 {
        let robot = self.robot();
        let d = robot.dynamics(&self.body.pose, &self.body.twist);
        let kinetic = 0.5 * self.body.twist.dot(&(d.mass * self.body.twist));
        let mut elastic = 0.0;
        for i in 0..M {
            let l0 = self.free_length(i);
            let s = self.cables.lengths[i] - l0;
            if s > 0.0 {
                elastic += 0.5 * self.cables.axial_stiffness / l0 * s * s;
            }
        }
        let frame = robot.frame(&self.body.pose);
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
        let k = SVector::<f64, M>::from_fn(|i, _| {
            if self.cables.lengths[i] > self.free_length(i) {
                self.cables.axial_stiffness / self.free_length(i)
            } else {
                0.0
            }
        });
        stiffest_mode_squared(self.robot(), &self.body.pose, &k, None).sqrt()
    }

    /// The integrator's stability bound at the current state (s): [`stable_step_bound`]
    /// of the stiffest mode with every cable counted taut at its current free length (a
    /// slack cable may tighten within a step) and that mode's damping rate
    /// `(D / EA) omega^2` (the cable damping is stiffness-proportional; see the module
    /// docs). NaN when the mass matrix is not positive definite.
    pub fn stability_bound(&self) -> f64 {
        self.bound_at_current_state(None)
    }

    /// The bound at the current state; with `quick`, the cheap upper bound of the mode
    /// (the trace) is taken when it already shows the step stable (allocation-free).
    fn bound_at_current_state(&self, quick: Option<f64>) -> f64 {
        let k =
            SVector::<f64, M>::from_fn(|i, _| self.cables.axial_stiffness / self.free_length(i));
        let quick = quick.map(|step| (step, self.damping_time));
        let omega_squared = stiffest_mode_squared(self.robot(), &self.body.pose, &k, quick);
        stable_step_bound(omega_squared, self.damping_time * omega_squared)
    }

    /// The first tension beyond the physical bound or non-finite, or length not finite.
    fn check_cables(&self) -> Option<Divergence> {
        let time = self.time();
        for i in 0..M {
            let length = self.cables.lengths[i];
            if !length.is_finite() {
                let quantity = DivergedQuantity::Length { cable: i };
                return Some(Divergence { time, quantity, value: length, bound: f64::INFINITY });
            }
            let tension = self.cables.tensions[i];
            if tension.is_nan() || tension > self.tension_bound {
                let quantity = DivergedQuantity::Tension { cable: i };
                return Some(Divergence {
                    time,
                    quantity,
                    value: tension,
                    bound: self.tension_bound,
                });
            }
        }
        None
    }

    /// Lengths, tensions and the cable wrench at the current state.
    fn update_forces(&mut self) {
        let frame = self.body.robot().frame(&self.body.pose);
        self.body.rotation = frame.rotation;
        self.cables.update(
            self.body.robot(),
            &frame.position,
            &frame.rotation,
            &self.body.twist,
            &self.drives.angle,
            &self.drives.velocity,
        );
    }

    /// Applies the scheduled actions due by now (half a step early, against rounding).
    fn apply_actions(&mut self) {
        let now = self.time() + 0.5 * self.step;
        while let Some(action) = self.schedule.due(now) {
            match action {
                Action::Carry(k) => self.body.carry(k),
                Action::Push(w) => self.body.external_wrench += w,
                Action::PinLost(i) => self.pins.lose(i),
                Action::PinStuck(i) => self.pins.stick(i),
                Action::Glitch(i, c) => self.encoders.glitch(i, c),
                Action::Slip(i, p) => self.cables.slip(i, p),
                Action::DriveFault(i, code) => self.drives.fault_axis(i, code),
            }
        }
    }

    /// `tdot = M(x)^-1 (W tau + g + w_ext - C t)` at the current state (the platform's
    /// acceleration under the cables' wrench; see the body's notes on `M^-1`).
    pub fn acceleration(&self) -> SVector<f64, N> {
        self.body.acceleration(&self.cables.wrench)
    }

    /// One integration step (see the module docs): the platform, then the motors, then the
    /// actions and commands due, the forces at the new state and the load pins' sample if
    /// one is due.
    ///
    /// Then the checks: a non-finite state or a tension beyond [`SimPlant::tension_bound`]
    /// records the [`SimPlant::divergence`] and freezes the plant (a step of a diverged
    /// plant does nothing).
    pub fn step(&mut self) {
        if self.divergence.is_some() {
            return;
        }
        if let Some((quantity, value)) = self.body.step(self.step, &self.cables.wrench) {
            let time = (self.steps + 1) as f64 * self.step;
            self.divergence = Some(Divergence { time, quantity, value, bound: f64::INFINITY });
            return;
        }
        self.drives.step(self.step);
        self.steps += 1;
        self.apply_actions();
        self.drives.apply_due(self.time() + 0.5 * self.step);
        self.update_forces();
        if let Some(divergence) = self.check_cables() {
            self.divergence = Some(divergence);
            return;
        }
        if self.pins.due(self.time(), self.step) {
            self.pins.sample(&self.cables.tensions);
        }
    }

    /// Integrates until the simulated time reaches `time` (to within half a step), or
    /// until the plant diverges. With the step checked, first compares the step with the
    /// stability bound of the current state ([`SimPlant::stability_bound`], once per call:
    /// once per tick of a run) and stops with a divergence when it is above: the cables got
    /// stiffer than the step was sized for.
    pub fn advance(&mut self, time: f64) {
        if self.divergence.is_some() || self.time() >= time - 0.5 * self.step {
            return;
        }
        if self.check_step {
            let bound = self.bound_at_current_state(Some(self.step));
            if bound.is_nan() || self.step > bound {
                let quantity = DivergedQuantity::Step;
                let (time, value) = (self.time(), self.step);
                self.divergence = Some(Divergence { time, quantity, value, bound });
                return;
            }
        }
        while self.divergence.is_none() && self.time() < time - 0.5 * self.step {
            self.step();
        }
    }
}

impl<const N: usize, const M: usize> WinchDrives<M> for SimPlant<N, M> {
    fn read_drives(&mut self) -> DriveFeedback<M> {
        let (position, velocity) = self.encoders.read(&self.drives.angle, &self.drives.velocity);
        DriveFeedback {
            position,
            velocity,
            state: self.drives.state,
            error_code: self.drives.error_code,
        }
    }

    fn command_velocity(&mut self, velocity: &SVector<f64, M>) {
        self.drives.command(self.time(), velocity);
    }

    fn enable(&mut self) -> cdpr_hw::Result<()> {
        self.drives.enable()
    }

    fn disable(&mut self) {
        self.drives.disable()
    }

    fn fault(&self) -> Option<DriveFault> {
        self.drives.fault()
    }

    fn reset_faults(&mut self) {
        self.drives.reset_faults()
    }
}

impl<const N: usize, const M: usize> TensionSensors<M> for SimPlant<N, M> {
    fn read_tensions(&mut self) -> TensionReading<M> {
        self.pins.reading()
    }
}

impl<const N: usize, const M: usize> Backend<N, M> for SimPlant<N, M> {
    fn advance_to(&mut self, time: f64) {
        self.advance(time);
    }
}

impl<const N: usize, const M: usize> TruthSource<N, M> for SimPlant<N, M> {
    fn ground_truth(&self) -> Option<GroundTruth<N, M>> {
        Some(GroundTruth {
            pose: self.body.pose,
            twist: self.body.twist,
            tensions: self.cables.tensions,
        })
    }

    fn divergence(&self) -> Option<Divergence> {
        self.divergence
    }
}
