//! The per-tick math allocates nothing.

use cdpr_model::{Robot, SingularityError, presets};
use nalgebra::SVector;

#[test]
fn wrench_matrix_and_dynamics_do_not_allocate() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let planar = Robot::<3, 4>::new(presets::planar4()).unwrap();
    let x = SVector::<f64, 6>::new(0.1, -0.2, 1.1, 0.1, -0.05, 0.2);
    let t = SVector::<f64, 6>::new(0.2, 0.1, -0.1, 0.3, -0.2, 0.1);
    let tau = SVector::<f64, 8>::repeat(200.0);
    let xp = SVector::<f64, 3>::new(0.1, 0.2, 0.3);
    let mut sink = 0.0;
    let info = allocation_counter::measure(|| {
        for _ in 0..10 {
            sink += robot.wrench_matrix(&x).sum();
            sink += robot.lengths(&x).sum();
            sink += robot.unit_vectors(&x)[0].x;
            let d = robot.dynamics(&x, &t);
            sink += d.mass[(0, 0)] + d.coriolis[3] + d.gravity[2];
            sink += robot.forward_dynamics(&x, &t, &tau, &SVector::zeros()).unwrap()[2];
            sink += robot.pose_rate(&x, &t).unwrap()[4];
            sink += planar.wrench_matrix(&xp).sum() + planar.dynamics(&xp, &xp).mass[(2, 2)];
        }
    });
    assert!(sink.is_finite());
    assert_eq!(info.count_total, 0, "the per-tick path allocated {} times", info.count_total);
}

#[test]
fn a_singular_pose_fails_without_allocating() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let beta = core::f64::consts::FRAC_PI_2;
    let x = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.3, beta, -0.2);
    let t = SVector::<f64, 6>::new(0.0, 0.0, 0.0, 0.1, 0.2, 0.3);
    let mut failures = Vec::with_capacity(10);
    let info = allocation_counter::measure(|| {
        for _ in 0..10 {
            failures.push(robot.pose_rate(&x, &t).unwrap_err());
        }
    });
    assert_eq!(info.count_total, 0, "the failure allocated {} times", info.count_total);
    assert!(failures.iter().all(|e| *e == SingularityError::EulerAngles { beta }), "{failures:?}");
}
