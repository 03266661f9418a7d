//! The cable-platform modes: the natural frequencies of the platform held by elastic
//! cables, for the choices that depend on how stiff a robot is (the simulator's
//! integration step, the baseline's bandwidth, the safe stop's bandwidth).
//!
//! Linearised about a pose with every cable taut and the winches held, the platform obeys
//! `M x'' = -K x` with `K = W diag(k) W^T`, `k_i` the stiffness of cable `i` (N/m: `EA /
//! l0_i` for a free length `l0_i`; a cable's length changes by `-W^T dx`). The squared
//! angular frequencies are the eigenvalues of `M^-1 K`, computed in the symmetric form
//! `L^-1 K L^-T` (`M = L L^T`) by cyclic Jacobi rotations: for any fixed `N` (nalgebra's
//! symmetric eigen-decomposition needs dimension bounds a generic `N` does not carry) and
//! without allocating, so that the simulator can check its step on the real-time path.
//!
//! ```
//! use cdpr_kinematics::modes::{axial_stiffnesses, cable_modes_squared};
//! use cdpr_model::{Robot, presets};
//! use nalgebra::SVector;
//!
//! let robot = Robot::<6, 8>::new(presets::hrpcable())?;
//! let x = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
//! let stiffness = axial_stiffnesses(&robot, &x);
//! let (slowest, fastest) = cable_modes_squared(&robot, &x, &stiffness).unwrap();
//! assert!(0.0 < slowest && slowest < fastest);
//! # Ok::<(), cdpr_model::ModelError>(())
//! ```

use cdpr_model::Robot;
use nalgebra::{ComplexField, SMatrix, SVector};

/// The cables' stiffnesses `EA / l_i` (N/m) at `pose`, with the model's axial stiffness
/// `EA` and the geometric lengths `l_i` as free lengths (cables at their working
/// tensions stretch by `tau / EA`, well below 1 %).
pub fn axial_stiffnesses<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
) -> SVector<f64, M> {
    let lengths = robot.lengths(pose);
    let ea = robot.model().cable_properties.axial_stiffness;
    SVector::from_fn(|i, _| ea / lengths[i])
}

/// The symmetric form `L^-1 W diag(k) W^T L^-T` of `M^-1 K` at `pose` (`M = L L^T`),
/// whose eigenvalues are the squared mode frequencies; `None` when the mass matrix is not
/// positive definite or a value is not finite.
pub fn reduced_stiffness<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
    stiffness: &SVector<f64, M>,
) -> Option<SMatrix<f64, N, N>> {
    let w = robot.wrench_matrix(pose);
    let chol = robot.mass_matrix(pose).cholesky()?;
    let b = chol.l().solve_lower_triangular(&w)?;
    let mut sym = SMatrix::<f64, N, N>::zeros();
    for i in 0..M {
        let column = b.column(i);
        sym += column * column.transpose() * stiffness[i];
    }
    sym.iter().all(|v| v.is_finite()).then_some(sym)
}

/// The smallest and largest squared angular frequencies `(omega_min^2, omega_max^2)`
/// (rad^2/s^2) of the platform on cables of stiffnesses `stiffness` at `pose`; `None` when
/// the mass matrix is not positive definite or a value is not finite. A pose where `W`
/// has lower rank has `omega_min^2 = 0`.
pub fn cable_modes_squared<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
    stiffness: &SVector<f64, M>,
) -> Option<(f64, f64)> {
    let (lo, hi) = symmetric_eigenvalue_range(&reduced_stiffness(robot, pose, stiffness)?);
    Some((lo.max(0.0), hi.max(0.0)))
}

/// The smallest and largest eigenvalues of the symmetric matrix `a` (its symmetric part),
/// by cyclic Jacobi rotations, to the rounding of the largest; allocation-free.
pub fn symmetric_eigenvalue_range<const N: usize>(a: &SMatrix<f64, N, N>) -> (f64, f64) {
    let mut a = (a + a.transpose()) * 0.5;
    for _sweep in 0..64 {
        let mut off = 0.0;
        for p in 0..N {
            for q in p + 1..N {
                off += a[(p, q)] * a[(p, q)];
            }
        }
        let scale = a.norm_squared();
        if off.is_nan() || off <= f64::EPSILON * f64::EPSILON * scale {
            break;
        }
        for p in 0..N {
            for q in p + 1..N {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                // The rotation that zeroes a[p][q] (the smaller of the two angles).
                let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + ComplexField::sqrt(theta * theta + 1.0));
                let c = 1.0 / ComplexField::sqrt(t * t + 1.0);
                let s = t * c;
                for k in 0..N {
                    let (akp, akq) = (a[(k, p)], a[(k, q)]);
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..N {
                    let (apk, aqk) = (a[(p, k)], a[(q, k)]);
                    a[(p, k)] = c * apk - s * aqk;
                    a[(q, k)] = s * apk + c * aqk;
                }
            }
        }
    }
    (0..N)
        .map(|k| a[(k, k)])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn jacobi_gives_the_extreme_eigenvalues_of_nalgebra() {
        let mut rng = cdpr_rng::Rng::new(7);
        for _ in 0..50 {
            let g = SMatrix::<f64, 6, 6>::from_fn(|_, _| rng.uniform() - 0.5);
            // A positive semi-definite matrix with a wide spread of scales, as M^-1 K has.
            let d = SMatrix::<f64, 6, 6>::from_diagonal(&SVector::<f64, 6>::from_fn(|k, _| {
                10f64.powi(2 * k as i32)
            }));
            let a = g * d * g.transpose();
            let all = DMatrix::from_fn(6, 6, |r, c| a[(r, c)]).symmetric_eigenvalues();
            let (lo, hi) = symmetric_eigenvalue_range(&a);
            assert!((hi - all.max()).abs() <= 1e-12 * all.max(), "{hi} vs {}", all.max());
            // The smallest to the rounding of the largest.
            assert!((lo - all.min()).abs() <= 1e-12 * all.max(), "{lo} vs {}", all.min());
        }
        assert_eq!(symmetric_eigenvalue_range(&SMatrix::<f64, 1, 1>::new(3.5)), (3.5, 3.5));
        let (lo, hi) = symmetric_eigenvalue_range(&SMatrix::<f64, 2, 2>::new(2.0, 1.0, 1.0, 2.0));
        assert!((lo - 1.0).abs() < 1e-15 && (hi - 3.0).abs() < 1e-15);
    }
}
