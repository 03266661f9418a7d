//! The experiments of the paper's section IV from the command line (feature `cli`): the
//! glue of `examples/hrpcable_pick_place` and `cdpr simulate` around the engine of
//! `cdpr-sim` (flags, the files it writes: CSV logs, figures, `summary.json`, and the
//! printed table). The figures are drawn by [`crate::plot::figures`].

pub mod report;

use std::path::{Path, PathBuf};

use cdpr_hw::RunSummary;
use cdpr_model::{FixedSizeVisitor, FixedSizes, MotionPattern, Robot, RobotModel, StandardSizes};
use cdpr_sim::experiments::{ControllerKind, ExperimentSettings, RunReport, run_fixed};
use nalgebra::Vector3;
use serde::Serialize;

use crate::cli::{CliError, CliResult};
use crate::plot::{PlotError, figures};

pub use cdpr_sim::Scenario;

/// The `--controller` choice of the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ControllerChoice {
    /// The MPC (internal-force regularisation, the default).
    Mpc,
    /// The MPC with the paper's exact cost.
    MpcPaper,
    /// The MPC with the offset-free option.
    MpcOffsetFree,
    /// Computed-torque PID + tension distribution.
    Baseline,
    /// `mpc` and `baseline`, one after the other.
    Both,
    /// Every controller: `mpc`, `mpc-paper`, `mpc-offset-free`, `baseline`.
    All,
}

impl ControllerChoice {
    /// The controllers to run.
    pub fn kinds(self) -> Vec<ControllerKind> {
        match self {
            ControllerChoice::Mpc => vec![ControllerKind::Mpc],
            ControllerChoice::MpcPaper => vec![ControllerKind::MpcPaper],
            ControllerChoice::MpcOffsetFree => vec![ControllerKind::MpcOffsetFree],
            ControllerChoice::Baseline => vec![ControllerKind::Baseline],
            ControllerChoice::Both => vec![ControllerKind::Mpc, ControllerKind::Baseline],
            ControllerChoice::All => ControllerKind::ALL.to_vec(),
        }
    }
}

/// The command-line flags shared by `examples/hrpcable_pick_place` and `cdpr simulate`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunFlags {
    /// Output directory for CSV logs, summary.json and figures.
    #[arg(long, default_value = "target/hrpcable")]
    pub out: PathBuf,
    /// MPC prediction horizon (the paper's 6 by default).
    #[arg(long)]
    pub hp: Option<usize>,
    /// MPC control horizon (the paper's 3 by default).
    #[arg(long)]
    pub hc: Option<usize>,
    /// Controller sampling time (s), 0.01 by default, at most 1 s; a whole multiple of
    /// the tension loop's period (1 ms).
    #[arg(long)]
    pub dt: Option<f64>,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Shorter runs (each scenario's `quick_end`), for tests.
    #[arg(long)]
    pub quick: bool,
}

impl RunFlags {
    /// The run options these flags ask for.
    pub fn options(&self) -> ExperimentSettings {
        ExperimentSettings::default()
            .hp(self.hp)
            .hc(self.hc)
            .dt(self.dt)
            .seed(self.seed)
            .quick(self.quick)
            .out_dir(Some(self.out.clone()))
    }
}

/// Writes the figures of one run (pose and error over time, tensions with limits).
///
/// # Errors
/// A figure that cannot be drawn or written.
pub fn write_run_figures<const N: usize, const M: usize>(
    dir: &Path,
    report: &RunReport,
    summary: &RunSummary<N, M>,
    pattern: MotionPattern,
) -> Result<Vec<PathBuf>, PlotError> {
    use figures::Panel;
    let recs = &summary.records;
    let time: Vec<f64> = recs.iter().map(|r| r.time).collect();
    let col = |f: &dyn Fn(&cdpr_hw::Record<N, M>) -> f64| recs.iter().map(f).collect::<Vec<f64>>();
    let (pos_idx, rot_idx): (Vec<usize>, Vec<usize>) = match pattern {
        MotionPattern::Spatial => (vec![0, 1, 2], vec![3, 4, 5]),
        MotionPattern::Translational => (vec![0, 1, 2], vec![]),
        MotionPattern::Planar => (vec![0, 1], vec![2]),
    };
    let names = ["x", "y", "z"];
    let rot_names: &[&str] =
        if pattern == MotionPattern::Planar { &["theta"] } else { &["alpha", "beta", "gamma"] };
    let deg = 180.0 / std::f64::consts::PI;
    let pos_d: Vec<Vec<f64>> = pos_idx.iter().map(|&i| col(&|r| r.desired_pose[i])).collect();
    let pos_a: Vec<Vec<f64>> = pos_idx.iter().map(|&i| col(&|r| r.true_pose[i])).collect();
    let rot_d: Vec<Vec<f64>> = rot_idx.iter().map(|&i| col(&|r| r.desired_pose[i] * deg)).collect();
    let rot_a: Vec<Vec<f64>> = rot_idx.iter().map(|&i| col(&|r| r.true_pose[i] * deg)).collect();
    let err_t = col(&|r| r.translation_error * 1e3);
    let err_te = col(&|r| r.estimated_translation_error * 1e3);
    let err_o = col(&|r| r.orientation_error * deg);
    let err_oe = col(&|r| r.estimated_orientation_error * deg);
    let mut panels = vec![Panel {
        y_label: "position (m)",
        series: pos_idx
            .iter()
            .enumerate()
            .map(|(k, _)| (names[k].to_string(), &pos_d[k][..], &pos_a[k][..]))
            .collect(),
        limits: vec![],
        min_span: 0.05,
    }];
    panels.push(Panel {
        y_label: "translation error (mm)",
        series: vec![
            ("true |e|".to_string(), &[][..], &err_t[..]),
            ("estimated |e|".to_string(), &[][..], &err_te[..]),
        ],
        limits: vec![],
        min_span: 1.0,
    });
    if !rot_idx.is_empty() {
        panels.push(Panel {
            y_label: "orientation (deg)",
            series: rot_idx
                .iter()
                .enumerate()
                .map(|(k, _)| (rot_names[k].to_string(), &rot_d[k][..], &rot_a[k][..]))
                .collect(),
            limits: vec![],
            min_span: 0.2,
        });
        panels.push(Panel {
            y_label: "orientation error (deg)",
            series: vec![
                ("true angle".to_string(), &[][..], &err_o[..]),
                ("estimated angle".to_string(), &[][..], &err_oe[..]),
            ],
            limits: vec![],
            min_span: 0.05,
        });
    }
    let stem = format!("{}_{}", report.scenario, report.controller);
    let pose_path = dir.join(format!("{stem}_pose.svg"));
    figures::time_panels(
        &pose_path,
        &format!(
            "{} / {}: desired (dashed) and actual (solid) pose",
            report.scenario, report.controller
        ),
        &time,
        &panels,
    )?;
    let tensions: Vec<Vec<f64>> = (0..M).map(|i| col(&|r| r.measured_tensions[i])).collect();
    let commanded: Vec<Vec<f64>> = (0..M).map(|i| col(&|r| r.commanded_tensions[i])).collect();
    let named = |data: &[Vec<f64>]| -> Vec<String> {
        (0..data.len()).map(|i| format!("cable {}", i + 1)).collect()
    };
    let (measured_names, commanded_names) = (named(&tensions), named(&commanded));
    let limits = vec![
        (
            format!("limits [{:.0}, {:.0}] N", report.tension_min_limit, report.tension_max_limit),
            report.tension_min_limit,
        ),
        (String::new(), report.tension_max_limit),
    ];
    let tension_path = dir.join(format!("{stem}_tensions.svg"));
    figures::time_panels(
        &tension_path,
        &format!("{} / {}: cable tensions", report.scenario, report.controller),
        &time,
        &[
            Panel {
                y_label: "commanded tension (N)",
                series: commanded_names
                    .iter()
                    .zip(&commanded)
                    .map(|(n, v)| (n.clone(), &[][..], &v[..]))
                    .collect(),
                limits: limits.clone(),
                min_span: 20.0,
            },
            Panel {
                y_label: "measured tension (N)",
                series: measured_names
                    .iter()
                    .zip(&tensions)
                    .map(|(n, v)| (n.clone(), &[][..], &v[..]))
                    .collect(),
                limits,
                min_span: 20.0,
            },
        ],
    )?;
    Ok(vec![pose_path, tension_path])
}

/// The longest controller sampling time `--dt` takes (s): 1 s, a hundred times the
/// paper's, beyond which no controller holds the platform (and a sampling time of 1e300 s
/// overflowed the predictions into a run without a single command).
pub const MAX_SAMPLING_TIME: f64 = 1.0;

/// What [`run_experiments`] produced.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// One report per run, in order.
    pub reports: Vec<RunReport>,
    /// The `summary.json` written.
    pub summary_path: PathBuf,
    /// The figures written.
    pub figures: Vec<PathBuf>,
}

/// The `summary.json` document: `{"runs": [..]}`.
#[derive(Debug, Serialize)]
pub struct SummaryFile<'a> {
    /// The runs.
    pub runs: &'a [RunReport],
}

/// Runs every scenario with every controller on `model`, writing the CSV logs, the
/// figures and `summary.json` to `options.out_dir` (required). Progress goes to stderr
/// when `progress` is set (the caller checks that stderr is a terminal).
///
/// # Errors
/// No output directory, or one that cannot be created; a robot size that is not one of
/// [`StandardSizes`]; a run that fails; a file that cannot be written.
pub fn run_experiments(
    model: &RobotModel,
    scenarios: &[Scenario],
    controllers: &[ControllerKind],
    options: &ExperimentSettings,
    progress: bool,
) -> CliResult<Outcome> {
    if let Some(dt) = options.dt
        && !(dt > 0.0 && dt <= MAX_SAMPLING_TIME)
    {
        let reason =
            format!("{} s must be in (0, {MAX_SAMPLING_TIME}] s", crate::cli::error::number(dt));
        return Err(CliError::argument("--dt", reason));
    }
    let dir = options
        .out_dir
        .clone()
        .ok_or_else(|| CliError::argument("--out", "an output directory is required"))?;
    std::fs::create_dir_all(&dir).map_err(|source| CliError::Io {
        path: dir.clone(),
        action: "created",
        source,
    })?;
    let total = scenarios.len() * controllers.len();
    let mut reports = Vec::new();
    let mut figures_written = Vec::new();
    let mut k = 0;
    for scenario in scenarios {
        let mut path_traces = Vec::new();
        for &controller in controllers {
            k += 1;
            if progress {
                eprint!(
                    "\r[{k}/{total}] {} / {} ...            ",
                    scenario.name,
                    controller.name()
                );
            }
            let pattern = model.motion_pattern;
            let run = RunAndPlot { scenario, controller, options, dir: &dir, pattern };
            let (report, figs, trace) = StandardSizes::dispatch(model.clone(), run)??;
            reports.push(report);
            figures_written.extend(figs);
            path_traces.push((controller, trace));
        }
        if let Some(f) = write_path_figure(model, scenario, &path_traces, &dir)? {
            figures_written.push(f);
        }
    }
    if progress {
        eprintln!("\r{total} runs done.                                  ");
    }
    let summary_path = dir.join("summary.json");
    let text =
        serde_json::to_string_pretty(&SummaryFile { runs: &reports }).map_err(CliError::Output)?;
    std::fs::write(&summary_path, text).map_err(|source| CliError::Io {
        path: summary_path.clone(),
        action: "written",
        source,
    })?;
    Ok(Outcome { reports, summary_path, figures: figures_written })
}

/// The desired and actual path of a run in the x-z plane (m).
type PathTrace = (Vec<(f64, f64)>, Vec<(f64, f64)>);

/// One run on the fixed-size robot: the one place the simulator is instantiated, once
/// per size of [`StandardSizes`].
struct RunAndPlot<'a> {
    scenario: &'a Scenario,
    controller: ControllerKind,
    options: &'a ExperimentSettings,
    dir: &'a Path,
    pattern: MotionPattern,
}

impl FixedSizeVisitor for RunAndPlot<'_> {
    type Output = CliResult<(RunReport, Vec<PathBuf>, PathTrace)>;

    fn task(&self) -> &str {
        "the simulation"
    }

    fn visit<const N: usize, const M: usize>(self, robot: Robot<N, M>) -> Self::Output {
        run_and_plot(&robot, self.scenario, self.controller, self.options, self.dir, self.pattern)
    }
}

fn run_and_plot<const N: usize, const M: usize>(
    robot: &Robot<N, M>,
    scenario: &Scenario,
    controller: ControllerKind,
    options: &ExperimentSettings,
    dir: &Path,
    pattern: MotionPattern,
) -> CliResult<(RunReport, Vec<PathBuf>, PathTrace)> {
    let (report, summary) = run_fixed::<N, M>(robot.model(), scenario, controller, options)?;
    let figs = write_run_figures(dir, &report, &summary, pattern)?;
    let (ix, iz) = match pattern {
        MotionPattern::Planar => (0, 1),
        _ => (0, 2),
    };
    let desired =
        summary.records.iter().map(|r| (r.desired_pose[ix], r.desired_pose[iz])).collect();
    let actual = summary.records.iter().map(|r| (r.true_pose[ix], r.true_pose[iz])).collect();
    Ok((report, figs, (desired, actual)))
}

fn write_path_figure(
    model: &RobotModel,
    scenario: &Scenario,
    traces: &[(ControllerKind, PathTrace)],
    dir: &Path,
) -> Result<Option<PathBuf>, PlotError> {
    let Some((_, (desired, actual))) = traces.iter().find(|(c, _)| *c == ControllerKind::Mpc)
    else {
        return Ok(None);
    };
    // The runs used these limits (run_fixed applied them the same way, or failed).
    let mut model = model.clone();
    if scenario.apply_tension_limits(&mut model).is_err() {
        return Ok(None);
    }
    let model = &model;
    let lowest = model.cables.iter().map(|c| c.tension_min).fold(f64::INFINITY, f64::min);
    let highest = model.cables.iter().map(|c| c.tension_max).fold(f64::NEG_INFINITY, f64::max);
    let feasible = feasible_side_view(model, scenario, desired);
    let path = dir.join(format!("{}_path_side_view.svg", scenario.name));
    let labels = if model.motion_pattern == MotionPattern::Planar {
        ("x (m)", "y (m)")
    } else {
        ("x (m)", "z (m)")
    };
    figures::path_view(
        &path,
        &format!(
            "{}: side view, limits [{:.0}, {:.0}] N, MPC - desired (dashed) and actual (solid)",
            scenario.name, lowest, highest
        ),
        labels,
        desired,
        actual,
        &feasible,
    )?;
    Ok(Some(path))
}

/// The wrench-feasible (static equilibrium) poses of the path's plane, at the path's
/// orientation, with the limits of `model`: the shaded region of the side view.
fn feasible_side_view(
    model: &RobotModel,
    scenario: &Scenario,
    desired: &[(f64, f64)],
) -> Vec<(f64, f64)> {
    let model = model.clone();
    let pattern = model.motion_pattern;
    let (lo_a, hi_a, lo_b, hi_b) = desired.iter().fold(
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY),
        |(a0, a1, b0, b1), &(a, b)| (a0.min(a), a1.max(a), b0.min(b), b1.max(b)),
    );
    if !lo_a.is_finite() {
        return Vec::new();
    }
    let (lo_a, hi_a, lo_b, hi_b) = (lo_a - 0.3, hi_a + 0.3, lo_b - 0.3, hi_b + 0.3);
    let side = scenario.start.get(1).copied().unwrap_or(0.0);
    let n = 60;
    let cells: Vec<(f64, f64)> = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| {
            let a = lo_a + (hi_a - lo_a) * (i as f64 + 0.5) / n as f64;
            let b = lo_b + (hi_b - lo_b) * (j as f64 + 0.5) / n as f64;
            (a, b)
        })
        .collect();
    let evaluated = cdpr_model::with_dyn_robot!(model, robot => {
        use cdpr_kinematics::workspace::{Criteria, DynWorkspaceAnalyzer, MetricSelection, pose_vector};
        let analyzer = DynWorkspaceAnalyzer::new(robot, Criteria::static_equilibrium(), MetricSelection::default());
        let angles = Vector3::zeros();
        let poses: Result<Vec<_>, _> = cells
            .iter()
            .map(|&(a, b)| {
                let position = match pattern {
                    MotionPattern::Planar => Vector3::new(a, b, 0.0),
                    _ => Vector3::new(a, side, b),
                };
                pose_vector(pattern, &position, &angles)
            })
            .collect();
        analyzer.ok().and_then(|an| poses.ok().and_then(|p| an.evaluate_poses(&p).ok()))
    });
    match evaluated {
        Ok(Some(reports)) => {
            cells.iter().zip(reports).filter(|(_, r)| r.inside).map(|(c, _)| *c).collect()
        }
        _ => Vec::new(),
    }
}
