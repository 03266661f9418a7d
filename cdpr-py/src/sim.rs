//! `cdpr.simulate`: a scenario run with one controller on the simulated plant, by the
//! experiments engine of `cdpr-sim` (`run_fixed`, as `cdpr simulate` runs it), with the
//! time series of the run as arrays.

use std::path::PathBuf;

use cdpr_model::error::ErrorChain;
use cdpr_model::{FixedSizeVisitor, FixedSizes, Robot, StandardSizes};
use cdpr_sim::Scenario;
use cdpr_sim::experiments::{ControllerKind, ExperimentSettings, RunReport, run_fixed};
use numpy::IntoPyArray;
use numpy::ndarray::{Array1, Array2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::convert::{path_or_name, type_name, value_error};
use crate::robot::robot_arg;

/// An error and its sources on one line, `outer: cause: root cause`.
fn error_chain(error: &dyn std::error::Error) -> String {
    ErrorChain(error).to_string()
}

/// The records of a run, row-major.
#[derive(Debug, Default)]
struct Series {
    n: usize,
    m: usize,
    time: Vec<f64>,
    desired_pose: Vec<f64>,
    true_pose: Vec<f64>,
    estimated_pose: Vec<f64>,
    commanded_tensions: Vec<f64>,
    measured_tensions: Vec<f64>,
}

/// One run on the fixed-size robot (the simulator is compiled for [`StandardSizes`]).
struct Run<'a> {
    scenario: &'a Scenario,
    controller: ControllerKind,
    options: &'a ExperimentSettings,
}

impl FixedSizeVisitor for Run<'_> {
    type Output = Result<(RunReport, Series), String>;

    fn task(&self) -> &str {
        "the simulation"
    }

    fn visit<const N: usize, const M: usize>(self, robot: Robot<N, M>) -> Self::Output {
        let (report, summary) =
            run_fixed::<N, M>(robot.model(), self.scenario, self.controller, self.options)
                .map_err(|e| error_chain(&e))?;
        let records = &summary.records;
        let mut s = Series { n: N, m: M, ..Series::default() };
        for r in records {
            s.time.push(r.time);
            s.desired_pose.extend(r.desired_pose.iter());
            s.true_pose.extend(r.true_pose.iter());
            s.estimated_pose.extend(r.estimated_pose.iter());
            s.commanded_tensions.extend(r.commanded_tensions.iter());
            s.measured_tensions.extend(r.measured_tensions.iter());
        }
        Ok((report, s))
    }
}

/// The scenario: a built-in name (`demo`: chosen for `model`), a TOML path, or a dict in
/// the scenario file schema.
fn scenario_arg(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    model: &cdpr_model::RobotModel,
) -> PyResult<Scenario> {
    if obj.cast::<PyDict>().is_ok() {
        let kwargs = PyDict::new(py);
        kwargs.set_item("allow_nan", false)?;
        kwargs.set_item("default", py.eval(c"lambda o: o.tolist()", None, None)?)?;
        let text: String = py
            .import("json")?
            .call_method("dumps", (obj,), Some(&kwargs))
            .map_err(|e| value_error(format!("`scenario`: the dict is not JSON data: {e}")))?
            .extract()?;
        let s: Scenario =
            serde_json::from_str(&text).map_err(|e| value_error(format!("`scenario`: {e}")))?;
        s.check().map_err(|e| value_error(format!("`scenario`: {}", error_chain(&e))))?;
        return Ok(s);
    }
    if obj.cast::<PyString>().is_ok() || obj.hasattr("__fspath__")? {
        let spec = path_or_name(obj, "scenario")?;
        return Scenario::from_spec_for(&spec, model).map_err(|e| value_error(error_chain(&e)));
    }
    Err(value_error(format!(
        "`scenario` must be a name (nominal, reduced, payload, demo), a TOML path or a dict, not {}",
        type_name(obj)
    )))
}

fn controller_kind(name: &str) -> PyResult<ControllerKind> {
    ControllerKind::ALL.into_iter().find(|kind| kind.name() == name).ok_or_else(|| {
        let names: Vec<&str> = ControllerKind::ALL.iter().map(|kind| kind.name()).collect();
        value_error(format!("`controller` = {name:?}: expected one of {}", names.join(", ")))
    })
}

fn horizon(v: Option<i64>, field: &str) -> PyResult<Option<usize>> {
    v.map(|h| {
        usize::try_from(h)
            .ok()
            .filter(|&h| h >= 1)
            .ok_or_else(|| value_error(format!("`{field}` = {h} must be a positive whole number")))
    })
    .transpose()
}

/// Runs the simulation; the package's `cdpr.simulate` wraps the answer in a
/// `SimulationResult`. Returns a dict: `summary` (the run's `summary.json` object, as JSON
/// text), `time` (k,), `desired_pose`, `true_pose`, `estimated_pose` (k, n),
/// `commanded_tensions`, `measured_tensions` (k, m).
#[pyfunction(name = "_simulate")]
#[pyo3(signature = (robot, scenario, controller = "mpc", hp = None, hc = None, dt = None, seed = None, quick = false, out_dir = None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate_raw<'py>(
    py: Python<'py>,
    robot: &Bound<'py, PyAny>,
    scenario: &Bound<'py, PyAny>,
    controller: &str,
    hp: Option<i64>,
    hc: Option<i64>,
    dt: Option<f64>,
    seed: Option<&Bound<'py, PyAny>>,
    quick: bool,
    out_dir: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let model = robot_arg(robot)?.model().clone();
    let scenario = scenario_arg(py, scenario, &model)?;
    let controller = controller_kind(controller)?;
    if let Some(dt) = dt
        && !(dt.is_finite() && dt > 0.0)
    {
        return Err(value_error(format!("`dt` = {dt} must be a finite positive time (s)")));
    }
    let seed = match seed {
        Some(s) => s.extract::<u64>().map_err(|_| {
            value_error(format!("`seed` = {s} must be a whole number in [0, 2^64)"))
        })?,
        None => ExperimentSettings::default().seed,
    };
    let out_dir = out_dir.map(|d| path_or_name(d, "out_dir").map(PathBuf::from)).transpose()?;
    let options = ExperimentSettings::default()
        .hp(horizon(hp, "hp")?)
        .hc(horizon(hc, "hc")?)
        .dt(dt)
        .seed(seed)
        .quick(quick)
        .out_dir(out_dir);
    let run = Run { scenario: &scenario, controller, options: &options };
    let (report, s) = py
        .detach(|| StandardSizes::dispatch(model, run))
        .map_err(value_error)?
        .map_err(value_error)?;
    let summary = serde_json::to_string(&report).map_err(value_error)?;
    let k = s.time.len();
    let rows = |v: Vec<f64>, cols: usize| Array2::from_shape_vec((k, cols), v).map_err(value_error);
    let out = PyDict::new(py);
    out.set_item("summary", summary)?;
    out.set_item("time", Array1::from_vec(s.time).into_pyarray(py))?;
    out.set_item("desired_pose", rows(s.desired_pose, s.n)?.into_pyarray(py))?;
    out.set_item("true_pose", rows(s.true_pose, s.n)?.into_pyarray(py))?;
    out.set_item("estimated_pose", rows(s.estimated_pose, s.n)?.into_pyarray(py))?;
    out.set_item("commanded_tensions", rows(s.commanded_tensions, s.m)?.into_pyarray(py))?;
    out.set_item("measured_tensions", rows(s.measured_tensions, s.m)?.into_pyarray(py))?;
    Ok(out)
}
