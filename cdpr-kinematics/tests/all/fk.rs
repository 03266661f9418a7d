//! Forward kinematics: round trips from random poses with noisy starts (spatial, pulley,
//! planar, suspended), noisy lengths, motor angles, twist estimation.

use crate::common::{
    Rng, hrp_pose, hrpcable_with_pulleys, planar_pose, suspended_pose, suspended8,
};
use cdpr_kinematics::{
    FkStatus, ForwardKinematics, KinematicModel, KinematicsError, WinchCalibration, cable_lengths,
    cable_velocities, estimate_twist,
};
use cdpr_model::{Robot, presets};
use nalgebra::SVector;
use proptest::prelude::*;

fn round_trip<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    model: KinematicModel,
    truth: SVector<f64, N>,
    start_error: SVector<f64, N>,
) -> Result<(), TestCaseError> {
    let lengths = cable_lengths(robot, model, &truth).unwrap();
    let sol = ForwardKinematics::new(model).solve(robot, &lengths, &(truth + start_error)).unwrap();
    prop_assert_eq!(sol.status, FkStatus::Converged, "{:?}", sol);
    prop_assert!((sol.pose - truth).amax() < 1e-7, "pose error {}", (sol.pose - truth).amax());
    prop_assert!(sol.residual <= 1e-9);
    Ok(())
}

fn error6(e: [f64; 6], pos: f64, ang: f64) -> SVector<f64, 6> {
    SVector::<f64, 6>::new(e[0] * pos, e[1] * pos, e[2] * pos, e[3] * ang, e[4] * ang, e[5] * ang)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn hrpcable_round_trip(seed in any::<u64>(), e in prop::array::uniform6(-1.0f64..1.0)) {
        let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
        let truth = hrp_pose(&mut Rng::new(seed));
        // Starts up to 10 cm and 6 degrees off.
        round_trip(&robot, KinematicModel::Point, truth, error6(e, 0.1, 0.1))?;
    }

    #[test]
    fn pulley_round_trip(seed in any::<u64>(), e in prop::array::uniform6(-1.0f64..1.0)) {
        let robot = Robot::<6, 8>::new(hrpcable_with_pulleys(0.08, seed % 5)).unwrap();
        let truth = hrp_pose(&mut Rng::new(seed));
        round_trip(&robot, KinematicModel::Pulley, truth, error6(e, 0.05, 0.05))?;
    }

    #[test]
    fn planar_and_suspended_round_trip(seed in any::<u64>(), e in prop::array::uniform6(-1.0f64..1.0)) {
        let mut rng = Rng::new(seed);
        let planar = Robot::<3, 4>::new(presets::planar4()).unwrap();
        let x = planar_pose(&mut rng);
        round_trip(&planar, KinematicModel::Point, x, SVector::<f64, 3>::new(e[0] * 0.05, e[1] * 0.05, e[2] * 0.05))?;
        let suspended = Robot::<6, 8>::new(suspended8()).unwrap();
        round_trip(&suspended, KinematicModel::Point, suspended_pose(&mut rng), error6(e, 0.05, 0.05))?;
    }
}

#[test]
fn far_and_singular_starts_converge() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let mut rng = Rng::new(8);
    let fk = ForwardKinematics::new(KinematicModel::Point);
    for _ in 0..20 {
        let truth = hrp_pose(&mut rng);
        let lengths = cable_lengths(&robot, KinematicModel::Point, &truth).unwrap();
        // A start 0.8 m and 0.6 rad away.
        let start = truth + SVector::<f64, 6>::new(0.8, -0.5, 0.4, 0.6, -0.5, 0.6);
        let sol = fk.solve(&robot, &lengths, &start).unwrap();
        assert!(sol.converged(), "{sol:?}");
        assert!((sol.pose - truth).amax() < 1e-7, "{sol:?} vs {truth}");
        // At the Euler singularity beta = pi/2 the Jacobian J = -W^T T is rank
        // deficient: Gauss-Newton cannot step, Levenberg-Marquardt must.
        let singular = SVector::<f64, 6>::new(
            truth[0],
            truth[1],
            truth[2],
            0.1,
            std::f64::consts::FRAC_PI_2,
            0.0,
        );
        let sol = fk.solve(&robot, &lengths, &singular).unwrap();
        assert!(sol.damped_steps > 0, "{sol:?}");
        assert!(sol.converged(), "{sol:?}");
        assert!((sol.pose - truth).amax() < 1e-7, "{sol:?} vs {truth}");
    }
}

#[test]
fn noisy_lengths_give_the_least_squares_pose() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let mut rng = Rng::new(9);
    let fk = ForwardKinematics::new(KinematicModel::Point);
    for _ in 0..20 {
        let truth = hrp_pose(&mut rng);
        let noise = SVector::<f64, 8>::from_fn(|_, _| rng.range(-1e-4, 1e-4));
        let lengths = cable_lengths(&robot, KinematicModel::Point, &truth).unwrap() + noise;
        let sol = fk.solve(&robot, &lengths, &truth).unwrap();
        assert_eq!(sol.status, FkStatus::Stationary, "{sol:?}");
        assert!((sol.pose - truth).amax() < 5e-3);
        // At the least-squares pose the residual is orthogonal to the range of J.
        let j = cdpr_kinematics::length_jacobian(&robot, KinematicModel::Point, &sol.pose).unwrap();
        let r = lengths - cable_lengths(&robot, KinematicModel::Point, &sol.pose).unwrap();
        assert!((j.transpose() * r).amax() < 1e-10, "{}", j.transpose() * r);
        assert!((sol.residual - r.norm()).abs() < 1e-15);
        assert!(sol.residual <= noise.norm());
    }
}

#[test]
fn motor_angles_go_through_the_winch_model() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let home = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let q_ref = SVector::<f64, 8>::from_fn(|i, _| 10.0 * i as f64);
    let winch = WinchCalibration::at_pose(&robot, KinematicModel::Point, &home, q_ref).unwrap();
    let truth = SVector::<f64, 6>::new(0.3, -0.2, 1.2, 0.05, 0.02, -0.04);
    let l = cable_lengths(&robot, KinematicModel::Point, &truth).unwrap();
    // l = l_ref - (r_d / N_g)(q - q_ref), written out.
    let l_home = cable_lengths(&robot, KinematicModel::Point, &home).unwrap();
    let q = q_ref - (l - l_home) * (25.0 / 0.075);
    assert!((winch.motor_angles(&l) - q).amax() < 1e-9);
    let sol = ForwardKinematics::new(KinematicModel::Point)
        .solve_from_motor_angles(&robot, &winch, &q, &home)
        .unwrap();
    assert!(sol.converged() && (sol.pose - truth).amax() < 1e-7);
    // Rates: qdot = -(N_g / r_d) ldot.
    let ldot = SVector::<f64, 8>::from_fn(|i, _| 0.01 * i as f64 - 0.03);
    assert!((winch.motor_rates(&ldot) + ldot * (25.0 / 0.075)).amax() < 1e-12);
    assert!((winch.length_rates(&winch.motor_rates(&ldot)) - ldot).amax() < 1e-15);
}

#[test]
fn twist_is_recovered_from_cable_velocities() {
    let mut rng = Rng::new(10);
    let robot = Robot::<6, 8>::new(hrpcable_with_pulleys(0.05, 1)).unwrap();
    for model in [KinematicModel::Point, KinematicModel::Pulley] {
        for _ in 0..10 {
            let x = hrp_pose(&mut rng);
            let t = SVector::<f64, 6>::from_fn(|_, _| rng.range(-1.0, 1.0));
            let ldot = cable_velocities(&robot, model, &x, &t).unwrap();
            let est = estimate_twist(&robot, model, &x, &ldot).unwrap();
            assert!((est - t).amax() < 1e-12);
            // With noise, the estimate is the least-squares fit: the residual is
            // orthogonal to the columns of W^T.
            let noisy = ldot + SVector::<f64, 8>::from_fn(|_, _| rng.range(-1e-3, 1e-3));
            let est = estimate_twist(&robot, model, &x, &noisy).unwrap();
            let w = cdpr_kinematics::wrench_matrix(&robot, model, &x).unwrap();
            assert!((w * (noisy + w.transpose() * est)).amax() < 1e-12);
        }
    }
}

#[test]
fn bad_input_is_an_error() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let fk = ForwardKinematics::new(KinematicModel::Point);
    let guess = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let mut l = cable_lengths(&robot, KinematicModel::Point, &guess).unwrap();
    l[5] = -1.0;
    assert_eq!(
        fk.solve(&robot, &l, &guess).unwrap_err(),
        KinematicsError::NegativeLength { cable: 5, value: -1.0 }
    );
    l[5] = f64::NAN;
    assert!(matches!(
        fk.solve(&robot, &l, &guess).unwrap_err(),
        KinematicsError::NonFinite { field: "lengths", index: 5, .. }
    ));
}

#[test]
#[ignore = "needs CDPR_MODEL_CORPUS"]
fn wirex_hrpcables_round_trip() {
    let model = crate::common::wirex_hrpcables();
    let robot = Robot::<6, 8>::new(model).unwrap();
    let mut rng = Rng::new(12);
    let fk = ForwardKinematics::new(KinematicModel::Point);
    for _ in 0..10 {
        let truth = SVector::<f64, 6>::new(
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
            rng.range(0.5, 1.5),
            rng.range(-0.1, 0.1),
            rng.range(-0.1, 0.1),
            rng.range(-0.1, 0.1),
        );
        let lengths = cable_lengths(&robot, KinematicModel::Point, &truth).unwrap();
        let start = truth + SVector::<f64, 6>::new(0.03, -0.03, 0.03, 0.03, -0.03, 0.03);
        let sol = fk.solve(&robot, &lengths, &start).unwrap();
        assert!(sol.converged() && (sol.pose - truth).amax() < 1e-7, "{sol:?}");
    }
}

#[test]
fn a_twist_that_the_cables_do_not_see_is_a_typed_error() {
    // The tripod's point platform in the plane of its anchors: every cable is horizontal,
    // W has rank 2, and a vertical velocity changes no length.
    let robot = Robot::<3, 3>::new(crate::common::tripod3()).unwrap();
    let x = SVector::<f64, 3>::new(0.0, 0.0, 2.0);
    let err = estimate_twist(&robot, KinematicModel::Point, &x, &SVector::zeros()).unwrap_err();
    assert_eq!(err, KinematicsError::RankDeficient { matrix: "W" });
    // Below the plane the twist is observable again.
    let below = SVector::<f64, 3>::new(0.0, 0.0, 1.0);
    let t = SVector::<f64, 3>::new(0.1, -0.2, 0.3);
    let ldot = cable_velocities(&robot, KinematicModel::Point, &below, &t).unwrap();
    let est = estimate_twist(&robot, KinematicModel::Point, &below, &ldot).unwrap();
    assert!((est - t).amax() < 1e-12, "{est}");
}

/// The default starts from the anchors, computed here by hand: HRPCable's drawing points
/// are at two heights (centroid first), the suspended robot's at one (below first), the
/// planar robot's starts have no z.
#[test]
fn default_fk_starts_follow_the_anchor_heights() {
    use cdpr_kinematics::default_fk_starts;
    let hrp = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let anchors: Vec<_> = hrp.model().cables.iter().map(|c| c.anchor).collect();
    let (sx, sy, sz) =
        anchors.iter().fold((0.0, 0.0, 0.0), |(x, y, z), p| (x + p.x, y + p.y, z + p.z));
    let (cx, cy, cz) = (sx / 8.0, sy / 8.0, sz / 8.0);
    assert!(anchors.iter().any(|p| (p.z - anchors[0].z).abs() > 1e-3), "two heights");
    let at = |z: f64| SVector::<f64, 6>::new(cx, cy, z, 0.0, 0.0, 0.0);
    let starts = default_fk_starts(&hrp);
    for (got, want) in starts.iter().zip([at(cz), at(cz - 1.0), at(cz + 1.0)]) {
        assert!((got - want).amax() < 1e-12, "{got} != {want}");
    }

    let suspended = Robot::<6, 8>::new(suspended8()).unwrap();
    let z = suspended.model().cables[0].anchor.z;
    assert!(suspended.model().cables.iter().all(|c| c.anchor.z == z), "one height");
    let starts = default_fk_starts(&suspended);
    assert_eq!([starts[0][2], starts[1][2], starts[2][2]], [z - 1.0, z + 1.0, z]);

    let planar = Robot::<3, 4>::new(presets::planar4()).unwrap();
    let starts = default_fk_starts(&planar);
    assert!(starts.iter().all(|s| s[2] == 0.0 && *s == starts[0]), "{starts:?}");
}

/// Without a guess the solve is the first start's when that converges, and a later
/// start's when the first does not: the suspended robot's platform hangs below its
/// drawing points, which the first start (1 m below them) reaches.
#[test]
fn solve_from_default_starts_is_the_solve_from_the_first_start_that_converges() {
    use cdpr_kinematics::default_fk_starts;
    let mut rng = Rng::new(7);
    let fk = ForwardKinematics::new(KinematicModel::Point);
    let hrp = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    for _ in 0..20 {
        let truth = hrp_pose(&mut rng);
        let lengths = cable_lengths(&hrp, KinematicModel::Point, &truth).unwrap();
        let sol = fk.solve_from_default_starts(&hrp, &lengths).unwrap();
        let first = default_fk_starts(&hrp)
            .iter()
            .map(|s| fk.solve(&hrp, &lengths, s).unwrap())
            .find(|s| s.converged())
            .unwrap();
        assert_eq!(sol, first);
        assert!((sol.pose - truth).amax() < 1e-7);
    }
    let negative = nalgebra::SVector::<f64, 8>::repeat(-1.0);
    assert!(matches!(
        fk.solve_from_default_starts(&hrp, &negative),
        Err(KinematicsError::NegativeLength { cable: 0, .. })
    ));
}
