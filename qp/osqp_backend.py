"""OSQP (operator-splitting QP, osqp 1.x API): set up once, then updated and warm-started.

:class:`OsqpWorkspace` keeps one OSQP problem of a fixed sparsity pattern. The min-jerk solver
(QP (1), whose rows change only when a checkpoint is added) and the heading MPC (5) (one
pattern for the whole flight) both set up once and then only ``update`` the data that changed and
warm-start from the last solution, as OSQP's own examples do. OSQP reads constraints as
``l <= A x <= u``; :func:`solve_osqp` maps a :class:`QuadraticProgram` onto that form.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from .lazy import lazy_module
osqp = lazy_module("osqp")
sp = lazy_module("scipy.sparse")

from .errors import InfeasibleError, SolverError
from .problem import QuadraticProgram, Solution

__all__ = ["OSQP_SOLVED", "OsqpResult", "OsqpWorkspace", "solve_osqp"]

OSQP_SOLVED = (1, 2)  # status_val of "solved" and "solved inaccurate"


@dataclass(frozen=True)
class OsqpResult:
    """One OSQP solve: x (None when OSQP gave no finite iterate), y the multipliers of
    ``l <= A x <= u``, status in words and as OSQP's number, iterations."""

    x: np.ndarray | None
    y: np.ndarray | None
    status: str
    status_val: int
    iterations: int

    @property
    def infeasible(self) -> bool:
        return "infeasible" in self.status


class OsqpWorkspace:
    """An OSQP problem set up once per sparsity pattern, then updated and warm-started.

    Args:
        **settings: OSQP settings (``eps_abs``, ``max_iter``, ``polishing``, ...); ``verbose``
            defaults to False and ``warm_starting`` to True.
    """

    def __init__(self, **settings) -> None:
        self.settings = dict(verbose=False, warm_starting=True) | settings
        self._solver: osqp.OSQP | None = None
        self._pattern: tuple | None = None
        self.calls = 0

    @staticmethod
    def pattern(P_upper: sp.csc_matrix, A: sp.csc_matrix) -> tuple:
        """The sparsity pattern an OSQP set-up is bound to."""
        return (P_upper.shape, P_upper.indptr.tobytes(), P_upper.indices.tobytes(),
                A.shape, A.indptr.tobytes(), A.indices.tobytes())

    def setup(self, P_upper: sp.csc_matrix, q: np.ndarray, A: sp.csc_matrix, l: np.ndarray, u: np.ndarray) -> None:
        """A new OSQP problem (P_upper: the upper triangle of P, CSC)."""
        self._solver = osqp.OSQP()
        try:
            self._solver.setup(P_upper, q, A, l, u, **self.settings)
        except Exception as e:  # OSQP's data validation (non-finite or inconsistent data)
            self._solver = None
            raise SolverError(f"OSQP could not set up the problem: {' '.join(str(e).split())}") from e
        self._pattern = self.pattern(P_upper, A)

    def update(self, **data) -> None:
        """Change the data of the set-up problem (``q=``, ``l=``, ``u=``, ``Px=``, ``Ax=``)."""
        try:
            self._solver.update(**data)
        except Exception as e:  # OSQP's data validation
            raise SolverError(f"OSQP could not update the problem: {' '.join(str(e).split())}") from e

    def warm_start(self, x: np.ndarray | None = None, y: np.ndarray | None = None) -> None:
        """Start the next solve from x (and y)."""
        self._solver.warm_start(**{k: v for k, v in (("x", x), ("y", y)) if v is not None})

    def solve(self) -> OsqpResult:
        """Solve the set-up problem (never raises on a solver status)."""
        res = self._solver.solve(raise_error=False)
        self.calls += 1
        x = None if res.x is None or not np.all(np.isfinite(res.x)) else np.asarray(res.x)
        y = None if res.y is None else np.asarray(res.y)
        return OsqpResult(x, y, str(res.info.status), int(res.info.status_val), int(res.info.iter))

    def solve_data(self, P_upper: sp.csc_matrix, q: np.ndarray, A: sp.csc_matrix, l: np.ndarray, u: np.ndarray,
                   *, warm_x: np.ndarray | None = None, warm_y: np.ndarray | None = None) -> OsqpResult:
        """Solve for these data: updated in place when the pattern is the last set-up's, else set up anew.

        warm_x, warm_y: the warm start (y is used only on an unchanged pattern, where the rows
        are the same).
        """
        if self._solver is None or self.pattern(P_upper, A) != self._pattern:
            self.setup(P_upper, q, A, l, u)
            warm_y = None
        else:
            self.update(Px=P_upper.data, q=q, Ax=A.data, l=l, u=u)
        if warm_x is not None and warm_x.size == P_upper.shape[0]:
            self.warm_start(x=warm_x, y=warm_y)
        return self.solve()


def solve_osqp(problem: QuadraticProgram, *, workspace: OsqpWorkspace | None = None, **settings) -> Solution:
    """Solve a :class:`QuadraticProgram` with OSQP (accuracy: OSQP's ``eps_abs``/``eps_rel``;
    here 1e-9 and polishing by default).

    Raises:
        InfeasibleError: OSQP certified the problem primal infeasible.
        SolverError: OSQP stopped without a solution.
    """
    pr = problem
    P = sp.triu(sp.csc_matrix(pr.P), format="csc")
    A = sp.vstack([sp.csc_matrix(pr.G), sp.csc_matrix(pr.A)], format="csc")
    l = np.concatenate([np.full(pr.n_ineq, -np.inf), pr.b])
    u = np.concatenate([pr.h, pr.b])
    ws = workspace or OsqpWorkspace(**(dict(eps_abs=1e-9, eps_rel=1e-9, polishing=True, max_iter=20000) | settings))
    res = ws.solve_data(P, np.asarray(pr.q), A, l, u)
    if res.infeasible:
        raise InfeasibleError(f"OSQP: {res.status}")
    if res.x is None or res.status_val not in OSQP_SOLVED:
        raise SolverError(f"OSQP: {res.status} after {res.iterations} iterations")
    z = np.maximum(res.y[: pr.n_ineq], 0.0)
    return Solution(res.x, z, res.y[pr.n_ineq:], z > 0.0, res.iterations, "osqp")
