//! Property tests: random valid models survive a save/load round trip in TOML and JSON,
//! and breaking any one field is rejected with the right error kind, naming the cable
//! and field.

use crate::common::{RandomVectors, Rng};
use cdpr_model::pose::rotation_from_euler_xyz;
use cdpr_model::{
    Cable, CableProperties, ErrorKind, MotionPattern, Platform, Pulley, RobotModel, Shape, Winch,
    io, with_dyn_robot,
};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

/// A number with a random magnitude and all its digits, to exercise the float printing.
fn ugly(rng: &mut Rng, lo_exp: i32, hi_exp: i32) -> f64 {
    let e = lo_exp + rng.index((hi_exp - lo_exp + 1) as usize) as i32;
    let sign = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
    sign * rng.range(1.0, 10.0) * 10f64.powi(e)
}

fn point(rng: &mut Rng, planar: bool, scale: f64) -> Vector3<f64> {
    let v = rng.vec3(scale);
    if planar { Vector3::new(v.x, v.y, 0.0) } else { v }
}

fn random_model(seed: u64) -> RobotModel {
    let mut rng = Rng::new(seed);
    let pattern =
        [MotionPattern::Spatial, MotionPattern::Translational, MotionPattern::Planar][rng.index(3)];
    let planar = pattern.is_planar();
    let n = pattern.dof();
    let m = n + rng.index(5);
    let cables = (0..m)
        .map(|_| {
            let tension_min = if rng.uniform() < 0.2 { 0.0 } else { rng.range(0.0, 100.0) };
            let pulley = (rng.uniform() < 0.5).then(|| Pulley {
                frame: rotation_from_euler_xyz(&rng.vec3(3.0)),
                radius: rng.range(0.0, 0.2),
            });
            Cable {
                anchor: point(&mut rng, planar, 5.0) * 10f64.powi(rng.index(3) as i32 - 1),
                attachment: point(&mut rng, planar, 0.5),
                pulley,
                tension_min,
                tension_max: tension_min + ugly(&mut rng, -2, 4).abs(),
            }
        })
        .collect();
    let turn = rotation_from_euler_xyz(&rng.vec3(3.0));
    let principal = Matrix3::from_diagonal(&Vector3::new(
        ugly(&mut rng, -3, 2).abs(),
        ugly(&mut rng, -3, 2).abs(),
        ugly(&mut rng, -3, 2).abs(),
    ));
    let inertia = turn * principal * turn.transpose();
    let inertia = (inertia + inertia.transpose()) / 2.0;
    let shape = match rng.index(4) {
        0 => None,
        1 => Some(Shape::Box {
            center: rng.vec3(0.1),
            half_extents: rng.vec3(0.5).abs().add_scalar(0.01),
        }),
        2 => Some(Shape::Ball { center: rng.vec3(0.1), radius: ugly(&mut rng, -2, 0).abs() }),
        _ => Some(Shape::ConvexHull {
            points: (0..4 + rng.index(5)).map(|_| rng.vec3(0.5)).collect(),
        }),
    };
    RobotModel {
        name: format!("random robot {seed} \"quoted\" \\ é"),
        motion_pattern: pattern,
        cables,
        winch: Winch {
            drum_radius: ugly(&mut rng, -3, 0).abs(),
            gear_ratio: ugly(&mut rng, 0, 2).abs(),
            motor_speed_limit: ugly(&mut rng, 1, 3).abs(),
            motor_acceleration_limit: ugly(&mut rng, 2, 5).abs(),
            motor_inertia: ugly(&mut rng, -5, -2).abs(),
        },
        cable_properties: CableProperties {
            axial_stiffness: ugly(&mut rng, 4, 7).abs(),
            damping: ugly(&mut rng, 0, 4).abs(),
            mass_per_metre: ugly(&mut rng, -3, 0).abs(),
            diameter: ugly(&mut rng, -4, -2).abs(),
        },
        platform: Platform {
            mass: ugly(&mut rng, -1, 3).abs(),
            com: point(&mut rng, planar, 0.2),
            inertia,
            shape,
        },
        gravity: Vector3::new(0.0, 0.0, -9.81) + rng.vec3(0.1),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    }
}

/// One broken field and what the validation must say about it.
struct Breakage {
    kind: ErrorKind,
    cable: Option<usize>,
    field: &'static str,
}

fn break_model(model: &mut RobotModel, which: usize, rng: &mut Rng) -> Breakage {
    let planar = model.motion_pattern.is_planar();
    let i = rng.index(model.cable_count());
    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][rng.index(3)];
    let cable = Some(i);
    match which {
        0 => {
            let k = rng.index(if planar { 2 } else { 3 });
            model.cables[i].anchor[k] = bad;
            Breakage {
                kind: ErrorKind::NonFinite,
                cable,
                field: ["anchor.x", "anchor.y", "anchor.z"][k],
            }
        }
        1 => {
            let k = rng.index(if planar { 2 } else { 3 });
            model.cables[i].attachment[k] = bad;
            Breakage {
                kind: ErrorKind::NonFinite,
                cable,
                field: ["attachment.x", "attachment.y", "attachment.z"][k],
            }
        }
        2 => {
            model.cables[i].tension_max = bad;
            Breakage { kind: ErrorKind::NonFinite, cable, field: "tension_max" }
        }
        3 => {
            model.cables.truncate(model.dof() - 1 - rng.index(model.dof() - 1));
            Breakage { kind: ErrorKind::TooFewCables, cable: None, field: "cables" }
        }
        4 => {
            model.platform.mass = if rng.uniform() < 0.5 { 0.0 } else { -rng.range(0.1, 10.0) };
            Breakage { kind: ErrorKind::NonPositiveMass, cable: None, field: "platform.mass" }
        }
        5 => {
            model.platform.mass = bad;
            Breakage { kind: ErrorKind::NonFinite, cable: None, field: "platform.mass" }
        }
        6 => {
            // Not positive definite: the planar rule looks at Izz only.
            if planar {
                model.platform.inertia[(2, 2)] = -rng.range(0.0, 1.0);
                Breakage {
                    kind: ErrorKind::InvalidInertia,
                    cable: None,
                    field: "platform.inertia.zz",
                }
            } else {
                let turn = rotation_from_euler_xyz(&rng.vec3(3.0));
                let d = Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, -rng.range(0.01, 1.0)));
                let indefinite = turn * d * turn.transpose();
                model.platform.inertia = (indefinite + indefinite.transpose()) / 2.0;
                Breakage { kind: ErrorKind::InvalidInertia, cable: None, field: "platform.inertia" }
            }
        }
        7 => {
            model.platform.inertia[(0, 1)] += 0.5 * model.platform.inertia.amax().max(1.0);
            Breakage { kind: ErrorKind::InvalidInertia, cable: None, field: "platform.inertia" }
        }
        8 => {
            model.cables[i].tension_min = -rng.range(1e-9, 100.0);
            Breakage { kind: ErrorKind::InvalidTensionLimits, cable, field: "tension_min" }
        }
        9 => {
            let c = &mut model.cables[i];
            c.tension_max =
                c.tension_min - if rng.uniform() < 0.3 { 0.0 } else { rng.range(0.0, 10.0) };
            if c.tension_max < 0.0 {
                c.tension_min += -c.tension_max;
                c.tension_max = c.tension_min;
            }
            Breakage { kind: ErrorKind::InvalidTensionLimits, cable, field: "tension_max" }
        }
        10 => {
            model.winch.drum_radius = -rng.range(0.0, 1.0);
            Breakage { kind: ErrorKind::InvalidWinch, cable: None, field: "winch.drum_radius" }
        }
        11 => {
            model.winch.gear_ratio = -rng.range(0.0, 10.0);
            Breakage { kind: ErrorKind::InvalidWinch, cable: None, field: "winch.gear_ratio" }
        }
        12 => {
            model.platform.com.y = bad;
            Breakage { kind: ErrorKind::NonFinite, cable: None, field: "platform.com.y" }
        }
        13 => {
            model.cables[i].pulley =
                Some(Pulley { frame: Matrix3::identity(), radius: -rng.range(1e-6, 1.0) });
            Breakage { kind: ErrorKind::InvalidWinch, cable, field: "pulley_radius" }
        }
        14 => {
            model.cables[i].pulley = Some(Pulley { frame: Matrix3::identity() * 1.1, radius: 0.1 });
            Breakage { kind: ErrorKind::InvalidRotation, cable, field: "pulley_frame" }
        }
        15 => {
            model.cables[i].tension_min = bad;
            Breakage { kind: ErrorKind::NonFinite, cable, field: "tension_min" }
        }
        16 => {
            model.winch.motor_acceleration_limit =
                if rng.uniform() < 0.5 { 0.0 } else { -rng.range(1.0, 1e4) };
            Breakage {
                kind: ErrorKind::InvalidWinch,
                cable: None,
                field: "winch.motor_acceleration_limit",
            }
        }
        _ => {
            model.winch.motor_inertia = bad;
            Breakage { kind: ErrorKind::NonFinite, cable: None, field: "winch.motor_inertia" }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn random_models_round_trip(seed in any::<u64>()) {
        let model = random_model(seed);
        prop_assert!(model.validate().is_ok(), "{:?}", model.validate());
        let toml = io::to_toml_string(&model).unwrap();
        prop_assert_eq!(&io::from_toml_str(&toml).unwrap(), &model);
        let json = io::to_json_string(&model).unwrap();
        prop_assert_eq!(&io::from_json_str(&json).unwrap(), &model);
    }

    #[test]
    fn every_broken_field_is_named(seed in any::<u64>(), which in 0usize..18) {
        let mut model = random_model(seed);
        let mut rng = Rng::new(seed ^ 0xABCD);
        let expected = break_model(&mut model, which, &mut rng);
        let err = model.validate().unwrap_err();
        prop_assert_eq!(err.kind(), expected.kind, "{}", err);
        prop_assert_eq!(err.cable(), expected.cable, "{}", err);
        prop_assert_eq!(err.field(), Some(expected.field), "{}", err);
        if let Some(c) = expected.cable {
            let cable_text = format!("cable {}", c + 1);
            prop_assert!(err.to_string().contains(&cable_text), "{}", err);
        }
        // The same model through a TOML file (TOML can hold nan and inf) fails the same way.
        let toml = io::to_toml_string(&model).unwrap();
        let from_file = io::from_toml_str(&toml).unwrap_err();
        prop_assert_eq!(from_file.kind(), expected.kind, "{}", from_file);
        prop_assert_eq!(from_file.field(), Some(expected.field));
    }

    #[test]
    fn shared_points_are_legal(seed in any::<u64>()) {
        let mut model = random_model(seed);
        let m = model.cable_count();
        let (anchor, attachment) = (model.cables[0].anchor, model.cables[m - 1].attachment);
        model.cables[1].anchor = anchor;
        model.cables[0].attachment = attachment;
        prop_assert!(model.validate().is_ok());
        // The robot builds (whatever its size) and W is finite away from the shared points.
        let finite = with_dyn_robot!(model, robot => {
            let x = nalgebra::SVector::from_fn(|i, _| if i == 2 { 0.01 } else { 0.0 });
            robot.wrench_matrix(&x).iter().all(|v| v.is_finite())
        });
        prop_assert!(finite.unwrap());
    }
}

#[test]
fn planar_inertia_needs_only_izz() {
    // CASPR's planar files give Ixx = Iyy = 0: legal for a planar robot, not for others.
    let mut model = cdpr_model::presets::planar4();
    model.platform.inertia = Matrix3::from_diagonal(&Vector3::new(0.0, 0.0, 0.2));
    assert!(model.validate().is_ok());
    model.motion_pattern = MotionPattern::Translational;
    let err = model.validate().unwrap_err();
    assert_eq!((err.kind(), err.field()), (ErrorKind::InvalidInertia, Some("platform.inertia")));
}
