//! Shared fixtures of the integration tests: the seeded generator, robots built in code,
//! and an independent rotation.

use cdpr_model::{
    Cable, CableProperties, MotionPattern, Platform, Pulley, RobotModel, Winch, presets,
};
use nalgebra::{Matrix3, Rotation3, SVector, Vector3};

/// The workspace's one seeded generator (`cdpr-rng`).
pub use cdpr_rng::Rng;

/// Random rotations from [`Rng`].
pub trait RandomRotation {
    /// A uniformly random rotation (from a random unit quaternion).
    fn rotation(&mut self) -> Matrix3<f64>;
}

impl RandomRotation for Rng {
    fn rotation(&mut self) -> Matrix3<f64> {
        let q = nalgebra::Quaternion::new(
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
        );
        nalgebra::UnitQuaternion::from_quaternion(q).to_rotation_matrix().into_inner()
    }
}

/// `Rx(a) Ry(b) Rz(c)` from nalgebra's axis-angle rotations (independent of cdpr-model).
pub fn rotation_xyz(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), a);
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), b);
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), c);
    (rx * ry * rz).into_inner()
}

/// A random HRPCable-workspace pose: within 1 m of the centre at 0.6..1.6 m height,
/// angles within +-0.2 rad.
pub fn hrp_pose(rng: &mut Rng) -> SVector<f64, 6> {
    SVector::<f64, 6>::new(
        rng.range(-1.0, 1.0),
        rng.range(-0.6, 0.6),
        rng.range(0.7, 1.5),
        rng.range(-0.2, 0.2),
        rng.range(-0.2, 0.2),
        rng.range(-0.2, 0.2),
    )
}

/// A random pose of the planar preset (well inside its 2.2 x 2.1 m frame).
pub fn planar_pose(rng: &mut Rng) -> SVector<f64, 3> {
    SVector::<f64, 3>::new(rng.range(-0.4, 0.4), rng.range(-0.4, 0.4), rng.range(-0.3, 0.3))
}

/// A random pose of the suspended fixture, below the anchors.
pub fn suspended_pose(rng: &mut Rng) -> SVector<f64, 6> {
    SVector::<f64, 6>::new(
        rng.range(-0.5, 0.5),
        rng.range(-0.4, 0.4),
        rng.range(0.8, 1.6),
        rng.range(-0.1, 0.1),
        rng.range(-0.1, 0.1),
        rng.range(-0.1, 0.1),
    )
}

/// HRPCable's geometry with a pulley of radius `radius` at every drawing point, in a
/// random frame (seeded), for the pulley-model tests.
pub fn hrpcable_with_pulleys(radius: f64, seed: u64) -> RobotModel {
    let mut rng = Rng::new(seed);
    let mut model = presets::hrpcable();
    for c in &mut model.cables {
        c.pulley = Some(Pulley { frame: rng.rotation(), radius });
    }
    model
}

/// A suspended 6-DOF robot with 8 cables, all drawn from 3 m up (like WireX's
/// HRPCables): anchors in pairs near the corners of a 4 x 3 m frame, attachments on the
/// platform's top corners, 20 kg, limits [10, 1500] N.
pub fn suspended8() -> RobotModel {
    let corners = [(-2.0, -1.5), (2.0, -1.5), (2.0, 1.5), (-2.0, 1.5)];
    let platform = [(-0.2, -0.15), (0.2, -0.15), (0.2, 0.15), (-0.2, 0.15)];
    let mut cables = Vec::new();
    for (k, &(ax, ay)) in corners.iter().enumerate() {
        // Two cables per corner, crossing to the neighbouring platform corners.
        let next = platform[(k + 1) % 4];
        let prev = platform[(k + 3) % 4];
        cables.push(Cable::new(
            Vector3::new(ax * 0.95, ay, 3.0),
            Vector3::new(prev.0, prev.1, 0.1),
            10.0,
            1500.0,
        ));
        cables.push(Cable::new(
            Vector3::new(ax, ay * 0.95, 3.0),
            Vector3::new(next.0, next.1, 0.1),
            10.0,
            1500.0,
        ));
    }
    RobotModel {
        name: "suspended fixture".into(),
        motion_pattern: MotionPattern::Spatial,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform {
            mass: 20.0,
            com: Vector3::new(0.0, 0.0, -0.1),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.5, 0.5, 0.8)),
            shape: None,
        },
        gravity: Vector3::new(0.0, 0.0, -9.81),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    }
}

/// A planar 4-cable robot built in code (a 2 x 2 m square frame, crossed cables).
pub fn planar4_in_code() -> RobotModel {
    let a = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    let b = [(-0.1, 0.1), (0.1, 0.1), (0.1, -0.1), (-0.1, -0.1)];
    let cables = a
        .iter()
        .zip(b.iter())
        .map(|(&(ax, ay), &(bx, by))| {
            Cable::new(Vector3::new(ax, ay, 0.0), Vector3::new(bx, by, 0.0), 1.0, 100.0)
        })
        .collect();
    RobotModel {
        name: "planar fixture".into(),
        motion_pattern: MotionPattern::Planar,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform {
            mass: 2.0,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.0, 0.0, 0.05)),
            shape: None,
        },
        // In the plane, so that the planar gravity wrench is not zero.
        gravity: Vector3::new(0.0, -9.81, 0.0),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    }
}

/// The WireX HRPCables file from the folder named by `CDPR_MODEL_CORPUS`. The tests that
/// call this are `#[ignore = "needs CDPR_MODEL_CORPUS"]`; run without the variable they
/// fail here, never pass unchecked.
pub fn wirex_hrpcables() -> RobotModel {
    let dir = std::env::var_os("CDPR_MODEL_CORPUS")
        .expect("CDPR_MODEL_CORPUS is not set: it names the folder of other projects' model files");
    let path = std::path::Path::new(&dir).join("wirex/HRPCables.wcrfx");
    cdpr_model::io::load(&path).expect("HRPCables.wcrfx loads")
}

/// A robot with as many cables as degrees of freedom (m = n = 6): the octahedral
/// suspended robot of NIST's RoboCrane. Three anchor points 3 m up (radius 1.5 m, at 0,
/// 120 and 240 degrees), each drawing two cables to the two nearest of three platform
/// points (radius 0.3 m, at 60, 180 and 300 degrees); 10 kg, limits [1, 1000] N.
pub fn octahedron6() -> RobotModel {
    let at = |r: f64, deg: f64, z: f64| {
        let a = deg.to_radians();
        Vector3::new(r * a.cos(), r * a.sin(), z)
    };
    let cables = (0..6)
        .map(|i| {
            let anchor = at(1.5, 120.0 * (i / 2) as f64, 3.0);
            let side = if i % 2 == 0 { -60.0 } else { 60.0 };
            let attachment = at(0.3, 120.0 * (i / 2) as f64 + side, 0.0);
            Cable::new(anchor, attachment, 1.0, 1000.0)
        })
        .collect();
    RobotModel {
        name: "octahedron".into(),
        motion_pattern: MotionPattern::Spatial,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform {
            mass: 10.0,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.2, 0.2, 0.3)),
            shape: None,
        },
        gravity: Vector3::new(0.0, 0.0, -9.81),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    }
}

/// A translational robot with m = n = 3: a point mass hanging from three anchors 2 m up
/// (radius 1 m, at 0, 120 and 240 degrees); 5 kg, limits [1, 1000] N.
pub fn tripod3() -> RobotModel {
    let cables = (0..3)
        .map(|i| {
            let a = (120.0 * i as f64).to_radians();
            Cable::new(Vector3::new(a.cos(), a.sin(), 2.0), Vector3::zeros(), 1.0, 1000.0)
        })
        .collect();
    RobotModel {
        name: "tripod".into(),
        motion_pattern: MotionPattern::Translational,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform {
            mass: 5.0,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.1, 0.1, 0.1)),
            shape: None,
        },
        gravity: Vector3::new(0.0, 0.0, -9.81),
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    }
}
