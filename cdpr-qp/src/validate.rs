//! Input checks shared by the solvers. Each returns the typed error that
//! names the field, index and value at fault.

use crate::QpError;

pub(crate) fn capacity(what: &'static str, got: usize, capacity: usize) -> Result<(), QpError> {
    if got > capacity { Err(QpError::Capacity { what, got, capacity }) } else { Ok(()) }
}

pub(crate) fn len(field: &'static str, got: usize, expected: usize) -> Result<(), QpError> {
    if got != expected { Err(QpError::Dimension { field, expected, got }) } else { Ok(()) }
}

pub(crate) fn finite(field: &'static str, v: &[f64]) -> Result<(), QpError> {
    // A branch-free pass the compiler vectorises; the search for the
    // culprit runs only when there is one.
    if v.iter().fold(true, |ok, x| ok & x.is_finite()) {
        return Ok(());
    }
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(QpError::NonFinite { field, index, value: v[index], bound: false }),
        None => Ok(()),
    }
}

/// `lo` may hold `-inf`, `hi` may hold `+inf`; NaN, `lo = +inf`, `hi = -inf`
/// and `lo > hi` are rejected.
pub(crate) fn bounds(lo: &[f64], hi: &[f64]) -> Result<(), QpError> {
    // `l <= h` is false for a NaN on either side, so one branch-free pass
    // covers every case; the search for the culprit runs only on failure.
    let good = lo
        .iter()
        .zip(hi)
        .fold(true, |ok, (&l, &h)| ok & (l <= h) & (l != f64::INFINITY) & (h != f64::NEG_INFINITY));
    if good {
        return Ok(());
    }
    for (i, (&l, &h)) in lo.iter().zip(hi).enumerate() {
        if l.is_nan() || l == f64::INFINITY {
            return Err(QpError::NonFinite { field: "lo", index: i, value: l, bound: true });
        }
        if h.is_nan() || h == f64::NEG_INFINITY {
            return Err(QpError::NonFinite { field: "hi", index: i, value: h, bound: true });
        }
        if l > h {
            return Err(QpError::CrossedBounds { index: i, lo: l, hi: h });
        }
    }
    Ok(())
}

/// Checks that a column-major `n x n` matrix is symmetric up to rounding,
/// `|h_ij - h_ji| <= 1e-9 sqrt(h_ii h_jj)`.
///
/// The solvers read only the lower triangle of `H` (as LAPACK's `dpotrf`
/// with `uplo = 'L'`), so they never need this in their real-time path; use
/// it where `H` comes from outside (the CLI does).
///
/// # Errors
/// [`QpError::Dimension`] if `h.len() != n * n`, [`QpError::NotSymmetric`]
/// naming the first offending pair.
///
/// ```
/// assert!(cdpr_qp::check_symmetric(&[2.0, 1.0, 1.0, 2.0], 2).is_ok());
/// assert!(cdpr_qp::check_symmetric(&[2.0, 1.0, 0.0, 2.0], 2).is_err());
/// ```
pub fn check_symmetric(h: &[f64], n: usize) -> Result<(), QpError> {
    len("h", h.len(), n * n)?;
    // 16 x 16 tiles keep the transposed reads in cache.
    const T: usize = 16;
    for jb in (0..n).step_by(T) {
        for ib in (jb..n).step_by(T) {
            for j in jb..(jb + T).min(n) {
                for i in ib.max(j + 1)..(ib + T).min(n) {
                    let (a, b) = (h[j * n + i], h[i * n + j]);
                    let diff = a - b;
                    if diff != 0.0 {
                        let scale = h[j * n + j] * h[i * n + i];
                        if diff.is_nan() || diff * diff > 1e-18 * scale.abs() {
                            return Err(QpError::NotSymmetric {
                                row: i,
                                col: j,
                                lower: a,
                                upper: b,
                            });
                        }
                    }
                }
            }
        }
    }
    Ok(())
}
