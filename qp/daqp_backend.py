"""DAQP (Arnström, Bemporad and Axehill, 2022): a dual active-set solver in C, warm-started.

DAQP solves ``min 1/2 x^T H x + f^T x  s.t.  lower <= A x <= upper`` (rows may be equalities) by a
dual active-set method on the least-distance form of the problem, exactly (to its primal
tolerance), and keeps its working set between solves. :class:`DaqpWorkspace` wraps ``daqp.Model``:
set up once (H factorised once), then only ``update``-d and solved, as the heading MPC (5) does at
every T_MPC; :func:`solve_daqp` maps a :class:`QuadraticProgram` onto DAQP's form. DAQP needs a
dense, positive-definite H.
"""
from __future__ import annotations

from dataclasses import dataclass

import daqp
import numpy as np

from .errors import InfeasibleError, SolverError
from .problem import QuadraticProgram, Solution

__all__ = ["DAQP_INFEASIBLE", "DAQP_SOLVED", "DaqpResult", "DaqpWorkspace", "solve_daqp"]

DAQP_SOLVED = (1, 2)  # exitflag: optimal, soft optimal
DAQP_INFEASIBLE = -1
SENSE_ACTIVE = 1  # a row of the initial working set
SENSE_EQUALITY = 5  # an equality row (active and immutable)
BIG = 1e30  # DAQP's "no bound" (its infinities)
DEFAULT_SETTINGS = dict(primal_tol=1e-9)


@dataclass(frozen=True)
class DaqpResult:
    """One DAQP solve: x, lam (multipliers of the rows, > 0 on upper and < 0 on lower bounds),
    exitflag (DAQP's status: 1 optimal, -1 infeasible, ...), iterations."""

    x: np.ndarray
    lam: np.ndarray
    exitflag: int
    iterations: int

    @property
    def solved(self) -> bool:
        return self.exitflag in DAQP_SOLVED


def _bounds(v: np.ndarray) -> np.ndarray:
    return np.clip(np.asarray(v, dtype=float), -BIG, BIG)


class DaqpWorkspace:
    """A DAQP problem set up once, then updated and solved (the working set carries over).

    Args:
        **settings: DAQP settings (``primal_tol``, ``iter_limit``, ...); primal_tol defaults to 1e-9.
    """

    def __init__(self, **settings) -> None:
        self.settings = DEFAULT_SETTINGS | settings
        self._model: daqp.Model | None = None
        self.calls = 0

    def setup(self, H: np.ndarray, f: np.ndarray, A: np.ndarray, upper: np.ndarray, lower: np.ndarray,
              sense: np.ndarray | None = None) -> None:
        """A new DAQP problem (dense H and A; ``sense`` as in ``daqp.solve``)."""
        self._model = daqp.Model()
        sense = np.zeros(len(upper), dtype=np.int32) if sense is None else np.asarray(sense, dtype=np.int32)
        self._model.setup(np.array(H, dtype=float, order="C"), np.array(f, dtype=float),
                          np.array(A, dtype=float, order="C"), _bounds(upper), _bounds(lower), sense)
        self._model.settings = self.settings

    def update(self, *, f: np.ndarray | None = None, upper: np.ndarray | None = None,
               lower: np.ndarray | None = None) -> None:
        """Change f and the bounds of the set-up problem (same sizes)."""
        self._model.update(f=None if f is None else np.array(f, dtype=float),
                           bupper=None if upper is None else _bounds(upper),
                           blower=None if lower is None else _bounds(lower))

    def solve(self) -> DaqpResult:
        """Solve the set-up problem (never raises on a solver status)."""
        x, _, flag, info = self._model.solve()
        self.calls += 1
        return DaqpResult(np.asarray(x, dtype=float), np.asarray(info["lam"], dtype=float), int(flag),
                          int(info["iterations"]))


def solve_daqp(problem: QuadraticProgram, working: np.ndarray | None = None, **settings) -> Solution:
    """Solve a :class:`QuadraticProgram` (P positive definite) with DAQP.

    working: (m,) bool, inequality rows to start from as active (a warm start).

    Raises:
        InfeasibleError: DAQP found the constraints infeasible.
        SolverError: any other failure (iteration limit, cycling, a singular H).
    """
    pr = problem.dense()
    m, p = pr.n_ineq, pr.n_eq
    A = np.vstack([pr.G, pr.A])
    upper = np.concatenate([pr.h, pr.b])
    lower = np.concatenate([np.full(m, -BIG), pr.b])
    sense = np.zeros(m + p, dtype=np.int32)
    sense[m:] = SENSE_EQUALITY
    if working is not None:
        sense[:m][np.asarray(working, dtype=bool)] = SENSE_ACTIVE
    ws = DaqpWorkspace(**settings)
    ws.setup(pr.P, pr.q, A, upper, lower, sense)
    res = ws.solve()
    if res.exitflag == DAQP_INFEASIBLE:
        raise InfeasibleError("DAQP: the constraints are infeasible")
    if not res.solved:
        raise SolverError(f"DAQP: exitflag {res.exitflag} after {res.iterations} iterations")
    z = np.maximum(res.lam[:m], 0.0)
    return Solution(res.x, z, res.lam[m:], res.lam[:m] > 0.0, res.iterations, "daqp")
