//! Scenarios: a path, tension limits, payload events and faults, from the built-in
//! experiments of the paper ([the experiments](https://github.com/cdpr-rs/cdpr/blob/main/docs/experiments.md)) or from a TOML file.
//!
//! ```toml
//! format = 1
//! name = "my-path"
//! tension_min = 100.0          # N, every cable
//! tension_max = 400.0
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
//! cable 0, a code beyond 0xFFFF), with an error naming the field.

#[cfg(feature = "formats")]
use std::path::Path;
use std::path::PathBuf;

use cdpr_kinematics::KinematicsError;
use serde::{Deserialize, Serialize};

use crate::plant::Fault;

/// The scenario file's schema version.
pub const SCENARIO_FORMAT: u32 = 1;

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
    #[error("unknown scenario `{spec}`: expected nominal, reduced, payload or a scenario file")]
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
    /// The path of the segments could not be built.
    #[error("segments: the path cannot be built")]
    Path(#[source] KinematicsError),
}

/// A complete scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Schema version, 1.
    pub format: u32,
    /// Name, used in file names and the summary.
    pub name: String,
    /// Minimum tension of every cable (N).
    pub tension_min: f64,
    /// Maximum tension of every cable (N).
    pub tension_max: f64,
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
            tension_min: 100.0,
            tension_max: 400.0,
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
        Scenario { name: "reduced".into(), tension_max: 260.0, ..Scenario::nominal() }
    }

    /// The payload robustness test: vertical motion at (0, 0), 11.5 kg added at 7 s.
    pub fn payload() -> Self {
        Scenario {
            format: SCENARIO_FORMAT,
            name: "payload".into(),
            tension_min: 100.0,
            tension_max: 400.0,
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
        let text = std::fs::read_to_string(path)
            .map_err(|source| ScenarioError::Read { path: path.to_path_buf(), source })?;
        let s: Scenario = toml::from_str(&text)
            .map_err(|source| ScenarioError::Syntax { path: path.to_path_buf(), source })?;
        s.check().map_err(|e| ScenarioError::Invalid {
            path: path.to_path_buf(),
            source: Box::new(e),
        })?;
        Ok(s)
    }

    /// A built-in name or a file path (files with the feature `formats` only).
    pub fn from_spec(spec: &str) -> Result<Self, ScenarioError> {
        match Scenario::builtin(spec) {
            Some(s) => Ok(s),
            #[cfg(feature = "formats")]
            None if Path::new(spec).exists() => Scenario::load(Path::new(spec)),
            None => Err(ScenarioError::Unknown { spec: spec.to_string() }),
        }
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
        let finite = |v: f64, field: &dyn Fn() -> String| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(ScenarioError::Value { field: field(), value: v, reason: "must be finite" })
            }
        };
        finite(self.tension_min, &|| "tension_min".into())?;
        finite(self.tension_max, &|| "tension_max".into())?;
        if self.tension_min < 0.0 || self.tension_min >= self.tension_max {
            return Err(ScenarioError::TensionLimits {
                min: self.tension_min,
                max: self.tension_max,
            });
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
