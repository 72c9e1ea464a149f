"""The joint QP (1) of a problem that separates at interior stops, finished block by block.

A problem solved as one QP (``MinJerkSolver(split_at_stops=False)``, what the lockstep parts of
(2) use) still separates at its interior stops: a stop fixes every state of its knot, so the
blocks between stops share no variable. :class:`JointBlocks` (a part of
:class:`~.solver.MinJerkSolver`) finishes each block the equality-constrained minimum violates
alone, on its dense matrices, and keeps the solutions of blocks whose durations and rows did not
change.
"""
from __future__ import annotations

import numpy as np
from longtake.qp.lazy import lazy_module
sp = lazy_module("scipy.sparse")

from typing import TYPE_CHECKING

from .assembly import DenseQP, QPData, row_segments
from .problem import MinJerkError

if TYPE_CHECKING:
    from longtake.qp import BandedKKT

__all__ = ["JointBlocks", "member"]


def member(keys: np.ndarray, active: np.ndarray) -> np.ndarray:
    """(len(keys),) bool: which row keys are in ``active`` (the warm-start working set, int64
    keys); on small arrays a broadcast comparison, on large ones a binary search in the sorted
    keys of ``active`` (``np.isin``'s answer, without its sort of both arrays together)."""
    if keys.size * active.size <= 4096:
        return np.any(keys[:, None] == active[None, :], axis=1)
    a = np.sort(active)
    pos = np.searchsorted(a, keys)
    np.minimum(pos, a.size - 1, out=pos)
    return a[pos] == keys


class JointBlocks:
    """The block-by-block finish of :class:`~.solver.MinJerkSolver` (its state: ``_seg_block``,
    ``_var_block``, ``_block_nf``, ``_block_v0``, ``_p_off``, ``_p_flat``, ``_p_size``,
    ``_block_segs``, and the per-block caches set by its ``reset``)."""

    def _qp_solve_joint(self, qp: QPData, x0: np.ndarray, factor: "BandedKKT | None",
                        T: np.ndarray | None = None) -> np.ndarray:
        """:meth:`_qp_solve` for a QP that separates at interior stops into several blocks.

        The blocks share no variable (the stops fix every state between them), so each block
        the equality-constrained minimum ``x0`` violates is finished alone, from its own
        previous active set, by the dual active-set method on its dense matrices (exact and
        finite; warm-started, it is cheaper on these small blocks than the polish, which can
        fail and fall back to OSQP: bench/README.md); should it fail, as :meth:`_qp_solve_one` finishes a whole problem
        (OSQP warm-started per block, the polish, the active-set method from OSQP's set). A
        block whose durations and rows are those of its last solve keeps its last solution.
        Everything else of the solve (assembly, the banded factor and direct solve, trajectory,
        corridors, maxima) is one set of array operations over all blocks.
        """
        if isinstance(qp, DenseQP):
            qp = qp.sparse()
        ex = self._extraction(qp)
        nf_b, v0 = self._block_nf, self._block_v0
        viol = qp.G @ x0 > qp.h + 1e-9 * (1 + np.abs(qp.h))
        todo = np.unique(ex["rb"][viol])
        x = x0.copy()
        Pbuf = Abuf = None
        for b in todo.tolist():
            rows = ex["rows"][b]
            keys_b = qp.row_keys[rows]
            a_, e_ = v0[b], v0[b] + nf_b[b]
            sig = (None if T is None else T[self._block_segs[b]].tobytes(), keys_b.tobytes(), self.workspace.generation)
            hit = self._block_cache.get(b)
            if hit is not None and hit[0] == sig:
                x[a_:e_] = hit[1]
                continue
            if Pbuf is None:
                Pbuf = np.zeros(self._p_size)
                Pbuf[self._p_flat] = qp.P_full.data
                Abuf = np.zeros(ex["a_size"])
                Abuf[ex["a_flat"]] = qp.G.data
            n_b = int(nf_b[b])
            Pb = Pbuf[self._p_off[b] : self._p_off[b] + n_b * n_b].reshape(n_b, n_b)
            Ab = Abuf[ex["a_off"][b] : ex["a_off"][b] + rows.size * n_b].reshape(rows.size, n_b)
            qb, ub = qp.q[a_:e_], qp.h[rows]
            act = self._block_active.get(b)
            W0 = member(keys_b, act) if act is not None and act.size else np.zeros(rows.size, dtype=bool)
            xb, Wb, ok = self.workspace.active_set(Pb, qb, Ab, ub, W0, certify=False)
            if not ok:
                Pc = sp.csc_matrix(Pb)
                sub = QPData(Pc, sp.triu(Pc, format="csc"), qb, sp.csc_matrix(Ab), ub, qp.free[a_:e_], qp.x_fixed,
                             keys_b)
                xb, Wb = self._finish(sub, x0[a_:e_], None, W0, osqp=self.workspace.osqp_for(b), polish_first=False)
            x[a_:e_] = xb
            self._block_active[b] = keys_b[Wb]
            self._block_cache[b] = (sig, xb.copy())
        self._active_keys = np.concatenate([self._block_active.get(b, np.zeros(0, dtype=np.int64))
                                            for b in range(self.n_blocks)])
        return x

    def _extraction(self, qp: QPData) -> dict:
        """Where each entry of A goes in its block's dense matrix (per row structure, cached)."""
        pat = (qp.G.indptr.tobytes(), qp.G.indices.tobytes(), qp.row_keys.tobytes())
        if self._ex_key == pat:
            return self._ex
        rb = self._seg_block[row_segments(qp.row_keys)]
        m = rb.size
        order = np.argsort(rb, kind="stable")
        counts = np.bincount(rb, minlength=self.n_blocks)
        starts = np.concatenate([[0], np.cumsum(counts)])
        rows = [order[starts[b] : starts[b + 1]] for b in range(self.n_blocks)]
        rpos = np.zeros(m, dtype=np.int64)
        rpos[order] = np.arange(m) - starts[rb[order]]
        A = qp.G
        cols = np.repeat(np.arange(A.shape[1]), np.diff(A.indptr))
        r = A.indices
        cb = self._var_block[cols]
        if np.any(cb != rb[r]):
            raise MinJerkError("a row of QP (1) couples two stop-separated blocks")
        a_off = np.concatenate([[0], np.cumsum(counts * self._block_nf)])
        a_flat = a_off[cb] + rpos[r] * self._block_nf[cb] + (cols - self._block_v0[cb])
        self._ex_key = pat
        self._ex = dict(rb=rb, rows=rows, a_off=a_off, a_flat=a_flat, a_size=int(a_off[-1]))
        return self._ex

