"""Dense QP solvers: ``min 1/2 x^T H x + d^T x`` subject to ``lo <= x <= hi`` (and
``A x = b``), exact active-set solvers from the Rust crate ``cdpr-qp``.

``solve(H, d, lo, hi, A=None, b=None)`` solves one problem with the checks of the
``cdpr qp`` command; ``BoxQp(n)`` keeps its storage between solves for loops: ``solve``
loads a problem, ``resolve`` changes parts of it and solves again from the previous
active set.
"""

from ._cdpr import BoxQp, QpSolution
from ._cdpr import solve

__all__ = ["BoxQp", "QpSolution", "solve"]
