"""The dual active-set method of Goldfarb and Idnani (1983) for strictly convex QPs.

``min 1/2 x^T P x + q^T x  s.t.  G x <= h`` with P positive definite: from a dual-feasible start
(the unconstrained minimum, or the minimum on a warm-start working set with every negative
multiplier dropped), the most violated row is added, primal and dual variables moving along the
KKT directions with partial steps that drop a row whose multiplier reaches zero. Finite (no
cycling), exact, and it certifies infeasibility. P is factorised once (dense Cholesky, or sparse
LU); the KKT systems of the working set W go through the Schur complement ``G_W P^-1 G_W^T``,
whose Cholesky factor grows by one row per added constraint.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
from .lazy import lazy_module
sp = lazy_module("scipy.sparse")
spla = lazy_module("scipy.sparse.linalg")

from .errors import InfeasibleError, SolverError
from .interleaved_kkt import InterleavedKKT, KKTWorkingSet
from .lapack import cho_factor, cho_solve, tri_lower_solve
from .problem import QuadraticProgram, Solution

__all__ = ["dual_active_set", "dual_active_set_banded", "solve_dual_active_set"]


class _WorkingSet:
    """Rows G_W, columns P^-1 G_W^T and the Cholesky factor of S = G_W P^-1 G_W^T of a working set.

    Preallocated buffers; a row is added with a rank-one extension of the factor (O(w^2)) and
    deleted by moving the last row into its place and refactoring (O(w^3) / 3).
    """

    def __init__(self, n: int) -> None:
        self.n = n
        self.cap = 16
        self.w = 0
        self.active: list[int] = []
        self._Aw = np.zeros((self.cap, n))
        self._Zw = np.zeros((n, self.cap))
        self._S = np.zeros((self.cap, self.cap))
        self._L = None

    @property
    def Aw(self):
        return self._Aw[: self.w]

    @property
    def Zw(self):
        return self._Zw[:, : self.w]

    def _grow(self, need: int) -> None:
        if need <= self.cap:
            return
        cap = max(need, 2 * self.cap)
        Aw, Zw, S = np.zeros((cap, self.n)), np.zeros((self.n, cap)), np.zeros((cap, cap))
        Aw[: self.w], Zw[:, : self.w], S[: self.w, : self.w] = self.Aw, self.Zw, self._S[: self.w, : self.w]
        self._Aw, self._Zw, self._S, self.cap = Aw, Zw, S, cap

    def factor(self) -> None:
        """Refactor S (after several drops with ``refactor=False``)."""
        w = self.w
        try:
            self._L = cho_factor(self._S[:w, :w]) if w else np.zeros((0, 0))
        except np.linalg.LinAlgError:
            self._L = None  # dependent rows (warm start): least squares until the next change

    def reset(self, active, Aw, Zw, S=None) -> None:
        """Start from the rows ``active`` (Aw dense, Zw = P^-1 Aw^T; S = Aw Zw when the caller
        has it cheaper, from sparse rows)."""
        self.w = 0
        self._grow(len(active))
        self.w = len(active)
        self.active = [int(j) for j in active]
        self._Aw[: self.w], self._Zw[:, : self.w] = Aw, Zw
        self._S[: self.w, : self.w] = Aw @ Zw if S is None else S
        self.factor()

    def solve(self, b: np.ndarray) -> np.ndarray:
        if self._L is None:
            return np.linalg.lstsq(self._S[: self.w, : self.w], b, rcond=None)[0]
        return cho_solve(self._L, b) if self.w else np.zeros(0)

    def add(self, j: int, aj: np.ndarray, zj: np.ndarray) -> None:
        w = self.w
        self._grow(w + 1)
        c = self.Aw @ zj
        d = float(aj @ zj)
        self._Aw[w], self._Zw[:, w] = aj, zj
        self._S[:w, w] = c
        self._S[w, :w] = c
        self._S[w, w] = d
        self.w = w + 1
        self.active.append(int(j))
        if self._L is not None:
            l = tri_lower_solve(self._L, c) if w else np.zeros(0)
            d2 = d - float(l @ l)
            if d2 > 1e-14 * max(d, 1e-300):
                L = np.zeros((w + 1, w + 1))
                L[:w, :w] = self._L
                L[w, :w] = l
                L[w, w] = np.sqrt(d2)
                self._L = L
                return
        self.factor()

    def drop(self, k: int, *, refactor: bool = True) -> None:
        """Remove row k (the last row takes its place); refactor=False leaves the factor stale
        (the caller refactors once after several drops)."""
        last = self.w - 1
        if k != last:
            self._Aw[k] = self._Aw[last]
            self._Zw[:, k] = self._Zw[:, last]
            self._S[k, :] = self._S[last, :]
            self._S[:, k] = self._S[:, last]
            self._S[k, k] = self._S[last, last]
            self.active[k] = self.active[last]
        self.active.pop()
        self.w = last
        if refactor:
            self.factor()


def _operators(P, G, psolve=None):
    """(P^-1 b, row j of G, G x, rows of G) for a dense or sparse P and G (psolve: P^-1 b given)."""
    if psolve is not None:
        if isinstance(G, np.ndarray):
            return psolve, (lambda j: G[j]), (lambda x: G @ x), (lambda idx: G[idx])
        Gc = sp.csr_matrix(G)
        return psolve, (lambda j: Gc[j].toarray().ravel()), (lambda x: Gc @ x), (lambda idx: Gc[idx].toarray())
    if isinstance(P, np.ndarray):
        cf = cho_factor(P)
        Gr = G if isinstance(G, np.ndarray) else G.toarray()
        return (lambda b: cho_solve(cf, b)), (lambda j: Gr[j]), (lambda x: Gr @ x), (lambda idx: Gr[idx])
    lu = spla.splu(sp.csc_matrix(P))
    Gc = sp.csr_matrix(G)
    return lu.solve, (lambda j: Gc[j].toarray().ravel()), (lambda x: Gc @ x), (lambda idx: Gc[idx].toarray())


def _dual_feasible_start(ws: _WorkingSet, x0: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """The minimum on the warm-start set, its negative multipliers dropped: (x, lambda, solves).

    A warm-start set of dependent rows (S singular) has no such minimum in general (its
    equalities may contradict each other: least squares gave a point off them, which the method
    then returned as converged while violating a row of the set); the start is then the empty
    set, the unconstrained minimum, from which the method is exact."""
    steps = 0
    while True:
        steps += 1
        if ws.w and ws._L is None:
            ws.reset([], np.zeros((0, ws.n)), np.zeros((ws.n, 0)))
        if ws.w:
            lam = ws.solve(ws.Aw @ x0 - h[ws.active])
            x = x0 - ws.Zw @ lam
        else:
            lam, x = np.zeros(0), x0.copy()
        if not ws.w or np.min(lam) >= 0.0:
            return x, np.maximum(lam, 0.0), steps
        for k in sorted(np.flatnonzero(lam < 0.0), reverse=True):  # any dual-feasible start will do
            ws.drop(int(k), refactor=False)
        ws.factor()  # once for all the rows dropped


def dual_active_set(P, q: np.ndarray, G, h: np.ndarray, working: np.ndarray, *, max_iter: int = 0,
                    tol: float = 1e-9, psolve=None) -> tuple[np.ndarray, np.ndarray, bool, int]:
    """Exact solution of ``min 1/2 x^T P x + q^T x s.t. G x <= h`` (P positive definite).

    Args:
        P: (n, n) Hessian, dense (Cholesky) or sparse (LU).
        q: (n,) linear cost.
        G: (m, n) inequality rows, dense or sparse.
        h: (m,) their bounds.
        working: (m,) bool, a warm-start working set (the previous solve's active rows).
        max_iter: step limit (0: ``10 m + 50``).
        tol: a row holds within ``tol (1 + |h|)``.
        psolve: ``b -> P^-1 b`` for (n,) and (n, k) b from a factor of P the caller keeps (a
            banded Cholesky factor, :class:`~longtake.qp.kkt.BandedKKT`), instead of factorising P.

    Returns:
        ``(x, working, converged, steps)``; converged means every row holds with non-negative
        multipliers, i.e. optimal.

    Raises:
        InfeasibleError: no point satisfies every row.
    """
    n = P.shape[0]
    m = G.shape[0]
    psolve, row, Gmul, rows = _operators(P, G, psolve)
    limit = max_iter if max_iter > 0 else 10 * m + 50
    x0 = psolve(-q)
    active = [int(j) for j in np.flatnonzero(np.asarray(working, dtype=bool))]
    ws = _WorkingSet(n)
    if active:
        Gw0 = rows(active)
        Z0 = psolve(np.ascontiguousarray(Gw0.T)).reshape(n, len(active))
        # G_W P^-1 G_W^T from the sparse rows of a sparse G: O(nnz w) instead of O(n w^2)
        ws.reset(active, Gw0, Z0, None if isinstance(G, np.ndarray) else np.asarray(sp.csr_matrix(G)[active] @ Z0))
    x, lam, steps = _dual_feasible_start(ws, x0, h)
    active = ws.active
    while steps < limit:
        slack = h - Gmul(x)
        if active:
            slack[np.asarray(active)] = np.inf
        p = int(np.argmin(slack)) if m else 0
        if m == 0 or slack[p] >= -tol * (1.0 + abs(h[p])):
            W = np.zeros(m, dtype=bool)
            W[np.asarray(active, dtype=int)] = True
            return x, W, True, steps
        ap = row(p)
        zp = psolve(ap)
        lam_p = 0.0
        while steps < limit:
            steps += 1
            if active:
                rr = ws.solve(ws.Aw @ zp)
                z = -zp + ws.Zw @ rr
            else:
                rr = np.zeros(0)
                z = -zp
            zn = -float(ap @ z)
            t2 = -float(h[p] - ap @ x) / zn if zn > 1e-10 * float(ap @ zp) else np.inf
            t1, k = np.inf, -1
            if active:
                pos = rr > 1e-12 * max(1.0, float(np.max(np.abs(rr))))
                if np.any(pos):
                    ratios = np.where(pos, lam / np.where(pos, rr, 1.0), np.inf)
                    k = int(np.argmin(ratios))
                    t1 = float(ratios[k])
            if not np.isfinite(t1) and not np.isfinite(t2):
                raise InfeasibleError(f"the QP is infeasible: row {p} cannot hold with the rows of the working set",
                                      row=p, rows=tuple(active))
            t = min(t1, t2)
            if np.isfinite(t2):
                x = x + t * z
            if active:
                lam = lam - t * rr
            lam_p += t
            if t2 <= t1:
                ws.add(p, ap, zp)
                lam = np.append(np.maximum(lam, 0.0), lam_p)
                break
            ws.drop(k)
            lam[k] = lam[-1]  # the working set deletes by moving its last row into k
            lam = np.maximum(lam[:-1], 0.0)
    W = np.zeros(m, dtype=bool)
    W[np.asarray(active, dtype=int)] = True
    return x, W, False, steps


def dual_active_set_banded(kkt: InterleavedKKT, q: np.ndarray, h: np.ndarray, working: np.ndarray, *,
                           quad, max_iter: int = 0, tol: float = 1e-9, kmax: int = 32,
                           ws: KKTWorkingSet | None = None) -> tuple[np.ndarray, np.ndarray, bool, int]:
    """:func:`dual_active_set` with its KKT systems solved in knot order (:mod:`.interleaved_kkt`).

    The same method, the same steps and tests: the minimum on the warm-start set with its
    negative multipliers dropped, then the most violated row added, with partial steps that drop
    the row whose multiplier reaches zero. Each step's directions (``z = -P^-1 a_p + Z_W r``,
    ``r = S^-1 G_W P^-1 a_p``) are one solve of the KKT system ``[[P, G_W^T], [G_W, 0]] [z; -r]
    = [-a_p; 0]`` through the banded LU of the interleaved KKT matrix (updated by one bordered
    column per row added or dropped), so nothing of order n w (the columns ``P^-1 G_W^T``) or w^3
    is formed; the result is the minimum on the final working set, solved and refined again.

    Args:
        kkt: the QP's P (banded) and G (local rows).
        q: (n,) linear cost.  h: (m,) bounds.  working: (m,) bool, the warm-start working set.
        quad: ``b -> b^T P^-1 b`` (:meth:`~.kkt.BandedKKT.quad` of a banded Cholesky factor of P
            the caller keeps), the scale of the dependence test ``a_p^T z`` against
            ``a_p^T P^-1 a_p``, as :func:`dual_active_set` makes it.
        max_iter: step limit (0: ``10 m + 50``).  tol: a row holds within ``tol (1 + |h|)``.
        kmax: changes of the working set before it is factorised anew.
        ws: the warm start as a working set on ``kkt`` with its factor (``working`` is then not
            read; the last solve's, :meth:`~.interleaved_kkt.KKTWorkingSet.rebind`-ed onto the
            next round's rows): it ends as the final working set, for the next call.

    Returns:
        ``(x, working, converged, steps)``; converged: x is certified optimal (the KKT residual
        on the final set at rounding level, every row within ``tol``, every multiplier >= -1e-7
        of the largest); not converged also where a KKT system was singular or that
        certificate fails (dependent warm-start rows): the caller then falls back to
        :func:`dual_active_set`.

    Raises:
        InfeasibleError: no point satisfies every row.
    """
    n, m = kkt.n, h.size
    limit = max_iter if max_iter > 0 else 10 * m + 50
    if ws is None:
        ws = KKTWorkingSet(kkt, np.flatnonzero(np.asarray(working, dtype=bool)), kmax=kmax)
    fail = (np.zeros(n), np.asarray(working, dtype=bool), False, 0)
    steps = 0
    while True:  # the minimum on the warm-start set, its negative multipliers dropped
        steps += 1
        if not ws.ok:
            return fail
        x, lam = ws.solve(-q, h[ws.active])
        if not (np.isfinite(x).all() and np.isfinite(lam).all()):
            return fail
        if not ws.w or np.min(lam) >= 0.0:
            lam = np.maximum(lam, 0.0)
            break
        neg = np.flatnonzero(lam < 0.0)
        if neg.size > kmax // 2:  # factorised anew: the drops' bordered columns would be discarded
            ws.drop_and_refactor(neg[::-1].tolist())
        else:
            for k in neg[::-1].tolist():
                ws.drop(k)
    e = np.zeros(n)
    while steps < limit:
        slack = h - kkt.gx(x)
        active = ws.active
        if active:
            slack[np.asarray(active)] = np.inf
        p = int(slack.argmin()) if m else 0
        if m == 0 or slack[p] >= -tol * (1.0 + abs(h[p])):
            # the minimum on the final set, solved and refined; returned as converged only with
            # its certificate: the KKT residual at rounding level, every row held, every
            # multiplier non-negative (a working set made singular by rounding fails here)
            x, lam, ok = ws.solve_refined(-q, h[ws.active])
            ok = ok and bool(np.all(kkt.gx(x) - h <= tol * (1.0 + np.abs(h)))) and (
                not lam.size or float(lam.min()) >= -1e-7 * max(1.0, float(np.abs(lam).max())))
            W = np.zeros(m, dtype=bool)
            W[np.asarray(ws.active, dtype=int)] = True
            return x, W, ok, steps
        cols, vals = kkt.row(p)
        e[cols] = vals
        apzp = quad(e)
        e[cols] = 0.0
        lam_p = 0.0
        while steps < limit:
            steps += 1
            if not ws.ok:  # a refactorisation of the set met a singular KKT matrix
                return fail
            z, rneg = ws.solve_row(p)
            rr = -rneg
            zn = -float(z[cols] @ vals)
            t2 = -float(h[p] - x[cols] @ vals) / zn if zn > 1e-10 * apzp else np.inf
            t1, k = np.inf, -1
            if ws.w:  # (array methods and math on scalars: the numbers of np.max, np.any, np.argmin, np.isfinite)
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
                ws.add(p)
                lam = np.append(np.maximum(lam, 0.0), lam_p)
                break
            ws.drop(k)
            lam[k] = lam[-1]  # the working set deletes by moving its last row into k
            lam = np.maximum(lam[:-1], 0.0)
        if not ws.ok:
            return fail
    W = np.zeros(m, dtype=bool)
    W[np.asarray(ws.active, dtype=int)] = True
    return x, W, False, steps


def solve_dual_active_set(problem: QuadraticProgram, working: np.ndarray | None = None, *, max_iter: int = 0,
                          tol: float = 1e-9) -> Solution:
    """Solve a :class:`QuadraticProgram` with a positive-definite P by :func:`dual_active_set`.

    The equalities ``A x = b`` are eliminated first (``x = x_p + N y`` with ``A x_p = b`` and N
    an orthonormal basis of A's null space), so the method runs on inequalities only and P need
    only be positive definite on that null space.

    Raises:
        InfeasibleError: the equalities are inconsistent or no point satisfies every row.
        SolverError: the step limit was reached, or P is not positive definite there.
    """
    pr = problem.dense()
    n = pr.n
    if pr.n_eq:
        xp = np.linalg.lstsq(pr.A, pr.b, rcond=None)[0]
        if np.max(np.abs(pr.A @ xp - pr.b)) > 1e-9 * (1.0 + np.max(np.abs(pr.b))):
            raise InfeasibleError("the QP is infeasible: its equality constraints A x = b are inconsistent")
        N = sla.null_space(pr.A)
    else:
        xp, N = np.zeros(n), np.eye(n)
    Pr = N.T @ pr.P @ N
    qr = N.T @ (pr.P @ xp + pr.q)
    Gr = pr.G @ N
    hr = pr.h - pr.G @ xp
    W0 = np.zeros(pr.n_ineq, dtype=bool) if working is None else np.asarray(working, dtype=bool)
    try:
        y, W, ok, steps = dual_active_set(Pr, qr, Gr, hr, W0, max_iter=max_iter, tol=tol)
    except np.linalg.LinAlgError as err:
        raise SolverError(f"dual active set: P is not positive definite on the equalities' null space ({err})")
    if not ok:
        raise SolverError(f"dual active set: no optimum in {steps} steps")
    x = xp + N @ y
    # multipliers: P x + q + G_W^T z_W + A^T y = 0, least squares over the active rows
    idx = np.flatnonzero(W)
    M = np.hstack([pr.G[idx].T, pr.A.T])
    mult = np.linalg.lstsq(M, -(pr.P @ x + pr.q), rcond=None)[0] if M.shape[1] else np.zeros(0)
    z = np.zeros(pr.n_ineq)
    z[idx] = np.maximum(mult[: idx.size], 0.0)
    return Solution(x, z, mult[idx.size:], W, steps, "dual_active_set")
