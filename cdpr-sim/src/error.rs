//! The crate's error type.

use cdpr_kinematics::KinematicsError;
use cdpr_kinematics::tension::TdStatus;
use cdpr_model::ModelError;

pub use cdpr_hw::HwError;

/// Why a simulation could not be set up or run, or a recorded log not be read.
///
/// Settings of the plant and of the runner fail as [`SimError::Hw`] with
/// [`HwError::InvalidSetting`] naming the field and value (the same checks as on a
/// machine).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A setting, the start of the run or its log failed as it would on a machine.
    #[error(transparent)]
    Hw(#[from] HwError),
    /// The plant's robot model is invalid or does not fit the fixed sizes.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The tension distribution at the start pose rejected its input.
    #[error("start pose: no tension distribution")]
    StartTensions(#[source] KinematicsError),
    /// No tensions within the limits hold the start pose.
    #[error(
        "start pose is not statically feasible: no tensions within the limits balance the wrench (tension distribution: {}, residual {residual:.3e})",
        .status.as_str()
    )]
    InfeasibleStart {
        /// How the tension distribution ended.
        status: TdStatus,
        /// Its equilibrium residual `|W tau + w|` (N, N m).
        residual: f64,
    },
    /// A recorded log could not be read.
    #[error("log {path}:{line}: {reason}")]
    Log {
        /// The file (or the name given to the text).
        path: String,
        /// 1-based line.
        line: usize,
        /// What is wrong there.
        reason: LogError,
    },
    /// A scenario could not be read or does not fit the robot.
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    /// The controller's settings were refused.
    #[error(transparent)]
    Controller(#[from] cdpr_mpc::SettingsError),
    /// The output directory could not be created.
    #[error("output directory {}", .path.display())]
    OutputDir {
        /// The directory.
        path: std::path::PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The simulated plant diverged (a non-finite state, a tension beyond the physical
    /// bound, or a state stiffer than its step can integrate): the run stops there.
    #[error("the simulated plant stopped: {divergence}{}", TripNote(.trip))]
    Diverged {
        /// Where and how.
        divergence: Divergence,
        /// The supervisor's trip before it, if any (then the safe state diverged).
        trip: Option<cdpr_hw::Trip>,
    },
    /// The user's integration step is above the integrator's stability bound at the
    /// start pose ([`stable_step_bound`](crate::plant::stable_step_bound)).
    #[error(
        "{field} = {value:e} s is above the stability bound {bound:e} s of the integrator at the start pose (stiffest mode {omega:.4e} rad/s); leave it unset to derive the step from the robot"
    )]
    StepAboveStabilityBound {
        /// The setting (`plant.step`).
        field: &'static str,
        /// The step asked for (s).
        value: f64,
        /// The stability bound (s).
        bound: f64,
        /// The stiffest mode at the start pose (rad/s).
        omega: f64,
    },
    /// The step the robot needs is absurdly small: the run would take too long to finish.
    #[error(
        "the integration step this robot needs, {step:e} s (stiffest mode {omega:.4e} rad/s at the start pose), is below the limit {limit:e} s (more than 1e4 sub-steps per 1 ms tick)"
    )]
    StepTooSmall {
        /// The step derived from the stability bound (s).
        step: f64,
        /// The smallest step accepted ([`MIN_STEP`](crate::plant::MIN_STEP), s).
        limit: f64,
        /// The stiffest mode at the start pose (rad/s).
        omega: f64,
    },
    /// A recorded log could not be read from disk.
    #[error("log {path}: cannot be read")]
    LogFile {
        /// The file.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

/// Where and how the simulated plant diverged.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Divergence {
    /// Simulated time of the state at fault (s).
    pub time: f64,
    /// The quantity at fault.
    pub quantity: DivergedQuantity,
    /// Its value.
    pub value: f64,
    /// The bound it broke (infinite for a value that is merely not finite).
    pub bound: f64,
}

/// The quantity that diverged. Cable indices count from 0 here and from 1 in the message
/// (as in the model files).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum DivergedQuantity {
    /// A cable's tension (N).
    Tension {
        /// The cable, from 0.
        cable: usize,
    },
    /// A cable's length (m), not finite.
    Length {
        /// The cable, from 0.
        cable: usize,
    },
    /// A coordinate of the platform's acceleration, not finite.
    Acceleration {
        /// The coordinate, from 0.
        coordinate: usize,
    },
    /// A coordinate of the pose rate, not finite.
    PoseRate {
        /// The coordinate, from 0.
        coordinate: usize,
    },
    /// The orientation reached the Euler-angle singularity (`cos beta = 0`; the value is
    /// `beta`, rad).
    EulerSingularity,
    /// The integration step (s), above the stability bound at the current state.
    Step,
}

impl core::fmt::Display for Divergence {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let (t, v, b) = (self.time, self.value, self.bound);
        match self.quantity {
            DivergedQuantity::Tension { cable } if v.is_finite() => write!(
                f,
                "at t = {t:.6} s the tension of cable {} is {v:.4e} N, beyond the physical bound {b:.4e} N (10 times the largest tension limit of the model)",
                cable + 1
            ),
            DivergedQuantity::Tension { cable } => {
                write!(f, "at t = {t:.6} s the tension of cable {} is {v}, not finite", cable + 1)
            }
            DivergedQuantity::Length { cable } => {
                write!(f, "at t = {t:.6} s the length of cable {} is {v}, not finite", cable + 1)
            }
            DivergedQuantity::Acceleration { coordinate } => write!(
                f,
                "at t = {t:.6} s the platform's acceleration[{coordinate}] is {v}, not finite"
            ),
            DivergedQuantity::PoseRate { coordinate } => {
                write!(f, "at t = {t:.6} s the pose rate[{coordinate}] is {v}, not finite")
            }
            DivergedQuantity::EulerSingularity => write!(
                f,
                "at t = {t:.6} s the orientation reached the Euler-angle singularity (beta = {v} rad)"
            ),
            DivergedQuantity::Step => write!(
                f,
                "at t = {t:.6} s the integration step {v:e} s is above the stability bound {b:e} s of the current state (the cables got shorter and stiffer than the step was sized for); set plant.step below it"
            ),
        }
    }
}

/// The note on the trip before a divergence, for the message.
struct TripNote<'a>(&'a Option<cdpr_hw::Trip>);

impl core::fmt::Display for TripNote<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.0 {
            Some(trip) => write!(
                f,
                " (after the supervisor tripped at t = {:.3} s on {})",
                trip.time,
                trip.reason.name()
            ),
            None => Ok(()),
        }
    }
}

/// What is wrong in a line of a recorded log.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LogError {
    /// The file has no header.
    #[error("empty file")]
    Empty,
    /// A column the replay needs is missing.
    #[error("missing column `{column}` (expected a {pattern} log with {cables} cables)")]
    MissingColumn {
        /// The column.
        column: String,
        /// The motion pattern asked for.
        pattern: cdpr_model::MotionPattern,
        /// The cables asked for.
        cables: usize,
    },
    /// The motion pattern asked for does not have the robot's degrees of freedom.
    #[error("motion pattern {pattern} has {coordinates} coordinates, not {dof}")]
    Pattern {
        /// The motion pattern asked for.
        pattern: cdpr_model::MotionPattern,
        /// Its coordinates.
        coordinates: usize,
        /// The robot's degrees of freedom.
        dof: usize,
    },
    /// A row has not as many fields as the header.
    #[error("{found} fields, header has {expected}")]
    FieldCount {
        /// Fields in the row.
        found: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// A field is not a number.
    #[error("`{column}` = `{text}` is not a number")]
    NotANumber {
        /// The column.
        column: String,
        /// The field's text.
        text: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T, E = SimError> = core::result::Result<T, E>;
