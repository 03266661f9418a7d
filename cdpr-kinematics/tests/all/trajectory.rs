//! Trajectories: quintic end conditions, twist and twist rate against finite differences of
//! the pose (through the angular velocity of the rotation matrices), the docs/experiments.md
//! paths, fixed-step sampling and the MPC reference window.

use crate::common::rotation_xyz;
use cdpr_kinematics::KinematicsError;
use cdpr_kinematics::trajectory::{
    PointToPoint, Reference, WaypointPath, fixed_step_samples, quintic_blend, reference_window,
};
use cdpr_model::MotionPattern;
use nalgebra::{Matrix3, SVector, Vector3};

fn pose6(p: [f64; 6]) -> SVector<f64, 6> {
    SVector::<f64, 6>::from_row_slice(&p)
}

/// The angular velocity from rotation matrices alone: `omega^ = Rdot R^T`, by central
/// differences of `R(psi(t))` (independent of the S(psi) formula).
fn omega_fd(path: &impl Reference<6>, t: f64, h: f64) -> Vector3<f64> {
    let r = |t: f64| {
        let x = path.sample(t).pose;
        rotation_xyz(x[3], x[4], x[5])
    };
    let r_dot: Matrix3<f64> = (r(t + h) - r(t - h)) / (2.0 * h);
    let w = r_dot * r(t).transpose();
    Vector3::new(w[(2, 1)] - w[(1, 2)], w[(0, 2)] - w[(2, 0)], w[(1, 0)] - w[(0, 1)]) * 0.5
}

#[test]
fn quintic_blend_has_zero_rate_and_acceleration_at_both_ends() {
    assert_eq!(quintic_blend(0.0), (0.0, 0.0, 0.0));
    assert_eq!(quintic_blend(1.0), (1.0, 0.0, 0.0));
    // Derivatives against finite differences inside.
    for &tau in &[0.1, 0.37, 0.5, 0.81] {
        let h = 1e-6;
        let (s, ds, dds) = quintic_blend(tau);
        let (sp, dsp, _) = quintic_blend(tau + h);
        let (sm, dsm, _) = quintic_blend(tau - h);
        assert!((ds - (sp - sm) / (2.0 * h)).abs() < 1e-8);
        assert!((dds - (dsp - dsm) / (2.0 * h)).abs() < 1e-7);
        assert!(s > 0.0 && s < 1.0);
    }
    // Symmetric about the middle.
    assert!((quintic_blend(0.3).0 + quintic_blend(0.7).0 - 1.0).abs() < 1e-15);
}

#[test]
fn twist_and_twist_rate_are_consistent_with_the_pose() {
    let a = pose6([0.1, -0.2, 1.0, 0.3, -0.4, 0.5]);
    let b = pose6([-0.6, 0.4, 1.4, -0.2, 0.5, -0.3]);
    let m = PointToPoint::new(MotionPattern::Spatial, a, b, 3.0).unwrap();
    for &t in &[0.3, 1.1, 1.5, 2.2, 2.9] {
        let s = m.sample(t);
        let h = 1e-5;
        // Linear velocity and acceleration.
        let dp = (m.sample(t + h).pose - m.sample(t - h).pose) / (2.0 * h);
        for k in 0..3 {
            assert!((s.twist[k] - dp[k]).abs() < 1e-8);
        }
        let dv = (m.sample(t + h).twist - m.sample(t - h).twist) / (2.0 * h);
        // Angular velocity from the rotation matrices.
        let w = omega_fd(&m, t, 1e-6);
        for k in 0..3 {
            assert!((s.twist[3 + k] - w[k]).abs() < 1e-8, "omega at {t}: {} vs {}", s.twist, w);
        }
        // The twist rate is the derivative of the twist (omega_dot = S psiddot + Sdot psidot).
        assert!((s.twist_rate - dv).amax() < 1e-7, "twist rate at {t}");
    }
    // A NaN clock gives the start, never a NaN reference.
    assert_eq!(m.sample(f64::NAN).pose, a);
    // Ends: zero twist and twist rate, exact poses.
    for (t, pose) in [(0.0, a), (3.0, b), (-1.0, a), (5.0, b)] {
        let s = m.sample(t);
        assert_eq!(s.pose, pose);
        assert_eq!(s.twist, SVector::<f64, 6>::zeros());
        assert_eq!(s.twist_rate, SVector::<f64, 6>::zeros());
    }
}

fn pick_and_place() -> WaypointPath<6> {
    let p = |x: f64, z: f64| pose6([x, 0.0, z, 0.0, 0.0, 0.0]);
    WaypointPath::builder(MotionPattern::Spatial, p(0.0, 1.0))
        .dwell(2.0)
        .segment(p(-1.5, 1.5), 6.0)
        .dwell(2.0)
        .segment(p(-1.5, 0.9), 4.0)
        .dwell(2.0)
        .segment(p(-1.5, 1.5), 4.0)
        .dwell(2.0)
        .segment(p(1.5, 1.5), 8.0)
        .dwell(2.0)
        .segment(p(1.5, 0.9), 4.0)
        .dwell(2.0)
        .build()
        .unwrap()
}

#[test]
fn the_experiment_paths_have_the_right_timing() {
    let path = pick_and_place();
    assert_eq!(path.duration(), 38.0);
    let waypoints: Vec<_> = path.waypoints().collect();
    assert_eq!(waypoints.len(), 6);
    assert_eq!(waypoints[2], pose6([-1.5, 0.0, 0.9, 0.0, 0.0, 0.0]));
    // Segment boundaries (waypoints) at 2, 8 | 10, 14 | 16, 20 | 22, 30 | 32, 36.
    let arrivals = [(8.0, 1), (14.0, 2), (20.0, 3), (30.0, 4), (36.0, 5)];
    for (t, k) in arrivals {
        let s = path.sample(t);
        assert!((s.pose - waypoints[k]).amax() < 1e-15, "t = {t}");
        assert_eq!(s.twist, SVector::<f64, 6>::zeros());
    }
    // Dwells hold still.
    for t in [0.5, 9.0, 15.5, 21.0, 31.0, 37.0, 40.0] {
        let s = path.sample(t);
        assert_eq!(s.twist, SVector::<f64, 6>::zeros(), "t = {t}");
        assert_eq!(s.twist_rate, SVector::<f64, 6>::zeros(), "t = {t}");
    }
    // Mid-segment: half-way in space (the quintic is symmetric), peak speed 15/8 of the mean.
    let s = path.sample(26.0);
    assert!((s.pose[0] - 0.0).abs() < 1e-15);
    assert!((s.twist[0] - 15.0 / 8.0 * 3.0 / 8.0).abs() < 1e-12);
    // Experiment 3: the vertical payload path.
    let z = |z: f64| pose6([0.0, 0.0, z, 0.0, 0.0, 0.0]);
    let vertical = WaypointPath::builder(MotionPattern::Spatial, z(1.2))
        .dwell(2.0)
        .segment(z(0.8), 5.0)
        .dwell(4.0)
        .segment(z(1.2), 5.0)
        .dwell(2.0)
        .build()
        .unwrap();
    assert_eq!(vertical.duration(), 18.0);
    assert!((vertical.sample(7.0).pose[2] - 0.8).abs() < 1e-15);
    assert!(vertical.sample(4.5).twist[2] < 0.0);
}

#[test]
fn builder_reports_the_first_bad_value() {
    let x = pose6([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let err = WaypointPath::builder(MotionPattern::Spatial, x)
        .segment(x, -1.0)
        .dwell(f64::NAN)
        .build()
        .unwrap_err();
    assert!(
        matches!(err, KinematicsError::InvalidParameter { field: "segment.duration", value, .. } if value == -1.0)
    );
    let err = WaypointPath::builder(MotionPattern::Spatial, x).dwell(-2.0).build().unwrap_err();
    assert!(matches!(err, KinematicsError::InvalidParameter { field: "dwell", .. }));
    let mut bad = x;
    bad[2] = f64::INFINITY;
    let err =
        WaypointPath::builder(MotionPattern::Spatial, x).segment(bad, 1.0).build().unwrap_err();
    assert!(matches!(err, KinematicsError::NonFinite { field: "segment.pose", index: 2, .. }));
    // A pattern whose dof is not N.
    let err = WaypointPath::builder(MotionPattern::Planar, x).build().unwrap_err();
    assert!(matches!(err, KinematicsError::Dimension { .. }));
}

#[test]
fn fixed_step_samples_cover_the_path() {
    let path = pick_and_place();
    let samples: Vec<_> = fixed_step_samples(&path, 0.01).unwrap().collect();
    assert_eq!(samples.len(), 3801);
    assert_eq!(samples[0].time, 0.0);
    assert!((samples[3800].time - 38.0).abs() < 1e-9);
    for (k, s) in samples.iter().enumerate().step_by(97) {
        assert_eq!(s, &path.sample(k as f64 * 0.01));
    }
    assert_eq!(fixed_step_samples(&path, 0.01).unwrap().len(), 3801);
    assert!(fixed_step_samples(&path, 0.0).is_err());
    assert!(fixed_step_samples(&path, f64::NAN).is_err());
}

#[test]
fn reference_window_holds_the_future_states() {
    let path = pick_and_place();
    let (hp, dt, now) = (6, 0.01, 4.123);
    let mut yd = vec![0.0; 2 * 6 * hp];
    reference_window(&path, now, dt, hp, &mut yd).unwrap();
    for k in 0..hp {
        let s = path.sample(now + (k + 1) as f64 * dt);
        let block = &yd[12 * k..12 * (k + 1)];
        assert_eq!(&block[..6], s.pose.as_slice());
        assert_eq!(&block[6..], s.twist.as_slice());
    }
    // Planar references work the same way.
    let a = SVector::<f64, 3>::new(0.0, 0.0, 0.0);
    let b = SVector::<f64, 3>::new(0.3, -0.2, 0.4);
    let m = PointToPoint::new(MotionPattern::Planar, a, b, 1.0).unwrap();
    let mut yd3 = [0.0; 2 * 3 * 4];
    reference_window(&m, 0.5, 0.1, 4, &mut yd3).unwrap();
    let s = m.sample(0.6);
    assert_eq!(&yd3[..3], s.pose.as_slice());
    // Planar twist = pose rate (omega_z = thetadot).
    let h = 1e-6;
    let rate = (m.sample(0.6 + h).pose - m.sample(0.6 - h).pose) / (2.0 * h);
    assert!((SVector::<f64, 3>::from_row_slice(&yd3[3..6]) - rate).amax() < 1e-8);
    // Wrong buffer length.
    let err = reference_window(&path, now, dt, hp, &mut yd[..71]).unwrap_err();
    assert_eq!(err, KinematicsError::Dimension { field: "out", expected: 72, got: 71 });
}
