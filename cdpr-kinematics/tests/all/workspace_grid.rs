//! Grid evaluation: invariance to ordering and threads, volume, progress, validation,
//! and the planar and suspended robots through the same code.
#![cfg(feature = "std")]

use std::sync::Mutex;

use crate::common::Rng;
use crate::workspace_support::{model, null_vector, planar_four_cable, suspended_four_cable};
use cdpr_kinematics::workspace::{
    Criteria, InterferenceSettings, LengthLimits, MetricSelection, OrientationSet, PoseGrid,
    PositionGrid, Progress, StaticsSolver, WorkspaceAnalyzer, WorkspaceError, pose_vector,
};
use cdpr_model::{Cable, MotionPattern, Robot, presets};
use nalgebra::{DMatrix, SVector, Vector3};

/// Runs `f` on a rayon pool of `threads` threads (feature `parallel`), else on this thread.
fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    #[cfg(feature = "parallel")]
    {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(f)
    }
    #[cfg(not(feature = "parallel"))]
    {
        let _ = threads;
        f()
    }
}

fn hrpcable_260() -> Robot<6, 8> {
    let mut m = presets::hrpcable();
    m.set_tension_limits(100.0, 260.0);
    Robot::new(m).unwrap()
}

#[test]
fn membership_is_invariant_to_grid_order_and_thread_count() {
    let criteria = Criteria {
        interference: Some(InterferenceSettings::default()),
        ..Criteria::static_equilibrium()
    };
    let analyzer =
        WorkspaceAnalyzer::new(hrpcable_260(), criteria, MetricSelection::default()).unwrap();
    let orientations =
        OrientationSet::new(vec![Vector3::zeros(), Vector3::new(0.02, -0.02, 0.05)]).unwrap();
    let grid = PoseGrid::new(
        PositionGrid::new([13, 5, 11], [-3.0, 3.0, -1.2, 1.2, 0.2, 2.6]).unwrap(),
        orientations,
    );
    let one = with_threads(1, || analyzer.evaluate_grid(&grid, None)).unwrap();
    let two = with_threads(2, || analyzer.evaluate_grid(&grid, None)).unwrap();
    let three = with_threads(3, || analyzer.evaluate_grid(&grid, None)).unwrap();
    assert_eq!(one.inside, two.inside);
    assert_eq!(one.inside, three.inside);
    assert_eq!(one.reports, two.reports);
    assert!(
        one.inside_count > 10 && one.inside_count < one.points() - 10,
        "{} inside",
        one.inside_count
    );

    // The same poses in a shuffled order, evaluated as a list.
    let poses: Vec<SVector<f64, 6>> = (0..grid.pose_count())
        .map(|k| {
            let (p, o) = grid.pose_parts(k);
            pose_vector::<6>(MotionPattern::Spatial, &p, &o).unwrap()
        })
        .collect();
    let mut order: Vec<usize> = (0..poses.len()).collect();
    let mut rng = Rng::new(3);
    for i in (1..order.len()).rev() {
        let j = (rng.uniform() * (i + 1) as f64) as usize;
        order.swap(i, j);
    }
    let shuffled: Vec<_> = order.iter().map(|&k| poses[k]).collect();
    let reports = with_threads(2, || analyzer.evaluate_poses(&shuffled)).unwrap();
    for (pos, &k) in order.iter().enumerate() {
        assert_eq!(reports[pos].inside, one.reports[k].inside, "pose {k}");
    }
    // And a grid numbered the other way round (z fastest) through single evaluations.
    let mut ev = analyzer.evaluator();
    for iz in (0..11).rev() {
        for iy in 0..5 {
            for ix in (0..13).rev() {
                let index = grid.positions.index(ix, iy, iz);
                for (o, angles) in grid.orientations.angles().iter().enumerate() {
                    let x = pose_vector::<6>(
                        MotionPattern::Spatial,
                        &grid.positions.position(index),
                        angles,
                    )
                    .unwrap();
                    assert_eq!(ev.evaluate(&x).unwrap().inside, one.reports[index * 2 + o].inside);
                }
            }
        }
    }
}

#[test]
fn a_position_is_inside_only_for_every_orientation() {
    let analyzer = WorkspaceAnalyzer::new(
        hrpcable_260(),
        Criteria::static_equilibrium(),
        MetricSelection::default(),
    )
    .unwrap();
    let orientations =
        OrientationSet::grid(Vector3::new(-0.2, -0.2, 0.0), Vector3::new(0.2, 0.2, 0.0), [3, 3, 1])
            .unwrap();
    assert_eq!(orientations.len(), 9);
    let grid = PoseGrid::new(
        PositionGrid::new([9, 1, 9], [-3.0, 3.0, 0.0, 0.0, 0.2, 2.6]).unwrap(),
        orientations,
    );
    let map = analyzer.evaluate_grid(&grid, None).unwrap();
    for p in 0..map.points() {
        assert_eq!(map.inside[p], map.position_reports(p).iter().all(|r| r.inside));
    }
    let fixed = analyzer
        .evaluate_grid(&PoseGrid::new(grid.positions, OrientationSet::identity()), None)
        .unwrap();
    // The total-orientation workspace lies within the constant-orientation one.
    assert!(map.inside.iter().zip(&fixed.inside).all(|(&t, &c)| !t || c));
    assert!(map.inside_count < fixed.inside_count);
}

/// Cable-length workspace of a point mass whose cables all start at the origin: the ball
/// `|p| <= R`. Its grid volume (inside count times cell volume) converges to 4/3 pi R^3.
#[test]
fn volume_is_count_times_cell_volume_and_converges_to_a_ball() {
    let cables =
        (0..4).map(|_| Cable::new(Vector3::zeros(), Vector3::zeros(), 1.0, 10.0)).collect();
    let robot =
        Robot::<3, 4>::new(model(MotionPattern::Translational, cables, 1.0, Vector3::zeros()))
            .unwrap();
    let r = 0.8;
    let criteria =
        Criteria { cable_length: Some(LengthLimits { min: 0.0, max: r }), ..Criteria::default() };
    let analyzer = WorkspaceAnalyzer::new(robot, criteria, MetricSelection::default()).unwrap();
    let grid = PoseGrid::new(
        PositionGrid::new([40, 40, 40], [-1.0, 1.0, -1.0, 1.0, -1.0, 1.0]).unwrap(),
        OrientationSet::identity(),
    );
    let map = analyzer.evaluate_grid(&grid, None).unwrap();
    // Independent count of cell centres in the ball.
    let h = 2.0 / 40.0;
    let mut count = 0;
    for i in 0..40 {
        for j in 0..40 {
            for k in 0..40 {
                let c = |n: usize| -1.0 + (n as f64 + 0.5) * h;
                if (c(i).powi(2) + c(j).powi(2) + c(k).powi(2)).sqrt() <= r {
                    count += 1;
                }
            }
        }
    }
    assert_eq!(map.inside_count, count);
    assert!((map.volume - count as f64 * h.powi(3)).abs() < 1e-12);
    let exact = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    assert!((map.volume - exact).abs() < 0.02 * exact, "{} vs {exact}", map.volume);
    // A slice (one zero-width axis) reports an area.
    let slice = PoseGrid::new(
        PositionGrid::new([40, 40, 1], [-1.0, 1.0, -1.0, 1.0, 0.0, 0.0]).unwrap(),
        OrientationSet::identity(),
    );
    let map = analyzer.evaluate_grid(&slice, None).unwrap();
    let disc = std::f64::consts::PI * r * r;
    assert!((map.volume - disc).abs() < 0.03 * disc, "{} vs {disc}", map.volume);
}

#[test]
fn progress_reaches_the_total() {
    let analyzer = WorkspaceAnalyzer::new(
        hrpcable_260(),
        Criteria::static_equilibrium(),
        MetricSelection::default(),
    )
    .unwrap();
    let grid = PoseGrid::new(
        PositionGrid::new([20, 5, 10], [-3.0, 3.0, -1.0, 1.0, 0.2, 2.6]).unwrap(),
        OrientationSet::identity(),
    );
    let seen = Mutex::new(Vec::new());
    let cb = |p: Progress| seen.lock().unwrap().push(p);
    analyzer.evaluate_grid(&grid, Some(&cb)).unwrap();
    let seen = seen.into_inner().unwrap();
    assert!(seen.len() >= 100, "{} calls", seen.len());
    assert!(seen.iter().all(|p| p.total == 1000 && p.done <= 1000));
    assert!(seen.iter().any(|p| p.done == 1000));
}

#[test]
fn grids_that_do_not_fit_are_errors() {
    assert!(matches!(
        PositionGrid::new([0, 1, 1], [0.0, 1.0, 0.0, 1.0, 0.0, 1.0]),
        Err(WorkspaceError::InvalidGrid { axis: 'x', .. })
    ));
    assert!(matches!(
        PositionGrid::new([2, 2, 2], [0.0, 1.0, 1.0, 0.0, 0.0, 1.0]),
        Err(WorkspaceError::InvalidGrid { axis: 'y', .. })
    ));
    assert!(matches!(
        PositionGrid::new([2, 2, 3], [0.0, 1.0, 0.0, 1.0, 1.0, 1.0]),
        Err(WorkspaceError::InvalidGrid { axis: 'z', .. })
    ));
    assert!(matches!(
        PositionGrid::new([2, 2, 2], [0.0, f64::NAN, 0.0, 1.0, 0.0, 1.0]),
        Err(WorkspaceError::NonFinite { field: "bounds.x1", index: None, .. })
    ));
    let crossed = PositionGrid::new([2, 2, 2], [0.0, 1.0, 1.0, 0.0, 0.0, 1.0]).unwrap_err();
    assert_eq!(
        crossed.to_string(),
        "grid axis y over [1, 0] with 2 points: the lower bound exceeds the upper bound"
    );
    assert!(matches!(
        OrientationSet::new(vec![Vector3::zeros(), Vector3::new(0.0, f64::NAN, 0.0)]),
        Err(WorkspaceError::NonFinite { field: "orientation.beta", index: Some(1), .. })
    ));
    assert!(matches!(
        OrientationSet::grid(Vector3::zeros(), Vector3::zeros(), [1, 0, 1]),
        Err(WorkspaceError::NoOrientations { axis: Some(1) })
    ));
    assert!(matches!(
        OrientationSet::new(vec![]),
        Err(WorkspaceError::NoOrientations { axis: None })
    ));
    let planar = WorkspaceAnalyzer::new(
        Robot::<3, 4>::new(planar_four_cable(1.0, 1.0, 50.0)).unwrap(),
        Criteria::static_equilibrium(),
        MetricSelection::default(),
    )
    .unwrap();
    let thick = PoseGrid::new(
        PositionGrid::new([3, 3, 2], [-0.5, 0.5, -0.5, 0.5, 0.0, 1.0]).unwrap(),
        OrientationSet::identity(),
    );
    let err = planar.evaluate_grid(&thick, None).unwrap_err();
    assert!(err.to_string().contains("nz = 1"), "{err}");
    let tilted = PoseGrid::new(
        PositionGrid::new([3, 3, 1], [-0.5, 0.5, -0.5, 0.5, 0.0, 0.0]).unwrap(),
        OrientationSet::single(Vector3::new(0.1, 0.0, 0.0)),
    );
    let err = planar.evaluate_grid(&tilted, None).unwrap_err();
    assert!(
        matches!(
            err,
            WorkspaceError::Orientation {
                pattern: MotionPattern::Planar,
                angles: [0.1, 0.0, 0.0],
                ..
            }
        ),
        "{err}"
    );
    let suspended = WorkspaceAnalyzer::new(
        Robot::<3, 4>::new(suspended_four_cable(1.0, 1.0, 50.0)).unwrap(),
        Criteria::static_equilibrium(),
        MetricSelection::default(),
    )
    .unwrap();
    let rotated = PoseGrid::new(
        PositionGrid::new([3, 3, 3], [-0.5, 0.5, -0.5, 0.5, 0.5, 1.0]).unwrap(),
        OrientationSet::single(Vector3::new(0.0, 0.0, 0.3)),
    );
    assert!(matches!(
        suspended.evaluate_grid(&rotated, None),
        Err(WorkspaceError::Orientation { .. })
    ));
    let mut ev = suspended.evaluator();
    let err = ev.evaluate(&SVector::<f64, 3>::new(0.0, f64::INFINITY, 1.0)).unwrap_err();
    assert!(matches!(err, WorkspaceError::NonFinite { field: "pose", index: Some(1), .. }));
    assert_eq!(err.to_string(), "`pose[1]` = inf is not finite");
    // A pose vector of another pattern's size.
    assert!(matches!(
        pose_vector::<6>(MotionPattern::Planar, &Vector3::zeros(), &Vector3::zeros()),
        Err(WorkspaceError::Dimension { field: "pose", expected: 3, got: 6 })
    ));
}

/// The planar robot's wrench-closure area through the grid code, against the cofactor
/// null vector at every grid point; the suspended robot's static workspace against the
/// cofactor interval method on every grid point.
#[test]
fn planar_and_suspended_robots_run_through_the_same_grid_code() {
    let planar = Robot::<3, 4>::new(planar_four_cable(1.0, 1.0, 50.0)).unwrap();
    let analyzer = WorkspaceAnalyzer::new(
        planar.clone(),
        Criteria::wrench_closure(),
        MetricSelection::default(),
    )
    .unwrap();
    let grid = PoseGrid::new(
        PositionGrid::new([21, 21, 1], [-0.9, 0.9, -0.9, 0.9, 0.0, 0.0]).unwrap(),
        OrientationSet::single(Vector3::new(0.0, 0.0, 0.3)),
    );
    let map = analyzer.evaluate_grid(&grid, None).unwrap();
    let mut expected = 0;
    for p in 0..map.points() {
        let pos = grid.positions.position(p);
        let w = planar.wrench_matrix(&SVector::<f64, 3>::new(pos.x, pos.y, 0.3));
        let h = null_vector(&DMatrix::from_column_slice(3, 4, w.as_slice()));
        let s = h.amax();
        let closure = h.iter().all(|&v| v > 1e-9 * s) || h.iter().all(|&v| v < -1e-9 * s);
        expected += closure as usize;
        if h.iter().all(|v| v.abs() > 1e-6 * s) {
            assert_eq!(map.inside[p], closure, "position {pos:?}");
        }
    }
    assert!(expected > 20 && expected < map.points(), "{expected}");
    let cell = (1.8 / 21.0) * (1.8 / 21.0);
    assert!(
        (map.volume - map.inside_count as f64 * cell).abs() < 1e-12,
        "planar volume is an area"
    );

    let suspended = Robot::<3, 4>::new(suspended_four_cable(10.0, 1.0, 100.0)).unwrap();
    let analyzer = WorkspaceAnalyzer::new(
        suspended.clone(),
        Criteria::static_equilibrium(),
        MetricSelection::default(),
    )
    .unwrap();
    let grid = PoseGrid::new(
        PositionGrid::new([9, 9, 6], [-2.2, 2.2, -2.2, 2.2, 0.2, 2.8]).unwrap(),
        OrientationSet::identity(),
    );
    let map = analyzer.evaluate_grid(&grid, None).unwrap();
    let mut solver = StaticsSolver::<3, 4>::new();
    for p in 0..map.points() {
        let x = grid.positions.position(p);
        let w = suspended.wrench_matrix(&x);
        let f = -suspended.gravity_wrench(&x);
        let wd = DMatrix::from_column_slice(3, 4, w.as_slice());
        let fd = nalgebra::DVector::from_column_slice(f.as_slice());
        if let Some((l0, l1)) = crate::workspace_support::interval_method(&wd, &fd, 1.0, 100.0)
            && (l1 - l0).abs() > 1e-6
        {
            assert_eq!(map.inside[p], l0 <= l1, "position {x:?}");
        }
        let _ = solver.balances(&w, &-f, suspended.tension_min(), suspended.tension_max()).unwrap();
    }
    assert!(map.inside_count > 0 && map.inside_count < map.points());
}
