//! Inverse kinematics: the point model against the explicit formula, the pulley model
//! against an independent geometric construction, the small-pulley limit, W against finite
//! differences, and the errors.

use crate::common::{
    Rng, hrp_pose, hrpcable_with_pulleys, planar_pose, rotation_xyz, suspended_pose, suspended8,
};
use cdpr_kinematics::{
    KinematicModel, KinematicsError, cable_geometry, cable_lengths, cable_velocities,
    length_jacobian, wrench_matrix,
};
use cdpr_model::{Pulley, Robot, presets};
use nalgebra::{Matrix3, SVector, Vector2, Vector3};

#[test]
fn point_lengths_match_the_explicit_formula() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let mut rng = Rng::new(1);
    for _ in 0..50 {
        let x = hrp_pose(&mut rng);
        let r = rotation_xyz(x[3], x[4], x[5]);
        let p = Vector3::new(x[0], x[1], x[2]);
        let l = cable_lengths(&robot, KinematicModel::Point, &x).unwrap();
        let g = cable_geometry(&robot, KinematicModel::Point, &x).unwrap();
        for (i, c) in robot.model().cables.iter().enumerate() {
            let v = c.anchor - p - r * c.attachment;
            assert!((l[i] - v.norm()).abs() < 1e-12, "cable {i}");
            assert!((g.units[i] - v / v.norm()).norm() < 1e-12);
        }
    }
    // Planar: R = Rz(theta), z = 0.
    let planar = Robot::<3, 4>::new(presets::planar4()).unwrap();
    for _ in 0..20 {
        let x = planar_pose(&mut rng);
        let r = rotation_xyz(0.0, 0.0, x[2]);
        let l = cable_lengths(&planar, KinematicModel::Point, &x).unwrap();
        for (i, c) in planar.model().cables.iter().enumerate() {
            let v = c.anchor - Vector3::new(x[0], x[1], 0.0) - r * c.attachment;
            assert!((l[i] - v.norm()).abs() < 1e-12);
        }
    }
}

/// The pulley cable built without the closed-form formulas: the swivel plane from the
/// pulley axis and the platform point by Gram-Schmidt, and the exit point found as the
/// root of the tangency condition by scanning and bisection along the pulley.
/// Returns (length, exit point).
fn pulley_by_construction(
    a: Vector3<f64>,
    frame: Matrix3<f64>,
    r: f64,
    b: Vector3<f64>,
) -> (f64, Vector3<f64>) {
    let e_z = frame.column(2).into_owned();
    let d = b - a;
    let e_r = (d - e_z * e_z.dot(&d)).normalize();
    // In-plane coordinates (along e_r, along e_z); the pulley centre is at (r, 0) and the
    // cable arrives at the origin travelling along +e_z, wrapping towards e_r.
    let target = Vector2::new(d.dot(&e_r), d.dot(&e_z));
    let exit = |t: f64| Vector2::new(r - r * t.cos(), r * t.sin());
    let tangent = |t: f64| Vector2::new(t.sin(), t.cos());
    // Tangency: the forward tangent points at the platform point.
    let g = |t: f64| {
        let to = target - exit(t);
        tangent(t).perp(&to)
    };
    let steps = 20_000;
    let mut found = None;
    for k in 0..steps {
        let (t0, t1) = (
            k as f64 * std::f64::consts::TAU / steps as f64,
            (k + 1) as f64 * std::f64::consts::TAU / steps as f64,
        );
        if g(t0).signum() != g(t1).signum() && tangent(t0).dot(&(target - exit(t0))) > 0.0 {
            let (mut lo, mut hi) = (t0, t1);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if g(lo).signum() == g(mid).signum() {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            found = Some(0.5 * (lo + hi));
            break;
        }
    }
    let theta = found.expect("a tangent point exists");
    let c = exit(theta);
    let exit_point = a + e_r * c.x + e_z * c.y;
    (r * theta + (b - exit_point).norm(), exit_point)
}

#[test]
fn pulley_model_matches_a_geometric_construction() {
    let mut rng = Rng::new(2);
    for seed in 0..4 {
        let robot = Robot::<6, 8>::new(hrpcable_with_pulleys(rng.range(0.02, 0.15), seed)).unwrap();
        for _ in 0..10 {
            let x = hrp_pose(&mut rng);
            let g = cable_geometry(&robot, KinematicModel::Pulley, &x).unwrap();
            for (i, c) in robot.model().cables.iter().enumerate() {
                let p = c.pulley.unwrap();
                let (length, exit) =
                    pulley_by_construction(c.anchor, p.frame, p.radius, g.platform_points[i]);
                assert!(
                    (g.lengths[i] - length).abs() < 1e-9,
                    "cable {i}: {} vs {length}",
                    g.lengths[i]
                );
                assert!((g.exit_points[i] - exit).norm() < 1e-9, "cable {i}");
                let u = (exit - g.platform_points[i]).normalize();
                assert!((g.units[i] - u).norm() < 1e-9);
            }
        }
    }
    // IPAnema 1 has real pulleys (r = 0.1 m, identity frames).
    let robot = Robot::<6, 8>::new(presets::ipanema1()).unwrap();
    for _ in 0..10 {
        let x = SVector::<f64, 6>::new(
            rng.range(-0.8, 0.8),
            rng.range(-0.6, 0.6),
            rng.range(0.3, 1.5),
            0.05,
            -0.05,
            0.1,
        );
        let g = cable_geometry(&robot, KinematicModel::Pulley, &x).unwrap();
        for (i, c) in robot.model().cables.iter().enumerate() {
            let p = c.pulley.unwrap();
            let (length, _) =
                pulley_by_construction(c.anchor, p.frame, p.radius, g.platform_points[i]);
            assert!((g.lengths[i] - length).abs() < 1e-9);
        }
    }
}

#[test]
fn small_pulleys_tend_to_the_point_model() {
    let mut rng = Rng::new(3);
    let point = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let poses: Vec<_> = (0..10).map(|_| hrp_pose(&mut rng)).collect();
    let mut previous = f64::INFINITY;
    for radius in [1e-1, 1e-2, 1e-3, 1e-4, 1e-5] {
        let pulley = Robot::<6, 8>::new(hrpcable_with_pulleys(radius, 7)).unwrap();
        let mut worst = 0.0_f64;
        let mut worst_unit = 0.0_f64;
        for x in &poses {
            let gp = cable_geometry(&pulley, KinematicModel::Pulley, x).unwrap();
            let g0 = cable_geometry(&point, KinematicModel::Point, x).unwrap();
            worst = worst.max((gp.lengths - g0.lengths).amax());
            for i in 0..8 {
                worst_unit = worst_unit.max((gp.units[i] - g0.units[i]).norm());
            }
        }
        // The arc is at most pi r and the exit point is within 2 r of a_i.
        assert!(worst <= (std::f64::consts::PI + 2.0) * radius, "r = {radius}: {worst}");
        assert!(worst_unit <= 2.0 * radius, "r = {radius}: {worst_unit}");
        assert!(worst < previous);
        previous = worst;
    }
    // A zero radius is the point model exactly.
    let zero = Robot::<6, 8>::new(hrpcable_with_pulleys(0.0, 7)).unwrap();
    for x in &poses {
        let d = cable_lengths(&zero, KinematicModel::Pulley, x).unwrap()
            - cable_lengths(&point, KinematicModel::Point, x).unwrap();
        assert!(d.amax() < 1e-12);
    }
}

/// Central differences of the lengths in pose coordinates.
fn fd_jacobian<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    model: KinematicModel,
    x: &SVector<f64, N>,
) -> nalgebra::SMatrix<f64, M, N> {
    let h = 1e-6;
    let mut j = nalgebra::SMatrix::<f64, M, N>::zeros();
    for k in 0..N {
        let mut xp = *x;
        let mut xm = *x;
        xp[k] += h;
        xm[k] -= h;
        let d = (cable_lengths(robot, model, &xp).unwrap()
            - cable_lengths(robot, model, &xm).unwrap())
            / (2.0 * h);
        j.set_column(k, &d);
    }
    j
}

fn check_wrench_matrix<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    model: KinematicModel,
    x: &SVector<f64, N>,
    rng: &mut Rng,
) {
    let j = length_jacobian(robot, model, x).unwrap();
    let fd = fd_jacobian(robot, model, x);
    assert!((j - fd).amax() < 1e-7, "{model}: J vs FD {}", (j - fd).amax());
    // ldot = -W^T t along a random twist.
    let t = SVector::<f64, N>::from_fn(|_, _| rng.range(-0.5, 0.5));
    let xdot = robot.pose_rate(x, &t).unwrap();
    let h = 1e-6;
    let fd_rate = (cable_lengths(robot, model, &(x + xdot * h)).unwrap()
        - cable_lengths(robot, model, &(x - xdot * h)).unwrap())
        / (2.0 * h);
    let ldot = cable_velocities(robot, model, x, &t).unwrap();
    assert!((ldot - fd_rate).amax() < 1e-7, "{model}: ldot vs FD");
    let w = wrench_matrix(robot, model, x).unwrap();
    assert!((ldot + w.transpose() * t).amax() < 1e-12);
}

#[test]
fn wrench_matrix_matches_finite_differences_for_both_models() {
    let mut rng = Rng::new(4);
    let point = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let pulley = Robot::<6, 8>::new(hrpcable_with_pulleys(0.08, 11)).unwrap();
    let ipanema = Robot::<6, 8>::new(presets::ipanema1()).unwrap();
    let suspended = Robot::<6, 8>::new(suspended8()).unwrap();
    let planar = Robot::<3, 4>::new(presets::planar4()).unwrap();
    for _ in 0..10 {
        let x = hrp_pose(&mut rng);
        check_wrench_matrix(&point, KinematicModel::Point, &x, &mut rng);
        check_wrench_matrix(&pulley, KinematicModel::Pulley, &x, &mut rng);
        check_wrench_matrix(&pulley, KinematicModel::Point, &x, &mut rng);
        let xi = SVector::<f64, 6>::new(
            rng.range(-0.8, 0.8),
            rng.range(-0.6, 0.6),
            rng.range(0.3, 1.5),
            0.1,
            0.0,
            -0.1,
        );
        check_wrench_matrix(&ipanema, KinematicModel::Pulley, &xi, &mut rng);
        check_wrench_matrix(&suspended, KinematicModel::Point, &suspended_pose(&mut rng), &mut rng);
        check_wrench_matrix(&planar, KinematicModel::Point, &planar_pose(&mut rng), &mut rng);
    }
}

#[test]
fn invalid_pulley_poses_name_the_cable() {
    // Cable 3 (index 2) gets a big pulley whose axis points at the platform.
    let mut model = presets::hrpcable();
    let x = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let robot = Robot::<6, 8>::new(model.clone()).unwrap();
    let b = cable_geometry(&robot, KinematicModel::Point, &x).unwrap().platform_points[2];
    let a = model.cables[2].anchor;
    for c in &mut model.cables {
        c.pulley = Some(Pulley { frame: Matrix3::identity(), radius: 0.05 });
    }
    // Axis along a -> B: the platform point is on the swivel axis.
    let e_z = (b - a).normalize();
    let e_x = e_z.cross(&Vector3::new(0.3, 0.4, 0.5)).normalize();
    let frame = Matrix3::from_columns(&[e_x, e_z.cross(&e_x), e_z]);
    model.cables[2].pulley = Some(Pulley { frame, radius: 0.05 });
    let robot = Robot::<6, 8>::new(model.clone()).unwrap();
    let err = cable_lengths(&robot, KinematicModel::Pulley, &x).unwrap_err();
    assert!(matches!(err, KinematicsError::OnSwivelAxis { cable: 2, .. }), "{err}");
    assert!(err.to_string().contains("cable 3"), "{err}");
    // A pulley so big that the platform point is within 2 r_p of its centre.
    let d = (b - a).norm();
    model.cables[2].pulley = Some(Pulley { frame: Matrix3::identity(), radius: d / 2.0 });
    let robot = Robot::<6, 8>::new(model).unwrap();
    let err = cable_lengths(&robot, KinematicModel::Pulley, &x).unwrap_err();
    assert!(matches!(err, KinematicsError::TooCloseToPulley { cable: 2, .. }), "{err}");
    assert!(err.to_string().contains("cable 3") && err.to_string().contains("BM"), "{err}");
    // The pulley model without pulleys.
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let err = wrench_matrix(&robot, KinematicModel::Pulley, &x).unwrap_err();
    assert_eq!(err, KinematicsError::MissingPulley { cable: 0 });
    // A non-finite pose.
    let mut bad = x;
    bad[4] = f64::NAN;
    let err = cable_lengths(&robot, KinematicModel::Point, &bad).unwrap_err();
    assert!(matches!(err, KinematicsError::NonFinite { field: "pose", index: 4, .. }));
}

#[test]
#[ignore = "needs CDPR_MODEL_CORPUS"]
fn wirex_hrpcables_goes_through_the_same_code() {
    let model = crate::common::wirex_hrpcables();
    let robot = Robot::<6, 8>::new(model).unwrap();
    let x = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let mut rng = Rng::new(5);
    check_wrench_matrix(&robot, KinematicModel::Point, &x, &mut rng);
    if robot.model().cables.iter().all(|c| c.pulley.is_some()) {
        check_wrench_matrix(&robot, KinematicModel::Pulley, &x, &mut rng);
    }
}
