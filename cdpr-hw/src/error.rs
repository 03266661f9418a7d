//! The crate's error type.

use cdpr_model::ModelError;

/// Why a configuration, a file or a run failed.
///
/// Configuration errors name the field and the value at fault. Nothing on the per-tick
/// path returns an error: faults there go to the [`Supervisor`](crate::Supervisor).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HwError {
    /// A configuration value is out of its domain.
    #[error("invalid configuration: `{field}` = {value}: {reason}")]
    InvalidConfig {
        /// The field at fault (for example `rates.tension_hz`).
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// The robot model is invalid or does not fit the fixed sizes.
    #[error("model: {0}")]
    Model(#[from] ModelError),
    /// No tension distribution holds the start pose within the limits.
    #[error("start pose is not statically feasible: {reason}")]
    InfeasibleStart {
        /// Why.
        reason: String,
    },
    /// Forward kinematics failed where a result was required (calibration, start).
    #[error("forward kinematics: {reason}")]
    Kinematics {
        /// Why.
        reason: String,
    },
    /// A drive could not be enabled.
    #[error("drive {axis} could not be enabled: {reason}")]
    Drive {
        /// 0-based axis index.
        axis: usize,
        /// Why.
        reason: &'static str,
    },
    /// Reading or writing a log failed.
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    /// A recorded log could not be parsed.
    #[error("log {path}:{line}: {reason}")]
    Parse {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// Why.
        reason: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T, E = HwError> = core::result::Result<T, E>;

/// Checks that `value` is finite and strictly positive; the error names `field`.
pub fn positive(field: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(HwError::InvalidConfig { field, value, reason: "must be finite and > 0" })
    }
}

/// Checks that `value` is finite and non-negative; the error names `field`.
pub fn non_negative(field: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(HwError::InvalidConfig { field, value, reason: "must be finite and >= 0" })
    }
}

/// The integer ratio `fast / slow` of two rates, or an error naming `field`.
pub(crate) fn rate_ratio(field: &'static str, fast: f64, slow: f64) -> Result<usize> {
    let r = fast / slow;
    let n = r.round();
    if !(r.is_finite() && n >= 1.0 && (r - n).abs() <= 1e-9 * n) {
        return Err(HwError::InvalidConfig {
            field,
            value: r,
            reason: "the faster rate must be an integer multiple of the slower one",
        });
    }
    Ok(n as usize)
}
