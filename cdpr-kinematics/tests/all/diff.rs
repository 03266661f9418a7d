//! Differential kinematics along a smooth motion: Wdot and cable accelerations against
//! finite differences of W and of the lengths, for both models.

use crate::common::{
    Rng, hrp_pose, hrpcable_with_pulleys, planar_pose, suspended_pose, suspended8,
};
use cdpr_kinematics::{
    KinematicModel, cable_accelerations, cable_kinematics, cable_lengths, wrench_matrix,
    wrench_matrix_rate,
};
use cdpr_model::{Robot, presets};
use nalgebra::SVector;

/// A quadratic motion in pose coordinates, `x(s) = x0 + v s + a s^2 / 2`.
struct Motion<const N: usize> {
    x0: SVector<f64, N>,
    v: SVector<f64, N>,
    a: SVector<f64, N>,
}

impl<const N: usize> Motion<N> {
    fn random(x0: SVector<f64, N>, rng: &mut Rng) -> Self {
        Motion {
            x0,
            v: SVector::from_fn(|_, _| rng.range(-0.4, 0.4)),
            a: SVector::from_fn(|_, _| rng.range(-1.0, 1.0)),
        }
    }
    fn pose(&self, s: f64) -> SVector<f64, N> {
        self.x0 + self.v * s + self.a * (0.5 * s * s)
    }
    /// The twist `T(x(s)) xdot(s)` (cdpr-model's T).
    fn twist<const M: usize>(&self, robot: &Robot<N, M>, s: f64) -> SVector<f64, N> {
        robot.twist_from_pose_rate_matrix(&self.pose(s)) * (self.v + self.a * s)
    }
}

fn check<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    model: KinematicModel,
    x0: SVector<f64, N>,
    rng: &mut Rng,
) {
    let m = Motion::random(x0, rng);
    let t = m.twist(robot, 0.0);
    // The twist rate by central differences of the twist itself (independent of the
    // Sdot formula).
    let h = 1e-5;
    let t_rate = (m.twist(robot, h) - m.twist(robot, -h)) / (2.0 * h);
    let lddot = cable_accelerations(robot, model, &x0, &t, &t_rate).unwrap();
    let l = |s: f64| cable_lengths(robot, model, &m.pose(s)).unwrap();
    let h2 = 1e-4;
    let fd = (l(h2) - l(0.0) * 2.0 + l(-h2)) / (h2 * h2);
    assert!((lddot - fd).amax() < 2e-5, "{model}: lddot {} vs FD {}", lddot, fd);
    let w_dot = wrench_matrix_rate(robot, model, &x0, &t).unwrap();
    let w = |s: f64| wrench_matrix(robot, model, &m.pose(s)).unwrap();
    let fd_w = (w(h) - w(-h)) / (2.0 * h);
    assert!((w_dot - fd_w).amax() < 1e-7, "{model}: Wdot vs FD {}", (w_dot - fd_w).amax());
    let all = cable_kinematics(robot, model, &x0, &t, &t_rate).unwrap();
    assert_eq!(all.accelerations, lddot);
    assert_eq!(all.lengths, l(0.0));
}

#[test]
fn accelerations_and_wrench_rate_match_finite_differences() {
    let mut rng = Rng::new(21);
    let point = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let pulley = Robot::<6, 8>::new(hrpcable_with_pulleys(0.1, 3)).unwrap();
    let ipanema = Robot::<6, 8>::new(presets::ipanema1()).unwrap();
    let suspended = Robot::<6, 8>::new(suspended8()).unwrap();
    let planar = Robot::<3, 4>::new(presets::planar4()).unwrap();
    for _ in 0..10 {
        check(&point, KinematicModel::Point, hrp_pose(&mut rng), &mut rng);
        check(&pulley, KinematicModel::Pulley, hrp_pose(&mut rng), &mut rng);
        let xi = SVector::<f64, 6>::new(
            rng.range(-0.8, 0.8),
            rng.range(-0.6, 0.6),
            rng.range(0.3, 1.5),
            0.1,
            -0.05,
            0.0,
        );
        check(&ipanema, KinematicModel::Pulley, xi, &mut rng);
        check(&suspended, KinematicModel::Point, suspended_pose(&mut rng), &mut rng);
        check(&planar, KinematicModel::Point, planar_pose(&mut rng), &mut rng);
    }
}
