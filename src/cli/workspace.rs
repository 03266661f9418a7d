//! `cdpr workspace`: the workspace of a robot on a position grid, for one orientation.
//!
//! ```text
//! cdpr workspace --robot R [--tension-min A] [--tension-max B] --grid nx,ny,nz
//!     --bounds x0,x1,y0,y1,z0,z1 [--orientation a,b,c]
//!     [--criterion wrench-feasible|wrench-closure|interference] [--csv F] [--svg F]
//! ```
//!
//! prints `{"points":N,"inside":K,"volume":V}`: N grid positions, K of them inside, and
//! `V = K` times the cell volume (m^3; m^2 for planar robots and for grids with a
//! zero-width axis; 0 for a single point). Positions are the cell centres of the box
//! `--bounds` split into `nx x ny x nz` cells. The criteria:
//!
//! * `wrench-feasible` (default): the platform's weight is balanced with tensions in
//!   `[A, B]` (static equilibrium, `cdpr-qp` problem 3);
//! * `wrench-closure`: `W` has full rank and a positive tension vector in its null space;
//! * `interference`: no cable touches another cable or the platform shape.
//!
//! `--orientation` takes the Euler XYZ angles `alpha,beta,gamma` in radians (default
//! `0,0,0`); planar robots take `theta` (or `0,0,theta`), and their grid must have
//! `nz = 1` (z is ignored). Translational robots take no orientation. The tension limits
//! default to the model's. `--csv` writes one row per position with the criterion and
//! the metrics; `--svg` a cross-section through the middle of the grid (coloured by the
//! capacity margin for `wrench-feasible`). Progress goes to stderr when it is a terminal.
//! Bad input is a [`CliError`] naming the flag (exit code 2); an empty workspace is an
//! answer. The map is
//! computed on the model's [`DynRobot`], so any cable count works.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Mutex;

use cdpr_kinematics::workspace::{
    CriterionKind, DynWorkspaceAnalyzer, Metric, MetricSelection, OrientationSet, PoseGrid,
    PositionGrid, Progress, WorkspaceMap, write_csv,
};
use cdpr_model::{DynRobot, MotionPattern, with_dyn_robot};
use clap::{Args, ValueEnum};
use nalgebra::Vector3;

use super::{CliError, CliResult, memory};
use crate::plot::{SectionPlot, write_svg};

/// Which workspace `cdpr workspace` computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CriterionArg {
    /// The platform's weight is balanced within the tension limits.
    WrenchFeasible,
    /// Wrench closure (fully constrained robots).
    WrenchClosure,
    /// No cable-cable or cable-platform interference.
    Interference,
}

impl From<CriterionArg> for CriterionKind {
    fn from(c: CriterionArg) -> Self {
        match c {
            CriterionArg::WrenchFeasible => CriterionKind::WrenchFeasible,
            CriterionArg::WrenchClosure => CriterionKind::WrenchClosure,
            CriterionArg::Interference => CriterionKind::Interference,
        }
    }
}

/// Arguments of `cdpr workspace`.
#[derive(Debug, Clone, Args)]
pub struct WorkspaceArgs {
    /// Preset name, model file (.toml, .json, .wcrfx, .urdf), CASPR directory or
    /// `bodies.xml,cables.xml`.
    #[arg(long)]
    pub robot: String,
    /// Minimum tension of every cable (N); default: the model's.
    #[arg(long, allow_hyphen_values = true)]
    pub tension_min: Option<f64>,
    /// Maximum tension of every cable (N); default: the model's.
    #[arg(long, allow_hyphen_values = true)]
    pub tension_max: Option<f64>,
    /// Grid points per axis: `nx,ny,nz` (planar robots: nz = 1).
    #[arg(long)]
    pub grid: String,
    /// The box: `x0,x1,y0,y1,z0,z1` (m).
    #[arg(long, allow_hyphen_values = true)]
    pub bounds: String,
    /// Platform orientation: `alpha,beta,gamma` (rad, Euler XYZ); planar: `theta`.
    #[arg(long, allow_hyphen_values = true)]
    pub orientation: Option<String>,
    /// The criterion of membership.
    #[arg(long, value_enum, default_value_t = CriterionArg::WrenchFeasible)]
    pub criterion: CriterionArg,
    /// Write the per-position results as CSV.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write a cross-section plot as SVG.
    #[arg(long)]
    pub svg: Option<PathBuf>,
}

/// Comma-separated finite numbers for `flag`, `count` of them (any number for 0).
fn numbers(flag: &'static str, text: &str, count: usize) -> CliResult<Vec<f64>> {
    let values =
        text.split(',')
            .map(|s| {
                let s = s.trim();
                s.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                    CliError::argument(flag, format!("`{s}` is not a finite number"))
                })
            })
            .collect::<CliResult<Vec<f64>>>()?;
    if count != 0 && values.len() != count {
        let reason =
            format!("takes {count} comma-separated values, got {} (`{text}`)", values.len());
        return Err(CliError::argument(flag, reason));
    }
    Ok(values)
}

fn counts(text: &str) -> CliResult<[usize; 3]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(CliError::argument("--grid", format!("takes nx,ny,nz, got `{text}`")));
    }
    let mut out = [0usize; 3];
    for (k, p) in parts.iter().enumerate() {
        out[k] = p.parse::<usize>().ok().filter(|&n| n > 0).ok_or_else(|| {
            CliError::argument("--grid", format!("`{p}` is not a positive whole number"))
        })?;
    }
    if out.iter().try_fold(1usize, |a, &n| a.checked_mul(n)).is_none_or(|t| t > 1_000_000_000) {
        return Err(CliError::argument("--grid", format!("{text}: more than 10^9 points")));
    }
    Ok(out)
}

fn orientation(pattern: MotionPattern, text: Option<&str>) -> CliResult<Vector3<f64>> {
    let Some(text) = text else { return Ok(Vector3::zeros()) };
    let v = numbers("--orientation", text, 0)?;
    match (pattern, v.len()) {
        (MotionPattern::Planar, 1) => Ok(Vector3::new(0.0, 0.0, v[0])),
        (_, 3) => Ok(Vector3::new(v[0], v[1], v[2])),
        (MotionPattern::Planar, n) => Err(CliError::argument(
            "--orientation",
            format!("planar robots take theta (or 0,0,theta), got {n} values"),
        )),
        (_, n) => Err(CliError::argument(
            "--orientation",
            format!("takes alpha,beta,gamma, got {n} values"),
        )),
    }
}

/// Runs `cdpr workspace`: the JSON answer.
///
/// # Errors
/// The robot cannot be loaded, malformed or inconsistent flags, a grid that does not fit
/// the robot's motion pattern, an output file that cannot be written.
pub fn run(args: &WorkspaceArgs) -> CliResult {
    let mut model = super::model::load_robot(&args.robot)?;
    for c in &mut model.cables {
        if let Some(v) = args.tension_min {
            c.tension_min = v;
        }
        if let Some(v) = args.tension_max {
            c.tension_max = v;
        }
    }
    let grid = counts(&args.grid)?;
    let bounds: [f64; 6] = numbers("--bounds", &args.bounds, 6)?
        .try_into()
        .map_err(|_| CliError::argument("--bounds", "takes 6 values"))?;
    let angles = orientation(model.motion_pattern, args.orientation.as_deref())?;
    let positions = PositionGrid::new(grid, bounds)
        .map_err(|source| CliError::ArgumentRejected { flag: "--grid/--bounds", source })?;
    let grid = PoseGrid::new(positions, OrientationSet::single(angles));
    memory::check("the workspace map of --grid", estimated_bytes(&grid, args))?;
    with_dyn_robot!(model, robot => evaluate(robot, args, &grid))?
}

/// What `cdpr workspace` allocates for `grid` (bytes, saturating): the map, and for
/// `--svg` the cells of the section and their SVG text (at most the two largest axes,
/// about 300 bytes a cell). The CSV is written row by row.
fn estimated_bytes(grid: &PoseGrid, args: &WorkspaceArgs) -> u64 {
    let map = WorkspaceMap::estimated_bytes(grid) as u64;
    let mut counts = grid.positions.axes().map(|a| a.count as u64);
    counts.sort_unstable();
    let section = if args.svg.is_some() { counts[1].saturating_mul(counts[2]) } else { 0 };
    map.saturating_add(section.saturating_mul(300))
}

fn evaluate<const N: usize>(
    robot: DynRobot<N>,
    args: &WorkspaceArgs,
    grid: &PoseGrid,
) -> CliResult {
    let outputs = args.csv.is_some() || args.svg.is_some();
    let (metrics, colour) = match args.criterion {
        CriterionArg::WrenchFeasible => (
            MetricSelection {
                capacity_margin: outputs,
                condition_number: outputs,
                ..Default::default()
            },
            Some(Metric::CapacityMargin),
        ),
        CriterionArg::WrenchClosure => {
            (MetricSelection { condition_number: outputs, ..Default::default() }, None)
        }
        CriterionArg::Interference => (MetricSelection::default(), None),
    };
    let criteria = CriterionKind::from(args.criterion).criteria();
    let analyzer = DynWorkspaceAnalyzer::new(robot, criteria, metrics)?;
    let terminal = std::io::stderr().is_terminal();
    let last = Mutex::new(0usize);
    let report = |p: Progress| {
        let pct = 100 * p.done / p.total.max(1);
        let mut last = last.lock().unwrap_or_else(|e| e.into_inner());
        if pct > *last || p.done == p.total {
            *last = pct;
            eprint!("\rworkspace: {pct:3}% ({}/{} poses)", p.done, p.total);
            if p.done == p.total {
                eprintln!();
            }
        }
    };
    let progress: Option<&(dyn Fn(Progress) + Sync)> = if terminal { Some(&report) } else { None };
    let map = analyzer.evaluate_grid(grid, progress)?;
    if let Some(path) = &args.csv {
        write_csv(&map, path)?;
    }
    if let Some(path) = &args.svg {
        let kind = match args.criterion {
            CriterionArg::WrenchFeasible => "static",
            CriterionArg::WrenchClosure => "wrench-closure",
            CriterionArg::Interference => "interference-free",
        };
        let subject = format!("{} {kind} workspace", analyzer.robot().model().name);
        let plot = SectionPlot { metric: colour, subject: Some(subject), ..SectionPlot::default() };
        write_svg(&map, &plot, path)?;
    }
    let robot = analyzer.robot();
    let limits = super::kinematics::tension_limits_json(
        robot.tension_min().as_slice(),
        robot.tension_max().as_slice(),
        (args.tension_min, args.tension_max),
    );
    let json = serde_json::json!({
        "points": map.points(),
        "inside": map.inside_count,
        "volume": map.volume,
        "tension_limits": limits,
    });
    serde_json::to_string(&json).map_err(CliError::Output)
}
