//! A backend that plays a recorded log, for tests and offline studies.
//!
//! It reads the runner's own CSV ([`cdpr_hw::log`]): at [`Backend::advance_to`]`(t)` it
//! selects the last record at or before `t` and serves its motor positions, velocities and
//! measured tensions (a NaN tension reads as an invalid sensor); the drives are always
//! *operation enabled*. The commands it receives are stored (in a buffer allocated at
//! construction) for comparison with the recorded ones: replaying a log through the same
//! controller and runner settings must reproduce its commands exactly.

use nalgebra::SVector;

use cdpr_model::MotionPattern;

use crate::error::{HwError, LogError, Result, SimError};
use crate::truth::{GroundTruth, TruthSource};
use cdpr_hw::hardware::{
    AxisState, Backend, DriveFault, DriveFeedback, TensionReading, TensionSensors, WinchDrives,
};
use cdpr_hw::log::Record;

/// The largest CSV log [`ReplayBackend::from_csv`] reads (8 GiB; a one-hour run at 1 kHz
/// logs about 6 GB): it is held in memory whole.
pub const MAX_LOG_BYTES: u64 = 8 << 30;
/// One recorded instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplayFrame<const N: usize, const M: usize> {
    /// Time (s).
    pub time: f64,
    /// Motor positions (rad).
    pub motor_positions: SVector<f64, M>,
    /// Motor velocities (rad/s).
    pub motor_velocities: SVector<f64, M>,
    /// Measured tensions (N; NaN = invalid).
    pub measured_tensions: SVector<f64, M>,
    /// The commands recorded at this instant (rad/s).
    pub motor_commands: SVector<f64, M>,
    /// True pose (NaN when unknown).
    pub true_pose: SVector<f64, N>,
    /// True tensions (NaN when unknown).
    pub true_tensions: SVector<f64, M>,
}

/// Plays recorded frames. See the module docs.
#[derive(Debug, Clone)]
pub struct ReplayBackend<const N: usize, const M: usize> {
    frames: Vec<ReplayFrame<N, M>>,
    cursor: usize,
    time: f64,
    commands: Vec<(f64, SVector<f64, M>)>,
    dropped: u64,
}

impl<const N: usize, const M: usize> ReplayBackend<N, M> {
    /// From frames sorted by time (at least one).
    pub fn new(frames: Vec<ReplayFrame<N, M>>) -> Result<Self> {
        if frames.is_empty() {
            return Err(HwError::InvalidSetting {
                field: "replay.frames",
                value: 0.0,
                reason: "need at least one frame",
            }
            .into());
        }
        if let Some(k) = (0..frames.len()).find(|&k| {
            !frames[k].time.is_finite() || (k > 0 && frames[k].time < frames[k - 1].time)
        }) {
            return Err(HwError::InvalidSetting {
                field: "replay.frames.time",
                value: frames[k].time,
                reason: "times must be finite and non-decreasing",
            }
            .into());
        }
        let commands = Vec::with_capacity(frames.len() + 16);
        Ok(ReplayBackend { frames, cursor: 0, time: f64::NEG_INFINITY, commands, dropped: 0 })
    }

    /// From in-memory records (for example a run's summary).
    pub fn from_records(records: &[Record<N, M>]) -> Result<Self> {
        Self::new(
            records
                .iter()
                .map(|r| ReplayFrame {
                    time: r.time,
                    motor_positions: r.motor_positions,
                    motor_velocities: r.motor_velocities,
                    measured_tensions: r.measured_tensions,
                    motor_commands: r.motor_commands,
                    true_pose: r.true_pose,
                    true_tensions: r.true_tensions,
                })
                .collect(),
        )
    }

    /// From a CSV log of the runner for a robot of the given motion pattern. The log is
    /// read whole, so it must be a regular file (a FIFO would block) of at most
    /// [`MAX_LOG_BYTES`].
    pub fn from_csv(path: &std::path::Path, pattern: MotionPattern) -> Result<Self> {
        let name = path.display().to_string();
        let text = cdpr_model::limits::read_input_file(path, MAX_LOG_BYTES)
            .map_err(|source| SimError::LogFile { path: name.clone(), source })?;
        Self::from_csv_str(&text, pattern, &name)
    }

    /// From CSV text; `name` appears in errors.
    pub fn from_csv_str(text: &str, pattern: MotionPattern, name: &str) -> Result<Self> {
        let at =
            |line: usize, reason: LogError| SimError::Log { path: name.to_string(), line, reason };
        let mut lines = text.lines();
        let header: Vec<&str> =
            lines.next().ok_or_else(|| at(1, LogError::Empty))?.split(',').collect();
        let col = |name: &str| -> Result<usize> {
            header.iter().position(|h| *h == name).ok_or_else(|| {
                at(1, LogError::MissingColumn { column: name.to_string(), pattern, cables: M })
            })
        };
        let pose_names = cdpr_hw::log::pose_names(pattern);
        if pose_names.len() != N {
            let coordinates = pose_names.len();
            return Err(at(1, LogError::Pattern { pattern, coordinates, dof: N }));
        }
        let time = col("time")?;
        let group = |prefix: &str| -> Result<[usize; M]> {
            let mut idx = [0; M];
            for (i, slot) in idx.iter_mut().enumerate() {
                *slot = col(&format!("{prefix}_{}", i + 1))?;
            }
            Ok(idx)
        };
        let q = group("q")?;
        let qdot = group("qdot")?;
        let tau = group("tau_meas")?;
        let cmd = group("qdot_cmd")?;
        let tau_true = group("tau_true")?;
        let mut xt = [0; N];
        for (k, slot) in xt.iter_mut().enumerate() {
            *slot = col(&format!("xt_{}", pose_names[k]))?;
        }
        let mut frames = Vec::new();
        for (k, line) in lines.enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let fields: Vec<&str> = line.split(',').collect();
            let lineno = k + 2;
            if fields.len() != header.len() {
                let reason = LogError::FieldCount { found: fields.len(), expected: header.len() };
                return Err(at(lineno, reason));
            }
            let num = |i: usize| -> Result<f64> {
                fields[i].parse::<f64>().map_err(|_| {
                    let column = header[i].to_string();
                    at(lineno, LogError::NotANumber { column, text: fields[i].to_string() })
                })
            };
            let vec = |idx: &[usize; M]| -> Result<SVector<f64, M>> {
                let mut v = SVector::zeros();
                for i in 0..M {
                    v[i] = num(idx[i])?;
                }
                Ok(v)
            };
            let mut pose = SVector::zeros();
            for i in 0..N {
                pose[i] = num(xt[i])?;
            }
            frames.push(ReplayFrame {
                time: num(time)?,
                motor_positions: vec(&q)?,
                motor_velocities: vec(&qdot)?,
                measured_tensions: vec(&tau)?,
                motor_commands: vec(&cmd)?,
                true_pose: pose,
                true_tensions: vec(&tau_true)?,
            });
        }
        Self::new(frames)
    }

    /// The recorded frames.
    pub fn frames(&self) -> &[ReplayFrame<N, M>] {
        &self.frames
    }

    /// The commands received so far, with the time of the frame they were sent at.
    pub fn commands(&self) -> &[(f64, SVector<f64, M>)] {
        &self.commands
    }

    /// Commands not stored because the buffer was full.
    pub fn dropped_commands(&self) -> u64 {
        self.dropped
    }

    fn frame(&self) -> &ReplayFrame<N, M> {
        &self.frames[self.cursor]
    }
}

impl<const N: usize, const M: usize> WinchDrives<M> for ReplayBackend<N, M> {
    fn read_drives(&mut self) -> DriveFeedback<M> {
        let f = self.frame();
        DriveFeedback {
            position: f.motor_positions,
            velocity: f.motor_velocities,
            state: [AxisState::OperationEnabled; M],
            error_code: [0; M],
        }
    }
    fn command_velocity(&mut self, velocity: &SVector<f64, M>) {
        if self.commands.len() < self.commands.capacity() {
            self.commands.push((self.frame().time, *velocity));
        } else {
            self.dropped += 1;
        }
    }
    fn enable(&mut self) -> cdpr_hw::Result<()> {
        Ok(())
    }
    fn disable(&mut self) {}
    fn fault(&self) -> Option<DriveFault> {
        None
    }
    fn reset_faults(&mut self) {}
}

impl<const N: usize, const M: usize> TensionSensors<M> for ReplayBackend<N, M> {
    fn read_tensions(&mut self) -> TensionReading<M> {
        let f = self.frame();
        TensionReading {
            tensions: f.measured_tensions,
            valid: core::array::from_fn(|i| f.measured_tensions[i].is_finite()),
            sequence: self.cursor as u64 + 1,
        }
    }
}

impl<const N: usize, const M: usize> Backend<N, M> for ReplayBackend<N, M> {
    fn advance_to(&mut self, time: f64) {
        if time < self.time {
            self.cursor = 0;
        }
        self.time = time;
        let eps = 1e-9 * (1.0 + time.abs());
        while self.cursor + 1 < self.frames.len() && self.frames[self.cursor + 1].time <= time + eps
        {
            self.cursor += 1;
        }
    }
}

impl<const N: usize, const M: usize> TruthSource<N, M> for ReplayBackend<N, M> {
    /// The recorded true pose and tensions, when the record has them.
    fn ground_truth(&self) -> Option<GroundTruth<N, M>> {
        let f = self.frame();
        f.true_pose.iter().all(|v| v.is_finite()).then(|| GroundTruth {
            pose: f.true_pose,
            twist: SVector::repeat(f64::NAN),
            tensions: f.true_tensions,
        })
    }
}
