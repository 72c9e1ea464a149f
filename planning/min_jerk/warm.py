"""The start of a later round's polish of QP (1) (:class:`.solver.MinJerkSolver`, the dense path).

A later round of the same durations only adds rows (corridor checkpoints, knot-speed and ground
cuts), and its polish starts from the working set the last round ended on, whose KKT system is
the same, bit for bit: :class:`RoundStart` keeps the last polish's KKT solution, so that the
first solve of the next is that solution, not a second factorisation of the same matrix.
"""
from __future__ import annotations

import numpy as np

from longtake.qp import OsqpWorkspace

__all__ = ["OsqpState", "RoundStart"]


class RoundStart:
    """The KKT solution ``(x, lambda)`` of the last successful polish of a dense QP (1), with what
    makes it that system's: the durations' values (``DenseQP.p_values()``, the same dict while the
    durations are the same: P and q), the solver's row generation (bumped when rows change under
    their keys) and the working set's row keys. A polish from the same keys under the same two
    has the same KKT matrix and right-hand side: rows are only ever appended, each keeping its
    key, its values (functions of the durations and its own data) and its order among the others.
    """

    def __init__(self) -> None:
        self._kept: tuple | None = None

    def start(self, qp, working: np.ndarray, rows_gen: int) -> tuple[np.ndarray, np.ndarray] | None:
        """The kept ``(x, lambda)`` where it solves the polish of ``qp`` from ``working`` (bool
        over its rows), else None."""
        k = self._kept
        if k is None or k[0] is not qp.p_values() or k[1] != rows_gen:
            return None
        return k[3] if np.array_equal(k[2], qp.row_keys[working]) else None

    def keep(self, qp, working: np.ndarray | None, rows_gen: int, last: dict) -> None:
        """Keep the polish's final solution (``last``: its ``x`` and ``lam``; empty when it
        failed or none ran: nothing is kept)."""
        self._kept = None if working is None or "x" not in last else (
            qp.p_values(), rows_gen, qp.row_keys[working], (last["x"], last["lam"]))


class OsqpState:
    """An OSQP workspace and its warm start (one per block solved alone)."""

    def __init__(self) -> None:
        self.workspace: OsqpWorkspace | None = None
        self.warm: tuple[np.ndarray, np.ndarray] | None = None
