//! Workspace analysis: which poses a cable robot can hold, and how well.
//!
//! A [`WorkspaceAnalyzer`] evaluates poses against [`Criteria`]:
//!
//! * **wrench-feasible** ([`RequiredWrench`]): a given external wrench, the platform's
//!   weight (static equilibrium) or every vertex of a wrench box is balanced,
//!   `W tau + w_e = 0`, with `tau_min <= tau <= tau_max`: the feasibility of
//!   `{W tau = -w_e, tau_min <= tau <= tau_max}`, decided by `cdpr-qp`'s problem 3
//!   ([`cdpr_qp::Feasibility`]);
//! * **wrench closure** (fully constrained robots): `rank W = n` and a strictly positive
//!   `tau` with `W tau = 0` ([`StaticsSolver::wrench_closure`]);
//! * **interference-free** ([`InterferenceSettings`], parry3d-f64): cable-cable,
//!   cable-platform, cable-obstacle and platform-obstacle;
//! * **cable length** within `[l_min, l_max]` ([`LengthLimits`]);
//!
//! and computes, on request ([`MetricSelection`]), the [`capacity_margin`], the
//! minimum-tension margin ([`StaticsSolver::tension_margin`]) and the
//! [`condition_number`] of `W`.
//!
//! [`WorkspaceAnalyzer::evaluate_grid`] evaluates a [`PoseGrid`] (a [`PositionGrid`] times
//! an [`OrientationSet`]) and returns a [`WorkspaceMap`]: membership per position, the
//! volume, and the per-pose reports. With the feature `parallel` (default) the poses are
//! spread over rayon's thread pool. Each pose is evaluated from a cold start, so
//! membership does not depend on the grid order or the number of threads. [`csv_string`]
//! writes the map out as CSV; the SVG cross-sections are drawn by the `cdpr` facade
//! (`cdpr::plot`, feature `plot`), so that this crate does not depend on a plotting library.
//!
//! ```
//! use cdpr_kinematics::workspace::{
//!     Criteria, MetricSelection, OrientationSet, PoseGrid, PositionGrid, WorkspaceAnalyzer,
//!     csv_string,
//! };
//! use cdpr_model::{presets, Robot};
//!
//! let robot = Robot::<6, 8>::new(presets::hrpcable())?; // limits [100, 400] N
//! let metrics = MetricSelection { capacity_margin: true, ..Default::default() };
//! let analyzer = WorkspaceAnalyzer::new(robot, Criteria::static_equilibrium(), metrics)?;
//! // A vertical xz section through y = 0: 9 x 1 x 7 positions, R = I.
//! let positions = PositionGrid::new([9, 1, 7], [-2.0, 2.0, 0.0, 0.0, 0.4, 2.2])?;
//! let grid = PoseGrid::new(positions, OrientationSet::identity());
//! let map = analyzer.evaluate_grid(&grid, None)?;
//! println!("{} of {} positions, {:.3} m^2", map.inside_count, map.points(), map.volume);
//! let csv = csv_string(&map);
//! assert!(csv.starts_with("x,y,z,alpha,beta,gamma,inside,wrench_feasible,capacity_margin\n"));
//! assert_eq!(csv.lines().count(), 1 + 9 * 7);
//! # Ok::<(), cdpr_kinematics::workspace::WorkspaceError>(())
//! ```
//!
//! Planar robots use the same code: their grid has one z point (z is ignored), their
//! orientations are `(0, 0, theta)`, and their "volume" is an area (m^2). So do robots
//! whose cable count is only known at run time: [`DynWorkspaceAnalyzer`] on a
//! [`DynRobot`](cdpr_model::DynRobot) gives the map of the fixed-size analyzer, and its
//! evaluators keep their buffers, so that a pose allocates nothing either.

mod analysis;
mod error;
mod grid;
mod interference;
mod output;
mod spec;
mod statics;

pub use analysis::{
    DynPoseEvaluator, DynWorkspaceAnalyzer, GenericPoseEvaluator, GenericWorkspaceAnalyzer, Metric,
    PoseEvaluator, PoseReport, Progress, WorkspaceAnalyzer, WorkspaceMap,
};
pub use error::{Result, WorkspaceError};
pub use grid::{Axis, OrientationSet, PoseGrid, PositionGrid, pose_vector};
pub use interference::{
    DEFAULT_CLEARANCE_DIAMETERS, InterferenceReport, InterferenceScene, InterferenceSettings,
    Obstacle, segment_distance,
};
pub use output::{csv_string, write_csv};
pub use spec::{Criteria, CriterionKind, LengthLimits, MetricSelection, RequiredWrench};
pub use statics::{
    DynStaticsSolver, GenericStaticsSolver, RANK_TOLERANCE, StaticsSolver, capacity_margin,
    condition_number,
};
