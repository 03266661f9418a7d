//! Evaluating poses and grids.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::vec::Vec;

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, Dim, Dyn, SVector, U1, Vector3};
#[cfg(feature = "parallel")]
use rayon::prelude::*;

use cdpr_model::{CableAllocator, CablePoints, GenericRobot, MotionPattern, WrenchMatrix};

use super::error::{Result, WorkspaceError, check_finite_at};
use super::grid::{PoseGrid, pose_vector};
use super::interference::{InterferenceReport, InterferenceScene};
use super::spec::{Criteria, MetricSelection, RequiredWrench};
use super::statics::{GenericStaticsSolver, capacity_margin, condition_number};

/// What was found at one pose. Criteria and metrics that were not asked for are `None`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PoseReport {
    /// Whether every criterion that was asked for holds.
    pub inside: bool,
    /// The required wrench(es) can be balanced within the tension limits.
    pub wrench_feasible: Option<bool>,
    /// The pose is in wrench closure.
    pub wrench_closure: Option<bool>,
    /// What the interference checks found.
    pub interference: Option<InterferenceReport>,
    /// Every cable length is within the limits.
    pub cable_length_ok: Option<bool>,
    /// Capacity margin (N, N m; see [`capacity_margin`](super::capacity_margin)).
    pub capacity_margin: Option<f64>,
    /// Minimum-tension margin (N); `None` also when the wrenches cannot be balanced.
    pub tension_margin: Option<f64>,
    /// Condition number of `W`.
    pub condition_number: Option<f64>,
}

/// Progress of a long evaluation, passed to the progress callback.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Poses evaluated so far.
    pub done: usize,
    /// Poses in all.
    pub total: usize,
}

/// The workspace over a pose grid.
///
/// A *position* is inside when the pose is inside for every orientation of the set (the
/// total-orientation workspace of the set; with one orientation, the constant-orientation
/// workspace). `volume = inside_count * grid.positions.cell_measure(pattern)` (see
/// [`PositionGrid::cell_measure`](super::PositionGrid::cell_measure): m^3, or m^2 for
/// planar robots and slices).
#[derive(Debug, Clone, PartialEq)]
pub struct WorkspaceMap {
    /// The motion pattern of the robot.
    pub pattern: MotionPattern,
    /// The grid evaluated.
    pub grid: PoseGrid,
    /// The metrics that were computed.
    pub metrics: MetricSelection,
    /// One report per pose, in pose order (see [`PoseGrid`]).
    pub reports: Vec<PoseReport>,
    /// One flag per position.
    pub inside: Vec<bool>,
    /// Number of inside positions.
    pub inside_count: usize,
    /// Measure of the inside positions (m^3, or m^2; see above).
    pub volume: f64,
}

impl WorkspaceMap {
    /// The memory a map of `grid` takes (bytes, saturating): one [`PoseReport`] per pose
    /// and one flag per position, what [`GenericWorkspaceAnalyzer::evaluate_grid`]
    /// allocates. Check it before evaluating a grid sized by user input.
    pub fn estimated_bytes(grid: &PoseGrid) -> usize {
        let poses = grid.positions.len().saturating_mul(grid.orientations.len());
        poses
            .saturating_mul(core::mem::size_of::<PoseReport>())
            .saturating_add(grid.positions.len())
    }

    /// Number of positions.
    pub fn points(&self) -> usize {
        self.inside.len()
    }

    /// The reports of the orientations at position `index`.
    pub fn position_reports(&self, index: usize) -> &[PoseReport] {
        let n_o = self.grid.orientations.len();
        &self.reports[index * n_o..(index + 1) * n_o]
    }

    /// A metric at position `index`, worst case over the orientations: smallest margin or
    /// clearance, largest condition number. `None` when it was not computed (or, for the
    /// tension margin, when an orientation cannot be balanced).
    pub fn position_metric(&self, index: usize, metric: Metric) -> Option<f64> {
        let mut worst: Option<f64> = None;
        for r in self.position_reports(index) {
            let v = metric.of(r)?;
            worst = Some(match worst {
                None => v,
                Some(w) if metric.larger_is_worse() => w.max(v),
                Some(w) => w.min(v),
            });
        }
        worst
    }
}

/// A per-pose metric, for plots and aggregation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Metric {
    /// [`PoseReport::capacity_margin`].
    CapacityMargin,
    /// [`PoseReport::tension_margin`].
    TensionMargin,
    /// [`PoseReport::condition_number`].
    ConditionNumber,
    /// [`InterferenceReport::min_cable_distance`].
    MinCableDistance,
}

impl Metric {
    /// Every metric, in the order of the CSV columns.
    pub const ALL: [Metric; 4] = [
        Metric::CapacityMargin,
        Metric::TensionMargin,
        Metric::ConditionNumber,
        Metric::MinCableDistance,
    ];

    /// The name of its CSV column: `capacity_margin`, `tension_margin`,
    /// `condition_number`, `min_cable_distance`.
    pub const fn name(self) -> &'static str {
        match self {
            Metric::CapacityMargin => "capacity_margin",
            Metric::TensionMargin => "tension_margin",
            Metric::ConditionNumber => "condition_number",
            Metric::MinCableDistance => "min_cable_distance",
        }
    }

    /// The metric of a name, with `-` accepted for `_` (`capacity-margin`).
    ///
    /// ```
    /// use cdpr_kinematics::workspace::Metric;
    /// assert_eq!(Metric::from_name("capacity-margin"), Some(Metric::CapacityMargin));
    /// assert!(Metric::ALL.iter().all(|m| Metric::from_name(m.name()) == Some(*m)));
    /// ```
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| super::spec::same_name(m.name(), name))
    }

    /// The value in a report.
    pub fn of(self, r: &PoseReport) -> Option<f64> {
        match self {
            Metric::CapacityMargin => r.capacity_margin,
            Metric::TensionMargin => r.tension_margin,
            Metric::ConditionNumber => r.condition_number,
            Metric::MinCableDistance => {
                r.interference.map(|i| i.min_cable_distance).filter(|d| d.is_finite())
            }
        }
    }

    /// A label with units, for axes and colour bars.
    pub fn label(self) -> &'static str {
        match self {
            Metric::CapacityMargin => "capacity margin (N, N m)",
            Metric::TensionMargin => "minimum-tension margin (N)",
            Metric::ConditionNumber => "condition number of W",
            Metric::MinCableDistance => "closest cable-cable distance (m)",
        }
    }

    /// The CSV column name.
    pub fn column(self) -> &'static str {
        match self {
            Metric::CapacityMargin => "capacity_margin",
            Metric::TensionMargin => "tension_margin",
            Metric::ConditionNumber => "condition_number",
            Metric::MinCableDistance => "min_cable_distance",
        }
    }

    fn larger_is_worse(self) -> bool {
        matches!(self, Metric::ConditionNumber)
    }
}

/// Evaluates poses of one robot against [`Criteria`], with optional metrics.
///
/// ```
/// use cdpr_kinematics::workspace::{Criteria, MetricSelection, OrientationSet, PoseGrid, PositionGrid, WorkspaceAnalyzer};
/// use cdpr_model::{presets, Robot};
///
/// let mut model = presets::hrpcable();
/// model.set_tension_limits(100.0, 260.0);
/// let robot = Robot::<6, 8>::new(model)?;
/// let analyzer = WorkspaceAnalyzer::new(robot, Criteria::static_equilibrium(), MetricSelection::default())?;
/// // A vertical line of 20 points through the centre, z from 0.5 to 2.5 m.
/// let grid = PoseGrid::new(PositionGrid::new([1, 1, 20], [0.0, 0.0, 0.0, 0.0, 0.5, 2.5])?, OrientationSet::identity());
/// let map = analyzer.evaluate_grid(&grid, None)?;
/// assert!(map.inside[4]); // z = 0.95 m
/// assert!(!map.inside[19]); // z = 2.45 m
/// # Ok::<(), cdpr_kinematics::workspace::WorkspaceError>(())
/// ```
///
/// Generic over the cable dimension `M`: [`WorkspaceAnalyzer<N, M>`] for a
/// [`Robot<N, M>`](cdpr_model::Robot), [`DynWorkspaceAnalyzer<N>`] for a
/// [`DynRobot<N>`](cdpr_model::DynRobot) of any cable count.
#[derive(Debug, Clone)]
pub struct GenericWorkspaceAnalyzer<const N: usize, M: Dim>
where
    DefaultAllocator: Allocator<M>,
{
    robot: GenericRobot<N, M>,
    criteria: Criteria<N>,
    metrics: MetricSelection,
    scene: Option<InterferenceScene>,
}

/// [`GenericWorkspaceAnalyzer`] of a robot with m cables fixed at compile time.
pub type WorkspaceAnalyzer<const N: usize, const M: usize> = GenericWorkspaceAnalyzer<N, Const<M>>;
/// [`GenericWorkspaceAnalyzer`] of a robot whose cable count is known at run time.
pub type DynWorkspaceAnalyzer<const N: usize> = GenericWorkspaceAnalyzer<N, Dyn>;

impl<const N: usize, M: Dim> GenericWorkspaceAnalyzer<N, M>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    /// An analyzer with the robot's tension limits.
    ///
    /// # Errors
    /// Invalid wrenches, length limits or interference geometry.
    pub fn new(
        robot: GenericRobot<N, M>,
        criteria: Criteria<N>,
        metrics: MetricSelection,
    ) -> Result<Self> {
        if let Some(w) = &criteria.wrench_feasible {
            w.validate()?;
        }
        if let Some(l) = &criteria.cable_length {
            l.validate()?;
        }
        let scene = match &criteria.interference {
            Some(opts) => Some(InterferenceScene::new(&robot, opts)?),
            None => None,
        };
        Ok(GenericWorkspaceAnalyzer { robot, criteria, metrics, scene })
    }

    /// The robot.
    pub fn robot(&self) -> &GenericRobot<N, M> {
        &self.robot
    }

    /// The criteria.
    pub fn criteria(&self) -> &Criteria<N> {
        &self.criteria
    }

    /// The prepared interference geometry, when interference is a criterion.
    pub fn interference_scene(&self) -> Option<&InterferenceScene> {
        self.scene.as_ref()
    }

    /// A per-thread evaluator. It owns the feasibility solver's storage and the per-pose
    /// buffers (`W`, the platform points), so that evaluating a pose allocates nothing
    /// for the standard criteria, with a fixed or a run-time cable count.
    pub fn evaluator(&self) -> GenericPoseEvaluator<'_, N, M> {
        let m = self.robot.cable_dim();
        GenericPoseEvaluator {
            analyzer: self,
            solver: GenericStaticsSolver::new_generic(m),
            wrenches: Vec::with_capacity(1 << N.min(16)),
            w: WrenchMatrix::<N, M>::zeros_generic(Const::<N>, m),
            points: CablePoints::from_element_generic(m, U1, Vector3::zeros()),
        }
    }

    /// Evaluates one pose.
    ///
    /// # Errors
    /// Non-finite poses.
    pub fn evaluate_pose(&self, x: &SVector<f64, N>) -> Result<PoseReport> {
        self.evaluator().evaluate(x)
    }

    /// Evaluates poses, in parallel with the feature `parallel` (rayon's global pool, or
    /// the pool this is `install`ed in), else one after the other. Each pose is evaluated
    /// independently from a cold start, so the answers do not depend on the order of the
    /// poses or on the number of threads.
    ///
    /// # Errors
    /// The first failing pose's error.
    pub fn evaluate_poses(&self, poses: &[SVector<f64, N>]) -> Result<Vec<PoseReport>>
    where
        Self: Sync,
    {
        #[cfg(feature = "parallel")]
        {
            poses.par_iter().map_init(|| self.evaluator(), |ev, x| ev.evaluate(x)).collect()
        }
        #[cfg(not(feature = "parallel"))]
        {
            let mut ev = self.evaluator();
            poses.iter().map(|x| ev.evaluate(x)).collect()
        }
    }

    /// Evaluates a pose grid (in parallel with the feature `parallel`), calling `progress`
    /// (from worker threads) about every 0.5 % of the poses and at the end.
    ///
    /// # Errors
    /// A grid that does not fit the motion pattern ([`PoseGrid::validate_for`]); a map
    /// that cannot be allocated ([`WorkspaceError::OutOfMemory`], with
    /// [`WorkspaceMap::estimated_bytes`]).
    pub fn evaluate_grid(
        &self,
        grid: &PoseGrid,
        progress: Option<&(dyn Fn(Progress) + Sync)>,
    ) -> Result<WorkspaceMap>
    where
        Self: Sync,
    {
        let pattern = self.robot.motion_pattern();
        grid.validate_for(pattern)?;
        let total = grid.pose_count();
        let step = (total / 200).max(1);
        let done = AtomicUsize::new(0);
        // Sized by the caller's grid: an allocation that fails is an error, not an abort.
        let out_of_memory =
            || WorkspaceError::OutOfMemory { bytes: WorkspaceMap::estimated_bytes(grid) };
        let mut reports = Vec::new();
        reports.try_reserve_exact(total).map_err(|_| out_of_memory())?;
        reports.resize(total, PoseReport::default());
        // The error of the lowest-numbered failing pose, so that the error is deterministic.
        let failure: Mutex<Option<(usize, WorkspaceError)>> = Mutex::new(None);
        let evaluate = |ev: &mut GenericPoseEvaluator<'_, N, M>,
                        (k, slot): (usize, &mut PoseReport)| {
            let (p, o) = grid.pose_parts(k);
            match pose_vector::<N>(pattern, &p, &o).and_then(|x| ev.evaluate(&x)) {
                Ok(r) => *slot = r,
                Err(e) => {
                    let mut f = failure.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
                    if f.as_ref().is_none_or(|(j, _)| k < *j) {
                        *f = Some((k, e));
                    }
                }
            }
            if let Some(cb) = progress {
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                if d.is_multiple_of(step) || d == total {
                    cb(Progress { done: d, total });
                }
            }
        };
        #[cfg(feature = "parallel")]
        reports.par_iter_mut().enumerate().for_each_init(|| self.evaluator(), evaluate);
        #[cfg(not(feature = "parallel"))]
        {
            let mut ev = self.evaluator();
            reports.iter_mut().enumerate().for_each(|item| evaluate(&mut ev, item));
        }
        if let Some((_, e)) = failure.into_inner().unwrap_or_else(|poisoned| poisoned.into_inner())
        {
            return Err(e);
        }
        let n_o = grid.orientations.len();
        let mut inside = Vec::new();
        inside.try_reserve_exact(grid.positions.len()).map_err(|_| out_of_memory())?;
        inside.extend(reports.chunks(n_o).map(|c| c.iter().all(|r| r.inside)));
        let inside_count = inside.iter().filter(|&&b| b).count();
        let volume = inside_count as f64 * grid.positions.cell_measure(pattern);
        Ok(WorkspaceMap {
            pattern,
            grid: grid.clone(),
            metrics: self.metrics,
            reports,
            inside,
            inside_count,
            volume,
        })
    }
}

/// Evaluates poses one at a time, reusing its solver and buffers; get one per thread from
/// [`GenericWorkspaceAnalyzer::evaluator`].
#[derive(Debug, Clone)]
pub struct GenericPoseEvaluator<'a, const N: usize, M: Dim>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    analyzer: &'a GenericWorkspaceAnalyzer<N, M>,
    solver: GenericStaticsSolver<N, M>,
    wrenches: Vec<SVector<f64, N>>,
    w: WrenchMatrix<N, M>,
    points: CablePoints<M>,
}

/// [`GenericPoseEvaluator`] of a robot with m cables fixed at compile time.
pub type PoseEvaluator<'a, const N: usize, const M: usize> = GenericPoseEvaluator<'a, N, Const<M>>;
/// [`GenericPoseEvaluator`] of a robot whose cable count is known at run time.
pub type DynPoseEvaluator<'a, const N: usize> = GenericPoseEvaluator<'a, N, Dyn>;

impl<const N: usize, M: Dim> GenericPoseEvaluator<'_, N, M>
where
    DefaultAllocator: CableAllocator<N, M>,
{
    /// Evaluates the pose `x` (the pose vector of the motion pattern).
    ///
    /// # Errors
    /// [`WorkspaceError::NonFinite`](super::WorkspaceError::NonFinite) for a non-finite
    /// pose.
    pub fn evaluate(&mut self, x: &SVector<f64, N>) -> Result<PoseReport> {
        for (k, v) in x.iter().enumerate() {
            check_finite_at("pose", k, *v)?;
        }
        let a = self.analyzer;
        let robot = &a.robot;
        let (lo, hi) = (robot.tension_min(), robot.tension_max());
        let mut report = PoseReport { inside: true, ..PoseReport::default() };
        if let Some(limits) = &a.criteria.cable_length {
            let frame = robot.frame(x);
            let ok = (0..robot.cable_count()).all(|i| {
                let l = robot.cable_vector(&frame, i).norm();
                l >= limits.min && l <= limits.max
            });
            report.cable_length_ok = Some(ok);
            report.inside &= ok;
        }
        let needs_w =
            a.criteria.wrench_feasible.is_some() || a.criteria.wrench_closure || a.metrics.any();
        if needs_w {
            robot.wrench_matrix_to(x, &mut self.w);
            let w = &self.w;
            let required = a.criteria.wrench_feasible.unwrap_or(RequiredWrench::Gravity);
            let needs_wrenches = a.criteria.wrench_feasible.is_some()
                || a.metrics.capacity_margin
                || a.metrics.tension_margin;
            if needs_wrenches {
                required.vertices(&robot.gravity_wrench(x), &mut self.wrenches);
            }
            if a.criteria.wrench_feasible.is_some() {
                let ok = self.solver.balances_all(w, &self.wrenches, lo, hi)?;
                report.wrench_feasible = Some(ok);
                report.inside &= ok;
            }
            if a.criteria.wrench_closure {
                let ok = self.solver.wrench_closure(w)?;
                report.wrench_closure = Some(ok);
                report.inside &= ok;
            }
            if a.metrics.capacity_margin {
                report.capacity_margin = Some(capacity_margin(w, lo, hi, &self.wrenches));
            }
            if a.metrics.tension_margin {
                report.tension_margin = self.solver.tension_margin(w, &self.wrenches, lo, hi)?;
            }
            if a.metrics.condition_number {
                report.condition_number = Some(condition_number(w));
            }
        }
        if let Some(scene) = &a.scene {
            let frame = robot.frame(x);
            let attachments = robot.attachments();
            for i in 0..robot.cable_count() {
                self.points[i] = frame.position + frame.rotation * attachments[i];
            }
            let r = scene.check(&frame, &self.points, robot.anchors());
            report.inside &= r.is_free();
            report.interference = Some(r);
        }
        Ok(report)
    }
}
