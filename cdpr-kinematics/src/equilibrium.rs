//! Static equilibrium at a pose: the tensions that hold the platform, and steps of the
//! internal force that leave its wrench unchanged.
//!
//! A simulator starts its platform at rest on [`equilibrium_tensions`], and a tension-loop
//! study steps the tensions along the null space of `W` with [`null_space_step`], so that
//! only the internal force changes. Both are tension distribution at one pose; like the
//! rest of this crate they report "no such tensions" in the answer, not as an error.

use cdpr_model::Robot;
use nalgebra::SVector;

use crate::error::{KinematicsError, Result, check_finite};
use crate::tension::{TdMethod, TdResult, TensionDistribution};

/// A tension distribution that holds `pose` against gravity and `external_wrench`
/// (`W tau + g + w = 0`) within the robot's limits: the [`TdMethod::Qp`] answer, the
/// tensions closest to the middle of the limits.
///
/// When no tensions within the limits hold the pose, the result says so
/// ([`TdResult::feasible`] false, with its [`TdResult::status`] and residual); errors are
/// for bad input only (non-finite pose or wrench, invalid limits).
///
/// ```
/// use cdpr_kinematics::equilibrium::equilibrium_tensions;
/// use cdpr_model::{presets, Robot};
/// use nalgebra::SVector;
///
/// # fn main() -> Result<(), cdpr_kinematics::KinematicsError> {
/// let robot = Robot::<6, 8>::new(presets::hrpcable())?;
/// let x = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
/// let hold = equilibrium_tensions(&robot, &x, &SVector::zeros())?;
/// assert!(hold.feasible);
/// let residual = robot.wrench_matrix(&x) * hold.tensions + robot.gravity_wrench(&x);
/// assert!(residual.norm() < 1e-6);
/// # Ok(())
/// # }
/// ```
pub fn equilibrium_tensions<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
    external_wrench: &SVector<f64, N>,
) -> Result<TdResult<N, M>> {
    check_finite("pose", pose.iter())?;
    check_finite("external_wrench", external_wrench.iter())?;
    let w = robot.wrench_matrix(pose);
    let wrench = robot.gravity_wrench(pose) + external_wrench;
    TensionDistribution::<N, M>::new(TdMethod::Qp)?.distribute(
        &wrench,
        &w,
        robot.tension_min(),
        robot.tension_max(),
    )
}

/// `tensions` plus a step of the internal force: the same platform wrench
/// (`W (tau' - tau) = 0`), with the step's largest component equal to `step` (N).
///
/// The direction is the projection of the all-ones vector on the null space of `W`,
/// `1 - W^T (W W^T)^-1 W 1`: the difference of the closed-form distributions around
/// `tau_m` and `tau_m + 1`. `None` when there is no such direction at this pose (`W`
/// rank deficient, or as many cables as degrees of freedom).
pub fn null_space_step<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    pose: &SVector<f64, N>,
    tensions: &SVector<f64, M>,
    step: f64,
) -> Result<Option<SVector<f64, M>>> {
    check_finite("pose", pose.iter())?;
    check_finite("tensions", tensions.iter())?;
    if !step.is_finite() {
        return Err(KinematicsError::InvalidParameter {
            field: "step",
            value: step,
            reason: "must be finite",
        });
    }
    let w = robot.wrench_matrix(pose);
    let ones = SVector::<f64, M>::repeat(1.0);
    // A failed Cholesky of W W^T is a rank-deficient W: no projection, an answer.
    let Some(y) = cdpr_model::solve_spd(w * w.transpose(), &(w * ones)) else {
        return Ok(None);
    };
    let direction = ones - w.transpose() * y;
    let scale = direction.amax();
    if scale.is_nan() || scale <= 1e-9 {
        return Ok(None);
    }
    Ok(Some(tensions + direction * (step / scale)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use cdpr_model::presets;

    fn hrpcable() -> Robot<6, 8> {
        Robot::new(presets::hrpcable()).unwrap()
    }

    #[test]
    fn equilibrium_holds_gravity_and_an_external_wrench_within_the_limits() {
        let robot = hrpcable();
        let x = SVector::<f64, 6>::new(0.2, -0.1, 1.1, 0.02, 0.0, -0.03);
        let push = SVector::<f64, 6>::new(10.0, -5.0, 20.0, 1.0, -2.0, 0.5);
        let r = equilibrium_tensions(&robot, &x, &push).unwrap();
        assert!(r.feasible, "{:?}", r.status);
        let residual = robot.wrench_matrix(&x) * r.tensions + robot.gravity_wrench(&x) + push;
        assert!(residual.norm() < 1e-6, "{residual:?}");
        for i in 0..8 {
            assert!(r.tensions[i] >= robot.tension_min()[i] - 1e-9);
            assert!(r.tensions[i] <= robot.tension_max()[i] + 1e-9);
        }
    }

    #[test]
    fn an_unholdable_pose_is_an_answer_and_bad_input_an_error() {
        let robot = hrpcable();
        // Near the ceiling no tensions within [tau_min, tau_max] hold the platform.
        let high = SVector::<f64, 6>::new(0.0, 0.0, 2.9, 0.0, 0.0, 0.0);
        let r = equilibrium_tensions(&robot, &high, &SVector::zeros()).unwrap();
        assert!(!r.feasible);
        let mut bad = high;
        bad[2] = f64::NAN;
        let e = equilibrium_tensions(&robot, &bad, &SVector::zeros()).unwrap_err();
        assert!(matches!(e, KinematicsError::NonFinite { field: "pose", index: 2, .. }), "{e}");
    }

    #[test]
    fn null_space_step_changes_only_the_internal_force() {
        let robot = hrpcable();
        let x = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
        let before = equilibrium_tensions(&robot, &x, &SVector::zeros()).unwrap().tensions;
        let after = null_space_step(&robot, &x, &before, 30.0).unwrap().unwrap();
        let w = robot.wrench_matrix(&x);
        assert!((w * (after - before)).norm() < 1e-9);
        assert!(((after - before).amax() - 30.0).abs() < 1e-9);
        // A fully constrained robot with as many cables as DOF has no internal force.
        let mut three = presets::planar4();
        three.cables.truncate(3);
        let square = Robot::<3, 3>::new(three).unwrap();
        let z = SVector::<f64, 3>::zeros();
        assert_eq!(null_space_step(&square, &z, &SVector::repeat(10.0), 5.0).unwrap(), None);
        assert!(null_space_step(&robot, &x, &before, f64::INFINITY).is_err());
    }
}
