//! Interference checks with parry3d-f64: cable-cable, cable-platform, cable-obstacle and
//! platform-obstacle.
//!
//! Cables are the straight segments of the point-anchor model, from the platform point
//! `p + R b_i` to the drawing point `a_i`, swept to capsules of the cable radius.
//!
//! * **Cable-cable.** Two capsules of diameter `d` touch iff their centrelines come
//!   closer than `d`, so the test is `dist(segment_i, segment_j) > d`. Pairs that share a
//!   drawing point or an attachment point (legal in real robots) meet there by design and
//!   are not checked (two straight segments with a common end can only meet elsewhere if
//!   they overlap, which a valid pose does not produce).
//! * **Cable-platform.** Each cable starts on (or inside) the platform it is attached to,
//!   so the neighbourhood of its own attachment point is excluded: the capsule checked
//!   against the platform shape starts at `p + R b_i + delta u_i`, a distance `delta`
//!   (the *attachment clearance*, by default five cable diameters) along the cable from
//!   its attachment. A cable that leaves its attachment into the platform, or wraps
//!   around an edge, still hits the shape beyond `delta`; a cable that leaves the surface
//!   at a grazing angle below about `asin(d / (2 delta))` (about 6 degrees by default) is
//!   reported as touching, which it physically does within a few diameters. Cables are
//!   checked against the whole platform shape, so attachments deep inside a loose
//!   bounding box are reported as interfering: give the shape the platform really has.
//! * **Cable-obstacle**: the whole capsule against each obstacle (cuboid, ball or convex
//!   mesh, placed in the base frame). **Platform-obstacle**: the platform shape against
//!   each obstacle.
//!
//! Touching counts as interference. Planar robots go through the same code (all points
//! at z = 0).

use std::boxed::Box;
use std::vec::Vec;

use nalgebra::{Matrix3, Vector3};
use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::{Ball, Capsule, ConvexPolyhedron, Cuboid, Segment, Shape as Solid};

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim};

use cdpr_model::{CableAllocator, CablePoints, GenericRobot, PlatformFrame, Shape, ShapeProblem};

use super::error::{Result, WorkspaceError, check_finite};

/// Default attachment clearance, in cable diameters.
pub const DEFAULT_CLEARANCE_DIAMETERS: f64 = 5.0;

/// A fixed obstacle in the base frame: a [`Shape`] given in the obstacle's frame, and
/// where that frame is.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// Its shape, in the obstacle frame.
    pub shape: Shape,
    /// Position of the obstacle frame's origin in the base frame (m).
    pub position: Vector3<f64>,
    /// Rotation from the obstacle frame to the base frame.
    pub rotation: Matrix3<f64>,
}

impl Obstacle {
    /// `shape` with its frame at `position`, axes those of the base frame.
    pub fn new(shape: Shape, position: Vector3<f64>) -> Self {
        Obstacle { shape, position, rotation: Matrix3::identity() }
    }

    /// An axis-aligned box centred at `center`.
    pub fn cuboid(center: Vector3<f64>, half_extents: Vector3<f64>) -> Self {
        Obstacle::new(Shape::cuboid(half_extents), center)
    }

    /// A ball.
    pub fn ball(center: Vector3<f64>, radius: f64) -> Self {
        Obstacle::new(Shape::ball(radius), center)
    }

    /// The convex hull of `points` given in the base frame.
    pub fn convex_hull(points: Vec<Vector3<f64>>) -> Self {
        Obstacle::new(Shape::ConvexHull { points }, Vector3::zeros())
    }
}

/// Which interference checks to run, and with what geometry. Build with
/// [`InterferenceSettings::default`] (every check, no obstacles) and the builder methods.
///
/// ```
/// use cdpr_kinematics::workspace::{InterferenceSettings, Obstacle};
/// use nalgebra::Vector3;
///
/// let s = InterferenceSettings::default()
///     .cable_diameter(0.008)
///     .obstacle(Obstacle::ball(Vector3::new(0.0, 0.0, 0.5), 0.2));
/// assert_eq!((s.cable_diameter, s.obstacles.len()), (Some(0.008), 1));
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct InterferenceSettings {
    /// Cable against cable.
    pub cable_cable: bool,
    /// Cable against the platform shape (skipped when the model has no shape).
    pub cable_platform: bool,
    /// Platform shape against the obstacles (skipped when the model has no shape).
    pub platform_obstacle: bool,
    /// Obstacles; every cable is checked against each.
    pub obstacles: Vec<Obstacle>,
    /// Cable diameter (m); `None` takes the model's `cable_properties.diameter`.
    pub cable_diameter: Option<f64>,
    /// Length of cable next to its attachment point excluded from the cable-platform
    /// check (m); `None` takes [`DEFAULT_CLEARANCE_DIAMETERS`] cable diameters.
    pub attachment_clearance: Option<f64>,
}

impl Default for InterferenceSettings {
    /// Every check, no obstacles, the model's cable diameter, the default clearance.
    fn default() -> Self {
        InterferenceSettings {
            cable_cable: true,
            cable_platform: true,
            platform_obstacle: true,
            obstacles: Vec::new(),
            cable_diameter: None,
            attachment_clearance: None,
        }
    }
}

impl InterferenceSettings {
    /// Sets [`InterferenceSettings::cable_cable`].
    pub fn cable_cable(mut self, check: bool) -> Self {
        self.cable_cable = check;
        self
    }
    /// Sets [`InterferenceSettings::cable_platform`].
    pub fn cable_platform(mut self, check: bool) -> Self {
        self.cable_platform = check;
        self
    }
    /// Sets [`InterferenceSettings::platform_obstacle`].
    pub fn platform_obstacle(mut self, check: bool) -> Self {
        self.platform_obstacle = check;
        self
    }
    /// Adds an obstacle.
    pub fn obstacle(mut self, obstacle: Obstacle) -> Self {
        self.obstacles.push(obstacle);
        self
    }
    /// Replaces the obstacles.
    pub fn obstacles(mut self, obstacles: Vec<Obstacle>) -> Self {
        self.obstacles = obstacles;
        self
    }
    /// Sets the cable diameter (m) instead of the model's.
    pub fn cable_diameter(mut self, diameter: f64) -> Self {
        self.cable_diameter = Some(diameter);
        self
    }
    /// Sets the attachment clearance (m) instead of the default.
    pub fn attachment_clearance(mut self, clearance: f64) -> Self {
        self.attachment_clearance = Some(clearance);
        self
    }
}

/// What the interference checks found at one pose. Indices count from 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InterferenceReport {
    /// The first pair of cables found touching.
    pub cable_cable: Option<(usize, usize)>,
    /// The first cable found touching the platform (beyond its attachment clearance).
    pub cable_platform: Option<usize>,
    /// The first (cable, obstacle) pair found touching.
    pub cable_obstacle: Option<(usize, usize)>,
    /// The first obstacle found touching the platform.
    pub platform_obstacle: Option<usize>,
    /// The smallest centreline distance between two checked cables (m), `+inf` when no
    /// pair is checked. The cables touch when it is at most the diameter.
    pub min_cable_distance: f64,
}

impl InterferenceReport {
    /// Whether nothing touches.
    pub fn is_free(&self) -> bool {
        self.cable_cable.is_none()
            && self.cable_platform.is_none()
            && self.cable_obstacle.is_none()
            && self.platform_obstacle.is_none()
    }
}

#[derive(Debug, Clone)]
enum Collider {
    Cuboid(Cuboid),
    Ball(Ball),
    Convex(Box<ConvexPolyhedron>),
}

impl Collider {
    fn shape(&self) -> &dyn Solid {
        match self {
            Collider::Cuboid(s) => s,
            Collider::Ball(s) => s,
            Collider::Convex(s) => s.as_ref(),
        }
    }
}

/// The prepared geometry of the interference checks for one robot: parry shapes built
/// once, the list of cable pairs to check.
#[derive(Debug, Clone)]
pub struct InterferenceScene {
    platform: Option<(Collider, Pose)>,
    obstacles: Vec<(Collider, Pose)>,
    pairs: Vec<(usize, usize)>,
    radius: f64,
    clearance: f64,
    cable_platform: bool,
    platform_obstacle: bool,
}

pub(crate) fn vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

fn pose(position: &Vector3<f64>, rotation: &Matrix3<f64>) -> Pose {
    let m = parry3d_f64::math::Matrix::from_cols(
        vector(&rotation.column(0).into_owned()),
        vector(&rotation.column(1).into_owned()),
        vector(&rotation.column(2).into_owned()),
    );
    Pose::from_parts(vector(position), Rotation::from_mat3(&m).normalize())
}

/// The convex hull of `points`, or `None` when they are (nearly) coplanar: the scatter
/// matrix of the points about their mean must have rank 3 (smallest to largest
/// eigenvalue above 1e-12).
fn hull(points: &[Vector3<f64>]) -> Option<ConvexPolyhedron> {
    if points.len() < 4 {
        return None;
    }
    let mean = points.iter().sum::<Vector3<f64>>() / points.len() as f64;
    let scatter: Matrix3<f64> = points.iter().map(|p| (p - mean) * (p - mean).transpose()).sum();
    let eig = scatter.symmetric_eigenvalues();
    if eig.min().is_nan() || eig.min() <= 1e-12 * eig.max() {
        return None;
    }
    let pts: Vec<Vector> = points.iter().map(vector).collect();
    ConvexPolyhedron::from_convex_hull(&pts)
}

/// The parry solid of a shape, with its placement in the shape's frame: the one place
/// where platform shapes and obstacles become colliders.
fn collider(shape: &Shape) -> core::result::Result<(Collider, Pose), ShapeProblem> {
    shape.check()?;
    Ok(match shape {
        Shape::Box { center, half_extents } => (
            Collider::Cuboid(Cuboid::new(vector(half_extents))),
            pose(center, &Matrix3::identity()),
        ),
        Shape::Ball { center, radius } => {
            (Collider::Ball(Ball::new(*radius)), pose(center, &Matrix3::identity()))
        }
        Shape::ConvexHull { points } => {
            let h = hull(points).ok_or(ShapeProblem::Flat)?;
            (Collider::Convex(Box::new(h)), Pose::IDENTITY)
        }
    })
}

impl InterferenceScene {
    /// Builds the scene for `robot`.
    ///
    /// # Errors
    /// A negative or non-finite diameter or clearance, a degenerate obstacle or platform
    /// hull, a non-finite obstacle pose.
    pub fn new<const N: usize, M: Dim>(
        robot: &GenericRobot<N, M>,
        settings: &InterferenceSettings,
    ) -> Result<Self>
    where
        DefaultAllocator: CableAllocator<N, M>,
    {
        let model = robot.model();
        let diameter = settings.cable_diameter.unwrap_or(model.cable_properties.diameter);
        check_finite("cable_diameter", diameter)?;
        if diameter < 0.0 {
            return Err(WorkspaceError::OutOfRange {
                field: "cable_diameter",
                index: None,
                value: diameter,
                reason: "must be >= 0",
            });
        }
        let clearance =
            settings.attachment_clearance.unwrap_or(DEFAULT_CLEARANCE_DIAMETERS * diameter);
        check_finite("attachment_clearance", clearance)?;
        if clearance < 0.0 {
            return Err(WorkspaceError::OutOfRange {
                field: "attachment_clearance",
                index: None,
                value: clearance,
                reason: "must be >= 0",
            });
        }
        let platform = match &model.platform.shape {
            Some(shape) => Some(collider(shape).map_err(WorkspaceError::InvalidPlatformShape)?),
            None => None,
        };
        let mut obstacles = Vec::with_capacity(settings.obstacles.len());
        for (index, o) in settings.obstacles.iter().enumerate() {
            let bad_pose = |reason| WorkspaceError::InvalidObstaclePose { index, reason };
            if o.position.iter().chain(o.rotation.iter()).any(|v| !v.is_finite()) {
                return Err(bad_pose("non-finite position or rotation"));
            }
            let orth = (o.rotation.transpose() * o.rotation - Matrix3::identity()).abs().max();
            if orth > 1e-9 || (o.rotation.determinant() - 1.0).abs() > 1e-9 {
                return Err(bad_pose("rotation is not orthonormal with determinant 1"));
            }
            let (solid, local) = collider(&o.shape)
                .map_err(|problem| WorkspaceError::InvalidObstacle { index, problem })?;
            obstacles.push((solid, pose(&o.position, &o.rotation) * local));
        }
        let mut pairs = Vec::new();
        if settings.cable_cable {
            let (a, b) = (robot.anchors(), robot.attachments());
            let m = robot.cable_count();
            for i in 0..m {
                for j in i + 1..m {
                    let shared = (a[i] - a[j]).norm() <= 1e-9 || (b[i] - b[j]).norm() <= 1e-9;
                    if !shared {
                        pairs.push((i, j));
                    }
                }
            }
        }
        Ok(InterferenceScene {
            cable_platform: settings.cable_platform && platform.is_some(),
            platform_obstacle: settings.platform_obstacle && platform.is_some(),
            platform,
            obstacles,
            pairs,
            radius: 0.5 * diameter,
            clearance,
        })
    }

    /// The cable diameter used (m).
    pub fn cable_diameter(&self) -> f64 {
        2.0 * self.radius
    }

    /// The attachment clearance used (m).
    pub fn attachment_clearance(&self) -> f64 {
        self.clearance
    }

    /// The cable pairs the cable-cable check looks at.
    pub fn cable_pairs(&self) -> &[(usize, usize)] {
        &self.pairs
    }

    /// Runs the checks for the platform at `frame`, with the cables from
    /// `platform_points[i]` (`p + R b_i`, base frame) to `anchors[i]`.
    ///
    /// # Panics
    /// When the points are fewer than the cables of the robot the scene was built for.
    pub fn check<M: Dim>(
        &self,
        frame: &PlatformFrame,
        platform_points: &CablePoints<M>,
        anchors: &CablePoints<M>,
    ) -> InterferenceReport
    where
        DefaultAllocator: Allocator<M>,
    {
        let m = platform_points.len();
        let mut report =
            InterferenceReport { min_cable_distance: f64::INFINITY, ..Default::default() };
        for &(i, j) in &self.pairs {
            let d = segment_distance(
                &platform_points[i],
                &anchors[i],
                &platform_points[j],
                &anchors[j],
            );
            report.min_cable_distance = report.min_cable_distance.min(d);
            if d <= 2.0 * self.radius && report.cable_cable.is_none() {
                report.cable_cable = Some((i, j));
            }
        }
        let platform_pose = self
            .platform
            .as_ref()
            .map(|(_, local)| pose(&frame.position, &frame.rotation) * *local);
        if self.cable_platform
            && let (Some((collider, _)), Some(pp)) = (&self.platform, &platform_pose)
        {
            for i in 0..m {
                let l = anchors[i] - platform_points[i];
                let len = l.norm();
                if len <= self.clearance {
                    continue;
                }
                let start = platform_points[i] + l * (self.clearance / len);
                let cap = Capsule::new(vector(&start), vector(&anchors[i]), self.radius);
                if touches(&Pose::IDENTITY, &cap, pp, collider.shape()) {
                    report.cable_platform = Some(i);
                    break;
                }
            }
        }
        'cables: for i in 0..m {
            if self.obstacles.is_empty() {
                break;
            }
            let cap = Capsule::new(vector(&platform_points[i]), vector(&anchors[i]), self.radius);
            for (k, (collider, op)) in self.obstacles.iter().enumerate() {
                if touches(&Pose::IDENTITY, &cap, op, collider.shape()) {
                    report.cable_obstacle = Some((i, k));
                    break 'cables;
                }
            }
        }
        if self.platform_obstacle
            && let (Some((collider, _)), Some(pp)) = (&self.platform, &platform_pose)
        {
            for (k, (oc, op)) in self.obstacles.iter().enumerate() {
                if touches(pp, collider.shape(), op, oc.shape()) {
                    report.platform_obstacle = Some(k);
                    break;
                }
            }
        }
        report
    }
}

/// Whether two shapes touch or overlap. Every pair used here is convex, which parry
/// supports; an unsupported pair would count as touching (the conservative answer).
fn touches(p1: &Pose, s1: &dyn Solid, p2: &Pose, s2: &dyn Solid) -> bool {
    query::distance(p1, s1, p2, s2).map(|d| d.distance <= 0.0).unwrap_or(true)
}

/// The distance between the segments `[p0, p1]` and `[q0, q1]` (parry's exact
/// segment-segment distance).
pub fn segment_distance(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> f64 {
    let s1 = Segment::new(vector(p0), vector(p1));
    let s2 = Segment::new(vector(q0), vector(q1));
    query::distance(&Pose::IDENTITY, &s1, &Pose::IDENTITY, &s2).map(|d| d.distance).unwrap_or(0.0)
}
