//! Reference trajectories: quintic point-to-point motions, multi-waypoint paths with
//! dwells ([the experiments' path](https://github.com/cdpr-rs/cdpr/blob/main/docs/experiments.md#pick-and-place-path)), fixed-step sampling and the MPC's reference window `Y_d`.
//!
//! # Interpolation and where it is valid
//!
//! Every segment moves each pose coordinate with the quintic blend
//! `s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`, `tau = (t - t0) / T`, which has zero velocity
//! and acceleration at both ends. Orientation is interpolated **in Euler angles** (the
//! pose vector's `alpha, beta, gamma`, [the pose](https://github.com/cdpr-rs/cdpr/blob/main/docs/conventions.md#pose)), and the twist is derived
//! consistently from the Euler rates: `omega = S(psi) psidot` and
//! `omega_dot = S(psi) psiddot + Sdot(psi, psidot) psidot`. So the sampled pose, twist and
//! twist rate are exact derivatives of one another wherever `cos(beta) != 0`. What Euler
//! interpolation does *not* give is the shortest rotation: the path between two
//! orientations is a geodesic only when a single angle changes (or all changes are small,
//! a few degrees, as in the paper's experiments where the orientation is held). Keep
//! `|beta|` well away from 90 degrees along the path (the Euler-rate map is singular
//! there), and give waypoint angles on the side you want to travel: angles are not
//! wrapped, so going from 170 to -170 degrees turns the long way through 0.
//! Planar (`theta`) and translational robots interpolate their coordinates directly and
//! their twists equal the pose rates.
//!
//! Outside `[0, duration]` a reference holds its end pose with zero twist (a NaN time
//! gives the start pose).

use alloc::vec::Vec;

use cdpr_model::pattern::MotionPattern;
use cdpr_model::pose::{euler_rate_matrix, euler_rate_matrix_derivative};
#[cfg(not(feature = "std"))]
use nalgebra::ComplexField;
use nalgebra::{SVector, Vector3};

use crate::error::{KinematicsError, Result, check_finite};

/// The desired state of the platform at one instant.
///
/// `pose` is the pose vector of the motion pattern, `twist` the twist `[v; omega]` (not
/// the Euler rates), `twist_rate` its time derivative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySample<const N: usize> {
    /// Time (s).
    pub time: f64,
    /// Pose vector.
    pub pose: SVector<f64, N>,
    /// Twist.
    pub twist: SVector<f64, N>,
    /// Time derivative of the twist.
    pub twist_rate: SVector<f64, N>,
}

/// Anything that gives a desired state at any time.
pub trait Reference<const N: usize> {
    /// The desired state at `time` (held constant outside the reference's time span).
    fn sample(&self, time: f64) -> TrajectorySample<N>;
    /// The time span's end (s).
    fn duration(&self) -> f64;
}

/// The quintic blend `s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5` and its first two
/// derivatives with respect to `tau`, with `tau` clamped to `[0, 1]` (a NaN `tau` counts
/// as the start, so that a bad clock never yields a NaN reference).
pub fn quintic_blend(tau: f64) -> (f64, f64, f64) {
    if tau.is_nan() || tau <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    if tau >= 1.0 {
        return (1.0, 0.0, 0.0);
    }
    let t2 = tau * tau;
    let t3 = t2 * tau;
    let s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
    let ds = 30.0 * t2 * (1.0 - 2.0 * tau + t2);
    let dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2);
    (s, ds, dds)
}

/// Twist and twist rate from the pose vector and its first two time derivatives.
///
/// Spatial robots: `t = [pdot; S(psi) psidot]`,
/// `tdot = [pddot; S psiddot + Sdot psidot]`. Planar and translational robots: the
/// pose rates themselves.
pub fn twist_from_pose_rates<const N: usize>(
    pattern: MotionPattern,
    pose: &SVector<f64, N>,
    pose_rate: &SVector<f64, N>,
    pose_acceleration: &SVector<f64, N>,
) -> (SVector<f64, N>, SVector<f64, N>) {
    let mut twist = *pose_rate;
    let mut twist_rate = *pose_acceleration;
    if pattern == MotionPattern::Spatial && N == 6 {
        let psi = Vector3::new(pose[3], pose[4], pose[5]);
        let psi_dot = Vector3::new(pose_rate[3], pose_rate[4], pose_rate[5]);
        let psi_ddot =
            Vector3::new(pose_acceleration[3], pose_acceleration[4], pose_acceleration[5]);
        let s = euler_rate_matrix(&psi);
        let omega = s * psi_dot;
        let omega_dot = s * psi_ddot + euler_rate_matrix_derivative(&psi, &psi_dot) * psi_dot;
        for k in 0..3 {
            twist[3 + k] = omega[k];
            twist_rate[3 + k] = omega_dot[k];
        }
    }
    (twist, twist_rate)
}

/// One quintic move from `start` to `end` over `[start_time, start_time + duration]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointToPoint<const N: usize> {
    pattern: MotionPattern,
    start: SVector<f64, N>,
    end: SVector<f64, N>,
    start_time: f64,
    duration: f64,
}

impl<const N: usize> PointToPoint<N> {
    /// A quintic move starting at time 0. Fails on non-finite poses, a duration that is
    /// not positive and finite, or a pattern with other than N degrees of freedom.
    pub fn new(
        pattern: MotionPattern,
        start: SVector<f64, N>,
        end: SVector<f64, N>,
        duration: f64,
    ) -> Result<Self> {
        check_pattern::<N>(pattern)?;
        check_finite("start", start.iter())?;
        check_finite("end", end.iter())?;
        check_duration("duration", duration, false)?;
        Ok(PointToPoint { pattern, start, end, start_time: 0.0, duration })
    }

    /// The state at `time`.
    fn state(&self, time: f64) -> TrajectorySample<N> {
        let tau = (time - self.start_time) / self.duration;
        let (s, ds, dds) = quintic_blend(tau);
        let delta = self.end - self.start;
        // Exactly the end pose once there (start + (end - start) need not round to end).
        let pose = if s >= 1.0 { self.end } else { self.start + delta * s };
        let rate = delta * (ds / self.duration);
        let acceleration = delta * (dds / (self.duration * self.duration));
        let (twist, twist_rate) = twist_from_pose_rates(self.pattern, &pose, &rate, &acceleration);
        TrajectorySample { time, pose, twist, twist_rate }
    }
}

impl<const N: usize> Reference<N> for PointToPoint<N> {
    fn sample(&self, time: f64) -> TrajectorySample<N> {
        self.state(time)
    }
    fn duration(&self) -> f64 {
        self.start_time + self.duration
    }
}

/// A piece of a [`WaypointPath`]: a quintic move or a dwell (a move whose start equals
/// its end).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece<const N: usize> {
    motion: PointToPoint<N>,
    is_dwell: bool,
}

/// A multi-waypoint path: quintic segments with per-segment durations and dwells
/// ([docs](https://github.com/cdpr-rs/cdpr/blob/main/docs/experiments.md#pick-and-place-path)).
/// Build it with [`WaypointPath::builder`]; sampling allocates nothing. (Named for what it
/// is, so that it never shadows `std::path::Path`.)
///
/// The paper's pick-and-place path (experiment 1) at fixed orientation:
///
/// ```
/// use cdpr_kinematics::trajectory::{WaypointPath, Reference};
/// use cdpr_model::MotionPattern;
/// use nalgebra::SVector;
///
/// let p = |x: f64, z: f64| SVector::<f64, 6>::new(x, 0.0, z, 0.0, 0.0, 0.0);
/// let path = WaypointPath::builder(MotionPattern::Spatial, p(0.0, 1.0))
///     .dwell(2.0)
///     .segment(p(-1.5, 1.5), 6.0).dwell(2.0)
///     .segment(p(-1.5, 0.9), 4.0).dwell(2.0)
///     .segment(p(-1.5, 1.5), 4.0).dwell(2.0)
///     .segment(p(1.5, 1.5), 8.0).dwell(2.0)
///     .segment(p(1.5, 0.9), 4.0).dwell(2.0)
///     .build()
///     .unwrap();
/// assert_eq!(path.duration(), 38.0);
/// assert_eq!(path.sample(5.0).pose, p(-0.75, 1.25)); // half-way through segment 1
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointPath<const N: usize> {
    pattern: MotionPattern,
    start: SVector<f64, N>,
    pieces: Vec<Piece<N>>,
    duration: f64,
}

impl<const N: usize> WaypointPath<N> {
    /// Starts a path at `start` (time 0).
    pub fn builder(pattern: MotionPattern, start: SVector<f64, N>) -> WaypointPathBuilder<N> {
        WaypointPathBuilder::new(pattern, start)
    }

    /// The motion pattern.
    pub fn motion_pattern(&self) -> MotionPattern {
        self.pattern
    }

    /// The waypoints: the start and the end of every segment (dwells excluded).
    pub fn waypoints(&self) -> impl Iterator<Item = SVector<f64, N>> + '_ {
        core::iter::once(self.start)
            .chain(self.pieces.iter().filter(|p| !p.is_dwell).map(|p| p.motion.end))
    }

    /// The start and end times of each piece (segments and dwells), in order.
    pub fn piece_times(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.pieces.iter().map(|p| (p.motion.start_time, p.motion.start_time + p.motion.duration))
    }

    /// The end pose.
    pub fn end(&self) -> SVector<f64, N> {
        self.pieces.last().map_or(self.start, |p| p.motion.end)
    }
}

impl<const N: usize> Reference<N> for WaypointPath<N> {
    fn sample(&self, time: f64) -> TrajectorySample<N> {
        // The last piece starting at or before `time`.
        let idx = self.pieces.partition_point(|p| p.motion.start_time <= time);
        match idx {
            0 => match self.pieces.first() {
                Some(p) => p.motion.state(time),
                None => TrajectorySample {
                    time,
                    pose: self.start,
                    twist: SVector::zeros(),
                    twist_rate: SVector::zeros(),
                },
            },
            i => self.pieces[i - 1].motion.state(time),
        }
    }
    fn duration(&self) -> f64 {
        self.duration
    }
}

/// Builds a [`WaypointPath`]: `segment(pose, duration)` appends a quintic move from the
/// current pose, `dwell(duration)` holds it. The first error is kept and returned by
/// [`WaypointPathBuilder::build`].
#[derive(Debug, Clone)]
pub struct WaypointPathBuilder<const N: usize> {
    path: WaypointPath<N>,
    current: SVector<f64, N>,
    error: Option<KinematicsError>,
}

impl<const N: usize> WaypointPathBuilder<N> {
    /// Starts at `start`.
    pub fn new(pattern: MotionPattern, start: SVector<f64, N>) -> Self {
        let error =
            check_pattern::<N>(pattern).and_then(|_| check_finite("start", start.iter())).err();
        WaypointPathBuilder {
            path: WaypointPath { pattern, start, pieces: Vec::new(), duration: 0.0 },
            current: start,
            error,
        }
    }

    fn push(mut self, end: SVector<f64, N>, duration: f64, is_dwell: bool) -> Self {
        if self.error.is_some() {
            return self;
        }
        let field = if is_dwell { "dwell" } else { "segment.duration" };
        if let Err(e) = check_finite("segment.pose", end.iter())
            .and_then(|_| check_duration(field, duration, is_dwell))
        {
            self.error = Some(e);
            return self;
        }
        if duration == 0.0 {
            return self;
        }
        let motion = PointToPoint {
            pattern: self.path.pattern,
            start: self.current,
            end,
            start_time: self.path.duration,
            duration,
        };
        self.path.pieces.push(Piece { motion, is_dwell });
        self.path.duration += duration;
        self.current = end;
        self
    }

    /// A quintic move to `pose` taking `duration` seconds (positive).
    pub fn segment(self, pose: SVector<f64, N>, duration: f64) -> Self {
        self.push(pose, duration, false)
    }

    /// Holds the current pose for `duration` seconds (zero is allowed and adds nothing).
    pub fn dwell(self, duration: f64) -> Self {
        let pose = self.current;
        self.push(pose, duration, true)
    }

    /// The path, or the first error met while building.
    pub fn build(self) -> Result<WaypointPath<N>> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.path),
        }
    }
}

/// Samples a reference at `0, dt, 2 dt, ...` up to and including its duration
/// (to within `1e-9 dt`). Made by [`fixed_step_samples`].
#[derive(Debug, Clone)]
pub struct FixedStepSamples<'a, R: ?Sized, const N: usize> {
    reference: &'a R,
    dt: f64,
    next: usize,
    count: usize,
}

/// An iterator over fixed-step samples of `reference`; `dt` must be positive and finite.
pub fn fixed_step_samples<R: Reference<N> + ?Sized, const N: usize>(
    reference: &R,
    dt: f64,
) -> Result<FixedStepSamples<'_, R, N>> {
    check_duration("dt", dt, false)?;
    let duration = reference.duration().max(0.0);
    let steps = (duration / dt + 1e-9).floor();
    if !steps.is_finite() || steps >= usize::MAX as f64 {
        return Err(KinematicsError::InvalidParameter {
            field: "dt",
            value: dt,
            reason: "too many samples",
        });
    }
    Ok(FixedStepSamples { reference, dt, next: 0, count: steps as usize + 1 })
}

impl<R: Reference<N> + ?Sized, const N: usize> Iterator for FixedStepSamples<'_, R, N> {
    type Item = TrajectorySample<N>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.next >= self.count {
            return None;
        }
        let t = self.next as f64 * self.dt;
        self.next += 1;
        Some(self.reference.sample(t))
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.count - self.next;
        (left, Some(left))
    }
}

impl<R: Reference<N> + ?Sized, const N: usize> ExactSizeIterator for FixedStepSamples<'_, R, N> {}

/// Fills the MPC reference window `Y_d = [y_1; ...; y_hp]` with `y_k = [x(t_k); t(t_k)]`,
/// `t_k = time + k dt` (the `hp` future states after `time`, [docs](https://github.com/cdpr-rs/cdpr/blob/main/docs/mpc.md#state-and-sampling)), into a
/// caller-provided buffer of length `2 n hp`. Allocates nothing.
///
/// ```
/// use cdpr_kinematics::trajectory::{PointToPoint, reference_window};
/// use cdpr_model::MotionPattern;
/// use nalgebra::SVector;
///
/// let a = SVector::<f64, 3>::new(0.0, 0.0, 0.0);
/// let b = SVector::<f64, 3>::new(1.0, 0.0, 0.0);
/// let move_ = PointToPoint::new(MotionPattern::Planar, a, b, 2.0).unwrap();
/// let mut yd = [0.0; 2 * 3 * 6];
/// reference_window(&move_, 0.0, 0.01, 6, &mut yd).unwrap();
/// assert!(yd[0] > 0.0 && yd[3] > 0.0); // x and vx of y_1
/// ```
pub fn reference_window<R: Reference<N> + ?Sized, const N: usize>(
    reference: &R,
    time: f64,
    dt: f64,
    hp: usize,
    out: &mut [f64],
) -> Result<()> {
    if !time.is_finite() {
        return Err(KinematicsError::NonFinite { field: "time", index: 0, value: time });
    }
    check_duration("dt", dt, false)?;
    let expected = 2 * N * hp;
    if out.len() != expected {
        return Err(KinematicsError::Dimension { field: "out", expected, got: out.len() });
    }
    for (k, block) in out.chunks_exact_mut(2 * N).enumerate() {
        let s = reference.sample(time + (k + 1) as f64 * dt);
        block[..N].copy_from_slice(s.pose.as_slice());
        block[N..].copy_from_slice(s.twist.as_slice());
    }
    Ok(())
}

fn check_pattern<const N: usize>(pattern: MotionPattern) -> Result<()> {
    if pattern.dof() != N {
        return Err(KinematicsError::Dimension { field: "pose", expected: pattern.dof(), got: N });
    }
    Ok(())
}

fn check_duration(field: &'static str, value: f64, zero_ok: bool) -> Result<()> {
    let ok = value.is_finite() && (value > 0.0 || (zero_ok && value == 0.0));
    if ok {
        Ok(())
    } else {
        Err(KinematicsError::InvalidParameter {
            field,
            value,
            reason: if zero_ok {
                "must be finite and non-negative"
            } else {
                "must be finite and positive"
            },
        })
    }
}
