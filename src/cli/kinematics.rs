//! `cdpr ik`, `cdpr wrench-matrix`, `cdpr fk` and `cdpr td` (issue 4's JSON contract).
//!
//! Poses are `x,y,z,alpha,beta,gamma` (m, rad; planar robots `x,y,theta`, translational
//! `x,y,z`); values may start with a minus sign. Output is JSON on stdout:
//!
//! * `ik`: `{"lengths": [..]}`;
//! * `wrench-matrix`: `{"W": [[..], ..]}`, n rows of m;
//! * `fk`: `{"pose": [..], "iterations": k, "residual": r, "converged": b}`;
//! * `td`: `{"tensions": [..], "feasible": b, "residual": r, "raw_tensions": [..]}`;
//!   `tensions` are within the limits, `raw_tensions` are the method's own answer before
//!   clamping (how far outside the limits a closed form lies; with m = n the unique
//!   `W^-1 (-w)`). Without `--wrench` the external wrench is the platform's gravity
//!   wrench.
//!
//! Bad input is a [`CliError`] naming the flag (exit code 2); an answer such as
//! "infeasible" or "not converged" is not. Every number given must be finite and of
//! magnitude at most [`MAX_MAGNITUDE`] (1e9: m, rad, N, N m), far beyond any robot and
//! small enough that no length, residual or tension computed from it overflows or drowns
//! in rounding; and an answer is checked before it is printed, so that the JSON never
//! holds a `null` (a NaN or an infinity) where a number is promised.
//!
//! Every command runs on the model's [`DynRobot`] (through
//! [`with_dyn_robot!`](cdpr_model::with_dyn_robot), one instantiation per n), so any
//! cable count a model file can hold works, m = n included.

use cdpr_kinematics::{
    DynTensionDistribution, ForwardKinematics, KinematicModel, KinematicsError, TdMethod,
    cable_geometry, check_tension_limits, external_wrench,
};
use cdpr_model::{DynRobot, MotionPattern, with_dyn_robot};
use clap::{Args, ValueEnum};
use nalgebra::{DVector, Dim, Matrix, SVector, Storage, Vector};
use serde_json::{Value, json};

use super::error::number;
use super::model::load_robot;
use super::{CliError, CliResult, to_json};

/// The cable model on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelArg {
    /// Straight cables from fixed drawing points.
    Point,
    /// Swivelling pulleys at the drawing points (the model must give them).
    Pulley,
}

impl From<ModelArg> for KinematicModel {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Point => KinematicModel::Point,
            ModelArg::Pulley => KinematicModel::Pulley,
        }
    }
}

/// The tension distribution method on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Pott's closed form (may leave the limits, then says infeasible).
    ClosedForm,
    /// Pott's improved closed form.
    ImprovedClosedForm,
    /// Least-distance QP (exact).
    Qp,
    /// The puncture method.
    Puncture,
    /// The barycentric method (m = n + 2 only).
    Barycentric,
}

impl From<MethodArg> for TdMethod {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::ClosedForm => TdMethod::ClosedForm,
            MethodArg::ImprovedClosedForm => TdMethod::ImprovedClosedForm,
            MethodArg::Qp => TdMethod::Qp,
            MethodArg::Puncture => TdMethod::Puncture,
            MethodArg::Barycentric => TdMethod::Barycentric,
        }
    }
}

/// `cdpr ik --robot R --pose P [--model point|pulley]`: cable lengths.
#[derive(Debug, Clone, Args)]
pub struct IkArgs {
    /// Preset name, model file (.toml, .json, .wcrfx, .urdf), CASPR directory or
    /// `bodies.xml,cables.xml`.
    #[arg(long)]
    pub robot: String,
    /// Pose `x,y,z,alpha,beta,gamma` (m, rad); planar `x,y,theta`.
    #[arg(long, allow_hyphen_values = true)]
    pub pose: String,
    /// Cable model.
    #[arg(long, value_enum, default_value = "point")]
    pub model: ModelArg,
}

/// `cdpr wrench-matrix --robot R --pose P [--model point|pulley]`: W, n rows of m.
#[derive(Debug, Clone, Args)]
pub struct WrenchMatrixArgs {
    /// The robot spec, as for `ik`.
    #[arg(long)]
    pub robot: String,
    /// Pose `x,y,z,alpha,beta,gamma` (m, rad); planar `x,y,theta`.
    #[arg(long, allow_hyphen_values = true)]
    pub pose: String,
    /// Cable model.
    #[arg(long, value_enum, default_value = "point")]
    pub model: ModelArg,
}

/// `cdpr fk --robot R --lengths l1,..,lm [--guess P] [--model point|pulley]`.
#[derive(Debug, Clone, Args)]
pub struct FkArgs {
    /// The robot spec, as for `ik`.
    #[arg(long)]
    pub robot: String,
    /// Measured cable lengths `l1,..,lm` (m).
    #[arg(long, allow_hyphen_values = true)]
    pub lengths: String,
    /// Initial guess (a pose). Without it the solve starts from the centroid of the
    /// drawing points with zero rotation, and retries 1 m below and above it (below
    /// first for robots whose drawing points are all at one height) if that fails.
    #[arg(long, allow_hyphen_values = true)]
    pub guess: Option<String>,
    /// Cable model of the measured lengths.
    #[arg(long, value_enum, default_value = "point")]
    pub model: ModelArg,
}

/// `cdpr td --robot R --pose P --method M [--tension-min A] [--tension-max B] [--wrench w]`.
#[derive(Debug, Clone, Args)]
pub struct TdArgs {
    /// The robot spec, as for `ik`.
    #[arg(long)]
    pub robot: String,
    /// Pose `x,y,z,alpha,beta,gamma` (m, rad); planar `x,y,theta`.
    #[arg(long, allow_hyphen_values = true)]
    pub pose: String,
    /// Tension distribution method.
    #[arg(long, value_enum)]
    pub method: MethodArg,
    /// Minimum tension of every cable (N); default: each cable's own, from the model.
    #[arg(long, allow_hyphen_values = true)]
    pub tension_min: Option<f64>,
    /// Maximum tension of every cable (N); default: each cable's own, from the model.
    #[arg(long, allow_hyphen_values = true)]
    pub tension_max: Option<f64>,
    /// The external wrench `w` on the platform, `fx,fy,fz,mx,my,mz` (N, N m), with
    /// `W tau + w = 0`; it replaces the default, the platform's gravity wrench. Planar and
    /// translational robots also accept their 3 components (`fx,fy,mz` or `fx,fy,fz`).
    #[arg(long, allow_hyphen_values = true)]
    pub wrench: Option<String>,
    /// Cable model for W.
    #[arg(long, value_enum, default_value = "point")]
    pub model: ModelArg,
}

/// The largest magnitude of a number the kinematics commands take (m, rad, N, N m):
/// 1e9. Lengths of poses this far stay far from overflow (squares up to 1e18), and the
/// rounding of tensions this large (1e9 times 2e-16) stays below a micronewton, where a
/// limit of 1e20 N made `td` call a 9,818 N equilibrium residual feasible.
pub const MAX_MAGNITUDE: f64 = 1e9;

/// Parses a comma-separated list of finite numbers given to `flag` (`--pose`), each of
/// magnitude at most [`MAX_MAGNITUDE`].
///
/// # Errors
/// [`CliError::Argument`] naming `flag` and the value at fault.
pub fn parse_list(text: &str, flag: &'static str) -> CliResult<Vec<f64>> {
    text.split(',')
        .enumerate()
        .map(|(i, s)| {
            let s = s.trim();
            let v: f64 = s.parse().map_err(|_| {
                CliError::argument(flag, format!("value {} `{s}` is not a number", i + 1))
            })?;
            if !v.is_finite() {
                Err(CliError::argument(flag, format!("value {} `{s}` is not finite", i + 1)))
            } else if v.abs() > MAX_MAGNITUDE {
                let reason = format!("value {} `{s}` is out of range [-1e9, 1e9]", i + 1);
                Err(CliError::argument(flag, reason))
            } else {
                Ok(v)
            }
        })
        .collect()
}

/// Checks that every number of an answer is finite before it is printed: a NaN or an
/// infinity would print as `null`. The error names the output field.
fn finite_output<'a>(
    field: &'static str,
    values: impl IntoIterator<Item = &'a f64>,
) -> CliResult<()> {
    match values.into_iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((index, &value)) => Err(CliError::NotFinite { field, index, value }),
        None => Ok(()),
    }
}

/// The pose layout of a motion pattern, for messages.
fn pose_layout(pattern: MotionPattern) -> &'static str {
    match pattern {
        MotionPattern::Spatial => "x,y,z,alpha,beta,gamma",
        MotionPattern::Translational => "x,y,z",
        MotionPattern::Planar => "x,y,theta",
    }
}

/// `count` values for `flag`, with `what` they are for the message.
fn parse_count(text: &str, flag: &'static str, what: &str, count: usize) -> CliResult<Vec<f64>> {
    let v = parse_list(text, flag)?;
    if v.len() != count {
        let reason = format!("expected {count} values ({what}), got {}", v.len());
        return Err(CliError::argument(flag, reason));
    }
    Ok(v)
}

fn parse_pose<const N: usize>(
    robot: &DynRobot<N>,
    text: &str,
    flag: &'static str,
) -> CliResult<SVector<f64, N>> {
    let v = parse_count(text, flag, pose_layout(robot.motion_pattern()), N)?;
    Ok(SVector::from_column_slice(&v))
}

fn matrix_rows<R: Dim, C: Dim, S: Storage<f64, R, C>>(m: &Matrix<f64, R, C, S>) -> Value {
    let (rows, cols) = m.shape();
    Value::Array(
        (0..rows).map(|r| json!((0..cols).map(|c| m[(r, c)]).collect::<Vec<_>>())).collect(),
    )
}

fn vector<D: Dim, S: Storage<f64, D>>(v: &Vector<f64, D, S>) -> Value {
    json!(v.iter().copied().collect::<Vec<_>>())
}

/// Runs `cdpr ik`.
///
/// # Errors
/// The robot cannot be loaded, a malformed `--pose`, a pose the cable model cannot take.
pub fn run_ik(args: &IkArgs) -> CliResult {
    let model = KinematicModel::from(args.model);
    let value =
        with_dyn_robot!(load_robot(&args.robot)?, robot => ik_json(&robot, &args.pose, model))??;
    to_json(&value)
}

fn ik_json<const N: usize>(
    robot: &DynRobot<N>,
    pose: &str,
    model: KinematicModel,
) -> CliResult<Value> {
    let x = parse_pose(robot, pose, "--pose")?;
    let g = cable_geometry(robot, model, &x)?;
    finite_output("lengths", g.lengths.iter())?;
    Ok(json!({ "lengths": vector(&g.lengths) }))
}

/// Runs `cdpr wrench-matrix`.
///
/// # Errors
/// As [`run_ik`].
pub fn run_wrench_matrix(args: &WrenchMatrixArgs) -> CliResult {
    let model = KinematicModel::from(args.model);
    let value = with_dyn_robot!(load_robot(&args.robot)?, robot => wrench_json(&robot, &args.pose, model))??;
    to_json(&value)
}

fn wrench_json<const N: usize>(
    robot: &DynRobot<N>,
    pose: &str,
    model: KinematicModel,
) -> CliResult<Value> {
    let x = parse_pose(robot, pose, "--pose")?;
    let w = cable_geometry(robot, model, &x)?.wrench_matrix(robot);
    finite_output("W", w.iter())?;
    Ok(json!({ "W": matrix_rows(&w) }))
}

/// Runs `cdpr fk`.
///
/// # Errors
/// The robot cannot be loaded, malformed `--lengths` or `--guess`, lengths the solver
/// refuses (negative, not finite).
pub fn run_fk(args: &FkArgs) -> CliResult {
    let model = KinematicModel::from(args.model);
    let value = with_dyn_robot!(load_robot(&args.robot)?, robot => fk_json(&robot, args, model))??;
    to_json(&value)
}

fn fk_json<const N: usize>(
    robot: &DynRobot<N>,
    args: &FkArgs,
    model: KinematicModel,
) -> CliResult<Value> {
    let lengths = DVector::from_vec(parse_count(
        &args.lengths,
        "--lengths",
        "one per cable",
        robot.cable_count(),
    )?);
    let fk = ForwardKinematics::new(model);
    let sol = match &args.guess {
        Some(g) => {
            let guess = parse_pose(robot, g, "--guess")?;
            fk.solve(robot, &lengths, &guess)?
        }
        None => fk.solve_from_default_starts(robot, &lengths)?,
    };
    finite_output("pose", sol.pose.iter())?;
    finite_output("residual", [sol.residual].iter())?;
    Ok(json!({
        "pose": vector(&sol.pose),
        "iterations": sol.iterations,
        "residual": sol.residual,
        "converged": sol.converged(),
    }))
}

/// Runs `cdpr td`.
///
/// # Errors
/// The robot cannot be loaded, a malformed `--pose` or `--wrench`, invalid tension limits,
/// a method that does not support the robot's `(n, m)`.
pub fn run_td(args: &TdArgs) -> CliResult {
    let value = with_dyn_robot!(load_robot(&args.robot)?, robot => td_json(&robot, args))??;
    to_json(&value)
}

fn td_json<const N: usize>(robot: &DynRobot<N>, args: &TdArgs) -> CliResult<Value> {
    let x = parse_pose(robot, &args.pose, "--pose")?;
    for (v, flag) in [(args.tension_min, "--tension-min"), (args.tension_max, "--tension-max")] {
        if let Some(v) = v
            && !(v.is_finite() && (0.0..=MAX_MAGNITUDE).contains(&v))
        {
            let reason = format!("{} must be a finite tension in [0, 1e9] N", number(v));
            return Err(CliError::argument(flag, reason));
        }
    }
    // A limit not given is each cable's own, from the model.
    let m = robot.cable_count();
    let lo = args
        .tension_min
        .map_or_else(|| robot.tension_min().clone(), |v| DVector::from_element(m, v));
    let hi = args
        .tension_max
        .map_or_else(|| robot.tension_max().clone(), |v| DVector::from_element(m, v));

    check_tension_limits(lo.as_slice(), hi.as_slice()).map_err(|e| match e {
        KinematicsError::InvalidTension { field, value, .. } => {
            let flag = if field == "tension_min" { "--tension-min" } else { "--tension-max" };
            CliError::argument(flag, format!("{value} must be a finite non-negative tension (N)"))
        }
        KinematicsError::InvalidLimits { min, max, .. } => {
            CliError::argument("--tension-min", format!("{min} exceeds --tension-max {max}"))
        }
        e => e.into(),
    })?;
    let w = match &args.wrench {
        None => robot.gravity_wrench(&x),
        Some(text) => {
            external_wrench(robot, &parse_list(text, "--wrench")?).map_err(|e| match e {
                KinematicsError::WrenchComponents { n, got } => {
                    // A 6-DOF robot takes the spatial wrench only: name the count once.
                    let counts = if n == 6 {
                        "6 values (fx,fy,fz,mx,my,mz)".to_string()
                    } else {
                        format!("6 values (fx,fy,fz,mx,my,mz) or {n} (the robot's own wrench)")
                    };
                    CliError::argument("--wrench", format!("expected {counts}, got {got}"))
                }
                e => e.into(),
            })?
        }
    };
    let wm = cable_geometry(robot, args.model.into(), &x)?.wrench_matrix(robot);
    let mut td = DynTensionDistribution::<N>::for_robot(args.method.into(), robot)?;
    let r = td.distribute(&w, &wm, &lo, &hi)?;
    finite_output("tensions", r.tensions.iter())?;
    finite_output("residual", [r.residual].iter())?;
    Ok(json!({
        "tensions": vector(&r.tensions),
        "feasible": r.feasible,
        "residual": r.residual,
        "raw_tensions": vector(&r.raw_tensions),
        "tension_limits": tension_limits_json(lo.as_slice(), hi.as_slice(), (args.tension_min, args.tension_max)),
    }))
}

/// The `tension_limits` object of the JSON answers of `td` and `workspace`: the limits
/// used, per cable, and where they came from (`model`, `flags`, or `flags and model`
/// when one flag of the pair was given).
pub(crate) fn tension_limits_json(
    min: &[f64],
    max: &[f64],
    flags: (Option<f64>, Option<f64>),
) -> Value {
    let source = match flags {
        (None, None) => "model",
        (Some(_), Some(_)) => "flags",
        _ => "flags and model",
    };
    json!({ "source": source, "min": min, "max": max })
}
