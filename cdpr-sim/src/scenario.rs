//! Scenarios: a path, tension limits, payload events and faults, from the built-in
//! experiments of the paper (DESIGN section 8) or from a TOML file.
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
//! kind = "load_pin_lost"       # load_pin_lost | load_pin_stuck | encoder_glitch |
//! time = 20.0                  # cable_slack | drive_fault | controller_stall
//! cable = 3
//! ```

use std::path::Path as FsPath;

use serde::{Deserialize, Serialize};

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

/// An injected fault. Cable and axis numbers count from 1, as in the model files.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// `load_pin_lost`, `load_pin_stuck`, `encoder_glitch`, `cable_slack`,
    /// `drive_fault` or `controller_stall`.
    pub kind: String,
    /// When (s).
    pub time: f64,
    /// Cable or axis number (from 1), for the faults that have one.
    #[serde(default)]
    pub cable: Option<usize>,
    /// Duration (s) of an encoder glitch or a controller stall.
    #[serde(default)]
    pub duration: Option<f64>,
    /// Encoder glitch offset (counts), slipped cable length (m) or drive error code.
    #[serde(default)]
    pub amount: Option<f64>,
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
    /// The pick-and-place of DESIGN section 8, nominal limits [100, 400] N (38 s).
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

    /// Reads a scenario file.
    pub fn load(path: &FsPath) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let s: Scenario = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        s.check().map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(s)
    }

    /// A built-in name or a file path.
    pub fn from_spec(spec: &str) -> Result<Self, String> {
        match Scenario::builtin(spec) {
            Some(s) => Ok(s),
            None if FsPath::new(spec).exists() => Scenario::load(FsPath::new(spec)),
            None => Err(format!(
                "unknown scenario `{spec}`: expected nominal, reduced, payload or a scenario file"
            )),
        }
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

    /// Checks the numbers a run relies on; the message names the field.
    pub fn check(&self) -> Result<(), String> {
        if self.format != SCENARIO_FORMAT {
            return Err(format!("format = {} is not supported (expected 1)", self.format));
        }
        let finite = |v: f64, f: &str| {
            if v.is_finite() { Ok(()) } else { Err(format!("{f} = {v} is not finite")) }
        };
        finite(self.tension_min, "tension_min")?;
        finite(self.tension_max, "tension_max")?;
        if self.tension_min < 0.0 || self.tension_min >= self.tension_max {
            return Err(format!(
                "tension limits [{}, {}] must satisfy 0 <= tension_min < tension_max",
                self.tension_min, self.tension_max
            ));
        }
        for (i, v) in self.start.iter().enumerate() {
            finite(*v, &format!("start[{i}]"))?;
        }
        if self.initial_dwell < 0.0 || !self.initial_dwell.is_finite() {
            return Err(format!("initial_dwell = {} must be >= 0", self.initial_dwell));
        }
        for (k, s) in self.segments.iter().enumerate() {
            if s.to.len() != self.start.len() {
                return Err(format!(
                    "segments[{k}].to has {} values, start has {}",
                    s.to.len(),
                    self.start.len()
                ));
            }
            for (i, v) in s.to.iter().enumerate() {
                finite(*v, &format!("segments[{k}].to[{i}]"))?;
            }
            if !(s.duration > 0.0 && s.duration.is_finite()) {
                return Err(format!("segments[{k}].duration = {} must be > 0", s.duration));
            }
            if !(s.dwell >= 0.0 && s.dwell.is_finite()) {
                return Err(format!("segments[{k}].dwell = {} must be >= 0", s.dwell));
            }
        }
        for (k, p) in self.payloads.iter().enumerate() {
            finite(p.time, &format!("payloads[{k}].time"))?;
            if !(p.mass > 0.0 && p.mass.is_finite()) {
                return Err(format!("payloads[{k}].mass = {} must be > 0", p.mass));
            }
        }
        for (k, f) in self.faults.iter().enumerate() {
            finite(f.time, &format!("faults[{k}].time"))?;
        }
        if let Some(q) = self.quick_end
            && !(q > 0.0 && q.is_finite())
        {
            return Err(format!("quick_end = {q} must be > 0"));
        }
        Ok(())
    }
}
