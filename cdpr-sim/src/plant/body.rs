//! The rigid platform: its state, the robots it becomes as payloads are added, the
//! external wrench on it, and the integrator step.

use cdpr_model::{ErrorKind, ModelError, Robot};

use crate::error::DivergedQuantity;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// The platform: pose and twist, the robot currently simulated (one per payload added),
/// the external wrench.
#[derive(Debug, Clone)]
pub(crate) struct Body<const N: usize, const M: usize> {
    /// The robot before any payload, then one per payload, in the order they are added.
    robots: Vec<Robot<N, M>>,
    /// Inverse mass matrix of each robot at the identity orientation (see `acceleration`).
    mass_inverse: Vec<SMatrix<f64, N, N>>,
    active: usize,
    pub(crate) pose: SVector<f64, N>,
    pub(crate) twist: SVector<f64, N>,
    /// The platform's rotation at `pose`, kept from the last force evaluation.
    pub(crate) rotation: Matrix3<f64>,
    pub(crate) external_wrench: SVector<f64, N>,
    diverged: bool,
}

impl<const N: usize, const M: usize> Body<N, M> {
    /// At rest at `pose`, as `robots[0]`. Fails when a robot's mass matrix is singular.
    pub(crate) fn new(robots: Vec<Robot<N, M>>, pose: SVector<f64, N>) -> Result<Self, ModelError> {
        let mut mass_inverse = Vec::with_capacity(robots.len());
        for r in &robots {
            let inverse = r
                .mass_matrix(&SVector::zeros())
                .try_inverse()
                .ok_or_else(|| ModelError::new(ErrorKind::SingularMassMatrix))?;
            mass_inverse.push(inverse);
        }
        Ok(Body {
            robots,
            mass_inverse,
            active: 0,
            pose,
            twist: SVector::zeros(),
            rotation: Matrix3::identity(),
            external_wrench: SVector::zeros(),
            diverged: false,
        })
    }

    /// The robot simulated now.
    pub(crate) fn robot(&self) -> &Robot<N, M> {
        &self.robots[self.active]
    }

    /// Switches to the robot with payload `k` added (built beforehand: no allocation).
    pub(crate) fn carry(&mut self, k: usize) {
        self.active = k;
    }

    /// Whether the integration produced a non-finite state (then frozen).
    #[cfg(test)]
    pub(crate) fn diverged(&self) -> bool {
        self.diverged
    }

    /// Rotates both 3-vector halves of a pattern vector by `r` (`blkdiag(R, R) v`).
    fn rotate(robot: &Robot<N, M>, r: &Matrix3<f64>, v: &SVector<f64, N>) -> SVector<f64, N> {
        let s = robot.embed(v);
        let a = r * Vector3::new(s[0], s[1], s[2]);
        let b = r * Vector3::new(s[3], s[4], s[5]);
        robot.project(&SVector::<f64, 6>::new(a.x, a.y, a.z, b.x, b.y, b.z))
    }

    /// `tdot = M(x)^-1 (w_cables + g + w_ext - C t)` at the current state.
    ///
    /// `M(R) = T M_0 T^T` with `T = blkdiag(R, R)` and `M_0` the mass matrix at the
    /// identity orientation (`c = R c_0`, `I_G = R I_0 R^T`, `c^ = R c_0^ R^T`, see
    /// [the inertia terms](https://github.com/cdpr-rs/cdpr/blob/main/docs/dynamics.md#inertia-terms)), so `M^-1 = T M_0^-1 T^T` with `M_0^-1` computed once per payload: this
    /// replaces a 6x6 Cholesky per step by two rotations. The planar projection (rows x, y,
    /// wz) keeps the identity because `Rz` maps those rows onto themselves. Checked against
    /// `Robot::forward_dynamics` in the tests.
    pub(crate) fn acceleration(&self, cable_wrench: &SVector<f64, N>) -> SVector<f64, N> {
        let robot = &self.robots[self.active];
        let d = robot.dynamics(&self.pose, &self.twist);
        let rhs = cable_wrench + d.gravity + self.external_wrench - d.coriolis;
        let local = Self::rotate(robot, &self.rotation.transpose(), &rhs);
        Self::rotate(robot, &self.rotation, &(self.mass_inverse[self.active] * local))
    }

    /// One semi-implicit Euler step of `h` seconds under `cable_wrench`: the twist with the
    /// acceleration at the current state, then the pose with the new twist. A non-finite
    /// result (or the Euler singularity) freezes the state, marks it diverged and is
    /// returned: the quantity and its value.
    pub(crate) fn step(
        &mut self,
        h: f64,
        cable_wrench: &SVector<f64, N>,
    ) -> Option<(DivergedQuantity, f64)> {
        if self.diverged {
            return None;
        }
        let acceleration = self.acceleration(cable_wrench);
        let failure = if let Some(k) = acceleration.iter().position(|a| !a.is_finite()) {
            Some((DivergedQuantity::Acceleration { coordinate: k }, acceleration[k]))
        } else {
            let twist = self.twist + acceleration * h;
            match self.robots[self.active].pose_rate(&self.pose, &twist) {
                Ok(rate) => match rate.iter().position(|r| !r.is_finite()) {
                    Some(k) => Some((DivergedQuantity::PoseRate { coordinate: k }, rate[k])),
                    None => {
                        self.twist = twist;
                        self.pose += rate * h;
                        None
                    }
                },
                Err(cdpr_model::SingularityError::EulerAngles { beta }) => {
                    Some((DivergedQuantity::EulerSingularity, beta))
                }
                Err(_) => Some((DivergedQuantity::EulerSingularity, f64::NAN)),
            }
        };
        self.diverged = failure.is_some();
        failure
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cdpr_model::presets;

    fn body(pose: SVector<f64, 6>) -> Body<6, 8> {
        Body::new(vec![Robot::new(presets::hrpcable()).unwrap()], pose).unwrap()
    }

    fn refresh(b: &mut Body<6, 8>) {
        b.rotation = b.robot().frame(&b.pose).rotation;
    }

    #[test]
    fn a_free_platform_falls_by_the_semi_implicit_euler_steps() {
        let x0 = SVector::<f64, 6>::new(0.1, -0.2, 1.0, 0.0, 0.0, 0.0);
        let mut b = body(x0);
        let g = presets::hrpcable().gravity;
        let h = 1e-3;
        for k in 1..=10 {
            b.step(h, &SVector::zeros());
            refresh(&mut b);
            // v_k = k g h, x_k = x_0 + sum_j j g h^2 = x_0 + k (k + 1) / 2 g h^2: the new
            // twist moves the pose (explicit Euler would give k (k - 1) / 2).
            let v = g * (k as f64 * h);
            let dx = g * ((k * (k + 1)) as f64 / 2.0 * h * h);
            for a in 0..3 {
                assert!((b.twist[a] - v[a]).abs() < 1e-12, "step {k}: {:?}", b.twist);
                assert!((b.pose[a] - x0[a] - dx[a]).abs() < 1e-12, "step {k}: {:?}", b.pose);
            }
            // Gravity at the centre of mass turns a free body by nothing.
            assert!(b.twist.fixed_rows::<3>(3).norm() < 1e-12);
        }
    }

    #[test]
    fn acceleration_matches_cdpr_model_forward_dynamics_at_any_orientation() {
        let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
        let x = SVector::<f64, 6>::new(0.2, 0.1, 1.1, 0.3, -0.2, 0.5);
        let mut b = body(x);
        b.twist = SVector::<f64, 6>::new(0.1, -0.2, 0.05, 0.3, 0.1, -0.2);
        refresh(&mut b);
        let wrench = SVector::<f64, 6>::new(20.0, -10.0, 300.0, 1.0, 2.0, -3.0);
        b.external_wrench = SVector::<f64, 6>::new(1.0, 0.0, -2.0, 0.1, 0.0, 0.0);
        let expected = robot
            .forward_dynamics(&x, &b.twist, &SVector::zeros(), &(wrench + b.external_wrench))
            .unwrap();
        let a = b.acceleration(&wrench);
        assert!((a - expected).amax() < 1e-9 * (1.0 + expected.amax()), "{a:?} vs {expected:?}");
    }

    #[test]
    fn a_payload_changes_the_robot_and_a_non_finite_wrench_freezes_the_state() {
        // Twice the mass and inertia: twice the mass matrix, half the acceleration.
        let mut heavy = presets::hrpcable();
        heavy.platform.mass *= 2.0;
        heavy.platform.inertia *= 2.0;
        let robots = vec![
            Robot::<6, 8>::new(presets::hrpcable()).unwrap(),
            Robot::<6, 8>::new(heavy).unwrap(),
        ];
        let x = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
        let mut b = Body::new(robots, x).unwrap();
        let push = SVector::<f64, 6>::new(10.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let g = b.robot().gravity_wrench(&x);
        let light = b.acceleration(&(push - g));
        b.carry(1);
        let g = b.robot().gravity_wrench(&x);
        let twice = b.acceleration(&(push - g));
        assert!((light - 2.0 * twice).amax() < 1e-12 * light.amax(), "{light:?} {twice:?}");

        let mut nan = SVector::<f64, 6>::zeros();
        nan[2] = f64::NAN;
        let failure = b.step(1e-3, &nan);
        assert!(b.diverged());
        assert!(matches!(failure, Some((DivergedQuantity::Acceleration { .. }, v)) if v.is_nan()));
        assert_eq!(b.pose, x);
        b.step(1e-3, &SVector::zeros());
        assert_eq!(b.pose, x, "a diverged state stays frozen");
    }
}
