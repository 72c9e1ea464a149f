"""A workspace for a QP solved again and again: the cascade of its methods and their warm starts.

A caller that solves a sequence of related QPs (the rounds of a cutting-plane method, the
evaluations of an outer search: the same sparsity, rows appended under stable keys, the values
changing) keeps one :class:`QPWorkspace` and hands it each QP with the equality-free minimum
``x0 = -P^-1 q`` (which violates a row) and a warm-start working set. The cascade
(:meth:`QPWorkspace.solve`):

0. a sparse QP with a banded P and a banded factor of it: the dual active-set method on its KKT
   systems banded in knot order (:func:`~.dual_active_set.dual_active_set_banded`), going on
   from the last solve's factorised working set where the key allows (below);
1. the warm-start set polished (:func:`~.kkt.polish_active_set`: an exact KKT solve and a few
   set corrections);
2. a dense QP: the dual active-set method in its Schur-complement form finds the set and the
   same polish finishes on it; a sparse one of at most ``osqp_max_vars`` variables: OSQP (set up
   once, updated and warm-started) guesses it and the polish finishes;
3. the dual active-set method (Schur-complement form) from the best set known: exact, finite,
   and it certifies infeasibility.

**The warm-start key.** What a solve leaves for the next (the factorised working set of step 0;
the KKT solution of step 1's or 2's polish, which a later polish from the same set would compute
again bit for bit) is kept under :attr:`QPWorkspace.key`, ``(epoch, generation)``, and the row
keys of its working set. The caller starts a new epoch where P and q may change
(:meth:`~QPWorkspace.new_epoch`: new durations) and a new generation where rows keep their keys
but not their data (:meth:`~QPWorkspace.rows_changed`); within one key, a row's key names the
same row, so a kept result applies wherever its working set's keys are present again.

The QP is handed as an object with ``P_full`` (dense ndarray, or scipy CSC), ``q``, ``G`` (of the
same kind), ``h``, ``row_keys`` ((m,) int64, stable per row) and ``P_band`` (the upper band of P,
or None); a sparse one also has ``P`` (P's upper triangle, OSQP's form), ``p_values()`` (a dict
the workspace may keep results of P in while the epoch lasts) and ``g_csr()`` (G in CSR and
:func:`~.interleaved_kkt.csr_row_spans` of it); a dense one ``p_values()`` and ``sparse()`` (the
same QP in that sparse form, for OSQP).
"""
from __future__ import annotations

import numpy as np

from .dual_active_set import dual_active_set, dual_active_set_banded
from .errors import InfeasibleError, NotConvergedError, QPError
from .interleaved_kkt import InterleavedKKT, KKTWorkingSet, band_upper_entries
from .kkt import DENSE_KKT_MAX, BandedKKT, polish_active_set
from .osqp_backend import OsqpWorkspace

__all__ = ["OsqpState", "QPWorkspace"]


class OsqpState:
    """An OSQP workspace and its warm start (one per QP structure solved: a workspace's own, and
    one per block a caller solves alone)."""

    def __init__(self) -> None:
        self.workspace: OsqpWorkspace | None = None
        self.warm: tuple[np.ndarray, np.ndarray] | None = None


class QPWorkspace:
    """The cascade of methods and the warm starts of a sequence of QPs (module docstring).

    eps: OSQP's absolute and relative tolerance (its set is polished exactly).  osqp_max_iter:
    its iteration limit.  osqp_max_vars: above this many variables OSQP is skipped (its ADMM
    stalls on long, ill-conditioned chains: at ~1300 variables 4000 iterations did not reach the
    active set).  polish_iter, warm_polish_iter: KKT solves of a polish from a method's set and
    from the warm-start set.  banded: step 0 and the banded factor of P in the fallbacks (False:
    sparse LU factorisations and OSQP, the path before them, kept for the benchmarks).

    Counters: ``total_active_set`` (runs of the dual active-set method), ``total_osqp``,
    ``total_polish``, ``total_warm_polish`` (warm-start polishes that finished),
    ``total_osqp_polish`` (polishes of OSQP's set that finished).
    """

    def __init__(self, *, eps: float = 1e-4, osqp_max_iter: int = 400, osqp_max_vars: int = 600,
                 polish_iter: int = 6, warm_polish_iter: int = 12, banded: bool = True) -> None:
        self.eps = float(eps)
        self.osqp_max_iter = int(osqp_max_iter)
        self.osqp_max_vars = int(osqp_max_vars)
        self.polish_iter = int(polish_iter)
        self.warm_polish_iter = int(warm_polish_iter)
        self.banded = bool(banded)
        self.reset()

    def reset(self) -> None:
        """Forget every warm start, the OSQP set-ups and the counters."""
        self._epoch = 0
        self.generation = 0
        self._osqp = OsqpState()
        self._block_osqp: dict[int, OsqpState] = {}
        self._banded_set = None  # (key, row keys, KKTWorkingSet) of the last banded solve that converged
        self._kkt_solution = None  # (key, the working set's row keys, (x, lambda)) of the last polish
        self.total_active_set = 0
        self.total_osqp = 0
        self.total_polish = 0
        self.total_warm_polish = 0
        self.total_osqp_polish = 0

    @property
    def key(self) -> tuple[int, int]:
        """The warm-start key ``(epoch, generation)`` (module docstring)."""
        return self._epoch, self.generation

    def new_epoch(self) -> None:
        """P and q may change from here on (new durations): nothing kept applies."""
        self._epoch += 1

    def rows_changed(self, factor: BandedKKT | None = None) -> None:
        """Rows kept their keys but not their data: nothing kept by key applies (nor the columns
        ``factor`` keeps by key)."""
        self.generation += 1
        if factor is not None:
            factor.forget_columns()

    def osqp_for(self, block: int) -> OsqpState:
        """The OSQP state of a block the caller solves alone (kept across solves)."""
        return self._block_osqp.setdefault(block, OsqpState())

    # -- the warm starts
    def _kept_solution(self, qp, working: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """The kept polish's ``(x, lambda)`` where it is the KKT solution of ``qp`` on ``working``."""
        k = self._kkt_solution
        if k is None or k[0] != self.key:
            return None
        return k[2] if np.array_equal(k[1], qp.row_keys[working]) else None

    def _keep_solution(self, qp, working: np.ndarray | None, last: dict) -> None:
        """Keep a polish's final KKT solution (``last``: its ``x`` and ``lam``; empty when it
        failed or none ran: nothing is kept)."""
        self._kkt_solution = None if working is None or "x" not in last else (
            self.key, qp.row_keys[working], (last["x"], last["lam"]))

    def _kept_set(self, keys: np.ndarray, kkt: InterleavedKKT) -> KKTWorkingSet | None:
        """The last banded solve's working set moved onto these rows, or None (another key, or a
        row of the set gone)."""
        k = self._banded_set
        if k is None or k[0] != self.key or not keys.size:
            return None
        keys0, ws = k[1], k[2]
        sorter = np.argsort(keys, kind="stable")
        new = sorter[np.minimum(np.searchsorted(keys, keys0, sorter=sorter), keys.size - 1)]
        rows = np.where(keys[new] == keys0, new, -1)
        return ws if ws.rebind(kkt, rows) else None

    # -- the methods
    def _banded_solve(self, qp, factor: BandedKKT, W0: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, bool]:
        """Step 0: the dual active set on the banded KKT systems, from the kept working set where
        it is ``W0``'s, else from ``W0`` (None: none)."""
        pv = qp.p_values()
        entries = pv.get("band_entries")
        if entries is None:  # P's band entries, the same for every QP of the epoch
            entries = band_upper_entries(qp.P_band)
            pv["band_entries"] = entries
        G, spans = qp.g_csr()
        kkt = InterleavedKKT(qp.P_band, qp.P_full, G, band_entries=entries, row_spans=spans)
        W0 = np.zeros(qp.h.size, dtype=bool) if W0 is None else W0
        ws = self._kept_set(qp.row_keys, kkt)
        if ws is not None and not np.array_equal(np.sort(ws.active), np.flatnonzero(W0)):
            ws = None  # the warm start is not the last solve's set
        if ws is None:
            ws = KKTWorkingSet(kkt, np.flatnonzero(W0))
        x, W, ok, _ = dual_active_set_banded(kkt, qp.q, qp.h, W0, quad=factor.quad, ws=ws,
                                             max_iter=20 * qp.G.shape[0] + 100)
        self._banded_set = (self.key, qp.row_keys, ws) if ok else None
        return x, W, ok

    def _osqp_solve(self, qp, x0: np.ndarray, state: OsqpState | None):
        """OSQP on the QP shifted to ``x0``: in ``d = x - x0`` it is ``min 1/2 d^T P d`` s.t.
        ``G d <= h - G x0`` (``P x0 + q = 0``), data of the size of the correction, which OSQP's
        relative tolerances need. Set up once per sparsity pattern, then updated and warm-started
        (x and y of the last solve). ``(x, y)``, both None on failure."""
        st = self._osqp if state is None else state
        if isinstance(qp.P_full, np.ndarray):
            qp = qp.sparse()
        if st.workspace is None:
            st.workspace = OsqpWorkspace(eps_abs=self.eps, eps_rel=self.eps, polishing=False,
                                         max_iter=self.osqp_max_iter, scaling=10)
        warm = st.warm if st.warm is not None and st.warm[0].size == qp.q.size else None
        res = st.workspace.solve_data(qp.P, np.zeros(qp.q.size), qp.G, np.full(qp.h.size, -np.inf), qp.h - qp.G @ x0,
                                      warm_x=None if warm is None else warm[0] - x0,
                                      warm_y=None if warm is None else warm[1])
        self.total_osqp += 1
        if res.x is not None and not res.infeasible:
            x = res.x + x0
            st.warm = (x.copy(), res.y.copy())
            return x, res.y
        st.warm = None
        return None, None

    def active_set(self, P, q: np.ndarray, G, h: np.ndarray, W0: np.ndarray, *,
                   certify: bool = True) -> tuple[np.ndarray, np.ndarray, bool]:
        """The dual active-set method (Schur-complement form) on a small dense QP: ``(x, W, ok)``,
        not ok where it raised anything but infeasibility, which it raises (``certify``) or
        reports as not ok (``certify=False``: the caller's fallbacks certify it).

        Raises:
            InfeasibleError: (``certify``) no point satisfies every row.
        """
        try:
            x, W, ok, _ = dual_active_set(P, q, G, h, W0, max_iter=20 * h.size + 100)
        except InfeasibleError:
            if certify:
                raise
            x, W, ok = None, None, False
        except (QPError, np.linalg.LinAlgError):
            x, W, ok = None, None, False
        self.total_active_set += 1
        return x, W, ok

    def solve(self, qp, x0: np.ndarray, factor: BandedKKT | None, W0: np.ndarray | None, groups: np.ndarray, *,
              osqp: OsqpState | None = None, polish_first: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """The exact solution of ``qp`` where ``x0``, its minimum without inequalities, violates a
        row: ``(x, W)``, W the active rows.

        factor: a banded Cholesky factor of P (None: none); W0: the warm-start working set (None:
        none); groups: (m,) a group label per row (the faces of one polyhedron: at most one joins a
        polish's set per correction); osqp: the OSQP state to use (None: the workspace's own);
        polish_first: False skips steps 0 and 1 (a block whose warm method did not finish).

        Raises:
            InfeasibleError: no point satisfies every row.
            NotConvergedError: the dual active-set method reached its step limit.
        """
        dense = isinstance(qp.P_full, np.ndarray)
        big = qp.q.size > self.osqp_max_vars
        if not dense and self.banded and factor is not None and factor.ok and polish_first:
            try:
                x, W, ok = self._banded_solve(qp, factor, W0)
            except InfeasibleError:  # certified again below by the Schur-complement form (steps 1-3)
                ok, self._banded_set = False, None
            self.total_active_set += 1
            if ok:
                return x, W
        last: dict = {}  # a dense polish's final KKT solution, kept for the next one
        if W0 is not None and polish_first:
            x, W, ok = polish_active_set(qp.P_full, qp.q, qp.G, qp.h, W0, groups=groups, factor=factor, keys=qp.row_keys,
                                         max_iter=2 if big else self.warm_polish_iter, factor_large=self.banded,
                                         start=self._kept_solution(qp, W0) if dense else None,
                                         last=last if dense else None)
            self.total_polish += 1
            self._keep_solution(qp, W if ok else None, last)
            if ok:
                self.total_warm_polish += 1
                return x, W
        xo = None
        if dense:
            # a small dense problem: the dual active-set method (exact, finite, no set-up) finds
            # the active set where OSQP would guess it (an OSQP set-up per new problem cost more
            # than the whole solve), and the same polish finishes on it
            xd, Wd, okd = self.active_set(qp.P_full, qp.q, qp.G, qp.h,
                                          W0 if W0 is not None else np.zeros(qp.h.size, dtype=bool))
            if okd:
                x, W, ok = polish_active_set(qp.P_full, qp.q, qp.G, qp.h, Wd, groups=groups, max_iter=self.polish_iter,
                                             factor=factor, keys=qp.row_keys, last=last)
                self.total_polish += 1
                self._keep_solution(qp, W if ok else None, last)
                return (x, W) if ok else (xd, Wd)
        if not big:
            xo, yo = self._osqp_solve(qp, x0, osqp)
        if xo is not None:
            ymax = float(np.max(yo)) if yo.size else 0.0
            guess = yo > 1e-6 * max(ymax, 1e-12)
            x, W, ok = polish_active_set(qp.P_full, qp.q, qp.G, qp.h, guess, groups=groups, max_iter=self.polish_iter,
                                         factor=factor, keys=qp.row_keys)
            self.total_polish += 1
            if ok:
                self.total_osqp_polish += 1
                return x, W
        if W0 is not None:
            guess = W0  # a dual-feasible start from it is cheaper
        elif xo is None:
            guess = np.zeros(qp.row_keys.size, dtype=bool)
        small = qp.q.size <= DENSE_KKT_MAX  # dense factorisations: less overhead
        x, W, ok, _ = dual_active_set(qp.P_full.toarray() if small and not dense else qp.P_full, qp.q,
                                      qp.G.toarray() if small and not dense else qp.G, qp.h, guess,
                                      psolve=factor.psolve if big and self.banded and factor is not None
                                      and factor.ok else None,
                                      max_iter=20 * qp.G.shape[0] + 100)
        self.total_active_set += 1
        if not ok:
            raise NotConvergedError("the active-set method did not converge")
        return x, W
