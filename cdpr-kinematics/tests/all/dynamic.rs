//! The run-time cable count against the fixed one: a `DynRobot` gives the same bits as the
//! `Robot<N, M>` of the same model (IK, W and its rate, the Jacobian, FK, twist estimation,
//! every tension distribution method, the workspace criteria and metrics), on random
//! poses of HRPCable and on random robots of random sizes; and a 32-cable robot through
//! everything, checked against formulas written here.
#![cfg(feature = "std")]

use cdpr_kinematics::workspace::{
    Criteria, DynWorkspaceAnalyzer, InterferenceSettings, MetricSelection, OrientationSet,
    PoseGrid, PositionGrid, RequiredWrench, WorkspaceAnalyzer,
};
use cdpr_kinematics::{
    DynTensionDistribution, FkSettings, ForwardKinematics, KinematicModel, KinematicsError,
    TdMethod, TensionDistribution, cable_geometry, cable_kinematics, estimate_twist,
    length_jacobian, wrench_matrix, wrench_matrix_rate,
};
use cdpr_model::{
    Cable, DynRobot, FixedSizeVisitor, FixedSizes, MotionPattern, Pulley, Robot, RobotModel,
    fixed_sizes, presets,
};
use nalgebra::{DVector, SVector, Vector3};
use proptest::prelude::*;

use crate::common::{RandomRotation, Rng, hrp_pose, hrpcable_with_pulleys, rotation_xyz};

/// `a == b` to the bit (NaN equal to NaN), with the values in the message otherwise.
fn same(a: &[f64], b: &[f64], what: &str) -> Result<(), TestCaseError> {
    let equal = a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
    prop_assert!(equal, "{}: fixed {:?} != dynamic {:?}", what, a, b);
    Ok(())
}

/// Everything the kinematics computes at pose `x`, on both instantiations.
fn compare_at<const N: usize, const M: usize>(
    fixed: &Robot<N, M>,
    dynamic: &DynRobot<N>,
    x: &SVector<f64, N>,
    rng: &mut Rng,
) -> Result<(), TestCaseError> {
    let twist = SVector::<f64, N>::from_fn(|_, _| rng.range(-0.3, 0.3));
    let twist_rate = SVector::<f64, N>::from_fn(|_, _| rng.range(-1.0, 1.0));
    let pulleys = fixed.model().cables.iter().all(|c| c.pulley.is_some());
    let models: &[KinematicModel] = if pulleys {
        &[KinematicModel::Point, KinematicModel::Pulley]
    } else {
        &[KinematicModel::Point]
    };
    for &model in models {
        let (gf, gd) = (cable_geometry(fixed, model, x), cable_geometry(dynamic, model, x));
        match (&gf, &gd) {
            (Ok(f), Ok(d)) => {
                same(f.lengths.as_slice(), d.lengths.as_slice(), "lengths")?;
                same(f.free_lengths.as_slice(), d.free_lengths.as_slice(), "free lengths")?;
                same(f.swivel_angles.as_slice(), d.swivel_angles.as_slice(), "swivel")?;
                same(f.wrap_angles.as_slice(), d.wrap_angles.as_slice(), "wrap")?;
                for (a, b, what) in [
                    (&f.units, &d.units, "units"),
                    (&f.exit_points, &d.exit_points, "exit points"),
                    (&f.platform_points, &d.platform_points, "platform points"),
                ] {
                    let a: Vec<f64> = a.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
                    let b: Vec<f64> = b.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
                    same(&a, &b, what)?;
                }
            }
            (Err(f), Err(d)) => {
                prop_assert_eq!(f, d);
                continue;
            }
            _ => return Err(TestCaseError::fail(format!("{model}: {gf:?} against {gd:?}"))),
        }
        let (wf, wd) =
            (wrench_matrix(fixed, model, x).unwrap(), wrench_matrix(dynamic, model, x).unwrap());
        same(wf.as_slice(), wd.as_slice(), "W")?;
        same(
            length_jacobian(fixed, model, x).unwrap().as_slice(),
            length_jacobian(dynamic, model, x).unwrap().as_slice(),
            "J",
        )?;
        same(
            wrench_matrix_rate(fixed, model, x, &twist).unwrap().as_slice(),
            wrench_matrix_rate(dynamic, model, x, &twist).unwrap().as_slice(),
            "Wdot",
        )?;
        let kf = cable_kinematics(fixed, model, x, &twist, &twist_rate).unwrap();
        let kd = cable_kinematics(dynamic, model, x, &twist, &twist_rate).unwrap();
        same(kf.velocities.as_slice(), kd.velocities.as_slice(), "ldot")?;
        same(kf.accelerations.as_slice(), kd.accelerations.as_slice(), "lddot")?;
        let ef = estimate_twist(fixed, model, x, &kf.velocities);
        let ed = estimate_twist(dynamic, model, x, &kd.velocities);
        prop_assert_eq!(ef, ed);

        // FK from a start off the pose, with exact and with noisy lengths.
        let start = x + SVector::<f64, N>::from_fn(|_, _| rng.range(-0.02, 0.02));
        let settings = FkSettings::default().max_iterations(30);
        let fk = ForwardKinematics::with_settings(model, settings);
        let noise = rng.range(0.0, 1e-3);
        let noisy: Vec<f64> = kf.lengths.iter().map(|l| l + noise * rng.range(-1.0, 1.0)).collect();
        for lengths in [kf.lengths.as_slice().to_vec(), noisy] {
            let sf = fk.solve(fixed, &SVector::<f64, M>::from_column_slice(&lengths), &start);
            let sd = fk.solve(dynamic, &DVector::from_vec(lengths), &start);
            prop_assert_eq!(sf, sd);
        }
    }

    // Every tension distribution method that applies, with gravity plus a disturbance and
    // limits from a range of widths (feasible and infeasible cases).
    let wm = wrench_matrix(fixed, KinematicModel::Point, x).unwrap();
    let wd = wrench_matrix(dynamic, KinematicModel::Point, x).unwrap();
    let mut w = fixed.gravity_wrench(x);
    for k in 0..N {
        w[k] += rng.range(-20.0, 20.0);
    }
    let (lo_value, width) = (rng.range(0.0, 50.0), rng.range(20.0, 500.0));
    let lo = SVector::<f64, M>::repeat(lo_value);
    let hi = SVector::<f64, M>::repeat(lo_value + width);
    let (lo_d, hi_d) =
        (DVector::from_column_slice(lo.as_slice()), DVector::from_column_slice(hi.as_slice()));
    for method in TdMethod::ALL {
        let Ok(mut tf) = TensionDistribution::<N, M>::new(method) else {
            prop_assert!(DynTensionDistribution::<N>::for_robot(method, dynamic).is_err());
            continue;
        };
        let mut td = DynTensionDistribution::<N>::for_robot(method, dynamic).unwrap();
        // Twice: the QP's second solve is warm-started.
        for _ in 0..2 {
            let rf = tf.distribute(&w, &wm, &lo, &hi).unwrap();
            let rd = td.distribute(&w, &wd, &lo_d, &hi_d).unwrap();
            same(rf.tensions.as_slice(), rd.tensions.as_slice(), method.name())?;
            prop_assert_eq!(
                (rf.feasible, rf.status, rf.iterations, rf.certificate),
                (rd.feasible, rd.status, rd.iterations, rd.certificate)
            );
            same(
                &[rf.residual, rf.limit_violation],
                &[rd.residual, rd.limit_violation],
                method.name(),
            )?;
        }
    }
    Ok(())
}

/// The workspace criteria and every metric at the poses, on both instantiations.
fn compare_workspace<const N: usize, const M: usize>(
    fixed: &Robot<N, M>,
    dynamic: &DynRobot<N>,
    poses: &[SVector<f64, N>],
) -> Result<(), TestCaseError> {
    let criteria = |wrench| Criteria {
        wrench_feasible: Some(wrench),
        wrench_closure: true,
        interference: Some(InterferenceSettings::default()),
        cable_length: Some(cdpr_kinematics::workspace::LengthLimits { min: 0.5, max: 4.0 }),
    };
    let boxed = RequiredWrench::GravityPlusBox {
        lo: SVector::<f64, N>::repeat(-5.0),
        hi: SVector::<f64, N>::repeat(5.0),
    };
    for wrench in [RequiredWrench::Gravity, boxed] {
        let af = WorkspaceAnalyzer::new(fixed.clone(), criteria(wrench), MetricSelection::all());
        let ad =
            DynWorkspaceAnalyzer::new(dynamic.clone(), criteria(wrench), MetricSelection::all());
        let (af, ad) = match (af, ad) {
            (Ok(af), Ok(ad)) => (af, ad),
            (Err(f), Err(d)) => {
                // The error type holds an I/O error (for files), so it has no PartialEq:
                // the same error prints the same.
                prop_assert_eq!(format!("{f:?}"), format!("{d:?}"));
                continue;
            }
            (f, d) => {
                return Err(TestCaseError::fail(format!("{:?} against {:?}", f.err(), d.err())));
            }
        };
        let (mut ef, mut ed) = (af.evaluator(), ad.evaluator());
        for x in poses {
            match (ef.evaluate(x), ed.evaluate(x)) {
                (Ok(f), Ok(d)) => prop_assert_eq!(f, d),
                (f, d) => prop_assert_eq!(format!("{f:?}"), format!("{d:?}")),
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn hrpcable_dynamic_equals_fixed(seed in any::<u64>()) {
        let mut rng = Rng::new(seed);
        for model in [presets::hrpcable(), hrpcable_with_pulleys(0.05, seed)] {
            let fixed = Robot::<6, 8>::new(model.clone()).unwrap();
            let dynamic = DynRobot::<6>::new(model).unwrap();
            let poses: Vec<_> = (0..4).map(|_| hrp_pose(&mut rng)).collect();
            for x in &poses {
                compare_at(&fixed, &dynamic, x, &mut rng)?;
            }
            compare_workspace(&fixed, &dynamic, &poses)?;
        }
    }

    #[test]
    fn random_robots_dynamic_equals_fixed(seed in any::<u64>()) {
        let mut rng = Rng::new(seed);
        let model = random_robot(&mut rng);
        TestSizes::dispatch(model, Compare { rng }).unwrap()?;
    }
}

fixed_sizes!(
    /// The sizes of the random robots: planar, translational and spatial robots with m = n,
    /// one, two and more redundant cables.
    struct TestSizes = [(3, 3), (3, 4), (3, 5), (3, 7), (6, 6), (6, 7), (6, 8), (6, 9), (6, 12)];
);

/// Compares the instantiations of the robot it is given.
struct Compare {
    rng: Rng,
}

impl FixedSizeVisitor for Compare {
    type Output = Result<(), TestCaseError>;
    fn task(&self) -> &str {
        "the comparison of the instantiations"
    }
    fn visit<const N: usize, const M: usize>(mut self, fixed: Robot<N, M>) -> Self::Output {
        let dynamic = DynRobot::<N>::new(fixed.model().clone()).unwrap();
        let rng = &mut self.rng;
        let pattern = fixed.motion_pattern();
        let poses: Vec<SVector<f64, N>> = (0..3)
            .map(|_| {
                SVector::from_fn(|k, _| match (pattern, k) {
                    (MotionPattern::Spatial, 3..) | (MotionPattern::Planar, 2) => {
                        rng.range(-0.2, 0.2)
                    }
                    (MotionPattern::Planar, _) => rng.range(-0.3, 0.3),
                    (_, 2) => rng.range(0.8, 1.6),
                    _ => rng.range(-0.4, 0.4),
                })
            })
            .collect();
        for x in &poses {
            compare_at(&fixed, &dynamic, x, rng)?;
        }
        compare_workspace(&fixed, &dynamic, &poses)
    }
}

/// A random robot of a [`TestSizes`] size: anchors scattered over a 4 x 4 x 2.5 m frame
/// (z = 0 for planar robots), attachments within 0.3 m, pulleys on every cable or on
/// none, a box-shaped platform on some.
fn random_robot(rng: &mut Rng) -> RobotModel {
    let sizes = TestSizes::sizes();
    let (n, m) = sizes[rng.index(sizes.len())];
    let pattern = match n {
        6 => MotionPattern::Spatial,
        _ if rng.uniform() < 0.5 => MotionPattern::Planar,
        _ => MotionPattern::Translational,
    };
    let planar = pattern == MotionPattern::Planar;
    let mut model = if planar { presets::planar4() } else { presets::hrpcable() };
    model.motion_pattern = pattern;
    if rng.uniform() < 0.5 {
        model.platform.shape = None;
    }
    let pulleys = !planar && rng.uniform() < 0.3;
    model.cables = (0..m)
        .map(|_| {
            let z = |rng: &mut Rng, lo: f64, hi: f64| if planar { 0.0 } else { rng.range(lo, hi) };
            let anchor = Vector3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), z(rng, 0.0, 2.5));
            let attachment =
                Vector3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), z(rng, -0.2, 0.2));
            let lo = rng.range(0.0, 20.0);
            let mut cable = Cable::new(anchor, attachment, lo, lo + rng.range(50.0, 2000.0));
            if pulleys {
                cable.pulley = Some(Pulley { frame: rng.rotation(), radius: rng.range(0.0, 0.05) });
            }
            cable
        })
        .collect();
    model
}

/// The 32-cable robot of the CLI tests: cables on a cylinder of radius 3 m, alternately
/// from the top and the bottom, twists of alternating sign; limits [10, 3000] N.
fn cylinder32() -> RobotModel {
    let mut model = presets::hrpcable();
    model.cables = (0..32)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 32.0;
            let (top, z) = if k % 2 == 0 { (3.0, 0.2) } else { (0.0, -0.2) };
            let twist = if (k / 2) % 2 == 0 { 0.3 } else { -0.3 };
            Cable::new(
                Vector3::new(3.0 * a.cos(), 3.0 * a.sin(), top),
                Vector3::new(0.3 * (a + twist).cos(), 0.3 * (a + twist).sin(), z),
                10.0,
                3000.0,
            )
        })
        .collect();
    model
}

#[test]
fn a_32_cable_robot_checked_against_its_formulas() {
    let model = cylinder32();
    let robot = DynRobot::<6>::new(model.clone()).unwrap();
    let x = SVector::<f64, 6>::new(0.2, -0.1, 1.3, 0.04, -0.03, 0.06);
    let rot = rotation_xyz(x[3], x[4], x[5]);
    let p = Vector3::new(x[0], x[1], x[2]);

    // IK and W from the cable vectors a_i - p - R b_i written out here.
    let lengths = cdpr_kinematics::cable_lengths(&robot, KinematicModel::Point, &x).unwrap();
    let w = wrench_matrix(&robot, KinematicModel::Point, &x).unwrap();
    assert_eq!((w.nrows(), w.ncols(), lengths.len()), (6, 32, 32));
    for (i, c) in model.cables.iter().enumerate() {
        let chord = c.anchor - p - rot * c.attachment;
        assert!((lengths[i] - chord.norm()).abs() < 1e-12, "cable {i}");
        let u = chord / chord.norm();
        let moment = (rot * c.attachment).cross(&u);
        let column = [u.x, u.y, u.z, moment.x, moment.y, moment.z];
        for r in 0..6 {
            assert!((w[(r, i)] - column[r]).abs() < 1e-12, "W[({r}, {i})]");
        }
    }

    // FK recovers the pose the lengths came from, from 5 cm and 3 degrees off.
    let start = x + SVector::<f64, 6>::new(0.05, -0.05, 0.05, 0.05, -0.05, 0.05);
    let sol =
        ForwardKinematics::new(KinematicModel::Point).solve(&robot, &lengths, &start).unwrap();
    assert!(sol.converged() && (sol.pose - x).amax() < 1e-8, "{:?}", sol);

    // Every method that applies: limits and equilibrium checked directly, with the W above
    // and the weight at the centre of mass (the reference point here).
    let gravity = SVector::<f64, 6>::new(0.0, 0.0, -model.platform.mass * 9.81, 0.0, 0.0, 0.0);
    assert_eq!(model.platform.com, Vector3::zeros());
    let (lo, hi) = (DVector::from_element(32, 10.0), DVector::from_element(32, 3000.0));
    for method in TdMethod::ALL {
        let td = DynTensionDistribution::<6>::for_robot(method, &robot);
        if method == TdMethod::Barycentric {
            assert!(matches!(td, Err(KinematicsError::Unsupported { n: 6, m: 32, .. })));
            continue;
        }
        let r = td.unwrap().distribute(&gravity, &w, &lo, &hi).unwrap();
        assert!(r.tensions.iter().all(|t| (10.0..=3000.0).contains(t)), "{method}");
        let residual = (&w * &r.tensions + gravity).norm();
        assert_eq!(r.feasible, residual < 1e-6, "{method}: {residual}");
        assert!(method == TdMethod::ClosedForm || r.feasible, "{method}: {:?}", r.status);
    }

    // The workspace: the middle of the frame is inside, beyond the drawing points nothing
    // is (every cable pulls towards -x there), and the map is the fixed-size robot's.
    let grid = PoseGrid::new(
        PositionGrid::new([4, 4, 3], [-4.0, 4.0, -4.0, 4.0, 0.5, 2.5]).unwrap(),
        OrientationSet::identity(),
    );
    let analyzer = DynWorkspaceAnalyzer::new(
        robot.clone(),
        Criteria::static_equilibrium(),
        MetricSelection::default(),
    )
    .unwrap();
    let centre = SVector::<f64, 6>::new(0.0, 0.0, 1.5, 0.0, 0.0, 0.0);
    assert!(analyzer.evaluate_pose(&centre).unwrap().inside);
    let beyond = SVector::<f64, 6>::new(3.5, 0.0, 1.5, 0.0, 0.0, 0.0);
    assert!(!analyzer.evaluate_pose(&beyond).unwrap().inside);
    let map = analyzer.evaluate_grid(&grid, None).unwrap();
    let fixed = WorkspaceAnalyzer::new(
        Robot::<6, 32>::new(model.clone()).unwrap(),
        Criteria::static_equilibrium(),
        MetricSelection::default(),
    )
    .unwrap();
    assert_eq!(map, fixed.evaluate_grid(&grid, None).unwrap());
    assert!(map.inside_count > 0 && map.inside_count < 48);

    // And the fixed and dynamic instantiations agree on everything else too.
    let fixed = Robot::<6, 32>::new(model).unwrap();
    let mut rng = Rng::new(32);
    compare_at(&fixed, &robot, &x, &mut rng).unwrap();
    compare_workspace(&fixed, &robot, &[x, centre]).unwrap();
}
