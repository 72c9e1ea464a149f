"""A sparse QP (1) by the dual active-set method on its KKT systems banded in knot order.

A QP (1) above ``MinJerkSolver.dense_max_vars`` free variables (200 lock waypoints: 1194; 100:
594) goes from the previous active set to the exact dual active-set method directly
(:func:`longtake.qp.dual_active_set_banded`), with no OSQP and no polish: P is block-tridiagonal in knot-major order and every
row touches one segment's knot states, so the KKT matrix of a working set, its multipliers
interleaved with the variables, is banded (:mod:`longtake.qp.interleaved_kkt`). A later round of
the same durations (more corridor checkpoints, speed or ground cuts; the rows kept have the
same data under the same keys) goes on from the last round's factor, its rows renumbered.
"""
from __future__ import annotations

import numpy as np

from longtake.qp import BandedKKT, InterleavedKKT, KKTWorkingSet, dual_active_set_banded
from longtake.qp.interleaved_kkt import band_upper_entries

from .assembly import QPData

__all__ = ["solve_banded"]


def _next_round(last, factor: BandedKKT, rows_gen: int, keys: np.ndarray, kkt: InterleavedKKT) -> KKTWorkingSet | None:
    """The last solve's working set moved onto this round's rows, or None (other durations, rows
    changed under their keys, or a row of the set gone)."""
    if last is None:
        return None
    f0, gen0, keys0, ws = last
    if f0 is not factor or gen0 != rows_gen:
        return None
    sorter = np.argsort(keys, kind="stable")
    pos = np.minimum(np.searchsorted(keys, keys0, sorter=sorter), keys.size - 1) if keys.size else None
    if pos is None:
        return None
    new = sorter[pos]
    rows = np.where(keys[new] == keys0, new, -1)
    return ws if ws.rebind(kkt, rows) else None


def solve_banded(qp: QPData, factor: BandedKKT, W0: np.ndarray | None, last, rows_gen: int):
    """QP (1) from the warm-start set ``W0`` (None: none): ``(x, W, converged, state)``; ``last``
    and the returned state: what the next round may go on from (``None`` at first; ``rows_gen``
    the solver's generation of rows changed under the same keys).

    Raises:
        longtake.qp.InfeasibleError: no point satisfies every row.
    """
    pv = qp.p_values()
    entries = pv.get("band_entries")
    if entries is None:  # P's band entries, the same for every round of these durations
        entries = band_upper_entries(qp.P_band)
        pv["band_entries"] = entries
    G, spans = qp.g_csr()
    kkt = InterleavedKKT(qp.P_band, qp.P_full, G, band_entries=entries, row_spans=spans)
    W0 = np.zeros(qp.h.size, dtype=bool) if W0 is None else W0
    ws = _next_round(last, factor, rows_gen, qp.row_keys, kkt)
    if ws is not None and not np.array_equal(np.sort(ws.active), np.flatnonzero(W0)):
        ws = None  # the warm start is not the last solve's set
    if ws is None:
        ws = KKTWorkingSet(kkt, np.flatnonzero(W0))
    x, W, ok, _ = dual_active_set_banded(kkt, qp.q, qp.h, W0, quad=factor.quad, ws=ws,
                                         max_iter=20 * qp.G.shape[0] + 100)
    return x, W, ok, ((factor, rows_gen, qp.row_keys, ws) if ok else None)
