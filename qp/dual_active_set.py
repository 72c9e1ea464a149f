"""The dual active-set method of Goldfarb and Idnani (1983) for strictly convex QPs.

``min 1/2 x^T P x + q^T x  s.t.  G x <= h`` with P positive definite: from a dual-feasible start
(the unconstrained minimum, or the minimum on a warm-start working set with every negative
multiplier dropped), the most violated row is added, primal and dual variables moving along the
KKT directions with partial steps that drop a row whose multiplier reaches zero. Finite (no
cycling), exact, and it certifies infeasibility. The method's loop is :mod:`.goldfarb_idnani`'s;
here P is factorised once (dense Cholesky, or sparse LU) and the KKT systems of the working set W
go through the Schur complement ``G_W P^-1 G_W^T``, whose Cholesky factor grows by one row per
added constraint (:class:`SchurWorkingSet`), or, for a banded P and local rows, through the KKT
matrix banded in knot order (:func:`dual_active_set_banded`).
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from .lazy import lazy_module
sp = lazy_module("scipy.sparse")
spla = lazy_module("scipy.sparse.linalg")

from .errors import InfeasibleError, SolverError
from .goldfarb_idnani import goldfarb_idnani
from .interleaved_kkt import BandedWorkingSet, InterleavedKKT, KKTWorkingSet
from .lapack import cho_factor, cho_solve, tri_lower_solve
from .problem import QuadraticProgram, Solution

__all__ = ["SchurWorkingSet", "dual_active_set", "dual_active_set_banded", "solve_dual_active_set"]


class SchurWorkingSet:
    """The working set of :func:`~.goldfarb_idnani.goldfarb_idnani` through the Schur complement:
    rows G_W, columns P^-1 G_W^T and the Cholesky factor of S = G_W P^-1 G_W^T.

    Preallocated buffers; a row is added with a rank-one extension of the factor (O(w^2)) and
    deleted by moving the last row into its place and refactoring (O(w^3) / 3). ``psolve``:
    ``b -> P^-1 b``; ``row``, ``gmul``: row j of G and ``G x``; ``x0``: the unconstrained minimum
    ``-P^-1 q``.
    """

    ok = True  # a singular S is met by least squares, or by the empty set at the start

    def __init__(self, n: int, psolve, row, gmul, x0: np.ndarray) -> None:
        self.n = n
        self.cap = 16
        self.active: list[int] = []
        self._Aw = np.zeros((self.cap, n))
        self._Zw = np.zeros((n, self.cap))
        self._S = np.zeros((self.cap, self.cap))
        self._L = None
        self._psolve, self._row, self.gx, self._x0 = psolve, row, gmul, x0

    @property
    def w(self) -> int:
        return len(self.active)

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
        self.active = []
        self._grow(len(active))
        self.active = [int(j) for j in active]
        self._Aw[: self.w], self._Zw[:, : self.w] = Aw, Zw
        self._S[: self.w, : self.w] = Aw @ Zw if S is None else S
        self.factor()

    def solve(self, b: np.ndarray) -> np.ndarray:
        if self._L is None:
            return np.linalg.lstsq(self._S[: self.w, : self.w], b, rcond=None)[0]
        return cho_solve(self._L, b) if self.w else np.zeros(0)

    def minimum(self, q: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The minimum on W. A set of dependent rows (S singular: a warm start) has no such
        minimum in general (its equalities may contradict each other: least squares gave a
        point off them, which the method then returned as converged while violating a row of
        the set); the set is then emptied, the unconstrained minimum, from which the method is
        exact."""
        if self.w and self._L is None:
            self.reset([], np.zeros((0, self.n)), np.zeros((self.n, 0)))
        x0 = self._x0
        if self.w:
            lam = self.solve(self.Aw @ x0 - h[self.active])
            return x0 - self.Zw @ lam, lam
        return x0.copy(), np.zeros(0)

    def drop_rows(self, ks: list[int]) -> None:
        for k in ks:
            self.drop(k, refactor=False)
        self.factor()  # once for all the rows dropped

    def row(self, p: int) -> tuple[tuple[np.ndarray, np.ndarray], float]:
        ap = self._row(p)
        zp = self._psolve(ap)
        return (ap, zp), float(ap @ zp)

    @staticmethod
    def row_dot(row, v: np.ndarray) -> float:
        return row[0] @ v

    def direction(self, row) -> tuple[np.ndarray, np.ndarray]:
        zp = row[1]
        if self.w:
            rr = self.solve(self.Aw @ zp)
            return -zp + self.Zw @ rr, rr
        return -zp, np.zeros(0)

    def add(self, j: int, row) -> None:
        aj, zj = row
        w = self.w
        self._grow(w + 1)
        c = self.Aw @ zj
        d = float(aj @ zj)
        self._Aw[w], self._Zw[:, w] = aj, zj
        self._S[:w, w] = c
        self._S[w, :w] = c
        self._S[w, w] = d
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
        if refactor:
            self.factor()

    @staticmethod
    def optimum(x: np.ndarray, q: np.ndarray, h: np.ndarray, tol: float) -> tuple[np.ndarray, bool]:
        return x, True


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


def dual_active_set(P, q: np.ndarray, G, h: np.ndarray, working: np.ndarray, *, max_iter: int = 0,
                    tol: float = 1e-9, psolve=None) -> tuple[np.ndarray, np.ndarray, bool, int]:
    """Exact solution of ``min 1/2 x^T P x + q^T x s.t. G x <= h`` (P positive definite): the
    method of :mod:`.goldfarb_idnani` on a :class:`SchurWorkingSet`.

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
    ws = SchurWorkingSet(n, psolve, row, Gmul, psolve(-q))
    active = [int(j) for j in np.flatnonzero(np.asarray(working, dtype=bool))]
    if active:
        Gw0 = rows(active)
        Z0 = psolve(np.ascontiguousarray(Gw0.T)).reshape(n, len(active))
        # G_W P^-1 G_W^T from the sparse rows of a sparse G: O(nnz w) instead of O(n w^2)
        ws.reset(active, Gw0, Z0, None if isinstance(G, np.ndarray) else np.asarray(sp.csr_matrix(G)[active] @ Z0))
    return goldfarb_idnani(ws, q, h, limit=limit, tol=tol)


def dual_active_set_banded(kkt: InterleavedKKT, q: np.ndarray, h: np.ndarray, working: np.ndarray, *,
                           quad, max_iter: int = 0, tol: float = 1e-9, kmax: int = 32,
                           ws: KKTWorkingSet | None = None) -> tuple[np.ndarray, np.ndarray, bool, int]:
    """:func:`dual_active_set` with its KKT systems solved in knot order (:mod:`.interleaved_kkt`):
    the method of :mod:`.goldfarb_idnani` on a :class:`~.interleaved_kkt.BandedWorkingSet`.

    The same method, the same steps and tests. Each step's directions are one solve of the KKT
    system ``[[P, G_W^T], [G_W, 0]] [z; -r] = [-a_p; 0]`` through the banded LU of the
    interleaved KKT matrix (updated by one bordered column per row added or dropped), so nothing
    of order n w (the columns ``P^-1 G_W^T``) or w^3 is formed; the result is the minimum on the
    final working set, solved and refined again.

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
    out = goldfarb_idnani(BandedWorkingSet(ws, quad, kmax), q, h, limit=limit, tol=tol)
    return (np.zeros(n), np.asarray(working, dtype=bool), False, 0) if out is None else out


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
