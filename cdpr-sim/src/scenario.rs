//! Scenarios: a path, tension limits, payload events and faults, from the built-in
//! experiments of the paper ([the experiments](https://github.com/cdpr-rs/cdpr/blob/main/docs/experiments.md)) or from a TOML file.
//!
//! ```toml
//! format = 1
//! name = "my-path"
//! tension_min = 100.0          # N, every cable; optional: the model's limits when absent
//! tension_max = 400.0          # optional, as tension_min
//! start = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]   # pose vector of the robot's motion pattern
//! initial_dwell = 2.0          # s at the start pose
//! quick_end = 10.0             # optional: where `--quick` stops (s)
//!
//! [[segments]]                 # quintic moves, zero velocity and acceleration at the ends
//! to = [-1.5, 0.0, 1.5, 0.0, 0.0, 0.0]
//! duration = 6.0
//! dwell = 2.0                  # optional hold after the move (s)
//!
//! [[payloads]]                 # added to the plant only, not to the controller's model
//! time = 7.0
//! mass = 11.5
//! com = [0.0, 0.0, 0.0]        # optional, platform frame (m)
//! inertia = [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]]   # optional (kg m^2)
//!
//! [[faults]]                   # optional; cable and axis numbers count from 1
//! kind = "load_pin_lost"       # the pin of `cable` reports no valid value from `time` on
//! time = 20.0
//! cable = 3
//!
//! [[faults]]
//! kind = "encoder_glitch"      # the encoder of `axis` reads `counts` high for `duration`
//! time = 21.0
//! axis = 4
//! duration = 0.05              # optional, 0.1 s
//! counts = 500                 # optional, 1000 (1 to 2^31 - 1)
//!
//! [[faults]]
//! kind = "drive_fault"         # the drive of `axis` faults with error `code`
//! time = 25.0
//! axis = 6
//! code = 0x2310                # optional, 0x7500
//! ```
//!
//! The fault kinds and their fields (`time` in seconds from the start, always required):
//!
//! | `kind` | fields | defaults |
//! |---|---|---|
//! | `load_pin_lost` | `cable` | |
//! | `load_pin_stuck` | `cable` | |
//! | `encoder_glitch` | `axis`, `duration` (s), `counts` | 0.1 s, 1000 counts |
//! | `cable_slack` | `cable`, `payout` (m slipped off the drum) | 0.05 m |
//! | `drive_fault` | `axis`, `code` (CiA-402 0x603F, 0 to 0xFFFF) | 0x7500 |
//! | `controller_stall` | `duration` (s) | 0.1 s |
//!
//! Any other field is refused, and so is a value out of its range (a negative time, a
//! cable 0, a code beyond 0xFFFF), with an error naming the field. The `name` becomes
//! part of the runs' file names, so it must be one file-name component (no `/`, `\`,
//! `:` or control characters, not `.` or `..`, at most 100 bytes); and a scenario lasts
//! at most [`MAX_DURATION`] (one hour).

#[cfg(feature = "formats")]
use std::path::Path;
use std::path::PathBuf;

use cdpr_kinematics::KinematicsError;
use serde::{Deserialize, Serialize};

use crate::plant::Fault;

/// The scenario file's schema version.
pub const SCENARIO_FORMAT: u32 = 1;

/// The longest scenario (s): one hour. At the default 1 kHz tick a run of an hour is
/// 3.6 million ticks, some minutes of computing and a CSV log of about 6 GB; anything
/// longer is refused by [`Scenario::check`] before it runs.
pub const MAX_DURATION: f64 = 3600.0;

/// The longest scenario name (bytes); names become file names.
const MAX_NAME_BYTES: usize = 100;

/// Checks that `name` can be used as one file-name component: not empty, at most
/// [`MAX_NAME_BYTES`], no path separator, no control character, not `.` or `..`.
fn check_name(name: &str) -> Result<(), ScenarioError> {
    let reason = if name.is_empty() {
        Some("must not be empty")
    } else if name.len() > MAX_NAME_BYTES {
        Some("must be at most 100 bytes")
    } else if name == "." || name == ".." {
        Some("must not be `.` or `..`")
    } else if name.chars().any(|c| matches!(c, '/' | '\\' | ':') || c.is_control()) {
        Some("must be one file-name component: no `/`, `\\`, `:` or control characters")
    } else {
        None
    };
    match reason {
        Some(reason) => Err(ScenarioError::Name { name: name.to_string(), reason }),
        None => Ok(()),
    }
}

/// One quintic move of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    /// The pose to reach.
    pub to: Vec<f64>,
    /// How long the move takes (s).
    pub duration: f64,
    /// Hold after the move (s).
    #[serde(default)]
    pub dwell: f64,
}

/// A payload added to the plant at `time`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpec {
    /// When (s).
    pub time: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the platform frame (m); the reference point when absent.
    #[serde(default)]
    pub com: Option<[f64; 3]>,
    /// Inertia about its own centre of mass (kg m^2); a point mass when absent.
    #[serde(default)]
    pub inertia: Option<[[f64; 3]; 3]>,
}

/// An injected fault, as written in a scenario file: cable and axis numbers count from 1,
/// as in the model files. See the module docs for the kinds and their defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultSpec {
    /// The load pin of `cable` stops reporting valid values (wire break).
    LoadPinLost {
        /// When (s).
        time: f64,
        /// Cable number (from 1).
        cable: i64,
    },
    /// The load pin of `cable` freezes at its last value.
    LoadPinStuck {
        /// When (s).
        time: f64,
        /// Cable number (from 1).
        cable: i64,
    },
    /// The encoder of `axis` reads `counts` high during `[time, time + duration)`.
    EncoderGlitch {
        /// When (s).
        time: f64,
        /// Axis number (from 1).
        axis: i64,
        /// How long (s); 0.1 s when absent.
        #[serde(default = "default_duration")]
        duration: f64,
        /// The offset (encoder counts, 1 to 2^31 - 1); 1000 when absent.
        #[serde(default = "default_counts")]
        counts: i64,
    },
    /// `payout` metres of `cable` slip off its drum: the cable goes slack.
    CableSlack {
        /// When (s).
        time: f64,
        /// Cable number (from 1).
        cable: i64,
        /// Slipped length (m); 0.05 m when absent.
        #[serde(default = "default_payout")]
        payout: f64,
    },
    /// The drive of `axis` faults with error `code`.
    DriveFault {
        /// When (s).
        time: f64,
        /// Axis number (from 1).
        axis: i64,
        /// CiA-402 error code 0x603F (0 to 0xFFFF); 0x7500 (communication) when absent.
        #[serde(default = "default_code")]
        code: i64,
    },
    /// The outer controller has no result during `[time, time + duration)`.
    ControllerStall {
        /// When (s).
        time: f64,
        /// How long (s); 0.1 s when absent.
        #[serde(default = "default_duration")]
        duration: f64,
    },
}

fn default_duration() -> f64 {
    0.1
}

fn default_counts() -> i64 {
    1000
}

fn default_payout() -> f64 {
    0.05
}

fn default_code() -> i64 {
    0x7500
}

/// The largest encoder glitch of a scenario (counts): far beyond any encoder's
/// resolution, and small enough that no sum of glitches overflows.
const MAX_GLITCH_COUNTS: i64 = i32::MAX as i64;

impl FaultSpec {
    /// When the fault happens (s).
    pub fn time(&self) -> f64 {
        match *self {
            FaultSpec::LoadPinLost { time, .. }
            | FaultSpec::LoadPinStuck { time, .. }
            | FaultSpec::EncoderGlitch { time, .. }
            | FaultSpec::CableSlack { time, .. }
            | FaultSpec::DriveFault { time, .. }
            | FaultSpec::ControllerStall { time, .. } => time,
        }
    }

    /// Checks every field of the `k`-th fault that does not depend on the robot.
    pub fn check(&self, k: usize) -> Result<(), ScenarioError> {
        let field = |name: &str| format!("faults[{k}].{name}");
        at_least_zero(self.time(), || field("time"))?;
        let number = |name: &str, n: i64| {
            if n >= 1 {
                Ok(())
            } else {
                Err(ScenarioError::Integer {
                    field: field(name),
                    value: n,
                    reason: "cables and axes count from 1",
                })
            }
        };
        match *self {
            FaultSpec::LoadPinLost { cable, .. } | FaultSpec::LoadPinStuck { cable, .. } => {
                number("cable", cable)
            }
            FaultSpec::EncoderGlitch { axis, duration, counts, .. } => {
                number("axis", axis)?;
                at_least_zero(duration, || field("duration"))?;
                if !(1..=MAX_GLITCH_COUNTS).contains(&counts) {
                    return Err(ScenarioError::Integer {
                        field: field("counts"),
                        value: counts,
                        reason: "must be between 1 and 2^31 - 1 counts",
                    });
                }
                Ok(())
            }
            FaultSpec::CableSlack { cable, payout, .. } => {
                number("cable", cable)?;
                at_least_zero(payout, || field("payout"))
            }
            FaultSpec::DriveFault { axis, code, .. } => {
                number("axis", axis)?;
                if u16::try_from(code).is_err() {
                    return Err(ScenarioError::Integer {
                        field: field("code"),
                        value: code,
                        reason: "is not a CiA-402 error code (0 to 0xFFFF)",
                    });
                }
                Ok(())
            }
            FaultSpec::ControllerStall { duration, .. } => {
                at_least_zero(duration, || field("duration"))
            }
        }
    }

    /// The plant's fault for the `k`-th fault of a scenario on a robot with `cables`
    /// cables (0-based indices). Fails as [`FaultSpec::check`] does, or naming a cable or
    /// axis the robot does not have.
    pub fn to_fault(&self, k: usize, cables: usize) -> Result<Fault, ScenarioError> {
        self.check(k)?;
        let index = |name: &str, n: i64| match usize::try_from(n) {
            Ok(n) if (1..=cables).contains(&n) => Ok(n - 1),
            _ => Err(ScenarioError::NoSuchCable {
                field: format!("faults[{k}].{name}"),
                value: n,
                cables,
            }),
        };
        // `check` bounded every integer below: the conversions cannot fail.
        Ok(match *self {
            FaultSpec::LoadPinLost { time, cable } => {
                Fault::LoadPinLost { cable: index("cable", cable)?, time }
            }
            FaultSpec::LoadPinStuck { time, cable } => {
                Fault::LoadPinStuck { cable: index("cable", cable)?, time }
            }
            FaultSpec::EncoderGlitch { time, axis, duration, counts } => {
                Fault::EncoderGlitch { axis: index("axis", axis)?, time, duration, counts }
            }
            FaultSpec::CableSlack { time, cable, payout } => {
                Fault::CableSlack { cable: index("cable", cable)?, time, payout }
            }
            FaultSpec::DriveFault { time, axis, code } => Fault::DriveFault {
                axis: index("axis", axis)?,
                time,
                code: u16::try_from(code).unwrap_or(u16::MAX),
            },
            FaultSpec::ControllerStall { time, duration } => {
                Fault::ControllerStall { time, duration }
            }
        })
    }
}

/// `value` must be finite and `>= 0`; the error names `field()`.
fn at_least_zero(value: f64, field: impl FnOnce() -> String) -> Result<(), ScenarioError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::Value { field: field(), value, reason: "must be finite and >= 0" })
    }
}

/// Why a scenario could not be read or used. Each names the field (or the file) at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("scenario {}: cannot be read", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a scenario in TOML (a syntax error, a missing or unknown field, a
    /// value of the wrong type).
    #[cfg(feature = "formats")]
    #[error("scenario {}", .path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// What the parser says, with the line.
        #[source]
        source: toml::de::Error,
    },
    /// The file parses, but a value is out of its range.
    #[error("scenario {}", .path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        #[source]
        source: Box<ScenarioError>,
    },
    /// Neither a built-in scenario nor a file.
    #[error(
        "unknown scenario `{spec}`: expected nominal, reduced, payload, demo or a scenario file"
    )]
    Unknown {
        /// What was asked for.
        spec: String,
    },
    /// A schema version this build does not read.
    #[error("format = {found} is not supported (expected {SCENARIO_FORMAT})")]
    Format {
        /// The version in the file.
        found: u32,
    },
    /// A number out of its range.
    #[error("{field} = {value}: {reason}")]
    Value {
        /// The field, with its index (`segments[2].duration`).
        field: String,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// An integer out of its range.
    #[error("{field} = {value}: {reason}")]
    Integer {
        /// The field, with its index (`faults[0].code`).
        field: String,
        /// Its value.
        value: i64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// A cable or axis the robot does not have.
    #[error("{field} = {value} is not in 1..={cables}")]
    NoSuchCable {
        /// The field, with its index (`faults[1].cable`).
        field: String,
        /// Its value.
        value: i64,
        /// The robot's cables.
        cables: usize,
    },
    /// `0 <= tension_min < tension_max` does not hold.
    #[error("tension limits [{min}, {max}] must satisfy 0 <= tension_min < tension_max")]
    TensionLimits {
        /// `tension_min`.
        min: f64,
        /// `tension_max`.
        max: f64,
    },
    /// A pose with the wrong number of values.
    #[error("{field} has {found} values, {of} has {expected}")]
    Length {
        /// The field (`segments[0].to`).
        field: String,
        /// Its number of values.
        found: usize,
        /// What it must match (`start`, `the robot's pose`).
        of: &'static str,
        /// The number of values of that.
        expected: usize,
    },
    /// A name that cannot be a file name: the runs' files are named after it.
    #[error("name = {name:?}: {reason}")]
    Name {
        /// The name.
        name: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A scenario longer than [`MAX_DURATION`], or whose duration overflows.
    #[error(
        "the scenario lasts {duration:e} s (initial_dwell and the segments' durations and dwells), more than the limit of {MAX_DURATION} s"
    )]
    TooLong {
        /// The total duration (s), possibly infinite.
        duration: f64,
    },
    /// No demo scenario for the robot ([`crate::demo`]).
    #[error("no demo scenario for {robot}: {reason}")]
    Demo {
        /// The robot's name.
        robot: String,
        /// Why (the model, or what the pose search found).
        reason: String,
    },
    /// `demo` asked for without a robot ([`Scenario::from_spec`] instead of
    /// [`Scenario::from_spec_for`]).
    #[error("the demo scenario is chosen for a robot: use Scenario::from_spec_for(spec, model)")]
    DemoNeedsRobot,
    /// The path of the segments could not be built.
    #[error("segments: the path cannot be built")]
    Path(#[source] KinematicsError),
}

/// Where the tension limits of a run come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitsSource {
    /// Each cable's own limits, from the robot's model (the scenario gives none).
    Model,
    /// The scenario's `tension_min` and `tension_max` (a limit it does not give stays
    /// the model's).
    Scenario,
}

impl LimitsSource {
    /// `model` or `scenario`, as in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            LimitsSource::Model => "model",
            LimitsSource::Scenario => "scenario",
        }
    }
}

/// A complete scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Schema version, 1.
    pub format: u32,
    /// Name, used in file names and the summary.
    pub name: String,
    /// Minimum tension of every cable (N); `None` keeps each cable's own, from the model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tension_min: Option<f64>,
    /// Maximum tension of every cable (N); `None` keeps each cable's own, from the model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tension_max: Option<f64>,
    /// Start pose (the robot starts at rest in static equilibrium there).
    pub start: Vec<f64>,
    /// Hold at the start (s).
    #[serde(default)]
    pub initial_dwell: f64,
    /// The moves.
    #[serde(default)]
    pub segments: Vec<Segment>,
    /// Payloads added to the plant.
    #[serde(default)]
    pub payloads: Vec<PayloadSpec>,
    /// Injected faults.
    #[serde(default)]
    pub faults: Vec<FaultSpec>,
    /// Where a `--quick` run stops (s); the first segment and its dwell when absent.
    #[serde(default)]
    pub quick_end: Option<f64>,
}

fn pose6(x: f64, z: f64) -> Vec<f64> {
    vec![x, 0.0, z, 0.0, 0.0, 0.0]
}

fn seg(to: Vec<f64>, duration: f64, dwell: f64) -> Segment {
    Segment { to, duration, dwell }
}

impl Scenario {
    /// The [pick-and-place](https://github.com/cdpr-rs/cdpr/blob/main/docs/experiments.md#pick-and-place-path), nominal limits [100, 400] N (38 s).
    pub fn nominal() -> Self {
        Scenario {
            format: SCENARIO_FORMAT,
            name: "nominal".into(),
            tension_min: Some(100.0),
            tension_max: Some(400.0),
            start: pose6(0.0, 1.0),
            initial_dwell: 2.0,
            segments: vec![
                seg(pose6(-1.5, 1.5), 6.0, 2.0),
                seg(pose6(-1.5, 0.9), 4.0, 2.0),
                seg(pose6(-1.5, 1.5), 4.0, 2.0),
                seg(pose6(1.5, 1.5), 8.0, 2.0),
                seg(pose6(1.5, 0.9), 4.0, 2.0),
            ],
            payloads: vec![],
            faults: vec![],
            // P1 -> P2 and its dwell: the climb that leaves the 260 N workspace.
            quick_end: Some(10.0),
        }
    }

    /// The same path with the maximum tension cut to 260 N.
    pub fn reduced() -> Self {
        Scenario { name: "reduced".into(), tension_max: Some(260.0), ..Scenario::nominal() }
    }

    /// The payload robustness test: vertical motion at (0, 0), 11.5 kg added at 7 s.
    pub fn payload() -> Self {
        Scenario {
            format: SCENARIO_FORMAT,
            name: "payload".into(),
            tension_min: Some(100.0),
            tension_max: Some(400.0),
            start: pose6(0.0, 1.2),
            initial_dwell: 2.0,
            segments: vec![seg(pose6(0.0, 0.8), 5.0, 4.0), seg(pose6(0.0, 1.2), 5.0, 2.0)],
            payloads: vec![PayloadSpec { time: 7.0, mass: 11.5, com: None, inertia: None }],
            faults: vec![],
            // Through the payload step, the dwell after it and the start of the climb.
            quick_end: Some(13.0),
        }
    }

    /// A built-in scenario by name: `nominal`, `reduced` or `payload`.
    pub fn builtin(name: &str) -> Option<Self> {
        match name {
            "nominal" => Some(Scenario::nominal()),
            "reduced" => Some(Scenario::reduced()),
            "payload" => Some(Scenario::payload()),
            _ => None,
        }
    }

    /// Reads and checks a scenario file (feature `formats`).
    #[cfg(feature = "formats")]
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        // Not a FIFO (which would block), not more than the limit of every input file.
        let text = cdpr_model::limits::read_input_file(path, cdpr_model::limits::MAX_INPUT_BYTES)
            .map_err(|source| ScenarioError::Read { path: path.to_path_buf(), source })?;
        Scenario::from_toml_str(&text, path)
    }

    /// Reads and checks the text of a scenario file; `path` names it in errors (feature
    /// `formats`).
    #[cfg(feature = "formats")]
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        let s: Scenario = toml::from_str(text)
            .map_err(|source| ScenarioError::Syntax { path: path.to_path_buf(), source })?;
        s.check().map_err(|e| ScenarioError::Invalid {
            path: path.to_path_buf(),
            source: Box::new(e),
        })?;
        Ok(s)
    }

    /// The [demo scenario](crate::demo) of `model`: a slow move out and back between two
    /// poses chosen inside its static workspace, with the model's own tension limits.
    ///
    /// # Errors
    /// As [`crate::demo::demo_scenario`].
    pub fn demo(model: &cdpr_model::RobotModel) -> Result<Self, ScenarioError> {
        crate::demo::demo_scenario(model)
    }

    /// [`Scenario::from_spec`], and `demo` for [`Scenario::demo`] of `model`.
    ///
    /// # Errors
    /// As [`Scenario::from_spec`] and [`Scenario::demo`].
    pub fn from_spec_for(
        spec: &str,
        model: &cdpr_model::RobotModel,
    ) -> Result<Self, ScenarioError> {
        if spec == crate::demo::DEMO_NAME {
            return Scenario::demo(model);
        }
        Scenario::from_spec(spec)
    }

    /// A built-in name or a file path (files with the feature `formats` only); `demo`
    /// needs the robot ([`Scenario::from_spec_for`]).
    pub fn from_spec(spec: &str) -> Result<Self, ScenarioError> {
        match Scenario::builtin(spec) {
            Some(s) => Ok(s),
            None if spec == crate::demo::DEMO_NAME => Err(ScenarioError::DemoNeedsRobot),
            #[cfg(feature = "formats")]
            None if Path::new(spec).exists() => Scenario::load(Path::new(spec)),
            None => Err(ScenarioError::Unknown { spec: spec.to_string() }),
        }
    }

    /// Where a run's tension limits come from: [`LimitsSource::Model`] when the scenario
    /// gives neither `tension_min` nor `tension_max`.
    pub fn limits_source(&self) -> LimitsSource {
        if self.tension_min.is_none() && self.tension_max.is_none() {
            LimitsSource::Model
        } else {
            LimitsSource::Scenario
        }
    }

    /// Sets the scenario's tension limits on `model` (a limit the scenario does not give
    /// stays the cable's own) and says where they came from.
    ///
    /// # Errors
    /// [`ScenarioError::TensionLimits`] when a cable's resulting limits do not satisfy
    /// `0 <= tension_min < tension_max` (a scenario's `tension_min` above a cable's own
    /// maximum, for example).
    pub fn apply_tension_limits(
        &self,
        model: &mut cdpr_model::RobotModel,
    ) -> Result<LimitsSource, ScenarioError> {
        match (self.tension_min, self.tension_max) {
            (None, None) => {}
            (Some(min), Some(max)) => model.set_tension_limits(min, max),
            (min, max) => {
                for cable in &mut model.cables {
                    let (lo, hi) =
                        (min.unwrap_or(cable.tension_min), max.unwrap_or(cable.tension_max));
                    if !(0.0 <= lo && lo < hi) {
                        return Err(ScenarioError::TensionLimits { min: lo, max: hi });
                    }
                    (cable.tension_min, cable.tension_max) = (lo, hi);
                }
                if max.is_some() {
                    model.defaulted.retain(|&f| f != cdpr_model::DefaultedField::TensionMax);
                }
            }
        }
        Ok(self.limits_source())
    }

    /// The plant's faults of the scenario on a robot with `cables` cables.
    pub fn plant_faults(&self, cables: usize) -> Result<Vec<Fault>, ScenarioError> {
        self.faults.iter().enumerate().map(|(k, f)| f.to_fault(k, cables)).collect()
    }

    /// The full duration (s).
    pub fn duration(&self) -> f64 {
        self.initial_dwell + self.segments.iter().map(|s| s.duration + s.dwell).sum::<f64>()
    }

    /// The simulated duration of a run, quick or not.
    pub fn run_duration(&self, quick: bool) -> f64 {
        if !quick {
            return self.duration();
        }
        let first = self.segments.first().map_or(0.0, |s| s.duration + s.dwell);
        self.quick_end.unwrap_or(self.initial_dwell + first).min(self.duration())
    }

    /// Checks the numbers a run relies on; the error names the field.
    pub fn check(&self) -> Result<(), ScenarioError> {
        if self.format != SCENARIO_FORMAT {
            return Err(ScenarioError::Format { found: self.format });
        }
        check_name(&self.name)?;
        let finite = |v: f64, field: &dyn Fn() -> String| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(ScenarioError::Value { field: field(), value: v, reason: "must be finite" })
            }
        };
        if let Some(min) = self.tension_min {
            finite(min, &|| "tension_min".into())?;
            at_least_zero(min, || "tension_min".into())?;
        }
        if let Some(max) = self.tension_max {
            finite(max, &|| "tension_max".into())?;
        }
        if let (Some(min), Some(max)) = (self.tension_min, self.tension_max)
            && min >= max
        {
            return Err(ScenarioError::TensionLimits { min, max });
        }
        for (i, v) in self.start.iter().enumerate() {
            finite(*v, &|| format!("start[{i}]"))?;
        }
        at_least_zero(self.initial_dwell, || "initial_dwell".into())?;
        for (k, s) in self.segments.iter().enumerate() {
            if s.to.len() != self.start.len() {
                return Err(ScenarioError::Length {
                    field: format!("segments[{k}].to"),
                    found: s.to.len(),
                    of: "start",
                    expected: self.start.len(),
                });
            }
            for (i, v) in s.to.iter().enumerate() {
                finite(*v, &|| format!("segments[{k}].to[{i}]"))?;
            }
            if !(s.duration > 0.0 && s.duration.is_finite()) {
                return Err(ScenarioError::Value {
                    field: format!("segments[{k}].duration"),
                    value: s.duration,
                    reason: "must be finite and > 0",
                });
            }
            at_least_zero(s.dwell, || format!("segments[{k}].dwell"))?;
        }
        // Each part is finite, but their sum can still overflow.
        let duration = self.duration();
        if duration.is_nan() || duration > MAX_DURATION {
            return Err(ScenarioError::TooLong { duration });
        }
        for (k, p) in self.payloads.iter().enumerate() {
            finite(p.time, &|| format!("payloads[{k}].time"))?;
            if !(p.mass > 0.0 && p.mass.is_finite()) {
                return Err(ScenarioError::Value {
                    field: format!("payloads[{k}].mass"),
                    value: p.mass,
                    reason: "must be finite and > 0",
                });
            }
        }
        for (k, f) in self.faults.iter().enumerate() {
            f.check(k)?;
        }
        if let Some(q) = self.quick_end
            && !(q > 0.0 && q.is_finite())
        {
            return Err(ScenarioError::Value {
                field: "quick_end".into(),
                value: q,
                reason: "must be finite and > 0",
            });
        }
        Ok(())
    }
}
