"""Cable-driven parallel robots, on NumPy, computed by the Rust crates of ``cdpr``.

Conventions are those of the crates: SI units; poses ``[x, y, z, alpha, beta, gamma]``
with Euler XYZ angles (``R = Rx Ry Rz``), planar robots ``[x, y, theta]``, translational
ones ``[x, y, z]``; cables in the order of the model file; ``W tau + w = 0``.

>>> import cdpr
>>> robot = cdpr.Robot.load("hrpcable")
>>> robot.ik([0, 0, 1, 0, 0, 0]).shape
(8,)

* :class:`Robot`: models (``Robot.load``, ``Robot.from_dict``), IK, FK, the wrench
  matrix, dynamics, tension distribution and workspace maps;
* :mod:`cdpr.qp`: the dense QP solvers;
* :func:`simulate`: the paper's experiments (or your scenario) on the simulated plant.

Bad input raises ``ValueError`` naming the field; model files raise :class:`ModelError`
(a ``ValueError``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
import json
import os
from typing import Any, Dict, Optional, Union

import numpy as np

from ._cdpr import (
    Dynamics,
    FkResult,
    ModelError,
    Robot,
    TdResult,
    WorkspaceResult,
    __version__,
)
from ._cdpr import _simulate
from . import qp

__all__ = [
    "Dynamics",
    "FkResult",
    "ModelError",
    "Robot",
    "SimulationResult",
    "TdResult",
    "WorkspaceResult",
    "qp",
    "simulate",
    "__version__",
]

@dataclass(frozen=True, eq=False)
class SimulationResult:
    """One simulated run: the fields of its ``summary.json`` object as attributes (and the
    whole object as ``summary``), and the time series as NumPy arrays, one row per logged
    tick (1 kHz): ``time`` (k,), ``desired_pose``, ``true_pose``, ``estimated_pose``
    (k, n), ``commanded_tensions``, ``measured_tensions`` (k, m).

    Errors are in mm and degrees, tensions in N, times in s (``*_us``: microseconds).
    ``wall_s`` and the ``controller_time_*`` fields are measured times and vary from run
    to run; every other number is the same on every run with the same inputs.
    """

    scenario: str
    controller: str
    tension_min_limit: float
    tension_max_limit: float
    tension_limits_source: str
    max_translation_error_mm: float
    rms_translation_error_mm: float
    max_orientation_error_deg: float
    commanded_tension_min: float
    commanded_tension_max: float
    measured_tension_min: float
    measured_tension_max: float
    true_tension_min: Optional[float]
    true_tension_max: Optional[float]
    limit_violations: int
    controller_time_median_us: float
    controller_time_p99_us: float
    simulated_s: float
    wall_s: float
    estimated_max_translation_error_mm: float
    estimated_rms_translation_error_mm: float
    estimated_max_orientation_error_deg: float
    max_wrench_error: float
    supervisor_trip: Optional[str]
    tension_total_variation_n_per_s: float
    peak_tension_after_trip_n: Optional[float]
    min_tension_after_trip_n: Optional[float]
    max_translation_error_after_payload_mm: Optional[float]
    max_orientation_error_after_payload_deg: Optional[float]
    estimated_max_translation_error_after_payload_mm: Optional[float]
    estimated_max_orientation_error_after_payload_deg: Optional[float]
    summary: Dict[str, Any] = field(repr=False)
    time: np.ndarray = field(repr=False)
    desired_pose: np.ndarray = field(repr=False)
    true_pose: np.ndarray = field(repr=False)
    estimated_pose: np.ndarray = field(repr=False)
    commanded_tensions: np.ndarray = field(repr=False)
    measured_tensions: np.ndarray = field(repr=False)


def simulate(
    robot: Union[Robot, str, "os.PathLike[str]"],
    scenario: Union[str, "os.PathLike[str]", Dict[str, Any]],
    controller: str = "mpc",
    *,
    hp: Optional[int] = None,
    hc: Optional[int] = None,
    dt: Optional[float] = None,
    seed: int = 1,
    quick: bool = False,
    out_dir: Optional[Union[str, "os.PathLike[str]"]] = None,
) -> SimulationResult:
    """Simulates ``scenario`` on ``robot`` with ``controller``, as ``cdpr simulate``.

    ``robot`` is a :class:`Robot` (or a preset name or model path). ``scenario`` is a
    built-in name (``"nominal"``, ``"reduced"``: maximum tension 260 N, ``"payload"``;
    ``"demo"``: a slow move chosen for ``robot`` inside its static workspace, with its
    own tension limits), a scenario TOML file, or a dict in the same schema (``format``,
    ``name``, ``tension_min`` and ``tension_max`` (optional: the model's), ``start``,
    ``segments``, ...). ``controller`` is
    ``"mpc"`` (the default MPC: internal-force regularisation, the horizon from the
    dynamics), ``"mpc-paper"`` (the paper's exact cost), ``"mpc-offset-free"`` (with a
    disturbance observer) or ``"baseline"`` (computed torque with tension distribution).
    ``hp``/``hc`` are the MPC horizons (default: hp from the robot's dynamics, 6 for
    ``"mpc-paper"``; hc 3), ``dt`` the
    controller period (default 0.01 s), ``seed`` the sensor-noise seed, ``quick`` the
    shorter run, ``out_dir`` a folder for the CSV log (nothing is written without it).

    The simulation runs with the GIL released. Raises ``ValueError`` for bad settings or
    scenarios and for robots whose size the simulator is not compiled for.
    """
    raw = _simulate(
        robot,
        scenario,
        controller,
        hp=hp,
        hc=hc,
        dt=dt,
        seed=seed,
        quick=quick,
        out_dir=out_dir,
    )
    summary = json.loads(raw["summary"])
    # Every field the extension does not return is a summary.json field (the
    # `*_after_payload_*` ones are None for runs without a payload).
    values = {f.name: summary.get(f.name) for f in fields(SimulationResult) if f.name not in raw}
    raw["summary"] = summary
    return SimulationResult(**values, **raw)
