//! The wrench matrix against finite differences of the cable lengths: `ldot = -W^T t`.
//!
//! The pose is moved along the twist the way a rigid body moves: `p(h) = p + v h`,
//! `R(h) = exp(omega^ h) R` (omega in the base frame), converted back to Euler angles, so
//! the test does not reuse the Euler-rate map it checks.

use crate::common::{RandomVectors, Rng};
use cdpr_model::pose::{euler_xyz_from_rotation, rotation_from_euler_xyz};
use cdpr_model::{MotionPattern, Robot, RobotModel, presets};
use nalgebra::{Rotation3, SVector, Vector3};

const H: f64 = 1e-6;

fn moved_spatial(x: &SVector<f64, 6>, t: &SVector<f64, 6>, h: f64) -> SVector<f64, 6> {
    let p = x.fixed_rows::<3>(0) + t.fixed_rows::<3>(0) * h;
    let r = rotation_from_euler_xyz(&x.fixed_rows::<3>(3).into_owned());
    let omega: Vector3<f64> = t.fixed_rows::<3>(3).into_owned();
    let r_h = Rotation3::new(omega * h).into_inner() * r;
    let psi = euler_xyz_from_rotation(&r_h);
    SVector::<f64, 6>::new(p.x, p.y, p.z, psi.x, psi.y, psi.z)
}

fn check_spatial<const M: usize>(robot: &Robot<6, M>, rng: &mut Rng, rotated: bool) {
    let angle = if rotated { 0.6 } else { 0.0 };
    let centre = Vector3::new(0.0, 0.0, 1.0);
    for _ in 0..50 {
        let p = centre + rng.vec3(0.4);
        let psi = rng.vec3(angle);
        let x = SVector::<f64, 6>::new(p.x, p.y, p.z, psi.x, psi.y, psi.z);
        let t = SVector::<f64, 6>::from_fn(|_, _| rng.range(-1.0, 1.0));
        let numeric = (robot.lengths(&moved_spatial(&x, &t, H))
            - robot.lengths(&moved_spatial(&x, &t, -H)))
            / (2.0 * H);
        let from_w = -robot.wrench_matrix(&x).transpose() * t;
        let err = (numeric - from_w).amax();
        assert!(err < 1e-7, "pose {x:?} twist {t:?}: |ldot_fd - (-W^T t)| = {err:e}");
    }
}

#[test]
fn hrpcable_identity_orientation() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    check_spatial(&robot, &mut Rng::new(1), false);
}

#[test]
fn hrpcable_rotated_poses() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    check_spatial(&robot, &mut Rng::new(2), true);
}

#[test]
fn ipanema1_rotated_poses() {
    let robot = Robot::<6, 8>::new(presets::ipanema1()).unwrap();
    check_spatial(&robot, &mut Rng::new(3), true);
}

#[test]
fn a_strongly_rotated_pose_fails_if_the_moment_arm_is_unrotated() {
    // The moment column is (R b_i) x u_i; with b_i instead the check must fail, which
    // shows that the rotated poses above exercise the rotation.
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let x = SVector::<f64, 6>::new(0.1, -0.2, 1.1, 0.5, -0.4, 0.7);
    let t = SVector::<f64, 6>::new(0.0, 0.0, 0.0, 0.3, -0.8, 0.5);
    let numeric = (robot.lengths(&moved_spatial(&x, &t, H))
        - robot.lengths(&moved_spatial(&x, &t, -H)))
        / (2.0 * H);
    let f = robot.frame(&x);
    let units = robot.unit_vectors(&x);
    let wrong = robot.wrench_matrix_from(robot.attachments(), &units);
    let right = robot.wrench_matrix_from(&robot.rotated_attachments(&f), &units);
    assert!((numeric + right.transpose() * t).amax() < 1e-7);
    assert!((numeric + wrong.transpose() * t).amax() > 1e-3);
}

#[test]
fn planar4() {
    let robot = Robot::<3, 4>::new(presets::planar4()).unwrap();
    let mut rng = Rng::new(4);
    for _ in 0..50 {
        let x = SVector::<f64, 3>::new(
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
            rng.range(-1.0, 1.0),
        );
        let t = SVector::<f64, 3>::from_fn(|_, _| rng.range(-1.0, 1.0));
        // Planar: theta_dot is omega_z, so the pose moves linearly along the twist.
        let numeric = (robot.lengths(&(x + t * H)) - robot.lengths(&(x - t * H))) / (2.0 * H);
        let from_w = -robot.wrench_matrix(&x).transpose() * t;
        assert!((numeric - from_w).amax() < 1e-7, "pose {x:?}");
    }
}

#[test]
fn translational_robot() {
    let mut model: RobotModel = presets::hrpcable();
    model.motion_pattern = MotionPattern::Translational;
    let robot = Robot::<3, 8>::new(model).unwrap();
    let mut rng = Rng::new(5);
    for _ in 0..50 {
        let x = Vector3::new(0.0, 0.0, 1.0) + rng.vec3(0.5);
        let t = rng.vec3(1.0);
        let numeric = (robot.lengths(&(x + t * H)) - robot.lengths(&(x - t * H))) / (2.0 * H);
        let from_w = -robot.wrench_matrix(&x).transpose() * t;
        assert!((numeric - from_w).amax() < 1e-7, "pose {x:?}");
    }
}

#[test]
fn wrench_is_the_sum_of_cable_forces_and_moments() {
    // f = W tau against the forces tau_i u_i applied at the attachment points, summed
    // about the reference point, with u_i from the anchor and attachment positions.
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let x = SVector::<f64, 6>::new(0.3, -0.1, 1.2, 0.2, -0.3, 0.4);
    let tau = SVector::<f64, 8>::from_fn(|i, _| 100.0 + 30.0 * i as f64);
    let r = rotation_from_euler_xyz(&Vector3::new(0.2, -0.3, 0.4));
    let p = Vector3::new(0.3, -0.1, 1.2);
    let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
    for (i, c) in robot.model().cables.iter().enumerate() {
        let point = p + r * c.attachment;
        let pull = (c.anchor - point).normalize() * tau[i];
        force += pull;
        moment += (point - p).cross(&pull);
    }
    let f = robot.wrench_matrix(&x) * tau;
    assert!((f.fixed_rows::<3>(0) - force).amax() < 1e-9);
    assert!((f.fixed_rows::<3>(3) - moment).amax() < 1e-9);
}
