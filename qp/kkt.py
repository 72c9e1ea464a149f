"""Direct KKT solves on a working set, dense, sparse or through a banded Cholesky factor of P.

For ``min 1/2 x^T P x + q^T x`` with the rows ``W`` of ``G x <= h`` held as equalities, the KKT
system ``[[P, G_W^T], [G_W, -delta I]] [x; lambda] = [-q; h_W]`` is solved directly (a small
``delta`` keeps it nonsingular when rows of W are dependent, and iterative refinement against the
unregularised system removes its error). :func:`polish_active_set` corrects a guessed working set
with such solves until the KKT conditions hold (a primal active-set polish); with a block-banded
P (the min-jerk QP (1) in knot-major order) :class:`BandedKKT` factorises P once and solves every
working set through the small Schur complement ``G_W P^-1 G_W^T``.
"""
from __future__ import annotations

import numpy as np
from .lazy import lazy_module
sp = lazy_module("scipy.sparse")
spla = lazy_module("scipy.sparse.linalg")

from .errors import SolverError
from .lapack import GETRF, GETRS, PBTRF, PBTRS, TBSV
from .problem import QuadraticProgram, Solution

__all__ = ["BANDED_KKT_MIN", "DENSE_KKT_MAX", "BandedKKT", "bandwidth", "kkt_on_active_set", "polish_active_set",
           "solve_kkt"]

DENSE_KKT_MAX = 400  # KKT systems up to this size are factorised densely (less overhead)
BANDED_KKT_MIN = 60  # a polish with at least this many variables and a narrow band of P: Schur complement


def _dense_kkt(P, q, Gw, hw, n, w, delta, refine):
    K0 = np.zeros((n + w, n + w))
    K0[:n, :n] = P if isinstance(P, np.ndarray) else P.toarray()
    if w:
        Gwd = Gw if isinstance(Gw, np.ndarray) else Gw.toarray()
        K0[n:, :n] = Gwd
        K0[:n, n:] = Gwd.T
    K = K0.copy()
    K[np.arange(n, n + w), np.arange(n, n + w)] = -delta
    lu, piv, info = GETRF(K, overwrite_a=1)  # LAPACK getrf/getrs, as lu_factor/lu_solve call them
    if info < 0:
        return None
    rhs = np.concatenate([-q, hw])
    z, info = GETRS(lu, piv, rhs, trans=0, overwrite_b=0)
    tiny = 1e-13 * (1.0 + float(np.abs(rhs).max()))
    for _ in range(refine if w else 0):
        r = rhs - K0 @ z
        if float(np.abs(r).max()) <= tiny:
            break
        z = z + GETRS(lu, piv, r, trans=0, overwrite_b=1)[0]
    return z


def kkt_on_active_set(P, q: np.ndarray, G, h: np.ndarray, idx: np.ndarray,
                      *, delta: float = 1e-10, refine: int = 3) -> tuple[np.ndarray, np.ndarray] | None:
    """min 1/2 x^T P x + q^T x s.t. G_W x = h_W: one direct solve of the KKT system.

    Factorised by SuperLU, or by a dense LU when small (at most ``DENSE_KKT_MAX`` rows, or a
    dense P).

    Args:
        P: (n, n) Hessian, dense or sparse.
        q: (n,) linear cost.
        G: (m, n) rows (dense or sparse, row-indexable).
        h: (m,) right-hand sides.
        idx: indices of the rows W held as equalities.
        delta: regularisation of the multiplier block.
        refine: iterative refinement steps against the unregularised system.

    Returns:
        ``(x, multipliers)``, or None when the factorisation fails.
    """
    n = P.shape[0]
    w = idx.size
    Gw = G[idx]
    if isinstance(P, np.ndarray) or n + w <= DENSE_KKT_MAX:  # small (a block between stops, a window)
        z = _dense_kkt(P, q, Gw, h[idx], n, w, delta, refine)
    else:
        rhs = np.concatenate([-q, h[idx]])
        K0 = sp.bmat([[P, Gw.T], [Gw, None]], format="csc") if w else sp.csc_matrix(P)
        K = (K0 - sp.diags(np.concatenate([np.zeros(n), np.full(w, delta)]), format="csc")) if w else K0
        try:
            lu = spla.splu(K)
        except RuntimeError:
            return None
        z = lu.solve(rhs)
        for _ in range(refine if w else 0):
            z = z + lu.solve(rhs - K0 @ z)
    if z is None or not np.all(np.isfinite(z)):
        return None
    return z[:n], z[n:]


class BandedKKT:
    """KKT solves on working sets through the banded Cholesky factor of P (factorised once).

    For ``[[P, G_W^T], [G_W, -delta I]]`` with P banded: ``Z = P^-1 G_W^T`` by banded solves, the
    small Schur complement ``G_W Z + delta I`` by a dense LU, and the same iterative refinement as
    :func:`kkt_on_active_set`, so the result is the same KKT solution to rounding, at
    O(n bw^2 + n bw w + w^3) instead of O((n + w)^3).

    Args:
        P: (n, n) dense symmetric positive-definite Hessian.
        bw: its upper bandwidth (:func:`bandwidth`).
    """

    def __init__(self, P: np.ndarray, bw: int) -> None:
        n = P.shape[0]
        ab = np.zeros((bw + 1, n))
        for d in range(bw + 1):
            ab[bw - d, d:] = np.diagonal(P, d)
        self.cf, info = PBTRF(ab, lower=0, overwrite_ab=1)
        self.ok = info == 0
        self.P = P
        self.forget_columns()

    def forget_columns(self) -> None:
        """Drop the kept columns P^-1 g_i (rows whose data changed under the same key)."""
        self._zcache: dict[int, int] = {}
        self._zcols = np.zeros((self.cf.shape[1], 64))

    @classmethod
    def from_band(cls, band: np.ndarray, P) -> "BandedKKT":
        """From the upper band storage of P (as ``scipy.linalg.solveh_banded`` reads it); P (dense
        or sparse) for the refinement."""
        self = cls.__new__(cls)
        self.cf, info = PBTRF(band, lower=0, overwrite_ab=0)
        self.ok = info == 0
        self.P = P
        self.forget_columns()
        return self

    def psolve(self, b: np.ndarray) -> np.ndarray:
        """P^-1 b for a (n,) or (n, k) b."""
        if b.ndim == 1:
            return PBTRS(self.cf, b[:, None], lower=0)[0][:, 0]
        return PBTRS(self.cf, b, lower=0)[0]

    def quad(self, b: np.ndarray) -> float:
        """b^T P^-1 b for a (n,) b: ``|U^-T b|^2`` with ``P = U^T U`` (one banded triangular
        solve, half of :meth:`psolve`)."""
        y = TBSV(self.cf.shape[0] - 1, self.cf, b, lower=0, trans=1)
        return float(y @ y)

    def _columns(self, Gw: np.ndarray, keys: np.ndarray | None) -> np.ndarray:
        """Z = P^-1 G_W^T, the columns of rows with a known key taken from the cache."""
        dense = (lambda A: A if isinstance(A, np.ndarray) else A.toarray())
        if keys is None:
            return self.psolve(np.ascontiguousarray(dense(Gw).T))
        cache = self._zcache
        kl = keys.tolist()
        new = [j for j, k in enumerate(kl) if k not in cache]
        if new:
            Zn = self.psolve(np.ascontiguousarray(dense(Gw[new]).T))
            c0 = len(cache)
            if c0 + len(new) > self._zcols.shape[1]:
                grown = np.zeros((Zn.shape[0], 2 * (c0 + len(new))))
                grown[:, :c0] = self._zcols[:, :c0]
                self._zcols = grown
            self._zcols[:, c0 : c0 + len(new)] = Zn
            for c_, j in enumerate(new):
                cache[kl[j]] = c0 + c_
        return self._zcols[:, [cache[k] for k in kl]]

    def solve(self, q: np.ndarray, G: np.ndarray, h: np.ndarray, idx: np.ndarray, *, delta: float = 1e-10,
              refine: int = 3, keys: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray] | None:
        """KKT solve on the rows ``idx`` of ``G`` (dense, or sparse CSR): ``(x, multipliers)`` or None.

        keys: stable keys of those rows (a row's data must not change while its key is the same):
        the columns P^-1 g_i are then kept across calls, and only new rows cost a banded solve.
        """
        n = q.size
        w = idx.size
        r1, r2 = -q, h[idx]
        if w == 0:
            x = self.psolve(r1)
            return (x, np.zeros(0)) if np.all(np.isfinite(x)) else None
        Gw = G[idx]  # for a sparse G, sparse rows: the products with them cost O(nnz w), not O(n w^2)
        Z = self._columns(Gw, keys)
        Sm = np.asarray(Gw @ Z)
        Sm[np.arange(w), np.arange(w)] += delta
        lu, piv, info = GETRF(Sm, overwrite_a=1)
        if info < 0:
            return None

        def msolve(b1, b2):
            y = self.psolve(b1)
            lam = GETRS(lu, piv, Gw @ y - b2, trans=0, overwrite_b=1)[0]
            return y - Z @ lam, lam

        x, lam = msolve(r1, r2)
        tiny = 1e-13 * (1.0 + max(float(np.abs(r1).max()) if n else 0.0, float(np.abs(r2).max())))
        for _ in range(refine):
            e1 = r1 - self.P @ x - Gw.T @ lam
            e2 = r2 - Gw @ x
            if max(float(np.abs(e1).max()), float(np.abs(e2).max())) <= tiny:
                break
            dx, dl = msolve(e1, e2)
            x, lam = x + dx, lam + dl
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(lam))):
            return None
        return x, lam


def bandwidth(P) -> int:
    """Upper bandwidth of a square sparse (CSC) or dense matrix."""
    if isinstance(P, np.ndarray):
        r, c = np.nonzero(P)
    else:
        Pc = sp.csc_matrix(P)
        r = Pc.indices
        c = np.repeat(np.arange(Pc.shape[1]), np.diff(Pc.indptr))
    return int(np.max(np.abs(c - r))) if r.size else 0


def _polish_factor(P, G, factor: BandedKKT | None, factor_large: bool = False):
    """(P, G, banded factor or None) in the forms the polish solves with."""
    small = P.shape[0] + G.shape[0] <= 2 * DENSE_KKT_MAX
    if factor is not None and factor.ok and small:
        return P, (G if isinstance(G, np.ndarray) else G.toarray()), factor
    if not small:
        return P, sp.csr_matrix(G), (factor if factor_large and factor is not None and factor.ok else None)
    banded = None
    if P.shape[0] >= BANDED_KKT_MIN:
        bw = bandwidth(P)
        if 4 * bw <= P.shape[0]:
            banded = bw
    P = P if isinstance(P, np.ndarray) else P.toarray()
    G = G if isinstance(G, np.ndarray) else G.toarray()
    if banded is not None:
        banded = BandedKKT(P, banded)
        if not banded.ok:
            banded = None
    return P, G, banded


def polish_active_set(P, q: np.ndarray, G, h: np.ndarray, working: np.ndarray,
                      *, groups: np.ndarray | None = None, max_iter: int = 8,
                      tol: float = 1e-9, factor: BandedKKT | None = None,
                      keys: np.ndarray | None = None, factor_large: bool = False,
                      start: tuple[np.ndarray, np.ndarray] | None = None,
                      last: dict | None = None) -> tuple[np.ndarray, np.ndarray, bool]:
    """Exact solution of ``min 1/2 x^T P x + q^T x s.t. G x <= h`` from a guessed working set.

    Solves the KKT system on the working set W (:func:`kkt_on_active_set`); the result is
    optimal when every row holds (``G x <= h + tol (1 + |h|)``) and every multiplier is
    non-negative (``>= -tol max(1, |lambda|)``). Otherwise the row with the most negative
    multiplier leaves W, or, with none negative, the most violated row of each violated group
    joins it, and the KKT system is solved again, at most ``max_iter`` times.

    Args:
        P, q, G, h: the QP (P positive definite).
        working: (m,) bool, the guessed active rows.
        groups: (m,) a group label per row (rows of a group are faces of one polyhedron: at most
            one of them joins W per correction); None: every row its own group.
        max_iter: KKT solves at most.
        tol: feasibility and multiplier-sign tolerance.
        factor: a banded factorisation of P (:meth:`BandedKKT.from_band`) the caller keeps.
        keys: stable keys of the rows, with which ``factor`` keeps P^-1 g_i across polishes.
        factor_large: use ``factor`` also for a large problem (G kept sparse; only the working
            rows made dense), instead of a sparse LU of each KKT system.
        start: ``(x, lambda)``, the KKT solution on ``working`` of this very system (the same P,
            q and rows of W, bit for bit: a later round of QP (1) with rows added), used for
            the first solve instead of solving it again.
        last: a dict that receives ``x`` and ``lam``, the KKT solution on the returned working
            set, when the polish succeeds.

    Returns:
        ``(x, working, ok)``; not ok: the caller falls back to an exact method
        (:func:`longtake.qp.dual_active_set.dual_active_set`).
    """
    P, Gd, banded = _polish_factor(P, G, factor, factor_large)
    W = np.asarray(working, dtype=bool).copy()
    g = np.arange(h.size) if groups is None else np.asarray(groups)
    x = None
    htol = tol * (1.0 + np.abs(h))
    dense = banded is None and isinstance(P, np.ndarray) and isinstance(Gd, np.ndarray)
    kkt = _DenseKKT(P, q, Gd, h) if dense else None
    for _ in range(max_iter):
        idx = W.nonzero()[0]
        res, start = start, None  # the first working set's solution where the caller has it
        if res is None and banded is not None:
            res = banded.solve(q, Gd, h, idx, keys=None if keys is None or banded is not factor else keys[idx])
        if res is None and dense:  # kkt_on_active_set's dense branch, without its dispatch
            res = kkt.solve(idx)
        elif res is None:
            res = kkt_on_active_set(P, q, Gd, h, idx)
        if res is None:
            break
        x, lam = res
        r = Gd @ x - h
        viol = r > htol
        any_neg = False
        if lam.size:
            # a multiplier below -tol max(1, max |lambda|): the smallest one is (two reductions)
            lo, hi = float(lam.min()), float(lam.max())
            any_neg = lo < -tol * max(1.0, -lo, hi)
        if not any_neg and not viol.any():
            if last is not None:
                last.update(x=x, lam=lam)
            return x, W, True
        if any_neg:
            # drop the most negative multiplier only (dropping several at once, next to
            # dependent rows such as the faces at a polyhedron's vertex, makes the set cycle)
            W[idx[int(lam.argmin())]] = False
        else:
            # the most violated row of each violated group joins
            vi = viol.nonzero()[0]
            order = vi[(-r[vi]).argsort(kind="stable")]
            seen = set()
            for j, gj in zip(order.tolist(), g[order].tolist()):
                if gj not in seen:
                    seen.add(gj)
                    W[j] = True
    return (np.zeros(P.shape[0]) if x is None else x), W, False


class _DenseKKT:
    """:func:`_dense_kkt` for the working sets of one dense QP: the KKT matrix of every row is
    laid out once and each working set's system taken from it (the same numbers, the same steps)."""

    def __init__(self, P: np.ndarray, q: np.ndarray, G: np.ndarray, h: np.ndarray) -> None:
        n, m = P.shape[0], h.size
        K = np.zeros((n + m, n + m))
        K[:n, :n] = P
        K[n:, :n] = G
        K[:n, n:] = G.T
        self.K, self.n = K, n
        self.rhs = np.concatenate([-q, h])
        self.top = np.arange(n)

    def solve(self, idx: np.ndarray, delta: float = 1e-10, refine: int = 3) -> tuple[np.ndarray, np.ndarray] | None:
        n, w = self.n, idx.size
        sel = np.concatenate([self.top, n + idx])
        K0 = self.K.take(sel, 0).take(sel, 1)  # K[sel][:, sel] (a third of the fancy index's time)
        K = K0.copy()
        N = n + w
        if w:
            K.flat[n * (N + 1) :: N + 1] = -delta
        lu, piv, info = GETRF(K, overwrite_a=1)
        if info < 0:
            return None
        rhs = self.rhs[sel]
        z, info = GETRS(lu, piv, rhs, trans=0, overwrite_b=0)
        tiny = 1e-13 * (1.0 + float(abs(rhs).max()))
        for _ in range(refine if w else 0):
            r = rhs - K0 @ z
            if float(abs(r).max()) <= tiny:
                break
            z = z + GETRS(lu, piv, r, trans=0, overwrite_b=1)[0]
        if not np.isfinite(z).all():
            return None
        return z[:n], z[n:]


def solve_kkt(problem: QuadraticProgram, working: np.ndarray | None = None, *, max_iter: int = 50,
              tol: float = 1e-9) -> Solution:
    """Solve a :class:`QuadraticProgram` (P positive definite) by direct KKT solves.

    The equalities ``A x = b`` are always held; the inequality rows start from ``working``
    (default: none) and are corrected by :func:`polish_active_set`. With no inequalities this is
    one direct solve (the banded one for a long banded P).

    Raises:
        SolverError: the working-set corrections did not reach the optimum in ``max_iter``
            solves, or the KKT system is singular.
    """
    m, p = problem.n_ineq, problem.n_eq
    stack = sp.vstack if sp.issparse(problem.G) or sp.issparse(problem.A) else np.vstack
    G = stack([problem.A, -problem.A, problem.G]) if p else problem.G
    G = sp.csr_matrix(G) if sp.issparse(G) else G
    h = np.concatenate([problem.b, -problem.b, problem.h]) if p else np.asarray(problem.h)
    W = np.zeros(2 * p + m, dtype=bool)
    W[:p] = True
    if working is not None:
        W[2 * p:] = np.asarray(working, dtype=bool)
    # an equality row is held by its first copy only; the second copy can only join W as the
    # most violated row, which the first copy's equality prevents
    x, W, ok = polish_active_set(problem.P, problem.q, G, h, W, max_iter=max_iter, tol=tol)
    if not ok:
        raise SolverError(f"KKT polish: no optimal working set in {max_iter} solves")
    lam = kkt_on_active_set(problem.P, problem.q, G, h, np.flatnonzero(W))
    full = np.zeros(2 * p + m)
    if lam is not None:
        full[np.flatnonzero(W)] = lam[1]
    return Solution(x, full[2 * p:], full[:p] - full[p:2 * p], W[2 * p:], int(W.sum()), "kkt")
