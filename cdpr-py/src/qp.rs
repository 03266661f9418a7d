//! `cdpr.qp`: the dense QP solvers of `cdpr-qp`, `min 1/2 x^T H x + d^T x` subject to
//! `lo <= x <= hi` (and `A x = b`), with the checks of `cdpr qp` (symmetric, positive
//! definite `H`) before the solve.

use cdpr_qp::{BoxQp, EqualityQp, QpError, QpSolver, Solution, WarmStart};
use numpy::PyArray1;
use numpy::ndarray::ArrayViewD;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{float_array, value_error};

fn qp_error(e: QpError) -> PyErr {
    value_error(e)
}

/// `H` as an n x n column-major slice, every entry finite.
fn hessian(obj: &Bound<'_, PyAny>) -> PyResult<(Vec<f64>, usize)> {
    let array = float_array(obj, "H")?;
    let view = array.as_array();
    let shape = view.shape();
    if shape.len() != 2 || shape[0] != shape[1] || shape[0] == 0 {
        return Err(value_error(format!("`H` must be a square n x n matrix, got shape {shape:?}")));
    }
    let n = shape[0];
    let h = column_major(&view, "H")?;
    Ok((h, n))
}

/// A 2-D array in column-major order, every entry finite (named `field[i][j]` if not).
fn column_major(view: &ArrayViewD<'_, f64>, field: &str) -> PyResult<Vec<f64>> {
    let (rows, cols) = (view.shape()[0], view.shape()[1]);
    let mut out = vec![0.0; rows * cols];
    for (idx, &x) in view.indexed_iter() {
        let (i, j) = (idx[0], idx[1]);
        if !x.is_finite() {
            return Err(value_error(format!("`{field}[{i}][{j}]` = {x} is not a finite number")));
        }
        out[j * rows + i] = x;
    }
    Ok(out)
}

/// A vector of `n` values; finite, or also infinite for bounds (`inf_ok`).
fn vector_n(obj: &Bound<'_, PyAny>, field: &str, n: usize, inf_ok: bool) -> PyResult<Vec<f64>> {
    let array = float_array(obj, field)?;
    let view = array.as_array();
    if view.ndim() != 1 {
        return Err(value_error(format!("`{field}` must be 1-D, got shape {:?}", view.shape())));
    }
    if view.len() != n {
        return Err(value_error(format!(
            "`{field}` has {} entries, but `H` is {n} x {n}",
            view.len()
        )));
    }
    let v: Vec<f64> = view.iter().copied().collect();
    for (i, &x) in v.iter().enumerate() {
        if x.is_nan() || (!inf_ok && !x.is_finite()) {
            return Err(value_error(format!("`{field}[{i}]` = {x} is not a finite number")));
        }
    }
    Ok(v)
}

/// The bounds; `None` is unbounded on that side. `lo > hi` is an error.
fn bounds(
    lo: Option<&Bound<'_, PyAny>>,
    hi: Option<&Bound<'_, PyAny>>,
    n: usize,
) -> PyResult<(Vec<f64>, Vec<f64>)> {
    let lo = match lo {
        Some(v) => vector_n(v, "lo", n, true)?,
        None => vec![f64::NEG_INFINITY; n],
    };
    let hi = match hi {
        Some(v) => vector_n(v, "hi", n, true)?,
        None => vec![f64::INFINITY; n],
    };
    for i in 0..n {
        if lo[i] > hi[i] {
            return Err(value_error(format!("`lo[{i}]` = {} > `hi[{i}]` = {}", lo[i], hi[i])));
        }
    }
    Ok((lo, hi))
}

/// The checks of `cdpr qp` on `H`: symmetric and positive definite (a full Cholesky
/// factorisation), so that a bad `H` is an error whatever the active set.
fn check_hessian(h: &[f64], n: usize) -> PyResult<()> {
    cdpr_qp::check_symmetric(h, n).map_err(qp_error)?;
    let mut chol = h.to_vec();
    cdpr_qp::cholesky_in_place(&mut chol, n, n).map_err(qp_error)
}

fn warm_start(name: &str) -> PyResult<WarmStart<'static>> {
    match name {
        "cold" => Ok(WarmStart::Cold),
        "previous" => Ok(WarmStart::Previous),
        _ => Err(value_error(format!("`warm` = {name:?}: expected \"cold\" or \"previous\""))),
    }
}

/// The answer of a QP solve (the fields of `cdpr qp`'s JSON).
#[pyclass(module = "cdpr.qp", frozen)]
#[derive(Debug, Clone)]
pub struct QpSolution {
    x: Vec<f64>,
    multipliers: Vec<f64>,
    eq_multipliers: Vec<f64>,
    active: Vec<usize>,
    status: &'static str,
    iterations: usize,
    kkt: cdpr_qp::Kkt,
    objective: f64,
}

impl QpSolution {
    fn of(s: &Solution) -> Self {
        QpSolution {
            x: s.x().to_vec(),
            multipliers: s.multipliers().to_vec(),
            eq_multipliers: s.eq_multipliers().to_vec(),
            active: s.active_indices().collect(),
            status: s.status().as_str(),
            iterations: s.iterations(),
            kkt: *s.kkt(),
            objective: s.objective(),
        }
    }
}

#[pymethods]
impl QpSolution {
    /// The minimiser (or the best iterate), shape `(n,)`.
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.x)
    }

    /// Bound multipliers `z`, shape `(n,)`: `z_i >= 0` at a lower bound, `<= 0` at an upper.
    #[getter]
    fn multipliers<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.multipliers)
    }

    /// Equality multipliers `y`, shape `(p,)` (a Farkas certificate when infeasible).
    #[getter]
    fn eq_multipliers<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.eq_multipliers)
    }

    /// Indices of the variables held at a bound, ascending (int array).
    #[getter]
    fn active<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<usize>> {
        PyArray1::from_slice(py, &self.active)
    }

    /// `"optimal"`, `"max_iterations"` or `"infeasible"`.
    #[getter]
    fn status(&self) -> &'static str {
        self.status
    }

    /// Iterations (linear solves with the free block).
    #[getter]
    fn iterations(&self) -> usize {
        self.iterations
    }

    /// `1/2 x^T H x + d^T x`.
    #[getter]
    fn objective(&self) -> f64 {
        self.objective
    }

    /// The KKT residuals: `stationarity`, `feasibility`, `complementarity`, `dual_sign`.
    #[getter]
    fn kkt<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("stationarity", self.kkt.stationarity)?;
        d.set_item("feasibility", self.kkt.feasibility)?;
        d.set_item("complementarity", self.kkt.complementarity)?;
        d.set_item("dual_sign", self.kkt.dual_sign)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "QpSolution(status={:?}, iterations={}, x={:?}, active={:?})",
            self.status, self.iterations, self.x, self.active
        )
    }
}

/// Solves `min 1/2 x^T H x + d^T x` subject to `lo <= x <= hi` and, when `A` (p x n) and
/// `b` (p,) are given, `A x = b`; as `cdpr qp`. `H` must be symmetric positive definite;
/// `None` bounds (or infinite entries) are open. An infeasible problem is an answer
/// (`status == "infeasible"`), bad input a `ValueError`.
#[pyfunction(name = "solve")]
#[pyo3(signature = (H, d, lo = None, hi = None, A = None, b = None))]
#[allow(non_snake_case)]
pub fn qp_solve(
    H: &Bound<'_, PyAny>,
    d: &Bound<'_, PyAny>,
    lo: Option<&Bound<'_, PyAny>>,
    hi: Option<&Bound<'_, PyAny>>,
    A: Option<&Bound<'_, PyAny>>,
    b: Option<&Bound<'_, PyAny>>,
) -> PyResult<QpSolution> {
    let (h, n) = hessian(H)?;
    let d = vector_n(d, "d", n, false)?;
    let (lo, hi) = bounds(lo, hi, n)?;
    let (a, b) = match (A, b) {
        (None, None) => (Vec::new(), Vec::new()),
        (Some(_), None) => return Err(value_error("`A` given without `b`")),
        (None, Some(_)) => return Err(value_error("`b` given without `A`")),
        (Some(a), Some(b)) => {
            let array = float_array(a, "A")?;
            let view = array.as_array();
            if view.ndim() != 2 || view.shape()[1] != n {
                return Err(value_error(format!(
                    "`A` must have shape (p, {n}), got {:?}",
                    view.shape()
                )));
            }
            let p = view.shape()[0];
            let a = column_major(&view, "A")?;
            let b_array = float_array(b, "b")?;
            let b_view = b_array.as_array();
            if b_view.ndim() != 1 || b_view.len() != p {
                return Err(value_error(format!(
                    "`A` has {p} rows but `b` has shape {:?}",
                    b_view.shape()
                )));
            }
            let b: Vec<f64> = b_view.iter().copied().collect();
            crate::convert::check_finite(&b, "b")?;
            (a, b)
        }
    };
    check_hessian(&h, n)?;
    if b.is_empty() {
        let mut qp = BoxQp::new(n);
        qp.solve(&h, &d, &lo, &hi, WarmStart::Cold).map(QpSolution::of).map_err(qp_error)
    } else {
        let mut qp = EqualityQp::new(n, b.len());
        qp.solve(&h, &d, &a, &b, &lo, &hi, WarmStart::Cold).map(QpSolution::of).map_err(qp_error)
    }
}

/// A box-constrained QP solver for up to `n` variables, kept between solves: `solve` loads
/// a problem, `resolve` changes parts of it in place and solves again from the previous
/// active set (what a control loop does), without allocating in the solver.
#[pyclass(name = "BoxQp", module = "cdpr.qp")]
#[derive(Debug)]
pub struct PyBoxQp {
    qp: BoxQp,
    /// The size of the loaded problem (0 before the first `solve`).
    n: usize,
    /// The bounds of the loaded problem, for a `resolve` that replaces one side only.
    lo: Vec<f64>,
    hi: Vec<f64>,
}

#[pymethods]
impl PyBoxQp {
    /// A solver for problems of up to `n` variables.
    #[new]
    fn new(n: usize) -> PyResult<Self> {
        if n == 0 {
            return Err(value_error("`n` must be at least 1"));
        }
        Ok(PyBoxQp { qp: BoxQp::new(n), n: 0, lo: Vec::new(), hi: Vec::new() })
    }

    /// The capacity `n` given at construction.
    #[getter]
    fn capacity(&self) -> usize {
        self.qp.capacity()
    }

    /// Loads `min 1/2 x^T H x + d^T x`, `lo <= x <= hi` (`None`: open) and solves it, from
    /// a cold start or (`warm="previous"`) from the last solution. `H` is checked as by
    /// `cdpr.qp.solve`.
    #[pyo3(signature = (H, d, lo = None, hi = None, warm = "cold"))]
    #[allow(non_snake_case)]
    fn solve(
        &mut self,
        H: &Bound<'_, PyAny>,
        d: &Bound<'_, PyAny>,
        lo: Option<&Bound<'_, PyAny>>,
        hi: Option<&Bound<'_, PyAny>>,
        warm: &str,
    ) -> PyResult<QpSolution> {
        let warm = warm_start(warm)?;
        let (h, n) = hessian(H)?;
        if n > self.qp.capacity() {
            return Err(value_error(format!(
                "`H` is {n} x {n}, more than the capacity {} of this BoxQp",
                self.qp.capacity()
            )));
        }
        let d = vector_n(d, "d", n, false)?;
        let (lo, hi) = bounds(lo, hi, n)?;
        check_hessian(&h, n)?;
        let sol = QpSolution::of(self.qp.solve(&h, &d, &lo, &hi, warm).map_err(qp_error)?);
        (self.n, self.lo, self.hi) = (n, lo, hi);
        Ok(sol)
    }

    /// Solves the loaded problem again after replacing any of `d`, the bounds and `H`, from
    /// the previous solution and active set (`warm="previous"`, the default) or cold.
    /// Unchanged parts stay; the Cholesky factor is kept when `H` is not replaced.
    #[pyo3(signature = (d = None, lo = None, hi = None, H = None, warm = "previous"))]
    #[allow(non_snake_case)]
    fn resolve(
        &mut self,
        d: Option<&Bound<'_, PyAny>>,
        lo: Option<&Bound<'_, PyAny>>,
        hi: Option<&Bound<'_, PyAny>>,
        H: Option<&Bound<'_, PyAny>>,
        warm: &str,
    ) -> PyResult<QpSolution> {
        let warm = warm_start(warm)?;
        let n = self.n;
        if n == 0 {
            return Err(value_error("`resolve` before any `solve`: no problem is loaded"));
        }
        if let Some(h) = H {
            let (h, size) = hessian(h)?;
            if size != n {
                return Err(value_error(format!(
                    "`H` is {size} x {size}, but the loaded problem has n = {n}"
                )));
            }
            check_hessian(&h, n)?;
            self.qp.update_h(&h).map_err(qp_error)?;
        }
        if let Some(d) = d {
            let array = float_array(d, "d")?;
            let view = array.as_array();
            match view.as_slice() {
                Some(s) if view.ndim() == 1 && s.len() == n && s.iter().all(|x| x.is_finite()) => {
                    self.qp.update_d(s).map_err(qp_error)?
                }
                _ => self.qp.update_d(&vector_n(d, "d", n, false)?).map_err(qp_error)?,
            }
        }
        if lo.is_some() || hi.is_some() {
            let lo = self.qp_bounds(lo, "lo")?.unwrap_or_else(|| self.lo.clone());
            let hi = self.qp_bounds(hi, "hi")?.unwrap_or_else(|| self.hi.clone());
            for i in 0..n {
                if lo[i] > hi[i] {
                    return Err(value_error(format!(
                        "`lo[{i}]` = {} > `hi[{i}]` = {}",
                        lo[i], hi[i]
                    )));
                }
            }
            self.qp.update_bounds(&lo, &hi).map_err(qp_error)?;
            (self.lo, self.hi) = (lo, hi);
        }
        self.qp.resolve(warm).map(QpSolution::of).map_err(qp_error)
    }

    fn __repr__(&self) -> String {
        format!("BoxQp(capacity={}, n={})", self.qp.capacity(), self.n)
    }
}

impl PyBoxQp {
    fn qp_bounds(&self, v: Option<&Bound<'_, PyAny>>, field: &str) -> PyResult<Option<Vec<f64>>> {
        v.map(|v| vector_n(v, field, self.n, true)).transpose()
    }
}
