"""Type stubs of the Rust extension ``cdpr._cdpr`` (re-exported by ``cdpr`` and ``cdpr.qp``)."""

import os
from typing import Any, Dict, Literal, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
PathLike = Union[str, "os.PathLike[str]"]
CableModel = Literal["point", "pulley"]
TdMethodName = Literal["qp", "closed-form", "improved-closed-form", "puncture", "barycentric"]
Criterion = Literal["wrench-feasible", "wrench-closure", "interference"]
MetricName = Literal["capacity_margin", "tension_margin", "condition_number", "min_cable_distance"]

class ModelError(ValueError):
    """A robot model that cannot be loaded or is invalid. The message names the file, line,
    cable and field; so do the attributes (None when not known)."""

    kind: str
    file: Optional[str]
    line: Optional[int]
    cable: Optional[int]
    field: Optional[str]

class FkResult:
    """The answer of ``Robot.fk``."""

    @property
    def pose(self) -> FloatArray:
        """The pose found, shape ``(n,)`` (angles wrapped to ``(-pi, pi]``)."""
    @property
    def converged(self) -> bool:
        """Whether the pose is a solution (exact, or least-squares for inconsistent lengths)."""
    @property
    def iterations(self) -> int:
        """Steps taken."""
    @property
    def residual(self) -> float:
        """``|l_measured - l(pose)|_2`` (m)."""
    @property
    def status(self) -> Literal["converged", "stationary", "max_iterations", "stalled"]:
        """How the solve ended."""

class Dynamics:
    """The answer of ``Robot.dynamics``: ``M tdot + C t = g + W tau + w``."""

    @property
    def mass(self) -> FloatArray:
        """Mass matrix ``M(x)``, shape ``(n, n)``."""
    @property
    def coriolis(self) -> FloatArray:
        """Coriolis and centrifugal wrench ``C(x, t) t``, shape ``(n,)``."""
    @property
    def gravity(self) -> FloatArray:
        """Gravity wrench ``g(x)`` (the weight on the platform), shape ``(n,)``."""

class TdResult:
    """The answer of ``Robot.tension_distribution``."""

    @property
    def tensions(self) -> FloatArray:
        """Tensions (N), shape ``(m,)``, always within the limits."""
    @property
    def feasible(self) -> bool:
        """Whether the tensions are within the limits and balance the wrench."""
    @property
    def residual(self) -> float:
        """``|W tau + w|_2`` of the returned tensions."""
    @property
    def status(self) -> Literal["feasible", "limits_violated", "infeasible", "singular", "max_iterations"]:
        """How the method ended."""
    @property
    def method(self) -> str:
        """The method used."""
    @property
    def iterations(self) -> int:
        """Passes (improved closed form), iterations (QP), 1 otherwise."""
    @property
    def limit_violation(self) -> float:
        """How far the method's own answer left the limits before clamping (N)."""

class WorkspaceResult:
    """The answer of ``Robot.workspace``."""

    @property
    def positions(self) -> FloatArray:
        """Cell centres (m), shape ``(points, 3)``, x fastest, then y, then z."""
    @property
    def inside(self) -> npt.NDArray[np.bool_]:
        """Membership per position, shape ``(points,)``; ``inside.reshape(shape, order="F")``
        is the ``(nx, ny, nz)`` grid."""
    @property
    def shape(self) -> Tuple[int, int, int]:
        """``(nx, ny, nz)``."""
    @property
    def points(self) -> int:
        """Number of positions."""
    @property
    def inside_count(self) -> int:
        """Number of positions inside."""
    @property
    def volume(self) -> float:
        """``inside_count`` times the cell volume (m^3; m^2 for planar robots and flat grids)."""
    @property
    def criterion(self) -> str:
        """The criterion."""
    @property
    def metrics(self) -> Dict[str, FloatArray]:
        """The metrics asked for, name to array ``(points,)``; NaN where a metric does not
        exist at a position."""

class Robot:
    """A cable robot: a validated model and the kinematics, statics and dynamics on it.

    Poses are ``[x, y, z, alpha, beta, gamma]`` (m, rad, Euler XYZ); planar robots
    ``[x, y, theta]``, translational ones ``[x, y, z]``. Cables are in file order.
    """

    @staticmethod
    def load(path_or_preset: PathLike) -> Robot:
        """Loads a preset (``hrpcable``, ``ipanema1``, ``planar4``), a model file (``.toml``,
        ``.json``, ``.wcrfx``, ``.urdf``), a CASPR directory or ``"bodies.xml,cables.xml"``.
        Raises ``ModelError``."""
    @staticmethod
    def from_dict(model: Dict[str, Any]) -> Robot:
        """A robot from a dict in the native model schema. Raises ``ModelError``."""
    def to_dict(self) -> Dict[str, Any]:
        """The model as a dict in the native schema (lossless; ``from_dict`` reads it)."""
    def save(self, path: PathLike) -> None:
        """Writes the model as native ``.toml`` or ``.json`` (by extension)."""
    @property
    def name(self) -> str:
        """The robot's name."""
    @property
    def dof(self) -> int:
        """Degrees of freedom n."""
    @property
    def cables(self) -> int:
        """Number of cables m."""
    @property
    def motion_pattern(self) -> Literal["3T3R", "3T", "2T1R"]:
        """Spatial, translational or planar."""
    @property
    def tension_min(self) -> FloatArray:
        """Minimum tension per cable (N), ``(m,)``."""
    @property
    def tension_max(self) -> FloatArray:
        """Maximum tension per cable (N), ``(m,)``."""
    @property
    def anchors(self) -> FloatArray:
        """Drawing points, base frame (m), ``(m, 3)``."""
    @property
    def attachments(self) -> FloatArray:
        """Attachment points, platform frame (m), ``(m, 3)``."""
    @property
    def mass(self) -> float:
        """Platform mass (kg)."""
    @property
    def com(self) -> FloatArray:
        """Centre of mass, platform frame (m), ``(3,)``."""
    @property
    def inertia(self) -> FloatArray:
        """Inertia about the centre of mass (kg m^2), ``(3, 3)``."""
    @property
    def gravity(self) -> FloatArray:
        """Gravity, base frame (m/s^2), ``(3,)``."""
    def ik(self, pose: ArrayLike, model: CableModel = "point") -> FloatArray:
        """Cable lengths (m): ``(n,)`` pose to ``(m,)``, or ``(k, n)`` poses to ``(k, m)``
        (GIL released)."""
    def wrench_matrix(self, pose: ArrayLike, model: CableModel = "point") -> FloatArray:
        """The wrench matrix ``W`` (n x m), ``f = W tau``."""
    def gravity_wrench(self, pose: ArrayLike) -> FloatArray:
        """The platform's gravity wrench at ``pose``, ``(n,)``."""
    def fk(
        self, lengths: ArrayLike, guess: Optional[ArrayLike] = None, model: CableModel = "point"
    ) -> FkResult:
        """Forward kinematics from cable lengths (default starts as ``cdpr fk``)."""
    def dynamics(self, pose: ArrayLike, twist: Optional[ArrayLike] = None) -> Dynamics:
        """Mass matrix, Coriolis and gravity wrenches at ``pose`` and ``twist`` (default 0):
        ``M tdot + C t = g + W tau + w``."""
    def tension_distribution(
        self,
        pose: ArrayLike,
        wrench: Optional[ArrayLike] = None,
        method: TdMethodName = "qp",
        tension_min: Optional[ArrayLike] = None,
        tension_max: Optional[ArrayLike] = None,
        model: CableModel = "point",
    ) -> TdResult:
        """Tensions with ``W tau + w = 0`` within the limits (default: the model's; a scalar
        for every cable); ``wrench`` defaults to the platform's weight."""
    def workspace(
        self,
        grid: Sequence[int],
        bounds: ArrayLike,
        orientation: Optional[ArrayLike] = None,
        criterion: Criterion = "wrench-feasible",
        tension_min: Optional[ArrayLike] = None,
        tension_max: Optional[ArrayLike] = None,
        metrics: Optional[Sequence[MetricName]] = None,
    ) -> WorkspaceResult:
        """The workspace on the cell centres of ``bounds = (x0, x1, y0, y1, z0, z1)`` split
        into ``grid = (nx, ny, nz)`` cells, at one orientation (GIL released)."""

class QpSolution:
    """The answer of a QP solve."""

    @property
    def x(self) -> FloatArray:
        """The minimiser (or best iterate), ``(n,)``."""
    @property
    def multipliers(self) -> FloatArray:
        """Bound multipliers ``z``, ``(n,)``."""
    @property
    def eq_multipliers(self) -> FloatArray:
        """Equality multipliers ``y``, ``(p,)``."""
    @property
    def active(self) -> npt.NDArray[np.uintp]:
        """Indices of the variables held at a bound."""
    @property
    def status(self) -> Literal["optimal", "max_iterations", "infeasible"]:
        """Outcome."""
    @property
    def iterations(self) -> int:
        """Iterations."""
    @property
    def objective(self) -> float:
        """``1/2 x^T H x + d^T x``."""
    @property
    def kkt(self) -> Dict[str, float]:
        """``stationarity``, ``feasibility``, ``complementarity``, ``dual_sign``."""

def solve(
    H: ArrayLike,
    d: ArrayLike,
    lo: Optional[ArrayLike] = None,
    hi: Optional[ArrayLike] = None,
    A: Optional[ArrayLike] = None,
    b: Optional[ArrayLike] = None,
) -> QpSolution:
    """``min 1/2 x^T H x + d^T x`` s.t. ``lo <= x <= hi`` (and ``A x = b``), as ``cdpr qp``."""

class BoxQp:
    """A reusable box-constrained QP solver for up to ``n`` variables."""

    def __init__(self, n: int) -> None: ...
    @property
    def capacity(self) -> int:
        """The capacity given at construction."""
    def solve(
        self,
        H: ArrayLike,
        d: ArrayLike,
        lo: Optional[ArrayLike] = None,
        hi: Optional[ArrayLike] = None,
        warm: Literal["cold", "previous"] = "cold",
    ) -> QpSolution:
        """Loads and solves a problem (``None`` bounds are open)."""
    def resolve(
        self,
        d: Optional[ArrayLike] = None,
        lo: Optional[ArrayLike] = None,
        hi: Optional[ArrayLike] = None,
        H: Optional[ArrayLike] = None,
        warm: Literal["cold", "previous"] = "previous",
    ) -> QpSolution:
        """Replaces the parts given (``None``: unchanged) and solves again, warm."""

def _simulate(
    robot: Union[Robot, PathLike],
    scenario: Union[PathLike, Dict[str, Any]],
    controller: str = "mpc",
    hp: Optional[int] = None,
    hc: Optional[int] = None,
    dt: Optional[float] = None,
    seed: Optional[int] = None,
    quick: bool = False,
    out_dir: Optional[PathLike] = None,
) -> Dict[str, Any]: ...
