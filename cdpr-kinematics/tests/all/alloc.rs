//! The fixed-size path allocates nothing after construction: IK (both models), the
//! differential kinematics, FK (including Levenberg-Marquardt steps), twist estimation,
//! trajectory sampling and the MPC window, and every tension distribution method.
//!
//! The counter counts the allocations of the measuring thread only, so the other tests
//! of the binary may run meanwhile.

use crate::common::{Rng, hrp_pose, hrpcable_with_pulleys};
use cdpr_kinematics::trajectory::WaypointPath;
use cdpr_kinematics::{
    ForwardKinematics, KinematicModel, Reference, TdMethod, TensionDistribution, cable_geometry,
    cable_kinematics, cable_lengths, estimate_twist, length_jacobian, reference_window,
    wrench_matrix,
};
use cdpr_model::{MotionPattern, Robot, presets};
use nalgebra::SVector;

#[test]
fn the_fixed_size_path_does_not_allocate() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let pulley = Robot::<6, 8>::new(hrpcable_with_pulleys(0.08, 2)).unwrap();
    let mut rng = Rng::new(41);
    let poses: Vec<_> = (0..20).map(|_| hrp_pose(&mut rng)).collect();
    let twist = SVector::<f64, 6>::new(0.1, -0.2, 0.05, 0.1, 0.0, -0.1);
    let fk = ForwardKinematics::new(KinematicModel::Point);
    let lengths: Vec<_> =
        poses.iter().map(|x| cable_lengths(&robot, KinematicModel::Point, x).unwrap()).collect();
    let singular = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0);
    let p = |x: f64, z: f64| SVector::<f64, 6>::new(x, 0.0, z, 0.0, 0.0, 0.0);
    let path = WaypointPath::builder(MotionPattern::Spatial, p(0.0, 1.0))
        .dwell(2.0)
        .segment(p(-1.5, 1.5), 6.0)
        .build()
        .unwrap();
    let mut window = vec![0.0; 2 * 6 * 6];
    let mut solvers: Vec<_> =
        TdMethod::ALL.iter().map(|&m| TensionDistribution::<6, 8>::new(m).unwrap()).collect();
    // Warm up once (the QP's first solve sizes nothing, but be fair to lazy paths).
    for td in &mut solvers {
        td.distribute_at_pose(&robot, KinematicModel::Point, &poses[0], None).unwrap();
    }
    let mut sink = 0.0;
    let info = allocation_counter::measure(|| {
        for (x, l) in poses.iter().zip(&lengths) {
            for (r, model) in [(&robot, KinematicModel::Point), (&pulley, KinematicModel::Pulley)] {
                sink += cable_geometry(r, model, x).unwrap().lengths[0];
                sink += wrench_matrix(r, model, x).unwrap()[(0, 0)];
                sink += length_jacobian(r, model, x).unwrap()[(0, 0)];
                sink += cable_kinematics(r, model, x, &twist, &twist).unwrap().accelerations[0];
                sink += estimate_twist(r, model, x, &SVector::repeat(0.01)).unwrap()[0];
            }
            let start = x + SVector::<f64, 6>::new(0.001, -0.001, 0.001, 0.0087, -0.0087, 0.0087);
            sink += fk.solve(&robot, l, &start).unwrap().pose[0];
            // From the Euler singularity: Levenberg-Marquardt steps.
            sink += fk.solve(&robot, l, &singular).unwrap().pose[0];
            for td in &mut solvers {
                // Tight limits too, so that the infeasible paths (QP certificate and box
                // fallback, empty polygon) run.
                let r = td.distribute_at_pose(&robot, KinematicModel::Point, x, None).unwrap();
                sink += r.tensions[0];
                let wm = wrench_matrix(&robot, KinematicModel::Point, x).unwrap();
                let w = robot.gravity_wrench(x);
                let r = td
                    .distribute(&w, &wm, &SVector::repeat(100.0), &SVector::repeat(150.0))
                    .unwrap();
                sink += r.tensions[0];
            }
        }
        for k in 0..500 {
            let s = path.sample(k as f64 * 0.02);
            sink += s.twist_rate[0];
            reference_window(&path, k as f64 * 0.02, 0.01, 6, &mut window).unwrap();
            sink += window[3];
        }
        for s in cdpr_kinematics::fixed_step_samples(&path, 0.1).unwrap() {
            sink += s.pose[2];
        }
    });
    assert!(sink.is_finite());
    assert_eq!(info.count_total, 0, "{info:?}");
    // The counter does see allocations (so the zero above means something).
    let control = allocation_counter::measure(|| {
        std::hint::black_box(TensionDistribution::<6, 8>::new(TdMethod::Qp).unwrap());
    });
    assert!(control.count_total > 0);
}

/// With m = n the QP method solves the square system (and falls back to the box QP when
/// the solution leaves the limits): without allocating either.
#[test]
fn the_square_qp_does_not_allocate() {
    let robot = Robot::<6, 6>::new(crate::common::octahedron6()).unwrap();
    let x = SVector::<f64, 6>::new(0.05, -0.03, 1.5, 0.02, -0.01, 0.03);
    let wm = wrench_matrix(&robot, KinematicModel::Point, &x).unwrap();
    let w = robot.gravity_wrench(&x);
    let mut td = TensionDistribution::<6, 6>::new(TdMethod::Qp).unwrap();
    let (lo, hi, tight) = (SVector::repeat(1.0), SVector::repeat(1000.0), SVector::repeat(5.0));
    let mut sink = 0.0;
    let info = allocation_counter::measure(|| {
        for _ in 0..10 {
            sink += td.distribute(&w, &wm, &lo, &hi).unwrap().tensions[0];
            sink += td.distribute(&w, &wm, &lo, &tight).unwrap().tensions[0];
        }
    });
    assert!(sink.is_finite());
    assert_eq!(info.count_total, 0, "{info:?}");
}

/// The workspace evaluator owns its buffers: a pose allocates nothing, with a fixed cable
/// count and with one known at run time (wrench feasibility, the margins, cable lengths,
/// interference; wrench closure and the condition number go through an SVD, which
/// allocates in both).
#[cfg(feature = "std")]
#[test]
fn the_workspace_evaluator_does_not_allocate_per_pose() {
    use cdpr_kinematics::workspace::{
        Criteria, DynWorkspaceAnalyzer, InterferenceSettings, MetricSelection, WorkspaceAnalyzer,
    };
    use cdpr_model::DynRobot;

    let model = presets::hrpcable();
    let mut rng = Rng::new(7);
    let poses: Vec<_> = (0..50).map(|_| hrp_pose(&mut rng)).collect();
    let metrics =
        MetricSelection { capacity_margin: true, tension_margin: true, ..Default::default() };
    let all = Criteria {
        interference: Some(InterferenceSettings::default()),
        cable_length: Some(cdpr_kinematics::workspace::LengthLimits { min: 0.1, max: 10.0 }),
        ..Criteria::static_equilibrium()
    };
    let fixed =
        WorkspaceAnalyzer::new(Robot::<6, 8>::new(model.clone()).unwrap(), all.clone(), metrics)
            .unwrap();
    let dynamic =
        DynWorkspaceAnalyzer::new(DynRobot::<6>::new(model).unwrap(), all, metrics).unwrap();
    let (mut ef, mut ed) = (fixed.evaluator(), dynamic.evaluator());
    // Warm up (the wrench list takes its one entry).
    ef.evaluate(&poses[0]).unwrap();
    ed.evaluate(&poses[0]).unwrap();
    let mut inside = 0;
    let info_fixed = allocation_counter::measure(|| {
        for x in &poses {
            inside += ef.evaluate(x).unwrap().inside as usize;
        }
    });
    let info_dynamic = allocation_counter::measure(|| {
        for x in &poses {
            inside += ed.evaluate(x).unwrap().inside as usize;
        }
    });
    assert!(inside > 0 && inside < 2 * poses.len(), "both answers occur: {inside}");
    assert_eq!(info_fixed.count_total, 0, "fixed: {info_fixed:?}");
    // A pose that fails (not finite) costs no allocation either: the error names the
    // field with a static name and an index.
    let mut bad = poses[1];
    bad[4] = f64::NAN;
    let mut failures = 0;
    let info_failing = allocation_counter::measure(|| {
        for _ in 0..10 {
            failures += ef.evaluate(&bad).is_err() as usize + ed.evaluate(&bad).is_err() as usize;
        }
    });
    assert_eq!(failures, 20);
    assert_eq!(info_failing.count_total, 0, "failing: {info_failing:?}");
    assert_eq!(info_dynamic.count_total, 0, "dynamic: {info_dynamic:?}");
}
