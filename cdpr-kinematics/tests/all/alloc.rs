//! The fixed-size path allocates nothing after construction: IK (both models), the
//! differential kinematics, FK (including Levenberg-Marquardt steps), twist estimation,
//! trajectory sampling and the MPC window, and every tension distribution method.
//!
//! The counter counts the allocations of the measuring thread only, so the other tests
//! of the binary may run meanwhile.

use crate::common::{Rng, hrp_pose, hrpcable_with_pulleys};
use cdpr_kinematics::trajectory::Path;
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
    let path = Path::builder(MotionPattern::Spatial, p(0.0, 1.0))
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
