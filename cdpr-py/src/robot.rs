//! `cdpr.Robot`: a validated model on the dynamic path of the crates ([`DynRobot`], one
//! instantiation per n, any m), with IK, FK, the wrench matrix, dynamics, the tension
//! distribution and the workspace map. Each method calls the library functions the `cdpr`
//! command line calls (`src/cli/kinematics.rs`, `src/cli/workspace.rs`), with its defaults.

use cdpr_kinematics::workspace::{
    CriterionKind, DynWorkspaceAnalyzer, Metric, MetricSelection, OrientationSet, PoseGrid,
    PositionGrid,
};
use cdpr_kinematics::{
    DynTensionDistribution, FkSolution, ForwardKinematics, KinematicModel, KinematicsError,
    TdMethod, cable_geometry, check_tension_limits, external_wrench,
};
use cdpr_model::{DynRobot, MotionPattern, RobotModel};
use nalgebra::{DVector, SVector, Vector3};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::convert::{
    check_finite, float_array, kinematic_model, model_error, path_or_name, per_cable, svector,
    type_name, value_error, vector,
};

/// The robot on the dynamic path, for its number of degrees of freedom.
#[derive(Debug, Clone)]
enum AnyRobot {
    /// Planar (2T1R) and translational (3T) robots.
    Three(DynRobot<3>),
    /// Spatial (3T3R) robots.
    Six(DynRobot<6>),
}

/// Runs `$body` with `$r` bound to the `DynRobot<N>` of `$robot`, compiled once per n.
macro_rules! on_robot {
    ($robot:expr, $r:ident => $body:expr) => {
        match $robot {
            AnyRobot::Three($r) => $body,
            AnyRobot::Six($r) => $body,
        }
    };
}

/// A cable robot: a validated model (`Robot.load`, `Robot.from_dict`) and the kinematics,
/// statics and dynamics on it. Poses are `[x, y, z, alpha, beta, gamma]` (m, rad, Euler
/// XYZ, `R = Rx Ry Rz`); planar robots `[x, y, theta]`, translational ones `[x, y, z]`.
/// Cables are in the order of the model file.
#[pyclass(name = "Robot", module = "cdpr", frozen)]
#[derive(Debug, Clone)]
pub struct PyRobot {
    robot: AnyRobot,
}

impl PyRobot {
    /// Validates `model` and builds its robot (as `with_dyn_robot!` does: n = 3 or 6).
    pub fn from_model(model: RobotModel) -> Result<Self, cdpr_model::ModelError> {
        let robot = match model.dof() {
            3 => AnyRobot::Three(DynRobot::<3>::new(model)?),
            _ => AnyRobot::Six(DynRobot::<6>::new(model)?),
        };
        Ok(PyRobot { robot })
    }

    /// The validated model.
    pub fn model(&self) -> &RobotModel {
        on_robot!(&self.robot, r => r.model())
    }

    fn pattern(&self) -> MotionPattern {
        self.model().motion_pattern
    }
}

/// A `Robot` argument, or a preset name or model path to load one from.
pub fn robot_arg(obj: &Bound<'_, PyAny>) -> PyResult<PyRobot> {
    if let Ok(r) = obj.cast::<PyRobot>() {
        return Ok(r.get().clone());
    }
    if obj.cast::<PyString>().is_ok() || obj.hasattr("__fspath__")? {
        return PyRobot::load_spec(obj.py(), &path_or_name(obj, "robot")?);
    }
    Err(value_error(format!(
        "`robot` must be a cdpr.Robot, a preset name or a model path, not {}",
        type_name(obj)
    )))
}

/// The layout of a pose, for messages.
fn pose_layout(pattern: MotionPattern) -> &'static str {
    match pattern {
        MotionPattern::Spatial => "x, y, z, alpha, beta, gamma",
        MotionPattern::Translational => "x, y, z",
        MotionPattern::Planar => "x, y, theta",
    }
}

fn kin_error(e: KinematicsError) -> PyErr {
    value_error(e)
}

fn points_array<'py>(py: Python<'py>, points: &[Vector3<f64>]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((points.len(), 3), |(i, j)| points[i][j]).into_pyarray(py)
}

fn matrix_array<'py, R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::RawStorage<f64, R, C>>(
    py: Python<'py>,
    m: &nalgebra::Matrix<f64, R, C, S>,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn(m.shape(), |(i, j)| m[(i, j)]).into_pyarray(py)
}

fn vector_array<'py>(
    py: Python<'py>,
    values: impl Iterator<Item = f64>,
) -> Bound<'py, PyArray1<f64>> {
    Array1::from_iter(values).into_pyarray(py)
}

/// IK of the poses in `poses` (row-major, `N` values each) into `out` (row-major, one row of
/// m lengths per pose), by [`cable_geometry`] as `cdpr ik` computes them. The error carries
/// the index of the first failing pose. The loop behind the vectorised `Robot.ik`, public so
/// that the Rust timing example measures the same code.
pub fn ik_rows<const N: usize>(
    robot: &DynRobot<N>,
    model: KinematicModel,
    poses: &[f64],
    out: &mut [f64],
) -> Result<(), (usize, KinematicsError)> {
    let m = robot.cable_count();
    for (k, (x, row)) in poses.chunks_exact(N).zip(out.chunks_exact_mut(m)).enumerate() {
        let x = SVector::<f64, N>::from_column_slice(x);
        let g = cable_geometry(robot, model, &x).map_err(|e| (k, e))?;
        row.copy_from_slice(g.lengths.as_slice());
    }
    Ok(())
}

/// The solve of `cdpr fk`: from `guess`, or the best of the default starts.
fn fk_solve<const N: usize>(
    robot: &DynRobot<N>,
    lengths: &DVector<f64>,
    guess: Option<SVector<f64, N>>,
    model: KinematicModel,
) -> PyResult<FkSolution<N>> {
    let fk = ForwardKinematics::new(model);
    match guess {
        Some(guess) => fk.solve(robot, lengths, &guess),
        None => fk.solve_from_default_starts(robot, lengths),
    }
    .map_err(kin_error)
}

/// The tension method from its name (`qp`, `closed-form`, `improved-closed-form`,
/// `puncture`, `barycentric`; `_` for `-` too).
fn td_method(name: &str) -> PyResult<TdMethod> {
    TdMethod::from_name(&name.replace('_', "-")).ok_or_else(|| {
        let names: Vec<&str> = TdMethod::ALL.iter().map(|m| m.name()).collect();
        value_error(format!("`method` = {name:?}: expected one of {}", names.join(", ")))
    })
}

/// The tension limits of `cdpr td`: finite, non-negative, `min <= max`, per cable.
fn tension_limits(
    robot_min: &[f64],
    robot_max: &[f64],
    tension_min: Option<&Bound<'_, PyAny>>,
    tension_max: Option<&Bound<'_, PyAny>>,
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let m = robot_min.len();
    let lo = match tension_min {
        Some(v) => per_cable(v, "tension_min", m)?,
        None => robot_min.to_vec(),
    };
    let hi = match tension_max {
        Some(v) => per_cable(v, "tension_max", m)?,
        None => robot_max.to_vec(),
    };
    check_tension_limits(&lo, &hi).map_err(kin_error)?;
    Ok((lo, hi))
}

/// The `wrench` argument of `Robot.tension_distribution` (default: the gravity wrench), read
/// as `cdpr td --wrench` reads it ([`external_wrench`]).
fn wrench_arg<const N: usize>(
    robot: &DynRobot<N>,
    x: &SVector<f64, N>,
    wrench: Option<&Bound<'_, PyAny>>,
) -> PyResult<SVector<f64, N>> {
    let Some(w) = wrench else { return Ok(robot.gravity_wrench(x)) };
    let v = vector(w, "wrench", None, "fx, fy, fz, mx, my, mz")?;
    external_wrench(robot, &v).map_err(kin_error)
}

/// The orientation argument of `cdpr workspace --orientation`.
fn orientation(pattern: MotionPattern, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vector3<f64>> {
    let Some(obj) = obj else { return Ok(Vector3::zeros()) };
    let array = float_array(obj, "orientation")?;
    let v: Vec<f64> = array.as_array().iter().copied().collect();
    if array.ndim() > 1 {
        return Err(value_error("`orientation` must be a scalar or 1-D"));
    }
    check_finite(&v, "orientation")?;
    match (pattern, v.len()) {
        (MotionPattern::Planar, 1) => Ok(Vector3::new(0.0, 0.0, v[0])),
        (_, 3) => Ok(Vector3::new(v[0], v[1], v[2])),
        (MotionPattern::Planar, n) => Err(value_error(format!(
            "`orientation`: planar robots take theta (or 0, 0, theta), got {n} values"
        ))),
        (_, n) => {
            Err(value_error(format!("`orientation` takes alpha, beta, gamma, got {n} values")))
        }
    }
}

/// The workspace criterion of a name (`wrench-feasible`, `wrench-closure`,
/// `interference`), as `cdpr workspace --criterion`.
fn criterion_kind(name: &str) -> PyResult<CriterionKind> {
    CriterionKind::from_name(name).ok_or_else(|| {
        let names: Vec<String> =
            CriterionKind::ALL.iter().map(|k| format!("{:?}", k.name())).collect();
        value_error(format!("`criterion` = {name:?}: expected one of {}", names.join(", ")))
    })
}

fn metric(name: &str) -> PyResult<Metric> {
    Metric::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = Metric::ALL.iter().map(|m| m.name()).collect();
        value_error(format!("`metrics`: unknown metric {name:?}; known: {}", names.join(", ")))
    })
}

/// What a workspace map computes, checked with the GIL held.
struct WorkspaceJob<const N: usize> {
    analyzer: DynWorkspaceAnalyzer<N>,
    grid: PoseGrid,
    metrics: Vec<Metric>,
}

#[allow(clippy::too_many_arguments)]
fn workspace_job<const N: usize>(
    robot: &DynRobot<N>,
    counts: [usize; 3],
    bounds: [f64; 6],
    orientation_arg: Option<&Bound<'_, PyAny>>,
    criterion: CriterionKind,
    tension_min: Option<&Bound<'_, PyAny>>,
    tension_max: Option<&Bound<'_, PyAny>>,
    metric_names: &[String],
) -> PyResult<WorkspaceJob<N>> {
    let mut model = robot.model().clone();
    let m = model.cable_count();
    // As `cdpr workspace --tension-min/--tension-max`: the limits replace the model's, and
    // the robot's own validation checks them.
    if let Some(v) = tension_min {
        for (c, t) in model.cables.iter_mut().zip(per_cable(v, "tension_min", m)?) {
            c.tension_min = t;
        }
    }
    if let Some(v) = tension_max {
        for (c, t) in model.cables.iter_mut().zip(per_cable(v, "tension_max", m)?) {
            c.tension_max = t;
        }
    }
    let angles = orientation(model.motion_pattern, orientation_arg)?;
    let positions = PositionGrid::new(counts, bounds)
        .map_err(|e| value_error(format!("`grid`/`bounds`: {e}")))?;
    let grid = PoseGrid::new(positions, OrientationSet::single(angles));
    let robot = DynRobot::<N>::new(model).map_err(value_error)?;
    let mut selection = MetricSelection::default();
    let mut metrics = Vec::new();
    for name in metric_names {
        let which = metric(name)?;
        selection = selection.with(which);
        metrics.push(which);
    }
    let criteria = criterion.criteria::<N>();
    if metrics.contains(&Metric::MinCableDistance) && criteria.interference.is_none() {
        return Err(value_error(
            "`metrics`: min_cable_distance is computed by the interference criterion only",
        ));
    }
    let analyzer = DynWorkspaceAnalyzer::new(robot, criteria, selection).map_err(value_error)?;
    Ok(WorkspaceJob { analyzer, grid, metrics })
}

fn grid_counts(obj: &Bound<'_, PyAny>) -> PyResult<[usize; 3]> {
    let values: Vec<Bound<'_, PyAny>> = obj
        .try_iter()
        .map_err(|_| value_error("`grid` takes (nx, ny, nz)"))?
        .collect::<PyResult<_>>()?;
    if values.len() != 3 {
        return Err(value_error(format!("`grid` takes (nx, ny, nz), got {} values", values.len())));
    }
    let mut out = [0usize; 3];
    for (k, v) in values.iter().enumerate() {
        out[k] = v.extract::<usize>().ok().filter(|&n| n > 0).ok_or_else(|| {
            value_error(format!("`grid[{k}]` = {v}: not a positive whole number"))
        })?;
    }
    if out.iter().try_fold(1usize, |a, &n| a.checked_mul(n)).is_none_or(|t| t > 1_000_000_000) {
        return Err(value_error(format!("`grid` {out:?}: more than 10^9 points")));
    }
    Ok(out)
}

#[pymethods]
impl PyRobot {
    /// Loads a robot: a preset name (`hrpcable`, `ipanema1`, `planar4`), a model file
    /// (`.toml`, `.json`, `.wcrfx`, `.urdf`), a CASPR directory or `"bodies.xml,cables.xml"`.
    ///
    /// Raises `cdpr.ModelError` when the file cannot be read or the model is invalid.
    #[staticmethod]
    fn load(py: Python<'_>, path_or_preset: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::load_spec(py, &path_or_name(path_or_preset, "path_or_preset")?)
    }

    /// A robot from a dict in the native model schema (what `Robot.to_dict()` returns and a
    /// native `.json` model file holds). Raises `cdpr.ModelError` naming the field at fault.
    #[staticmethod]
    fn from_dict(py: Python<'_>, model: &Bound<'_, PyAny>) -> PyResult<Self> {
        if model.cast::<PyDict>().is_err() {
            return Err(value_error(format!("`model` must be a dict, not {}", type_name(model))));
        }
        let json = py.import("json")?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("allow_nan", false)?;
        // NumPy arrays and scalars in the dict are written as lists and numbers.
        kwargs.set_item("default", py.eval(c"lambda o: o.tolist()", None, None)?)?;
        let text: String = json
            .call_method("dumps", (model,), Some(&kwargs))
            .map_err(|e| {
                crate::convert::ModelError::new_err(format!("the model dict is not JSON data: {e}"))
            })?
            .extract()?;
        let m = cdpr_model::io::from_json_str(&text).map_err(|e| model_error(py, &e))?;
        Self::from_model(m).map_err(|e| model_error(py, &e))
    }

    /// The model as a dict in the native schema (`format`, `name`, `motion_pattern`,
    /// `gravity`, `cables`, `winch`, `cable_properties`, `platform`): lossless, and what
    /// `Robot.from_dict` reads back. Planar robots have 2-vectors for points.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = cdpr_model::io::to_json_string(self.model()).map_err(|e| model_error(py, &e))?;
        py.import("json")?.call_method1("loads", (text,))
    }

    /// Writes the model as a native `.toml` or `.json` file (by extension).
    fn save(&self, py: Python<'_>, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let path = path_or_name(path, "path")?;
        cdpr_model::io::save(self.model(), std::path::Path::new(&path))
            .map_err(|e| model_error(py, &e))
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> String {
        self.model().name.clone()
    }

    /// Degrees of freedom n (6, or 3 for planar and translational robots).
    #[getter]
    fn dof(&self) -> usize {
        self.model().dof()
    }

    /// Number of cables m.
    #[getter]
    fn cables(&self) -> usize {
        self.model().cable_count()
    }

    /// `"3T3R"` (spatial), `"3T"` (translational) or `"2T1R"` (planar).
    #[getter]
    fn motion_pattern(&self) -> &'static str {
        self.pattern().name()
    }

    /// Minimum tension of each cable (N), shape `(m,)`.
    #[getter]
    fn tension_min<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_array(py, self.model().cables.iter().map(|c| c.tension_min))
    }

    /// Maximum tension of each cable (N), shape `(m,)`.
    #[getter]
    fn tension_max<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_array(py, self.model().cables.iter().map(|c| c.tension_max))
    }

    /// Drawing points on the base frame (m), shape `(m, 3)`.
    #[getter]
    fn anchors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p: Vec<Vector3<f64>> = self.model().cables.iter().map(|c| c.anchor).collect();
        points_array(py, &p)
    }

    /// Attachment points in the platform frame (m), shape `(m, 3)`.
    #[getter]
    fn attachments<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p: Vec<Vector3<f64>> = self.model().cables.iter().map(|c| c.attachment).collect();
        points_array(py, &p)
    }

    /// Platform mass (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.model().platform.mass
    }

    /// Platform centre of mass in the platform frame (m), shape `(3,)`.
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_array(py, self.model().platform.com.iter().copied())
    }

    /// Platform inertia about the centre of mass, platform frame (kg m^2), shape `(3, 3)`.
    #[getter]
    fn inertia<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix_array(py, &self.model().platform.inertia)
    }

    /// Gravity in the base frame (m/s^2), shape `(3,)`.
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector_array(py, self.model().gravity.iter().copied())
    }

    fn __repr__(&self) -> String {
        let m = self.model();
        format!(
            "Robot(name={:?}, motion_pattern={:?}, dof={}, cables={}, mass={})",
            m.name,
            m.motion_pattern.name(),
            m.dof(),
            m.cable_count(),
            m.platform.mass
        )
    }

    /// Inverse kinematics: the cable lengths (m) at `pose`, as `cdpr ik`.
    ///
    /// `pose` is one pose, shape `(n,)`, giving `(m,)`, or `k` poses, shape `(k, n)`, giving
    /// `(k, m)` (computed with the GIL released). `model` is `"point"` (straight cables from
    /// the drawing points) or `"pulley"` (swivelling pulleys; the model must have them).
    #[pyo3(signature = (pose, model = "point"))]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        model: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let kind = kinematic_model(model)?;
        let array = float_array(pose, "pose")?;
        let view = array.as_array();
        let n = self.model().dof();
        let m = self.model().cable_count();
        let layout = pose_layout(self.pattern());
        match view.shape() {
            [len] if *len == n => on_robot!(&self.robot, r => {
                let x = SVector::from_iterator(view.iter().copied());
                let g = cable_geometry(r, kind, &x).map_err(kin_error)?;
                Ok(PyArray1::from_slice(py, g.lengths.as_slice()).into_any())
            }),
            [k, len] if *len == n => {
                let k = *k;
                // A C-contiguous array is copied as one block; iterating an n-dimensional
                // view element by element costs about as much as the IK itself.
                let poses: Vec<f64> = match view.as_slice() {
                    Some(values) => values.to_vec(),
                    None => view.iter().copied().collect(),
                };
                let mut out = vec![0.0; k * m];
                let result =
                    on_robot!(&self.robot, r => py.detach(|| ik_rows(r, kind, &poses, &mut out)));
                result.map_err(|(i, e)| value_error(format!("`pose[{i}]`: {e}")))?;
                let lengths = Array2::from_shape_vec((k, m), out).map_err(value_error)?;
                Ok(lengths.into_pyarray(py).into_any())
            }
            shape => Err(value_error(format!(
                "`pose` must have shape ({n},) or (k, {n}) ({layout}), got {shape:?}"
            ))),
        }
    }

    /// The wrench matrix `W` (n rows of m) at `pose`, as `cdpr wrench-matrix`: column i is
    /// the unit wrench of cable i, so that the cables apply `f = W tau`.
    #[pyo3(signature = (pose, model = "point"))]
    fn wrench_matrix<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        model: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let kind = kinematic_model(model)?;
        let layout = pose_layout(self.pattern());
        on_robot!(&self.robot, r => {
            let x = svector(pose, "pose", layout)?;
            let w = cable_geometry(r, kind, &x).map_err(kin_error)?.wrench_matrix(r);
            Ok(matrix_array(py, &w))
        })
    }

    /// The platform's gravity wrench at `pose` (N, N m), shape `(n,)`: the default external
    /// wrench of `tension_distribution`.
    fn gravity_wrench<'py>(
        &self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let layout = pose_layout(self.pattern());
        on_robot!(&self.robot, r => {
            let x = svector(pose, "pose", layout)?;
            Ok(vector_array(py, r.gravity_wrench(&x).iter().copied()))
        })
    }

    /// Forward kinematics: the pose from measured cable `lengths` (m), as `cdpr fk`.
    ///
    /// Without `guess` the solve starts from the centroid of the drawing points with zero
    /// rotation, and retries 1 m below and above it (below first when the drawing points
    /// are all at one height). Returns an `FkResult` (pose, converged, iterations,
    /// residual, status); not converging is an answer, not an error.
    #[pyo3(signature = (lengths, guess = None, model = "point"))]
    fn fk(
        &self,
        py: Python<'_>,
        lengths: &Bound<'_, PyAny>,
        guess: Option<&Bound<'_, PyAny>>,
        model: &str,
    ) -> PyResult<FkResult> {
        let kind = kinematic_model(model)?;
        let m = self.model().cable_count();
        let layout = pose_layout(self.pattern());
        let l = DVector::from_vec(vector(lengths, "lengths", Some(m), "one per cable")?);
        on_robot!(&self.robot, r => {
            let guess = guess.map(|g| svector(g, "guess", layout)).transpose()?;
            let sol = fk_solve(r, &l, guess, kind)?;
            Ok(FkResult {
                pose: vector_array(py, sol.pose.iter().copied()).unbind(),
                converged: sol.converged(),
                iterations: sol.iterations,
                residual: sol.residual,
                status: sol.status.as_str(),
            })
        })
    }

    /// The platform dynamics at `pose` and `twist` (default zero): `M(x) tdot + C(x, t) t =
    /// g(x) + W tau + w`, with the mass matrix `M` (n x n), the Coriolis and centrifugal
    /// wrench `C t` and the gravity wrench `g` (n,), in the coordinates of the crates'
    /// dynamics (docs/dynamics.md).
    #[pyo3(signature = (pose, twist = None))]
    fn dynamics(
        &self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        twist: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Dynamics> {
        let layout = pose_layout(self.pattern());
        on_robot!(&self.robot, r => {
            let x = svector(pose, "pose", layout)?;
            let t = match twist {
                Some(t) => svector(t, "twist", "one rate per pose coordinate")?,
                None => SVector::zeros(),
            };
            let d = r.dynamics(&x, &t);
            Ok(Dynamics {
                mass: matrix_array(py, &d.mass).unbind(),
                coriolis: vector_array(py, d.coriolis.iter().copied()).unbind(),
                gravity: vector_array(py, d.gravity.iter().copied()).unbind(),
            })
        })
    }

    /// Tension distribution: tensions `tau` (N) with `W tau + w = 0` and `tension_min <= tau
    /// <= tension_max`, as `cdpr td`.
    ///
    /// `wrench` is the external wrench `w` on the platform (default: its gravity wrench),
    /// 6 components `fx, fy, fz, mx, my, mz` or the pattern's n. `method` is `"qp"`
    /// (least-distance QP, exact), `"closed-form"`, `"improved-closed-form"`,
    /// `"puncture"` or `"barycentric"` (m = n + 2). The limits default to the model's; a
    /// scalar applies to every cable. Returns a `TdResult`; infeasible is an answer.
    #[pyo3(signature = (pose, wrench = None, method = "qp", tension_min = None, tension_max = None, model = "point"))]
    #[allow(clippy::too_many_arguments)]
    fn tension_distribution(
        &self,
        py: Python<'_>,
        pose: &Bound<'_, PyAny>,
        wrench: Option<&Bound<'_, PyAny>>,
        method: &str,
        tension_min: Option<&Bound<'_, PyAny>>,
        tension_max: Option<&Bound<'_, PyAny>>,
        model: &str,
    ) -> PyResult<TdResult> {
        let method = td_method(method)?;
        let kind = kinematic_model(model)?;
        let layout = pose_layout(self.pattern());
        on_robot!(&self.robot, r => {
            let x = svector(pose, "pose", layout)?;
            let (lo, hi) = tension_limits(
                r.tension_min().as_slice(),
                r.tension_max().as_slice(),
                tension_min,
                tension_max,
            )?;
            let w = wrench_arg(r, &x, wrench)?;
            let wm = cable_geometry(r, kind, &x).map_err(kin_error)?.wrench_matrix(r);
            let mut td = DynTensionDistribution::for_robot(method, r).map_err(kin_error)?;
            let res = td
                .distribute(&w, &wm, &DVector::from_vec(lo), &DVector::from_vec(hi))
                .map_err(kin_error)?;
            Ok(TdResult {
                tensions: vector_array(py, res.tensions.iter().copied()).unbind(),
                feasible: res.feasible,
                residual: res.residual,
                status: res.status.as_str(),
                method: res.method.name(),
                iterations: res.iterations,
                limit_violation: res.limit_violation,
            })
        })
    }

    /// The workspace on a grid of positions at one orientation, as `cdpr workspace`
    /// (computed in parallel with the GIL released).
    ///
    /// `grid = (nx, ny, nz)` cells of the box `bounds = (x0, x1, y0, y1, z0, z1)` (m),
    /// evaluated at their centres (planar robots: `nz = 1`). `orientation` is the Euler XYZ
    /// angles `(alpha, beta, gamma)` (rad, default zero; planar robots `theta`).
    /// `criterion` is `"wrench-feasible"` (the platform's weight balanced within the
    /// limits), `"wrench-closure"` or `"interference"` (no cable-cable or cable-platform
    /// contact). `tension_min`/`tension_max` replace the model's limits. `metrics` names
    /// per-position metrics to compute: `capacity_margin`, `tension_margin`,
    /// `condition_number` (and `min_cable_distance` for `interference`).
    #[pyo3(signature = (grid, bounds, orientation = None, criterion = "wrench-feasible", tension_min = None, tension_max = None, metrics = None))]
    #[allow(clippy::too_many_arguments)]
    fn workspace(
        &self,
        py: Python<'_>,
        grid: &Bound<'_, PyAny>,
        bounds: &Bound<'_, PyAny>,
        orientation: Option<&Bound<'_, PyAny>>,
        criterion: &str,
        tension_min: Option<&Bound<'_, PyAny>>,
        tension_max: Option<&Bound<'_, PyAny>>,
        metrics: Option<Vec<String>>,
    ) -> PyResult<WorkspaceResult> {
        let metrics = metrics.unwrap_or_default();
        let counts = grid_counts(grid)?;
        let b = vector(bounds, "bounds", Some(6), "x0, x1, y0, y1, z0, z1")?;
        let b: [f64; 6] = [b[0], b[1], b[2], b[3], b[4], b[5]];
        let criterion = criterion_kind(criterion)?;
        on_robot!(&self.robot, r => {
            let job = workspace_job(
                r, counts, b, orientation, criterion, tension_min, tension_max, &metrics,
            )?;
            let map = py
                .detach(|| job.analyzer.evaluate_grid(&job.grid, None))
                .map_err(value_error)?;
            let positions = &map.grid.positions;
            let p = map.points();
            let mut xyz = Array2::zeros((p, 3));
            for (k, mut row) in xyz.rows_mut().into_iter().enumerate() {
                let position = positions.position(k);
                row.assign(&numpy::ndarray::aview1(position.as_slice()));
            }
            let values = PyDict::new(py);
            for which in &job.metrics {
                let column = Array1::from_shape_fn(p, |k| {
                    map.position_metric(k, *which).unwrap_or(f64::NAN)
                });
                values.set_item(which.name(), column.into_pyarray(py))?;
            }
            Ok(WorkspaceResult {
                positions: xyz.into_pyarray(py).unbind(),
                inside: Array1::from_vec(map.inside.clone()).into_pyarray(py).unbind(),
                shape: (counts[0], counts[1], counts[2]),
                points: p,
                inside_count: map.inside_count,
                volume: map.volume,
                criterion: criterion.name().to_string(),
                metrics: values.unbind(),
            })
        })
    }
}

impl PyRobot {
    /// `Robot.load` on a spec string.
    fn load_spec(py: Python<'_>, spec: &str) -> PyResult<Self> {
        let model = cdpr_model::io::load_spec(spec).map_err(|e| model_error(py, &e))?;
        Self::from_model(model).map_err(|e| model_error(py, &e))
    }
}

/// The answer of `Robot.fk`.
#[pyclass(module = "cdpr", frozen, get_all)]
#[derive(Debug)]
pub struct FkResult {
    /// The pose found, shape `(n,)` (angles wrapped to `(-pi, pi]`).
    pose: Py<PyArray1<f64>>,
    /// Whether the pose is a solution (exact, or least-squares for inconsistent lengths).
    converged: bool,
    /// Steps taken.
    iterations: usize,
    /// `|l_measured - l(pose)|_2` (m).
    residual: f64,
    /// `"converged"`, `"stationary"`, `"max_iterations"` or `"stalled"`.
    status: &'static str,
}

#[pymethods]
impl FkResult {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "FkResult(pose={}, converged={}, iterations={}, residual={:e}, status={:?})",
            repr(py, self.pose.bind(py).as_any()),
            py_bool(self.converged),
            self.iterations,
            self.residual,
            self.status
        )
    }
}

/// The answer of `Robot.dynamics`: `M tdot + C t = g + W tau + w`.
#[pyclass(module = "cdpr", frozen, get_all)]
#[derive(Debug)]
pub struct Dynamics {
    /// Mass matrix `M(x)`, shape `(n, n)`.
    mass: Py<PyArray2<f64>>,
    /// Coriolis and centrifugal wrench `C(x, t) t`, shape `(n,)`.
    coriolis: Py<PyArray1<f64>>,
    /// Gravity wrench `g(x)` (the weight on the platform), shape `(n,)`.
    gravity: Py<PyArray1<f64>>,
}

#[pymethods]
impl Dynamics {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "Dynamics(mass={}, coriolis={}, gravity={})",
            repr(py, self.mass.bind(py).as_any()),
            repr(py, self.coriolis.bind(py).as_any()),
            repr(py, self.gravity.bind(py).as_any())
        )
    }
}

/// The answer of `Robot.tension_distribution`.
#[pyclass(module = "cdpr", frozen, get_all)]
#[derive(Debug)]
pub struct TdResult {
    /// Tensions (N), shape `(m,)`, always within the limits.
    tensions: Py<PyArray1<f64>>,
    /// Whether the tensions are within the limits and balance the wrench.
    feasible: bool,
    /// `|W tau + w|_2` of the returned tensions.
    residual: f64,
    /// `"feasible"`, `"limits_violated"`, `"infeasible"`, `"singular"` or `"max_iterations"`.
    status: &'static str,
    /// The method used.
    method: &'static str,
    /// Passes (improved closed form), iterations (QP), 1 otherwise.
    iterations: usize,
    /// How far the method's own answer left the limits before clamping (N).
    limit_violation: f64,
}

#[pymethods]
impl TdResult {
    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "TdResult(tensions={}, feasible={}, residual={:e}, status={:?}, method={:?})",
            repr(py, self.tensions.bind(py).as_any()),
            py_bool(self.feasible),
            self.residual,
            self.status,
            self.method
        )
    }
}

/// The answer of `Robot.workspace`.
#[pyclass(module = "cdpr", frozen, get_all)]
#[derive(Debug)]
pub struct WorkspaceResult {
    /// Cell centres (m), shape `(points, 3)`, x fastest, then y, then z.
    positions: Py<PyArray2<f64>>,
    /// Membership of each position, bool, shape `(points,)`; `inside.reshape(shape,
    /// order="F")` is the `(nx, ny, nz)` grid.
    inside: Py<PyArray1<bool>>,
    /// `(nx, ny, nz)`.
    shape: (usize, usize, usize),
    /// Number of positions.
    points: usize,
    /// Number of positions inside.
    inside_count: usize,
    /// `inside_count` times the cell volume (m^3; m^2 for planar robots and flat grids).
    volume: f64,
    /// The criterion.
    criterion: String,
    /// The metrics asked for: name to array `(points,)`, NaN where a metric does not exist
    /// at a position (a tension margin where the weight cannot be balanced).
    metrics: Py<PyDict>,
}

#[pymethods]
impl WorkspaceResult {
    fn __repr__(&self) -> String {
        format!(
            "WorkspaceResult(criterion={:?}, shape={:?}, points={}, inside_count={}, volume={})",
            self.criterion, self.shape, self.points, self.inside_count, self.volume
        )
    }
}

fn repr(py: Python<'_>, obj: &Bound<'_, PyAny>) -> String {
    let _ = py;
    obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into())
}

fn py_bool(b: bool) -> &'static str {
    if b { "True" } else { "False" }
}
