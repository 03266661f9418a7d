//! Per-tick records and their CSV log.
//!
//! A [`Record`] is `Copy` and fixed-size. [`CsvLog`] writes one CSV row per record,
//! formatting floats with `zmij` (shortest round-trip, into a stack buffer) and the rest
//! with `write!`, so that a row allocates nothing. The floats round-trip exactly, which the
//! replay backend of `cdpr-sim` relies on. During a run the rows are written on a writer
//! thread, off the loop ([`CsvObserver`](crate::CsvObserver)), into a `BufWriter` of
//! [`CSV_BUFFER`] bytes.
//!
//! Columns (cables and axes counted from 1, pose and twist components named after the
//! motion pattern, e.g. `px py pz alpha beta gamma` and `vx vy vz wx wy wz` for spatial):
//!
//! | column | meaning |
//! |---|---|
//! | `time` | run time (s) |
//! | `xd_*`, `xe_*`, `xt_*` | desired, estimated and true pose (true: NaN when unknown) |
//! | `te_*` | estimated twist |
//! | `tau_cmd_i` | the controller's tension (before the supervisor's clamp) (N) |
//! | `tau_d_i` | the tension set-point applied to the tension loop (N) |
//! | `tau_meas_i`, `tau_true_i` | measured and true tension (N) |
//! | `q_i`, `qdot_i` | motor position (rad) and velocity (rad/s) as read from the drives |
//! | `qdot_cmd_i` | motor velocity command sent (rad/s) |
//! | `mpc_update` | 1 when the controller ran this tick |
//! | `qp_iterations`, `qp_status` | of the last controller step |
//! | `controller_time_us` | compute time of the last controller step (us) |
//! | `fk_iterations`, `fk_residual` | of this tick's forward kinematics |
//! | `err_pos`, `err_rot` | true against desired: translation (m), orientation angle (rad) |
//! | `err_pos_est`, `err_rot_est` | the same for the estimated pose |
//! | `supervisor` | `running`, or the trip reason ([`TripReason::name`]) |

use std::fmt::Write as _;
use std::io::Write;

use cdpr_kinematics::control::SolveStatus;
use cdpr_model::MotionPattern;
use nalgebra::SVector;

use crate::error::Result;
use crate::supervisor::TripReason;

/// Size of the CSV writer's buffer (bytes).
pub const CSV_BUFFER: usize = 1 << 20;

/// Everything logged at one tick of the tension loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record<const N: usize, const M: usize> {
    /// Run time (s).
    pub time: f64,
    /// Desired pose.
    pub desired_pose: SVector<f64, N>,
    /// Estimated pose (FK from the encoders).
    pub estimated_pose: SVector<f64, N>,
    /// True pose (NaN when the backend does not know it).
    pub true_pose: SVector<f64, N>,
    /// Estimated twist.
    pub estimated_twist: SVector<f64, N>,
    /// The controller's last tensions, before the supervisor's clamp (N).
    pub commanded_tensions: SVector<f64, M>,
    /// The tension set-point applied to the tension loop (N).
    pub desired_tensions: SVector<f64, M>,
    /// Measured tensions (N).
    pub measured_tensions: SVector<f64, M>,
    /// True tensions (NaN when unknown) (N).
    pub true_tensions: SVector<f64, M>,
    /// Motor positions read from the drives (rad).
    pub motor_positions: SVector<f64, M>,
    /// Motor velocities read from the drives (rad/s).
    pub motor_velocities: SVector<f64, M>,
    /// Motor velocity commands sent (rad/s).
    pub motor_commands: SVector<f64, M>,
    /// Whether the controller ran at this tick.
    pub controller_update: bool,
    /// QP iterations of the last controller step.
    pub qp_iterations: usize,
    /// Status of the last controller step (`None` before the first).
    pub qp_status: Option<SolveStatus>,
    /// Compute time of the last controller step (s).
    pub controller_time: f64,
    /// FK iterations at this tick.
    pub fk_iterations: usize,
    /// FK length residual at this tick (m).
    pub fk_residual: f64,
    /// Translation error true against desired (m; NaN without ground truth).
    pub translation_error: f64,
    /// Orientation error true against desired (rad; NaN without ground truth).
    pub orientation_error: f64,
    /// Translation error estimated against desired (m).
    pub estimated_translation_error: f64,
    /// Orientation error estimated against desired (rad).
    pub estimated_orientation_error: f64,
    /// The supervisor's trip, if tripped.
    pub trip: Option<TripReason>,
}

/// `optimal`, `max_iterations`, `infeasible`, `na` (no optimisation) or `none` (no step yet).
pub fn status_name(status: Option<SolveStatus>) -> &'static str {
    match status {
        Some(SolveStatus::Optimal) => "optimal",
        Some(SolveStatus::MaxIterations) => "max_iterations",
        Some(SolveStatus::Infeasible) => "infeasible",
        Some(SolveStatus::NotApplicable) => "na",
        None => "none",
    }
}

/// The names of the pose components of a motion pattern.
pub fn pose_names(pattern: MotionPattern) -> &'static [&'static str] {
    match pattern {
        MotionPattern::Spatial => &["px", "py", "pz", "alpha", "beta", "gamma"],
        MotionPattern::Translational => &["px", "py", "pz"],
        MotionPattern::Planar => &["px", "py", "theta"],
    }
}

/// The names of the twist components of a motion pattern.
pub fn twist_names(pattern: MotionPattern) -> &'static [&'static str] {
    match pattern {
        MotionPattern::Spatial => &["vx", "vy", "vz", "wx", "wy", "wz"],
        MotionPattern::Translational => &["vx", "vy", "vz"],
        MotionPattern::Planar => &["vx", "vy", "wz"],
    }
}

/// The CSV header line (without the newline) for `m` cables.
pub fn csv_header(pattern: MotionPattern, m: usize) -> String {
    let mut h = String::from("time");
    for prefix in ["xd", "xe", "xt"] {
        for n in pose_names(pattern) {
            let _ = write!(h, ",{prefix}_{n}");
        }
    }
    for n in twist_names(pattern) {
        let _ = write!(h, ",te_{n}");
    }
    for prefix in ["tau_cmd", "tau_d", "tau_meas", "tau_true", "q", "qdot", "qdot_cmd"] {
        for i in 1..=m {
            let _ = write!(h, ",{prefix}_{i}");
        }
    }
    h.push_str(",mpc_update,qp_iterations,qp_status,controller_time_us,fk_iterations,fk_residual,err_pos,err_rot,err_pos_est,err_rot_est,supervisor");
    h
}

/// A CSV log writer that does not allocate per row.
pub struct CsvLog<W: Write> {
    out: W,
    rows: u64,
    float: zmij::Buffer,
}

impl<W: Write> core::fmt::Debug for CsvLog<W> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("CsvLog").field("rows", &self.rows).finish_non_exhaustive()
    }
}

impl CsvLog<std::io::BufWriter<std::fs::File>> {
    /// Creates (truncates) `path`, its parent directories, and writes the header.
    pub fn create(path: &std::path::Path, pattern: MotionPattern, cables: usize) -> Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let file = std::fs::File::create(path)?;
        CsvLog::new(std::io::BufWriter::with_capacity(CSV_BUFFER, file), pattern, cables)
    }
}

impl<W: Write> CsvLog<W> {
    /// A log on `out`; writes the header.
    pub fn new(mut out: W, pattern: MotionPattern, cables: usize) -> Result<Self> {
        writeln!(out, "{}", csv_header(pattern, cables))?;
        Ok(CsvLog { out, rows: 0, float: zmij::Buffer::new() })
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Appends one row.
    pub fn write<const N: usize, const M: usize>(
        &mut self,
        r: &Record<N, M>,
    ) -> std::io::Result<()> {
        let o = &mut self.out;
        let fb = &mut self.float;
        o.write_all(fb.format(r.time).as_bytes())?;
        for v in [&r.desired_pose, &r.estimated_pose, &r.true_pose, &r.estimated_twist] {
            for x in v.iter() {
                o.write_all(b",")?;
                o.write_all(fb.format(*x).as_bytes())?;
            }
        }
        for v in [
            &r.commanded_tensions,
            &r.desired_tensions,
            &r.measured_tensions,
            &r.true_tensions,
            &r.motor_positions,
            &r.motor_velocities,
            &r.motor_commands,
        ] {
            for x in v.iter() {
                o.write_all(b",")?;
                o.write_all(fb.format(*x).as_bytes())?;
            }
        }
        writeln!(
            o,
            ",{},{},{},{},{},{},{},{},{},{},{}",
            r.controller_update as u8,
            r.qp_iterations,
            status_name(r.qp_status),
            r.controller_time * 1e6,
            r.fk_iterations,
            r.fk_residual,
            r.translation_error,
            r.orientation_error,
            r.estimated_translation_error,
            r.estimated_orientation_error,
            r.trip.map_or("running", |t| t.name())
        )?;
        self.rows += 1;
        Ok(())
    }

    /// Flushes and returns the writer.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_has_one_name_per_row_field() {
        let h = csv_header(MotionPattern::Spatial, 8);
        let names: Vec<&str> = h.split(',').collect();
        // time + 3 poses + twist + 7 cable groups + 11 scalars
        assert_eq!(names.len(), 1 + 4 * 6 + 7 * 8 + 11);
        let mut sorted = names.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len(), "duplicate column names");
        let r = Record::<6, 8> {
            time: 0.25,
            desired_pose: SVector::repeat(1.0),
            estimated_pose: SVector::repeat(2.0),
            true_pose: SVector::repeat(f64::NAN),
            estimated_twist: SVector::zeros(),
            commanded_tensions: SVector::repeat(150.0),
            desired_tensions: SVector::repeat(150.0),
            measured_tensions: SVector::repeat(149.5),
            true_tensions: SVector::repeat(150.1),
            motor_positions: SVector::repeat(0.1),
            motor_velocities: SVector::repeat(-0.2),
            motor_commands: SVector::repeat(0.3),
            controller_update: true,
            qp_iterations: 4,
            qp_status: Some(SolveStatus::Optimal),
            controller_time: 12.5e-6,
            fk_iterations: 2,
            fk_residual: 1e-9,
            translation_error: 1e-3,
            orientation_error: 2e-3,
            estimated_translation_error: 3e-3,
            estimated_orientation_error: 4e-3,
            trip: None,
        };
        let mut log = CsvLog::new(Vec::new(), MotionPattern::Spatial, 8).unwrap();
        log.write(&r).unwrap();
        let text = String::from_utf8(log.finish().unwrap()).unwrap();
        let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
        assert_eq!(row.len(), names.len());
        let col = |name: &str| row[names.iter().position(|n| *n == name).unwrap()];
        assert_eq!(col("time"), "0.25");
        assert_eq!(col("xt_gamma"), "NaN");
        assert_eq!(col("tau_meas_8"), "149.5");
        assert_eq!(col("qp_status"), "optimal");
        assert_eq!(col("supervisor"), "running");
        assert_eq!(col("err_rot_est"), "0.004");
        assert_eq!(col("controller_time_us").parse::<f64>().unwrap(), 12.5);
    }
}
