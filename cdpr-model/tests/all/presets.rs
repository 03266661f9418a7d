//! The presets against their published numbers.

use cdpr_model::{MotionPattern, Robot, presets};
use nalgebra::{Matrix3, SVector, Vector3};

/// docs/hrpcable.md#geometry, typed in from the table: (a_i, b_i).
const HRPCABLE: [([f64; 3], [f64; 3]); 8] = [
    ([-4.1948, -1.7756, 3.0136], [-0.2492, 0.2021, 0.1291]),
    ([-3.8532, -1.3288, 0.2429], [-0.2483, 0.2021, -0.2112]),
    ([-3.7834, 1.3632, 0.2441], [-0.2488, -0.2021, -0.2876]),
    ([-4.0968, 1.8087, 3.0151], [-0.1909, -0.2743, 0.2230]),
    ([4.1016, 1.7823, 3.0206], [0.2483, -0.2021, 0.2112]),
    ([3.7872, 1.3318, 0.2484], [0.1887, -0.2749, -0.2987]),
    ([3.7722, -1.3400, 0.2488], [0.2503, 0.2019, -0.2090]),
    ([4.0825, -1.7894, 3.0190], [0.2482, 0.2021, 0.1291]),
];

#[test]
fn hrpcable_matches_the_docs_table() {
    let m = presets::hrpcable();
    assert_eq!(m.motion_pattern, MotionPattern::Spatial);
    assert_eq!(m.cable_count(), 8);
    for (i, (c, (a, b))) in m.cables.iter().zip(HRPCABLE).enumerate() {
        assert_eq!(c.anchor, Vector3::from(a), "a_{}", i + 1);
        assert_eq!(c.attachment, Vector3::from(b), "b_{}", i + 1);
        assert_eq!(
            (c.tension_min, c.tension_max),
            (100.0, 400.0),
            "nominal limits, cable {}",
            i + 1
        );
        assert!(c.pulley.is_none());
    }
    assert_eq!(m.platform.mass, 23.0305);
    assert_eq!(m.platform.com, Vector3::zeros());
    assert_eq!(m.platform.inertia, Matrix3::from_diagonal_element(4.0));
    assert_eq!((m.winch.gear_ratio, m.winch.drum_radius), (25.0, 0.075));
    assert!((m.winch.motor_speed_limit * 60.0 / std::f64::consts::TAU - 6000.0).abs() < 1e-9);
    // 6 mm rope, E = 1.1e11 Pa on the nominal area: EA about 3.1e6 N.
    let ea = 1.1e11 * std::f64::consts::PI * 0.003 * 0.003;
    assert!((m.cable_properties.axial_stiffness - ea).abs() < 1e-6 * ea);
    assert!(m.cable_properties.damping > 0.0);
    assert_eq!(m.gravity, Vector3::new(0.0, 0.0, -9.81));
}

#[test]
fn hrpcable_is_fully_constrained_at_the_home_pose() {
    // m = n + 2 and W of full rank at (0, 0, 1): the robot of the paper is redundant.
    let robot = Robot::<6, 8>::new(presets::hrpcable()).unwrap();
    let x = SVector::<f64, 6>::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    assert_eq!(robot.wrench_matrix(&x).rank(1e-9), 6);
}

#[test]
fn every_preset_builds_its_robot() {
    for name in presets::NAMES {
        let model = presets::by_name(name).unwrap();
        assert_eq!(presets::by_name(&name.to_uppercase()).unwrap(), model);
        let rank = cdpr_model::with_dyn_robot!(model, robot => robot.wrench_matrix(&SVector::zeros()).rank(1e-9)).unwrap();
        assert!(rank >= 3, "{name}");
    }
    assert_eq!(presets::ipanema1().motion_pattern, MotionPattern::Spatial);
    assert_eq!(presets::planar4().motion_pattern, MotionPattern::Planar);
    assert!(presets::by_name("nope").is_err());
}

#[test]
fn ipanema1_and_planar4_numbers() {
    // Typed in from WireX IPAnema.wcrfx / CASPR IPAnema_1 and CASPR KNTU_planar.
    let ip = presets::ipanema1();
    assert_eq!(ip.cables[0].anchor, Vector3::new(-2.0, 1.5, 2.0));
    assert_eq!(ip.cables[6].anchor, Vector3::new(2.0, -1.5, 0.0));
    assert_eq!(ip.cables[2].attachment, Vector3::new(0.06, -0.06, 0.0));
    assert_eq!(ip.cables[0].attachment, ip.cables[4].attachment, "shared platform points");
    assert_eq!(ip.platform.mass, 25.0);
    assert_eq!(ip.platform.inertia, Matrix3::from_diagonal_element(14.0));
    assert!(ip.cables.iter().all(|c| c.tension_max == 720.0 && c.pulley.unwrap().radius == 0.1));
    assert_eq!((ip.winch.drum_radius, ip.winch.gear_ratio), (0.1, 3.0));
    let p4 = presets::planar4();
    assert_eq!(p4.cables[3].anchor, Vector3::new(1.12, 1.05, 0.0));
    assert_eq!(p4.cables[0].attachment, Vector3::new(-0.15, 0.0, 0.0));
    assert_eq!((p4.platform.mass, p4.platform.inertia[(2, 2)]), (5.0, 0.1));
    assert!(p4.cables.iter().all(|c| (c.tension_min, c.tension_max) == (0.001, 60.0)));
}

#[test]
fn the_frames_length_scale_leaves_flat_directions_out() {
    // HRPCable: the z extent of its anchors, the smallest of the three.
    let hrpcable = cdpr_model::presets::hrpcable();
    let (lo, hi) = hrpcable.anchor_box();
    let extents = hi - lo;
    assert_eq!(hrpcable.anchor_box_smallest_extent(), extents.min());
    // Suspended: anchors within 2 cm of one height on a 6 m x 4 m frame.
    let mut suspended = hrpcable.clone();
    for (i, c) in suspended.cables.iter_mut().enumerate() {
        c.anchor = nalgebra::Vector3::new(
            if i % 2 == 0 { -3.0 } else { 3.0 },
            if i % 4 < 2 { -2.0 } else { 2.0 },
            3.0 + 0.0025 * i as f64,
        );
    }
    assert_eq!(suspended.anchor_box_smallest_extent(), 4.0);
    // Planar: z is flat by construction.
    let planar = cdpr_model::presets::planar4();
    let (lo, hi) = planar.anchor_box();
    assert_eq!(planar.anchor_box_smallest_extent(), (hi.x - lo.x).min(hi.y - lo.y));
    // No cables: no scale.
    let mut empty = planar.clone();
    empty.cables.clear();
    assert_eq!(empty.anchor_box_smallest_extent(), f64::INFINITY);
}
