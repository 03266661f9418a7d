//! The Python package `cdpr`: the Rust crates of this workspace for people who script cable
//! robots in Python (users of CASPR, WiPy, cdpyr), with NumPy arrays in and out and the
//! conventions of the crates: SI units, poses `[x, y, z, alpha, beta, gamma]` with Euler XYZ
//! angles (`R = Rx Ry Rz`; planar robots `[x, y, theta]`, translational ones `[x, y, z]`),
//! cables in the order of the model file, `W tau + w = 0`.
//!
//! This crate is the extension module `cdpr._cdpr`, built by maturin
//! (`pip install ./cdpr-py` from a clone); the package around it (`python/cdpr/`) adds the
//! `cdpr.qp` namespace, the simulation result class and the type stubs. Every function calls
//! the same library code, with the same defaults, as the `cdpr` command line, so that both
//! give the same numbers to the last digit (the package's tests check it):
//!
//! ```python
//! import numpy as np
//! import cdpr
//!
//! robot = cdpr.Robot.load("hrpcable")            # a preset, or a .toml/.json/.wcrfx/.urdf file
//! lengths = robot.ik([0, 0, 1, 0, 0, 0])         # (8,) cable lengths, m
//! many = robot.ik(np.zeros((1000, 6)) + [0, 0, 1, 0, 0, 0])   # (1000, 8), GIL released
//! td = robot.tension_distribution([0, 0, 1, 0, 0, 0], method="qp", tension_max=260)
//! ws = robot.workspace(grid=(40, 1, 40), bounds=(-3, 3, 0, 0, 0.3, 2.5))
//! run = cdpr.simulate(robot, "reduced", controller="mpc", quick=True)
//! print(td.tensions, td.feasible, ws.volume, run.max_translation_error_mm)
//! ```
//!
//! Bad input raises `ValueError` with the Rust message, which names the field; model files
//! raise `cdpr.ModelError` (a `ValueError`). No Rust panic crosses into Python: every
//! fallible call returns a `Result`, and values are checked before they reach the math.
//! The workspace map, vectorised IK and the simulation release the GIL.
//!
//! `#![forbid(unsafe_code)]` holds here as in the other library crates: the FFI is PyO3's
//! and rust-numpy's, whose macros keep their `unsafe` inside their own crates.
#![forbid(unsafe_code)]

mod convert;
mod qp;
mod robot;
mod sim;

use pyo3::prelude::*;

pub use convert::ModelError;
pub use robot::{PyRobot, ik_rows};

/// The extension module `cdpr._cdpr`; the package `cdpr` re-exports it.
#[pymodule]
fn _cdpr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ModelError", m.py().get_type::<ModelError>())?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<robot::FkResult>()?;
    m.add_class::<robot::Dynamics>()?;
    m.add_class::<robot::TdResult>()?;
    m.add_class::<robot::WorkspaceResult>()?;
    m.add_class::<qp::PyBoxQp>()?;
    m.add_class::<qp::QpSolution>()?;
    m.add_function(wrap_pyfunction!(qp::qp_solve, m)?)?;
    m.add_function(wrap_pyfunction!(sim::simulate_raw, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
