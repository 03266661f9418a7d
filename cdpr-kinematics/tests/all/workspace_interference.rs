//! Interference checks: segment distances against brute force, and cable-cable,
//! cable-platform, cable-obstacle and platform-obstacle cases with known answers.
#![cfg(feature = "std")]

use crate::common::Rng;
use crate::workspace_support::{model, with_box};
use cdpr_kinematics::workspace::{
    Criteria, InterferenceScene, InterferenceSettings, MetricSelection, Obstacle,
    WorkspaceAnalyzer, WorkspaceError, segment_distance,
};
use cdpr_model::{Cable, MotionPattern, Robot, Shape, ShapeProblem, presets};
use nalgebra::{Rotation3, SVector, Vector3};

/// The smallest distance between points sampled along both segments. It exceeds the true
/// distance by at most half a sample spacing on each segment.
fn brute_force(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
    n: usize,
) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..n {
        let a = p0 + (p1 - p0) * (i as f64 / (n - 1) as f64);
        for j in 0..n {
            let b = q0 + (q1 - q0) * (j as f64 / (n - 1) as f64);
            best = best.min((a - b).norm());
        }
    }
    best
}

#[test]
fn segment_distance_matches_brute_force_sampling() {
    let mut rng = Rng::new(42);
    let mut v = || Vector3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
    let mut cases: Vec<[Vector3<f64>; 4]> = (0..60).map(|_| [v(), v(), v(), v()]).collect();
    // Crossing, parallel, collinear-overlapping and touching-at-an-end segments.
    cases.push([
        Vector3::new(-1.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, -1.0, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
    ]);
    cases.push([
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.2, 0.3, 0.0),
        Vector3::new(1.5, 0.3, 0.0),
    ]);
    cases.push([
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.5, 0.0, 0.0),
        Vector3::new(2.0, 0.0, 0.0),
    ]);
    cases.push([
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 1.0, 1.0),
        Vector3::new(1.0, 1.0, 1.0),
        Vector3::new(2.0, 0.0, 5.0),
    ]);
    cases.push([
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(2.0, 1.0, 0.0),
        Vector3::new(3.0, 1.0, 0.0),
    ]);
    let n = 401;
    for [p0, p1, q0, q1] in &cases {
        let exact = segment_distance(p0, p1, q0, q1);
        let sampled = brute_force(p0, p1, q0, q1, n);
        let slack = 0.5 * ((p1 - p0).norm() + (q1 - q0).norm()) / (n - 1) as f64;
        assert!(exact <= sampled + 1e-12, "{exact} > sampled {sampled}");
        assert!(sampled <= exact + slack + 1e-12, "{exact} vs sampled {sampled} (slack {slack})");
        assert!((segment_distance(q1, q0, p0, p1) - exact).abs() < 1e-12, "symmetry");
    }
}

/// Cable 0 runs along x at z = 0, cable 1 along y at z = gap above it, cable 2 shares
/// cable 0's attachment point. The centreline distance is `gap`; capsules of diameter d
/// touch iff d >= gap.
fn crossing_robot(gap: f64) -> Robot<3, 3> {
    let cables = vec![
        Cable::new(Vector3::new(2.0, 0.0, 0.0), Vector3::zeros(), 1.0, 10.0),
        Cable::new(Vector3::new(1.0, 1.0, gap), Vector3::new(1.0, -1.0, gap), 1.0, 10.0),
        Cable::new(Vector3::new(-2.0, 0.0, 0.0), Vector3::zeros(), 1.0, 10.0),
    ];
    Robot::new(model(MotionPattern::Translational, cables, 1.0, Vector3::zeros())).unwrap()
}

#[test]
fn cable_cable_touch_iff_the_centreline_distance_is_at_most_the_diameter() {
    let gap = 0.01;
    let robot = crossing_robot(gap);
    for (diameter, free) in [(0.009, true), (0.011, false)] {
        let opts = InterferenceSettings::default().cable_diameter(diameter);
        let scene = InterferenceScene::new(&robot, &opts).unwrap();
        assert_eq!(
            scene.cable_pairs(),
            &[(0, 1), (1, 2)],
            "the pair sharing an attachment is skipped"
        );
        let analyzer = WorkspaceAnalyzer::new(
            robot.clone(),
            Criteria::interference_free(opts),
            MetricSelection::default(),
        )
        .unwrap();
        let r = analyzer.evaluate_pose(&SVector::zeros()).unwrap();
        let i = r.interference.unwrap();
        assert!((i.min_cable_distance - gap).abs() < 1e-12, "{}", i.min_cable_distance);
        assert_eq!(i.is_free(), free);
        assert_eq!(r.inside, free);
        assert_eq!(i.cable_cable, if free { None } else { Some((0, 1)) });
    }
    // A zero diameter only touches when the centrelines meet.
    let opts = InterferenceSettings::default().cable_diameter(0.0);
    let analyzer = WorkspaceAnalyzer::new(
        robot,
        Criteria::interference_free(opts),
        MetricSelection::default(),
    )
    .unwrap();
    assert!(analyzer.evaluate_pose(&SVector::zeros()).unwrap().interference.unwrap().is_free());
    let touching = WorkspaceAnalyzer::new(
        crossing_robot(0.0),
        Criteria::interference_free(InterferenceSettings::default().cable_diameter(0.0)),
        MetricSelection::default(),
    )
    .unwrap();
    assert_eq!(
        touching.evaluate_pose(&SVector::zeros()).unwrap().interference.unwrap().cable_cable,
        Some((0, 1))
    );
}

/// A 0.2 m cube platform: cable 0 leaves the top face upwards, cable 2 the +x face
/// outwards, cable 1 leaves the bottom face towards an anchor above (through the
/// platform) or below (clear).
fn cube_robot(anchor_1_z: f64) -> Robot<3, 3> {
    let cables = vec![
        Cable::new(Vector3::new(0.0, 0.0, 3.0), Vector3::new(0.0, 0.0, 0.1), 1.0, 10.0),
        Cable::new(Vector3::new(0.0, 0.5, anchor_1_z), Vector3::new(0.0, 0.0, -0.1), 1.0, 10.0),
        Cable::new(Vector3::new(3.0, 0.0, 0.0), Vector3::new(0.1, 0.0, 0.0), 1.0, 10.0),
    ];
    let m = model(MotionPattern::Translational, cables, 1.0, Vector3::zeros());
    Robot::new(with_box(m, Vector3::new(0.1, 0.1, 0.1))).unwrap()
}

#[test]
fn cable_through_the_platform_is_found_and_own_attachments_are_excluded() {
    let opts = InterferenceSettings::default().cable_cable(false);
    for (z, expected) in [(3.0, Some(1)), (-3.0, None)] {
        let robot = cube_robot(z);
        let scene = InterferenceScene::new(&robot, &opts).unwrap();
        assert!(
            (scene.attachment_clearance() - 5.0 * 0.006).abs() < 1e-15,
            "default: five 6 mm diameters"
        );
        let analyzer = WorkspaceAnalyzer::new(
            robot,
            Criteria::interference_free(opts.clone()),
            MetricSelection::default(),
        )
        .unwrap();
        let x = SVector::<f64, 3>::new(0.2, -0.1, 1.0);
        assert_eq!(
            analyzer.evaluate_pose(&x).unwrap().interference.unwrap().cable_platform,
            expected,
            "anchor z = {z}"
        );
    }
    // Without a clearance every cable "touches" the platform at its own attachment.
    let no_clearance = InterferenceSettings::default().cable_cable(false).attachment_clearance(0.0);
    let analyzer = WorkspaceAnalyzer::new(
        cube_robot(-3.0),
        Criteria::interference_free(no_clearance),
        MetricSelection::default(),
    )
    .unwrap();
    assert_eq!(
        analyzer
            .evaluate_pose(&SVector::<f64, 3>::new(0.0, 0.0, 1.0))
            .unwrap()
            .interference
            .unwrap()
            .cable_platform,
        Some(0)
    );
}

/// Cable 0 of the cube robot at p = 0 is the vertical segment x = y = 0, z in [0.1, 3].
#[test]
fn obstacles_are_hit_at_the_closed_form_distance() {
    let robot = cube_robot(-3.0);
    let r = 0.003; // cable radius
    let check = |obstacle: Obstacle| {
        let opts = InterferenceSettings::default()
            .cable_cable(false)
            .cable_platform(false)
            .obstacles(vec![obstacle]);
        let a = WorkspaceAnalyzer::new(
            robot.clone(),
            Criteria::interference_free(opts),
            MetricSelection::default(),
        )
        .unwrap();
        a.evaluate_pose(&SVector::zeros()).unwrap().interference.unwrap()
    };
    // Ball centred 0.3 m from the cable axis.
    assert_eq!(
        check(Obstacle::ball(Vector3::new(0.3, 0.0, 1.5), 0.3 - r - 1e-4)).cable_obstacle,
        None
    );
    assert_eq!(
        check(Obstacle::ball(Vector3::new(0.3, 0.0, 1.5), 0.3 - r + 1e-4)).cable_obstacle,
        Some((0, 0))
    );
    // A cube whose near face is 1 mm / 5 mm from the axis.
    let near = |gap: f64| {
        Obstacle::cuboid(Vector3::new(gap + 0.05, 0.0, 2.0), Vector3::new(0.05, 0.05, 0.05))
    };
    assert_eq!(check(near(0.001)).cable_obstacle, Some((0, 0)));
    assert_eq!(check(near(0.005)).cable_obstacle, None);
    // A cube centred 0.072 m from the axis: its face is 0.022 m away, but turned 45
    // degrees about z its edge comes to 0.072 - 0.05 sqrt(2) = 0.0013 m < r.
    let centred = Obstacle::cuboid(Vector3::new(0.072, 0.0, 2.0), Vector3::new(0.05, 0.05, 0.05));
    assert_eq!(check(centred.clone()).cable_obstacle, None);
    let mut turned = centred;
    turned.rotation =
        *Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_4).matrix();
    assert_eq!(check(turned).cable_obstacle, Some((0, 0)));
    // A tetrahedron with a vertex pointing at the cable.
    let tetra = |tip: f64| {
        Obstacle::convex_hull(vec![
            Vector3::new(tip, 0.0, 1.5),
            Vector3::new(0.5, -0.2, 1.3),
            Vector3::new(0.5, 0.2, 1.3),
            Vector3::new(0.5, 0.0, 1.8),
        ])
    };
    assert_eq!(check(tetra(0.002)).cable_obstacle, Some((0, 0)));
    assert_eq!(check(tetra(0.01)).cable_obstacle, None);
}

/// The one shape type places its centre in its own frame, for obstacles as for the
/// platform: a box offset along the obstacle's x, the obstacle turned 90 degrees about z,
/// lies along the base y.
#[test]
fn a_shape_centre_is_placed_in_its_frame() {
    let robot = cube_robot(-3.0);
    let r = 0.003; // cable radius
    let check = |gap: f64| {
        let shape = Shape::Box {
            center: Vector3::new(gap + 0.05, 0.0, 0.0),
            half_extents: Vector3::new(0.05, 0.02, 0.05),
        };
        let mut obstacle = Obstacle::new(shape, Vector3::new(0.0, 0.0, 2.0));
        obstacle.rotation =
            *Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2).matrix();
        let opts = InterferenceSettings::default().cable_cable(false).obstacle(obstacle);
        let a = WorkspaceAnalyzer::new(
            robot.clone(),
            Criteria::interference_free(opts),
            MetricSelection::default(),
        )
        .unwrap();
        a.evaluate_pose(&SVector::zeros()).unwrap().interference.unwrap().cable_obstacle
    };
    // The near face is at y = gap from cable 0 (x = y = 0): it touches iff gap <= r. (A
    // centre left unturned, at x = gap + 0.05, would put the face 0.03 m further away.)
    assert_eq!(check(r - 1e-4), Some((0, 0)));
    assert_eq!(check(r + 1e-4), None);
}

/// A ball platform, off the reference point, against a ball obstacle: they touch iff the
/// distance of the centres is at most the sum of the radii.
#[test]
fn a_ball_platform_against_a_ball_obstacle() {
    let mut model = cube_robot(-3.0).model().clone();
    model.platform.shape = Some(Shape::Ball { center: Vector3::new(0.0, 0.0, 0.05), radius: 0.1 });
    let robot = Robot::<3, 3>::new(model).unwrap();
    let check = |x: f64| {
        let opts = InterferenceSettings::default()
            .cable_cable(false)
            .cable_platform(false)
            .obstacle(Obstacle::ball(Vector3::new(1.0, 0.0, 0.05), 0.2));
        let a = WorkspaceAnalyzer::new(
            robot.clone(),
            Criteria::interference_free(opts),
            MetricSelection::default(),
        )
        .unwrap();
        a.evaluate_pose(&SVector::<f64, 3>::new(x, 0.0, 0.0)).unwrap().interference.unwrap()
    };
    // Centres 1 - x apart, radii 0.1 + 0.2: they touch from x = 0.7 on.
    assert_eq!(check(0.7 - 1e-4).platform_obstacle, None);
    assert_eq!(check(0.7 + 1e-4).platform_obstacle, Some(0));
}

#[test]
fn platform_against_obstacles() {
    let robot = cube_robot(-3.0);
    let check = |radius: f64| {
        let opts = InterferenceSettings::default()
            .cable_cable(false)
            .cable_platform(false)
            .obstacles(vec![Obstacle::ball(Vector3::new(1.0, 0.0, 0.0), radius)]);
        let a = WorkspaceAnalyzer::new(
            robot.clone(),
            Criteria::interference_free(opts),
            MetricSelection::default(),
        )
        .unwrap();
        // Platform at x = 0.5: its +x face at 0.6 m, 0.4 m from the ball's centre.
        a.evaluate_pose(&SVector::<f64, 3>::new(0.5, 0.0, 0.0)).unwrap().interference.unwrap()
    };
    assert_eq!(check(0.35).platform_obstacle, None);
    assert_eq!(check(0.45).platform_obstacle, Some(0));
}

#[test]
fn hrpcable_is_interference_free_at_the_centre() {
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let analyzer = WorkspaceAnalyzer::new(
        robot,
        Criteria::interference_free(InterferenceSettings::default()),
        MetricSelection::default(),
    )
    .unwrap();
    let r = analyzer.evaluate_pose(&SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0)).unwrap();
    let i = r.interference.unwrap();
    assert!(i.is_free(), "{i:?}");
    assert!(i.min_cable_distance > 0.006 && i.min_cable_distance.is_finite());
}

#[test]
fn bad_geometry_is_an_error() {
    let robot = cube_robot(3.0);
    let bad = |o: Obstacle| {
        let opts = InterferenceSettings::default()
            .obstacles(vec![Obstacle::ball(Vector3::zeros(), 1.0), o]);
        InterferenceScene::new(&robot, &opts).unwrap_err()
    };
    assert!(matches!(
        bad(Obstacle::ball(Vector3::zeros(), -1.0)),
        WorkspaceError::InvalidObstacle {
            index: 1,
            problem: ShapeProblem::NonPositive { field: "radius", value: -1.0 }
        }
    ));
    let flat_box = bad(Obstacle::cuboid(Vector3::zeros(), Vector3::new(1.0, 0.0, 1.0)));
    assert!(matches!(
        flat_box,
        WorkspaceError::InvalidObstacle {
            index: 1,
            problem: ShapeProblem::NonPositive { field: "half_extents", value: 0.0 }
        }
    ));
    assert_eq!(flat_box.to_string(), "obstacle 2: `half_extents` must be positive, got 0");
    let flat = Obstacle::convex_hull(vec![
        Vector3::zeros(),
        Vector3::x(),
        Vector3::y(),
        Vector3::new(1.0, 1.0, 0.0),
    ]);
    assert!(matches!(
        bad(flat),
        WorkspaceError::InvalidObstacle { index: 1, problem: ShapeProblem::Flat }
    ));
    let mut skew = Obstacle::ball(Vector3::zeros(), 1.0);
    skew.rotation[(0, 1)] = 0.5;
    assert!(matches!(bad(skew), WorkspaceError::InvalidObstaclePose { index: 1, .. }));
    let mut lost = Obstacle::ball(Vector3::zeros(), 1.0);
    lost.position.y = f64::NAN;
    assert!(matches!(bad(lost), WorkspaceError::InvalidObstaclePose { index: 1, .. }));
    let opts = InterferenceSettings::default().cable_diameter(-0.1);
    assert!(matches!(
        InterferenceScene::new(&robot, &opts),
        Err(WorkspaceError::OutOfRange { .. })
    ));
}
