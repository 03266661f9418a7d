//! Problem 1: `min 1/2 x^T H x + d^T x` subject to `lo <= x <= hi`.

use crate::core::Core;
use crate::types::{Method, Settings, Solution, WarmStart};
use crate::{QpError, QpSolver};

/// Dense box-constrained QP solver, built once for a capacity and reused
/// without allocating.
///
/// `H` is `n x n`, column-major (nalgebra's `as_slice()`), symmetric positive
/// definite, and only its lower triangle is read; `n = d.len()` may be anything up to the capacity.
///
/// ```
/// use cdpr_qp::{BoxQp, QpSolver, Status, WarmStart};
/// let mut qp = BoxQp::new(2);
/// // min 1/2 (x0^2 + x1^2) - x0 - x1 with 0 <= x <= 0.5
/// let sol = qp
///     .solve(&[1.0, 0.0, 0.0, 1.0], &[-1.0, -1.0], &[0.0; 2], &[0.5; 2], WarmStart::Cold)
///     .unwrap();
/// assert_eq!(sol.status(), Status::Optimal);
/// assert_eq!(sol.x(), &[0.5, 0.5]);
/// // Change the linear term in place and re-solve from the previous active set.
/// qp.update_d(&[-0.2, -1.0]).unwrap();
/// let sol = qp.resolve(WarmStart::Previous).unwrap();
/// assert!((sol.x()[0] - 0.2).abs() < 1e-15);
/// ```
#[derive(Debug, Clone)]
pub struct BoxQp {
    core: Core,
}

impl BoxQp {
    /// A solver for up to `capacity` variables with default settings.
    pub fn new(capacity: usize) -> Self {
        Self::with_settings(capacity, Settings::default())
    }

    /// A solver for up to `capacity` variables.
    pub fn with_settings(capacity: usize, settings: Settings) -> Self {
        Self { core: Core::new(capacity, 0, settings) }
    }

    /// Capacity `n` given at construction.
    pub fn capacity(&self) -> usize {
        self.core.cap_n
    }

    /// Loads a problem without solving it (then [`QpSolver::resolve`]).
    /// The Cholesky factor is kept if `h` is bit-identical to the stored `H`.
    ///
    /// # Errors
    /// Capacity, dimension, non-finite, crossed-bound errors.
    pub fn set_problem(
        &mut self,
        h: &[f64],
        d: &[f64],
        lo: &[f64],
        hi: &[f64],
    ) -> Result<(), QpError> {
        self.core.load(h, d, &[], &[], lo, hi)
    }

    /// Loads and solves a problem.
    ///
    /// # Errors
    /// As [`BoxQp::set_problem`], plus [`QpError::NotPositiveDefinite`] when a
    /// pivot of the free block fails.
    pub fn solve(
        &mut self,
        h: &[f64],
        d: &[f64],
        lo: &[f64],
        hi: &[f64],
        warm: WarmStart<'_>,
    ) -> Result<&Solution, QpError> {
        self.set_problem(h, d, lo, hi)?;
        self.resolve(warm)
    }
}

impl QpSolver for BoxQp {
    fn resolve(&mut self, warm: WarmStart<'_>) -> Result<&Solution, QpError> {
        let c = &mut self.core;
        c.start(warm)?;
        c.sync_factor()?;
        let pdas = c.settings.method == Method::PrimalDualActiveSet;
        c.solve_prepared(0, pdas)
    }

    crate::core::forward_to_core!();
}

#[cfg(test)]
mod tests {
    use alloc::vec::Vec;

    use super::*;
    use crate::kernels::testing::{spd, uniform};
    use crate::{Simd, Status};

    /// Both paths in one test binary, one solver each: the same working
    /// sets, and solutions equal up to rounding; on a CPU with AVX2, not
    /// the same bits everywhere, which shows that the switch took hold of
    /// the whole solve.
    #[test]
    fn portable_path_matches_the_default() {
        let mut differ = false;
        for n in [1, 2, 3, 5, 8, 13, 24, 31, 48, 65] {
            let h = spd(n, 1000 + n as u64);
            let mut rnd = uniform(n as u64);
            let d: Vec<f64> = (0..n).map(|_| 4.0 * rnd()).collect();
            let (lo, hi) = (alloc::vec![-0.5; n], alloc::vec![0.5; n]);
            let mut auto = BoxQp::new(n);
            let mut portable = BoxQp::with_settings(n, Settings::default().simd(Simd::Portable));
            let a = auto.solve(&h, &d, &lo, &hi, WarmStart::Cold).unwrap();
            let p = portable.solve(&h, &d, &lo, &hi, WarmStart::Cold).unwrap();
            assert_eq!((a.status(), p.status()), (Status::Optimal, Status::Optimal), "n {n}");
            assert_eq!(a.active(), p.active(), "n {n}");
            for (x, y) in a.x().iter().zip(p.x()) {
                assert!((x - y).abs() <= 1e-12 * (1.0 + x.abs()), "n {n}: {x} vs {y}");
            }
            let bits = |s: &Solution| -> Vec<u64> {
                let k = s.kkt();
                s.x()
                    .iter()
                    .chain([&k.stationarity, &k.complementarity])
                    .map(|v| v.to_bits())
                    .collect()
            };
            differ |= bits(a) != bits(p);
        }
        #[cfg(target_arch = "x86_64")]
        if pulp::x86::V3::try_new().is_some() {
            assert!(differ, "the portable path gave the AVX2 path's bits everywhere");
        }
        let _ = differ;
    }
}
