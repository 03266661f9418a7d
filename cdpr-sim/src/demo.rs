//! The demo scenario: a slow move for any robot, chosen from its own model, so that a new
//! model file gets a working closed loop with one command (`cdpr simulate --robot R
//! --scenario demo`).
//!
//! How the poses are chosen ([`demo_scenario`]):
//!
//! 1. **A margin on the limits.** Every cable's range `[tau_min, tau_max]` is narrowed
//!    by a share of its width at both ends, 20 % first ([`DEMO_TENSION_MARGINS`]); the
//!    poses must hold the platform's weight within the narrowed range, so that the closed
//!    loop has room for the dynamic tensions of the move, the sensor noise and the inner
//!    loop's error. When steps 2 to 4 find no move, the share is halved and so on, down
//!    to 0.5 %.
//! 2. **Candidates.** A grid over the box of the cable anchors, narrowed by 2 % of
//!    its extent on every side, and extended by the box's largest extent `L` along
//!    gravity: a suspended robot (all anchors above the platform) hangs below its
//!    anchors, where a fully constrained robot's poses are inside the box. Planar robots
//!    use the x-y plane. The orientation is zero; when no candidate is inside at zero,
//!    the search turns the platform step by step towards the orientation that hangs its
//!    centre of mass below its origin (a quarter of that rotation, a half, ...), and takes
//!    the first orientation with a candidate inside.
//! 3. **The start** is the candidate with the largest capacity margin (the wrench it can
//!    still add in its weakest direction, [`capacity_margin`](cdpr_kinematics::workspace::capacity_margin))
//!    within the narrowed limits: the pose farthest inside the static workspace.
//! 4. **The goal** lies `d = min(L / 10, 0.2 m)` away along a coordinate axis (+x, -x,
//!    +y, -y, then +z, -z); every pose of the straight path to it, checked at a tenth of
//!    `d`, must be inside. Of the axes that pass, the path with the largest smallest
//!    margin wins; when none passes, `d` is halved, twice at most.
//! 5. **The timing.** Quintic moves out and back, each of duration
//!    `T = max(2 s, 15 d / (8 v))` rounded up to half a second, with the peak speed
//!    `v` = [`DEMO_PEAK_SPEED`]; one second of rest before, between and after. `--quick`
//!    stops after the first move and its rest.
//!
//! The scenario gives no tension limits: a run takes each cable's own from the model.

use cdpr_kinematics::workspace::{
    Criteria, DynWorkspaceAnalyzer, MetricSelection, PositionGrid, pose_vector,
};
use cdpr_model::pose::euler_xyz_from_rotation;
use cdpr_model::{MotionPattern, RobotModel};
use nalgebra::{SVector, Vector3};

use crate::scenario::{SCENARIO_FORMAT, Scenario, ScenarioError, Segment};

/// Shares of each cable's tension range left free at either end at the demo's poses, in
/// the order tried: the first with which the search finds a move is used. A suspended
/// robot whose limits are far above its platform's weight (`tau_min = 0`, `tau_max =
/// 720 N`, a 5 kg platform) cannot keep every cable a fifth of its range above its
/// minimum, so the margin shrinks until the poses exist.
pub const DEMO_TENSION_MARGINS: [f64; 6] = [0.2, 0.1, 0.05, 0.02, 0.01, 0.005];

/// Peak speed of the demo's moves (m/s): half the 0.1 m/s of a "slow move".
pub const DEMO_PEAK_SPEED: f64 = 0.05;

/// The longest demo move (m).
pub const DEMO_MAX_DISTANCE: f64 = 0.2;

/// The demo move as a share of the largest extent of the anchors' box.
pub const DEMO_DISTANCE_FRACTION: f64 = 0.1;

/// The name of the demo scenario.
pub const DEMO_NAME: &str = "demo";

/// Grid points per axis of the candidate search (spatial robots: along gravity, over
/// the box and the extension below it, [`AXIS_POINTS_ALONG_GRAVITY`]).
const AXIS_POINTS: usize = 15;
const AXIS_POINTS_ALONG_GRAVITY: usize = 21;
const PLANAR_AXIS_POINTS: usize = 61;

/// The move of [`plan_move`] with every cable's range narrowed by `fraction` of its width
/// at both ends; the outer error is the model's, the inner the search's.
fn plan_with_margin(model: &RobotModel, fraction: f64) -> Result<Plan, cdpr_model::ModelError> {
    let mut narrowed = model.clone();
    for cable in &mut narrowed.cables {
        let margin = fraction * (cable.tension_max - cable.tension_min);
        cable.tension_min += margin;
        cable.tension_max -= margin;
    }
    let pattern = model.motion_pattern;
    cdpr_model::with_dyn_robot!(narrowed, robot => {
        match DynWorkspaceAnalyzer::new(
            robot,
            Criteria::static_equilibrium(),
            MetricSelection { capacity_margin: true, ..MetricSelection::default() },
        ) {
            Err(e) => Err(e.to_string()),
            Ok(analyzer) => plan_move(model, pattern, fraction, &|poses| {
                analyzer
                    .evaluate_poses(poses)
                    .map(|reports| {
                        reports
                            .iter()
                            .map(|r| if r.inside { r.capacity_margin } else { None })
                            .collect()
                    })
                    .map_err(|e| e.to_string())
            }),
        }
    })
}

/// Poses checked along the path of a demo move (excluding its start).
const PATH_CHECKS: usize = 10;

/// The demo scenario of `model`: see the [module docs](self) for how its poses are
/// chosen.
///
/// # Errors
/// [`ScenarioError::Demo`] when the model is not a valid robot, or no pose holds the
/// platform within the narrowed limits (the reason says which), or no move of the
/// smallest length stays inside.
pub fn demo_scenario(model: &RobotModel) -> Result<Scenario, ScenarioError> {
    plan_demo(model).map(|demo| demo.scenario)
}

/// A demo scenario and the margin its poses keep.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Demo {
    /// The scenario.
    pub scenario: Scenario,
    /// The share of each cable's range its poses keep free at either end (one of
    /// [`DEMO_TENSION_MARGINS`]).
    pub tension_margin: f64,
}

/// [`demo_scenario`], with the margin its poses keep.
///
/// # Errors
/// As [`demo_scenario`].
pub fn plan_demo(model: &RobotModel) -> Result<Demo, ScenarioError> {
    let demo_error = |reason: String| ScenarioError::Demo { robot: model.name.clone(), reason };
    let mut last_reason = String::new();
    let mut plan = None;
    for fraction in DEMO_TENSION_MARGINS {
        match plan_with_margin(model, fraction).map_err(|e| demo_error(e.to_string()))? {
            Ok(found) => {
                plan = Some((found, fraction));
                break;
            }
            Err(reason) => last_reason = reason,
        }
    }
    let ((start, goal, distance), tension_margin) = plan.ok_or_else(|| {
        let smallest = DEMO_TENSION_MARGINS[DEMO_TENSION_MARGINS.len() - 1];
        demo_error(format!(
            "{last_reason}, even with a margin of {} % of the range",
            100.0 * smallest
        ))
    })?;
    let duration = (15.0 * distance / (8.0 * DEMO_PEAK_SPEED)).max(2.0);
    let duration = (2.0 * duration).ceil() / 2.0;
    let rest = 1.0;
    let scenario = Scenario {
        format: SCENARIO_FORMAT,
        name: DEMO_NAME.into(),
        tension_min: None,
        tension_max: None,
        start: start.clone(),
        initial_dwell: rest,
        segments: vec![
            Segment { to: goal, duration, dwell: rest },
            Segment { to: start, duration, dwell: rest },
        ],
        payloads: Vec::new(),
        faults: Vec::new(),
        quick_end: Some(rest + duration + rest),
    };
    Ok(Demo { scenario, tension_margin })
}

/// Evaluates poses: `Some(capacity margin)` inside the narrowed static workspace, `None`
/// outside.
type MarginsOf<'a, const N: usize> =
    dyn Fn(&[SVector<f64, N>]) -> Result<Vec<Option<f64>>, String> + 'a;

/// Start pose, goal pose and distance (m) of the demo, as pose vectors of the pattern.
type Plan = Result<(Vec<f64>, Vec<f64>, f64), String>;

/// Chooses the demo's move (module docs, steps 2 to 4), with `margins` evaluating
/// poses given as spatial `[x, y, z, alpha, beta, gamma]` (converted here to the
/// pattern's pose vectors).
fn plan_move<const N: usize>(
    model: &RobotModel,
    pattern: MotionPattern,
    fraction: f64,
    margins_of: &MarginsOf<'_, N>,
) -> Plan {
    let (low, high) = model.anchor_box();
    if !(low.iter().chain(high.iter()).all(|v| v.is_finite())) {
        return Err("the model has no cables".into());
    }
    let planar = pattern == MotionPattern::Planar;
    let extent = high - low;
    let largest =
        if planar { extent.x.max(extent.y) } else { extent.x.max(extent.y).max(extent.z) };
    if largest.is_nan() || largest <= 0.0 {
        return Err("the cable anchors coincide".into());
    }
    // Along gravity (its dominant axis), the search reaches one extent beyond the box.
    let g = model.gravity;
    let down = (0..3)
        .max_by(|&a, &b| g[a].abs().total_cmp(&g[b].abs()))
        .filter(|&k| !planar && g[k].abs() > 0.5 * g.norm() && g.norm() > 0.0);
    let mut bounds = [0.0; 6];
    let mut counts = [1; 3];
    for k in 0..3 {
        let inset = 0.02 * extent[k];
        let (mut lo, mut hi) = (low[k] + inset, high[k] - inset);
        if down == Some(k) {
            if g[k] < 0.0 {
                lo = low[k] - largest;
                hi = hi.min(high[k] - 0.05 * largest);
            } else {
                hi = high[k] + largest;
                lo = lo.max(low[k] + 0.05 * largest);
            }
        }
        if planar && k == 2 {
            (lo, hi) = (0.0, 0.0);
        }
        bounds[2 * k] = lo;
        bounds[2 * k + 1] = hi;
        counts[k] = if hi - lo <= 0.0 {
            1
        } else if planar {
            PLANAR_AXIS_POINTS
        } else if down == Some(k) {
            AXIS_POINTS_ALONG_GRAVITY
        } else {
            AXIS_POINTS
        };
        if counts[k] == 1 {
            let mid = 0.5 * (lo + hi);
            bounds[2 * k] = mid;
            bounds[2 * k + 1] = mid;
        }
    }
    let grid = PositionGrid::new(counts, bounds).map_err(|e| e.to_string())?;
    let positions: Vec<Vector3<f64>> = (0..grid.len()).map(|i| grid.position(i)).collect();
    let mut found = None;
    for angles in orientations(model, pattern) {
        let poses = positions
            .iter()
            .map(|p| pose_vector::<N>(pattern, p, &angles).map_err(|e| e.to_string()))
            .collect::<Result<Vec<_>, _>>()?;
        let margins = margins_of(&poses)?;
        let best = margins
            .iter()
            .enumerate()
            .filter_map(|(i, m)| m.map(|m| (i, m)))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((best, _)) = best {
            found = Some((best, angles));
            break;
        }
    }
    let Some((best, angles)) = found else {
        return Err(format!(
            "no pose of the {} candidates (the anchors' box, and along gravity below it; at \
             zero orientation, and turned towards the orientation that hangs the centre of \
             mass below the platform's origin) holds the platform with every tension at \
             least {:.0} % of its range inside its limits",
            positions.len(),
            100.0 * fraction
        ));
    };
    let pose_at = |position: &Vector3<f64>| {
        pose_vector::<N>(pattern, position, &angles).map_err(|e| e.to_string())
    };
    let start = positions[best];
    let axes: &[usize] = if planar { &[0, 1] } else { &[0, 1, 2] };
    let mut distance = (DEMO_DISTANCE_FRACTION * largest).min(DEMO_MAX_DISTANCE);
    for _ in 0..3 {
        let mut chosen: Option<(Vector3<f64>, f64)> = None;
        for &axis in axes {
            for sign in [1.0, -1.0] {
                let mut step = Vector3::zeros();
                step[axis] = sign * distance;
                let path: Vec<SVector<f64, N>> = (1..=PATH_CHECKS)
                    .map(|k| pose_at(&(start + step * (k as f64 / PATH_CHECKS as f64))))
                    .collect::<Result<_, _>>()?;
                let along = margins_of(&path)?;
                let worst = along.iter().try_fold(f64::INFINITY, |w, m| m.map(|m| w.min(m)));
                if let Some(worst) = worst
                    && chosen.is_none_or(|(_, best)| worst > best)
                {
                    chosen = Some((start + step, worst));
                }
            }
        }
        if let Some((goal, _)) = chosen {
            let as_vec = |p: &Vector3<f64>| pose_at(p).map(|x| x.as_slice().to_vec());
            return Ok((as_vec(&start)?, as_vec(&goal)?, distance));
        }
        distance /= 2.0;
    }
    Err(format!(
        "no straight move of {:.3} m or more from the start {:?} stays inside the narrowed \
         static workspace",
        2.0 * distance,
        start.as_slice()
    ))
}

/// The orientations the search tries, in order (Euler XYZ angles): zero, then a quarter,
/// half, three quarters and all of the rotation that turns the centre of mass's offset
/// onto the direction of gravity, so that its moment about the platform's origin vanishes
/// (a platform whose centre of mass lies far from its attachment points can often be
/// held only turned). Translational robots keep the identity; planar robots turn about z
/// only, so the rotation is tried when it is about z.
fn orientations(model: &RobotModel, pattern: MotionPattern) -> Vec<Vector3<f64>> {
    let mut out = vec![Vector3::zeros()];
    let (com, g) = (model.platform.com, model.gravity);
    if pattern == MotionPattern::Translational || com.norm() == 0.0 || g.norm() == 0.0 {
        return out;
    }
    let (from, to) = (com.normalize(), g.normalize());
    let axis = from.cross(&to);
    let angle = axis.norm().atan2(from.dot(&to));
    if axis.norm() < 1e-9 {
        return out;
    }
    let axis = axis.normalize();
    if pattern == MotionPattern::Planar && axis.x.hypot(axis.y) > 1e-9 {
        return out;
    }
    for fraction in [0.25, 0.5, 0.75, 1.0] {
        let rotation = nalgebra::Rotation3::from_axis_angle(
            &nalgebra::Unit::new_unchecked(axis),
            fraction * angle,
        );
        out.push(euler_xyz_from_rotation(rotation.matrix()));
    }
    out
}
