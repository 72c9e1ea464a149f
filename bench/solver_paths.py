"""The solver paths the benchmarks compare against, chosen for the solvers built inside a block.

``MinJerkSolver`` reads two module constants when it is built (``longtake.planning.min_jerk.solver``):
``DENSE_MAX_VARS`` (a problem of at most this many free variables is assembled and solved on dense
arrays) and ``BANDED_QP`` (a sparse problem by the dual active-set method on its banded KKT
systems, the fallbacks through the banded factor of P). :func:`solver_path` sets them for the
solvers built inside its block and restores them after: ``solver_path(dense_max_vars=0)`` is the
sparse path, ``solver_path(dense_max_vars=0, banded_qp=False)`` the path before both (OSQP, the
polish and sparse LU factorisations).
"""
from __future__ import annotations

import contextlib

from longtake.planning.min_jerk import solver as _solver

__all__ = ["PATH_BEFORE", "solver_path"]

#: the path before the dense and the banded ones (scipy.sparse assembly, OSQP, sparse LU)
PATH_BEFORE = {"dense_max_vars": 0, "banded_qp": False}


@contextlib.contextmanager
def solver_path(*, dense_max_vars: int | None = None, banded_qp: bool | None = None):
    """Solvers built inside take these (None: the default) in place of the module's constants."""
    saved = _solver.DENSE_MAX_VARS, _solver.BANDED_QP
    try:
        if dense_max_vars is not None:
            _solver.DENSE_MAX_VARS = int(dense_max_vars)
        if banded_qp is not None:
            _solver.BANDED_QP = bool(banded_qp)
        yield
    finally:
        _solver.DENSE_MAX_VARS, _solver.BANDED_QP = saved
