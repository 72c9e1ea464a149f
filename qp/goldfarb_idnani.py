"""The dual active-set method of Goldfarb and Idnani (1983), written once over a working set.

``min 1/2 x^T P x + q^T x  s.t.  G x <= h`` with P positive definite. From a dual-feasible start
(the minimum on a warm-start working set W with every negative multiplier dropped; the
unconstrained minimum for an empty W) the most violated row p is added: the primal and dual
variables move along the KKT directions

    z = -P^-1 a_p + P^-1 G_W^T r,    r = (G_W P^-1 G_W^T)^-1 G_W P^-1 a_p,

by the full step ``t2`` that makes row p hold, or by the partial step ``t1`` at which a
multiplier of W reaches zero, its row then dropped and the directions computed again. Finite (no
cycling), exact, and it certifies infeasibility (no step makes row p hold and none drops a row).

How the KKT systems of W are solved is the working set's (:class:`DualWorkingSet`): through the
Schur complement ``G_W P^-1 G_W^T`` (:class:`~.dual_active_set.SchurWorkingSet`) or through the
KKT matrix banded in knot order (:class:`~.interleaved_kkt.BandedWorkingSet`); the steps, the
tests and their tolerances are this module's, the same for both.
"""
from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from .errors import InfeasibleError

__all__ = ["DualWorkingSet", "goldfarb_idnani"]


class DualWorkingSet(Protocol):
    """The working set W of :func:`goldfarb_idnani` and the KKT solves on it.

    ``active``: the rows of W in the order the set keeps them (a row dropped is replaced by the
    last one, the multipliers follow the same order); ``w``: their number; ``ok``: False where a
    factorisation of W met a singular system (the method then gives up).
    """

    active: list[int]

    @property
    def w(self) -> int: ...

    @property
    def ok(self) -> bool: ...

    def minimum(self, q: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """``(x, lambda)``: the minimum with the rows of W held as equalities, or None where it
        cannot be had (a singular system the set cannot recover from)."""

    def drop_rows(self, ks: list[int]) -> None:
        """Drop the rows at positions ``ks`` of ``active`` (descending), each as :meth:`drop`."""

    def gx(self, x: np.ndarray) -> np.ndarray:
        """``G x`` over every row."""

    def row(self, p: int) -> tuple[Any, float]:
        """Row p as the set's handle for :meth:`direction`, :meth:`row_dot` and :meth:`add`, and
        ``a_p^T P^-1 a_p`` (the scale of the dependence test)."""

    def row_dot(self, row: Any, v: np.ndarray) -> float:
        """``a_p^T v`` for the handle of row p."""

    def direction(self, row: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(z, r)`` of the module docstring for the row to be added."""

    def add(self, p: int, row: Any) -> None:
        """Row p joins W (at the end)."""

    def drop(self, k: int) -> None:
        """Row ``active[k]`` leaves W (the last row takes its place)."""

    def optimum(self, x: np.ndarray, q: np.ndarray, h: np.ndarray, tol: float) -> tuple[np.ndarray, bool]:
        """The solution returned once every row holds: ``(x, certified)``."""


def _mask(m: int, active: list[int]) -> np.ndarray:
    W = np.zeros(m, dtype=bool)
    W[np.asarray(active, dtype=int)] = True
    return W


def goldfarb_idnani(ws: DualWorkingSet, q: np.ndarray, h: np.ndarray, *, limit: int,
                    tol: float) -> tuple[np.ndarray, np.ndarray, bool, int] | None:
    """The method on ``ws`` (its warm start: the rows it holds): ``(x, working, converged,
    steps)``, or None where the working set gave up (``ws.ok`` false, or no minimum on it).

    limit: the step limit (a step: one KKT solve of the start or one direction); tol: a row holds
    within ``tol (1 + |h|)``. converged: every row holds, every multiplier is non-negative and the
    working set certifies the result (:meth:`DualWorkingSet.optimum`).

    Raises:
        InfeasibleError: no point satisfies every row.
    """
    m = h.size
    steps = 0
    while True:  # the minimum on the warm-start set, its negative multipliers dropped
        steps += 1
        start = ws.minimum(q, h)
        if start is None:
            return None
        x, lam = start
        if not ws.w or lam.min() >= 0.0:
            lam = np.maximum(lam, 0.0)
            break
        ws.drop_rows(np.flatnonzero(lam < 0.0)[::-1].tolist())  # any dual-feasible start will do
    while steps < limit:
        slack = h - ws.gx(x)
        active = ws.active
        if active:
            slack[np.asarray(active)] = np.inf
        p = int(slack.argmin()) if m else 0
        if m == 0 or slack[p] >= -tol * (1.0 + abs(h[p])):
            x, ok = ws.optimum(x, q, h, tol)
            return x, _mask(m, ws.active), ok, steps
        row, apzp = ws.row(p)
        lam_p = 0.0
        while steps < limit:
            steps += 1
            if not ws.ok:  # a refactorisation of the set met a singular KKT matrix
                return None
            z, rr = ws.direction(row)
            zn = -float(ws.row_dot(row, z))
            t2 = -float(h[p] - ws.row_dot(row, x)) / zn if zn > 1e-10 * apzp else np.inf
            t1, k = np.inf, -1
            if ws.w:
                pos = rr > 1e-12 * max(1.0, float(np.abs(rr).max()))
                if pos.any():
                    ratios = np.where(pos, lam / np.where(pos, rr, 1.0), np.inf)
                    k = int(ratios.argmin())
                    t1 = float(ratios[k])
            finite2 = math.isfinite(t2)
            if not finite2 and not math.isfinite(t1):
                raise InfeasibleError(f"the QP is infeasible: row {p} cannot hold with the rows of the working set",
                                      row=p, rows=tuple(ws.active))
            t = min(t1, t2)
            if finite2:
                x = x + t * z
            if ws.w:
                lam = lam - t * rr
            lam_p += t
            if t2 <= t1:
                ws.add(p, row)
                lam = np.append(np.maximum(lam, 0.0), lam_p)
                break
            ws.drop(k)
            lam[k] = lam[-1]  # the working set deletes by moving its last row into k
            lam = np.maximum(lam[:-1], 0.0)
        if not ws.ok:
            return None
    return x, _mask(m, ws.active), False, steps
