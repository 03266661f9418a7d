//! Robots and independent reference computations shared by the workspace tests.

use cdpr_model::{Cable, CableProperties, MotionPattern, Platform, RobotModel, Shape, Winch};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// A model with the given cables; platform at the reference point, identity inertia.
pub fn model(
    pattern: MotionPattern,
    cables: Vec<Cable>,
    mass: f64,
    gravity: Vector3<f64>,
) -> RobotModel {
    RobotModel {
        name: "test".into(),
        motion_pattern: pattern,
        cables,
        winch: Winch::default(),
        cable_properties: CableProperties::default(),
        platform: Platform {
            mass,
            com: Vector3::zeros(),
            inertia: Matrix3::identity(),
            shape: None,
        },
        gravity,
        defaulted: Vec::new(),
        import_notes: Vec::new(),
    }
}

/// A point mass held by six cables along the axes, anchored at `+-l e_k`
/// (translational 3-DOF). At the centre `W = [e1, -e1, e2, -e2, e3, -e3]`.
pub fn axis_point_mass(l: f64, mass: f64, lo: f64, hi: f64) -> RobotModel {
    let mut cables = Vec::new();
    for k in 0..3 {
        for s in [1.0, -1.0] {
            let mut a = Vector3::zeros();
            a[k] = s * l;
            cables.push(Cable::new(a, Vector3::zeros(), lo, hi));
        }
    }
    model(MotionPattern::Translational, cables, mass, Vector3::new(0.0, 0.0, -9.81))
}

/// A vertical planar robot (the xy plane vertical, y up, gravity -y): a 2 m square frame
/// with anchors at its corners and a 0.4 m x 0.1 m platform, each platform corner to the
/// nearest anchor. 4 cables, n = 3. (With a square platform the cables would all be
/// radial at theta = 0 and the robot never in wrench closure.)
pub fn planar_four_cable(mass: f64, lo: f64, hi: f64) -> RobotModel {
    let corners = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)];
    let cables = corners
        .iter()
        .map(|&(x, y)| {
            Cable::new(Vector3::new(x, y, 0.0), Vector3::new(0.2 * x, 0.05 * y, 0.0), lo, hi)
        })
        .collect();
    model(MotionPattern::Planar, cables, mass, Vector3::new(0.0, -9.81, 0.0))
}

/// A suspended point-mass robot: four cables from the top corners of a 4 m x 4 m x 3 m
/// frame (translational 3-DOF).
pub fn suspended_four_cable(mass: f64, lo: f64, hi: f64) -> RobotModel {
    let cables = [(2.0, 2.0), (-2.0, 2.0), (-2.0, -2.0), (2.0, -2.0)]
        .iter()
        .map(|&(x, y)| Cable::new(Vector3::new(x, y, 3.0), Vector3::zeros(), lo, hi))
        .collect();
    model(MotionPattern::Translational, cables, mass, Vector3::new(0.0, 0.0, -9.81))
}

/// A box platform shape.
pub fn with_box(mut m: RobotModel, half: Vector3<f64>) -> RobotModel {
    m.platform.shape = Some(Shape::Box { center: Vector3::zeros(), half_extents: half });
    m
}

/// The null vector of an n x (n+1) matrix by cofactors: `h_k = (-1)^k det(W without column k)`.
pub fn null_vector(w: &DMatrix<f64>) -> DVector<f64> {
    let (n, m) = w.shape();
    assert_eq!(m, n + 1);
    DVector::from_fn(m, |k, _| {
        let sub = w.clone().remove_column(k);
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        sign * sub.determinant()
    })
}

/// The answer of the 1-D interval method for m = n + 1: all `tau = tau_p + lambda h`
/// solve `W tau = f`; each bound cuts an interval of lambda. Returns the interval
/// `(lambda_lo, lambda_hi)` scaled by `|h|` (feasible iff lo <= hi) or `None` when `W`
/// has rank < n.
pub fn interval_method(w: &DMatrix<f64>, f: &DVector<f64>, lo: f64, hi: f64) -> Option<(f64, f64)> {
    let wwt = w * w.transpose();
    let inv = wwt.try_inverse()?;
    let tau_p = w.transpose() * inv * f;
    let h = null_vector(w);
    let h = &h / h.norm();
    let (mut l0, mut l1) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..h.len() {
        if h[i].abs() < 1e-12 {
            if tau_p[i] < lo || tau_p[i] > hi {
                return Some((1.0, -1.0));
            }
            continue;
        }
        let (a, b) = ((lo - tau_p[i]) / h[i], (hi - tau_p[i]) / h[i]);
        l0 = l0.max(a.min(b));
        l1 = l1.min(a.max(b));
    }
    Some((l0, l1))
}
