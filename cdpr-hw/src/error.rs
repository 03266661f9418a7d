//! The crate's error type.

use cdpr_kinematics::KinematicsError;
use cdpr_model::ModelError;

/// Why a setting, the start of a run or its log failed.
///
/// Setting errors name the field and the value at fault. Nothing on the per-tick path
/// returns an error: faults there go to the [`Supervisor`](crate::Supervisor), and a log
/// that cannot be written reports at [`CsvObserver::finish`](crate::CsvObserver::finish).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HwError {
    /// A setting is out of its domain.
    #[error("invalid setting: `{field}` = {value}: {reason}")]
    InvalidSetting {
        /// The field at fault (for example `tension_loop.rate`).
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// A period that must be a whole multiple of the tick period is not (a controller's
    /// sampling time against the tension loop's).
    #[error(
        "invalid setting: `{field}` = {period} s: must be a whole multiple of the tick period {tick} s"
    )]
    Period {
        /// The field at fault (`controller.period`).
        field: &'static str,
        /// Its value (s).
        period: f64,
        /// The tick period (s), one over the tension loop's rate.
        tick: f64,
    },
    /// The robot model is invalid or does not fit the fixed sizes.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Homing could not use the readings at the home pose.
    #[error("homing: cable {}: {reason}", .cable + 1)]
    Homing {
        /// 0-based cable index.
        cable: usize,
        /// What was wrong with its reading.
        reason: &'static str,
    },
    /// The winch calibration of the estimator failed at homing.
    #[error("homing: the winch calibration failed")]
    Calibration(#[source] KinematicsError),
    /// A drive could not be enabled.
    #[error("drive {} could not be enabled: {reason}", .axis + 1)]
    Drive {
        /// 0-based axis index.
        axis: usize,
        /// Why.
        reason: &'static str,
    },
    /// The CSV log could not be created or written.
    #[error("the CSV log could not be written")]
    Log(#[from] std::io::Error),
    /// The thread writing the CSV log panicked: the log is incomplete.
    #[error("the CSV log writer thread panicked")]
    LogWriterPanicked,
}

/// Shorthand for results of this crate.
pub type Result<T, E = HwError> = core::result::Result<T, E>;

/// Checks that `value` is finite and strictly positive; the error names `field`.
pub fn positive(field: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(HwError::InvalidSetting { field, value, reason: "must be finite and > 0" })
    }
}

/// Checks that `value` is finite and non-negative; the error names `field`.
pub fn non_negative(field: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(HwError::InvalidSetting { field, value, reason: "must be finite and >= 0" })
    }
}

/// Checks that every entry of `values` is finite; the error names `field` and the value.
pub fn finite<'a>(field: &'static str, values: impl IntoIterator<Item = &'a f64>) -> Result<()> {
    match values.into_iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(HwError::InvalidSetting { field, value, reason: "must be finite" }),
        None => Ok(()),
    }
}

/// The whole number of ticks of `tick` seconds in `period` seconds, or an error naming
/// `field` that shows both periods (not their ratio, which the user never wrote).
pub(crate) fn rate_ratio(field: &'static str, period: f64, tick: f64) -> Result<usize> {
    let r = period / tick;
    let n = r.round();
    if !(r.is_finite() && n >= 1.0 && (r - n).abs() <= 1e-9 * n) {
        return Err(HwError::Period { field, period, tick });
    }
    Ok(n as usize)
}
