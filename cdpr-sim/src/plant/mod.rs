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
//! The platform starts at rest at [`PlantSettings::start_pose`] in static equilibrium: the
//! tensions of [`PlantSettings::start_tensions`] (by default a tension distribution at the
//! start pose) hold gravity, and each `l0_i` is set to `l_i / (1 + tau_i / EA)` so that
//! the elastic cables carry exactly those tensions. Motor angles start at 0.

mod body;
mod cables;
pub mod drives;
pub mod events;
pub mod sensors;

pub use drives::MotorSettings;
pub use events::{Fault, Payload, PlantEvent};
pub use sensors::{EncoderSettings, LoadPinSettings};

use cdpr_hw::error::{finite, positive};
use cdpr_hw::hardware::{
    Backend, DriveFault, DriveFeedback, TensionReading, TensionSensors, WinchDrives,
};
use cdpr_kinematics::equilibrium::equilibrium_tensions;
use cdpr_model::{Robot, RobotModel};
use nalgebra::{SMatrix, SVector};

use crate::error::{HwError, Result, SimError};
use crate::truth::{GroundTruth, TruthSource};
use body::Body;
use cables::Cables;
use drives::Drives;
use events::{Action, Schedule};
use sensors::{Encoders, LoadPins};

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
    /// Integration step (s), default 1e-4.
    pub step: f64,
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
    /// Defaults for `model` starting at `start_pose`: 0.1 ms step, 1 ms actuation delay,
    /// the default motor, load pins and encoders, no events or faults, seed 1.
    pub fn new(model: RobotModel, start_pose: SVector<f64, N>) -> Self {
        PlantSettings {
            model,
            step: 1e-4,
            start_pose,
            start_tensions: None,
            motor: MotorSettings::default(),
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
    /// Sets the integration step (s).
    pub fn step(mut self, step: f64) -> Self {
        self.step = step;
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
}

impl<const N: usize, const M: usize> SimPlant<N, M> {
    /// Builds the plant at rest in static equilibrium at the start pose. Fails naming the
    /// setting at fault, or when the start pose cannot be held within the tension limits.
    pub fn new(settings: &PlantSettings<N, M>) -> Result<Self> {
        let robot = Robot::<N, M>::new(settings.model.clone())?;
        let step = positive("plant.step", settings.step)?;
        let winch = &robot.model().winch;
        let quick_stop =
            cdpr_hw::safe_stop::drive_quick_stop_deceleration(&robot, &settings.start_pose);
        let drives = Drives::new(
            &settings.motor,
            settings.actuation_delay,
            step,
            winch.motor_speed_limit,
            quick_stop,
        )?;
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
        let cables = Cables::new(
            free_length_ref,
            winch.drum_radius / winch.gear_ratio,
            axial_stiffness,
            cable.damping,
        );
        let (robots, schedule) = Schedule::new(&robot, &settings.events, &settings.faults)?;
        let body = Body::new(robots, x0)?;
        let mut plant = SimPlant { body, cables, drives, pins, encoders, schedule, step, steps: 0 };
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

    /// Whether the integration produced a non-finite state or a singular mass matrix
    /// (the state is then frozen).
    pub fn diverged(&self) -> bool {
        self.body.diverged()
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
        let robot = self.robot();
        let w = robot.wrench_matrix(&self.body.pose);
        let k = SVector::<f64, M>::from_fn(|i, _| {
            if self.cables.lengths[i] > self.free_length(i) {
                self.cables.axial_stiffness / self.free_length(i)
            } else {
                0.0
            }
        });
        let stiffness: SMatrix<f64, N, N> =
            w * SMatrix::<f64, M, M>::from_diagonal(&k) * w.transpose();
        let mass = robot.mass_matrix(&self.body.pose);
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
    pub fn step(&mut self) {
        self.body.step(self.step, &self.cables.wrench);
        self.drives.step(self.step);
        self.steps += 1;
        self.apply_actions();
        self.drives.apply_due(self.time() + 0.5 * self.step);
        self.update_forces();
        if self.pins.due(self.time(), self.step) {
            self.pins.sample(&self.cables.tensions);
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
}
