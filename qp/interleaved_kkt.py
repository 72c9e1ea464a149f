"""KKT systems of changing working sets, banded in knot order (multipliers interleaved with the variables).

For ``min 1/2 x^T P x + q^T x s.t. G x <= h`` with a banded P and local rows of G (the nonzeros of
each row within a few consecutive variables: a row of QP (1) touches one segment's knot states),
the KKT matrix of a working set W,

    K_W = [[P, G_W^T], [G_W, -delta I]],

is itself banded once each multiplier is placed right after the last variable its row touches:
its bandwidth is that of P plus the rows placed within one row's span of variables (about 20 for
QP (1), against n = 1194 variables and w = 170 rows for 200 lock waypoints). One banded LU with
partial pivoting (LAPACK ``gbtrf``) costs O((n + w) b^2) and a solve O((n + w) b): no dense
n-by-w block ``P^-1 G_W^T`` is ever formed (:class:`~.kkt.BandedKKT` forms it, O(n bw w) per
working set).

A working set that changes by a few rows keeps the factor of its base set and solves through
the bordered system ``[[K_b, V], [V^T, C]]``: a column ``[g_j; 0]`` with ``C_jj = -delta`` per row
added, a column ``e_j`` with ``C_jj = 0`` per base row dropped (it holds that multiplier at zero
and frees the row's equation), the columns ``K_b^-1 V`` computed once each and the k-by-k Schur
complement ``C - V^T K_b^-1 V`` factorised densely (the block-LU update of active-set methods,
Gill, Murray, Saunders and Wright 1984). Past ``kmax`` changes the current set is factorised anew.
"""
from __future__ import annotations

import functools

import numpy as np
import scipy.linalg as sla
from .lazy import lazy_module
sp = lazy_module("scipy.sparse")

from .lapack import GETRF, GETRS

__all__ = ["BandedWorkingSet", "InterleavedKKT", "KKTWorkingSet", "band_upper_entries", "csr_row_spans"]

GBTRF, GBTRS = sla.get_lapack_funcs(("gbtrf", "gbtrs"), (np.zeros((1, 1)),))
#: a factor whose smallest |pivot| is below this fraction of its largest counts as singular
PIVOT_RATIO_MIN = 1e-12


@functools.cache
def _private_csr_matvec():
    """scipy's own kernel behind ``csr_matrix @ vector`` (``y += A x`` into a zeroed y, the same
    sums in the same order), or None where this scipy has no such private function or it does
    not give a probe's known product (then ``G @ x``). Looked up on first use: importing it
    imports scipy.sparse, which the receding-window plan never needs (qp/lazy.py)."""
    try:
        from scipy.sparse import _sparsetools

        fn = _sparsetools.csr_matvec
        indptr, indices = np.array([0, 2, 3], dtype=np.int32), np.array([0, 2, 1], dtype=np.int32)
        y = np.zeros(2)
        fn(2, 3, indptr, indices, np.array([1.0, 2.0, 3.0]), np.array([1.0, 10.0, 100.0]), y)
        if np.array_equal(y, [201.0, 30.0]):
            return fn
    except (ImportError, AttributeError, TypeError, ValueError):
        pass
    return None



@functools.lru_cache(maxsize=8)
def _band_entries(bw: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(rows, columns) of the upper band of an n-by-n matrix of bandwidth bw, read only (kept for
    the last few shapes: 0.2 MB each for 200 lock waypoints, and a process planning whole plans of
    many sizes, a sweep or a fuzz run, kept one per size before)."""
    d = np.repeat(np.arange(bw + 1), n - np.arange(bw + 1))
    c = np.concatenate([np.arange(k, n) for k in range(bw + 1)])
    r = c - d
    r.setflags(write=False)
    c.setflags(write=False)
    return r, c


def band_upper_entries(band: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rows, columns, values) of the nonzero entries of the upper band ``band`` ((bw + 1, n),
    ``scipy.linalg.solveh_banded``'s storage) of a symmetric matrix, in the order
    :class:`InterleavedKKT` scatters them (a caller may keep them for other KKT systems of the same P)."""
    bw, n = band.shape[0] - 1, band.shape[1]
    pr, pc = _band_entries(bw, n)
    pv = band[bw - (pc - pr), pc]
    nz = pv != 0.0
    return pr[nz], pc[nz], pv[nz]


def csr_row_spans(indptr: np.ndarray, indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the row of each stored entry, the last column each row touches (0 where none)) of a
    canonical CSR pattern: what :class:`InterleavedKKT` reads of G's structure (a caller may
    keep them for matrices of the same pattern)."""
    m = indptr.size - 1
    lens = np.diff(indptr)
    gr = np.repeat(np.arange(m), lens)
    hi = np.zeros(m, dtype=np.int64)  # the last variable each row touches
    nonempty = lens > 0
    if nonempty.any():
        hi[nonempty] = np.maximum.reduceat(indices, indptr[:-1][nonempty])
    return gr, hi


class _BaseFactor:
    """The banded LU of ``K_W`` for one working set W, in the interleaved order.

    pos_var: (n,) position of each variable; rowpos: (m,) position of each row of G (-1: not in
    W); N: the order of K_W; kl: its bandwidth (lower = upper)."""

    __slots__ = ("pos_var", "rowpos", "N", "kl", "lu", "piv", "ok")

    def solve(self, b: np.ndarray) -> np.ndarray:
        if not self.ok:
            return np.full(b.shape, np.nan)
        return GBTRS(self.lu, self.kl, self.kl, b, self.piv)[0]


class InterleavedKKT:
    """The KKT matrices of the working sets of one QP: P banded, the rows of G local.

    Args:
        band: (bw + 1, n) the upper band of P as ``scipy.linalg.solveh_banded`` reads it
            (``band[bw - d, j] = P[j - d, j]``).
        P: (n, n) P itself, dense or sparse (residuals of the iterative refinement).
        G: (m, n) the inequality rows, sparse or dense (with ``row_spans``: CSR, canonical).
        delta: the regularisation of the multiplier block (0: none; 1e-10, as
            :func:`~.kkt.kkt_on_active_set` uses, moves the multipliers of QP (1) by up to 4e-8
            relative, since the smallest eigenvalue of ``G_W P^-1 G_W^T`` is there about 3e-4,
            so the active-set method's steps solve the exact system and leave dependent rows,
            a singular factor, to its caller).
        band_entries: :func:`band_upper_entries` of ``band``, where the caller keeps them.
        row_spans: :func:`csr_row_spans` of G's pattern, where the caller keeps them.
    """

    def __init__(self, band: np.ndarray, P, G, *, delta: float = 0.0, band_entries=None, row_spans=None) -> None:
        n = band.shape[1]
        self.pr, self.pc, self.pv = band_upper_entries(band) if band_entries is None else band_entries
        self.n, self.delta, self.P = n, float(delta), P
        if row_spans is None:
            Gc = G if sp.isspmatrix_csr(G) else sp.csr_matrix(G)
            if not Gc.has_canonical_format:
                Gc = Gc.copy()
                Gc.sum_duplicates()
            self.gr, self.hi = csr_row_spans(Gc.indptr, Gc.indices)
        else:
            Gc = G
            self.gr, self.hi = row_spans
        self.G = Gc
        self.GT = Gc.T  # a CSC view: G^T y without a copy
        self.m = Gc.shape[0]

    def gx(self, x: np.ndarray) -> np.ndarray:
        """G x (float64 x of n): ``G @ x``'s numbers, without scipy's dispatch."""
        matvec = _private_csr_matvec()
        if matvec is None or x.dtype != np.float64 or self.G.data.dtype != np.float64:
            return self.G @ x
        y = np.zeros(self.m)
        G = self.G
        matvec(self.m, self.n, G.indptr, G.indices, G.data, x, y)
        return y

    def row(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        """(columns, values) of row j of G."""
        a, b = self.G.indptr[j], self.G.indptr[j + 1]
        return self.G.indices[a:b], self.G.data[a:b]

    def factor(self, W: np.ndarray) -> _BaseFactor:
        """The banded LU of ``K_W`` for the rows ``W`` (int array)."""
        n, m = self.n, self.m
        W = np.asarray(W, dtype=np.int64)
        w = W.size
        f = _BaseFactor()
        order = np.lexsort((W, self.hi[W]))
        rs = W[order]
        hs = self.hi[rs]
        ar = np.arange(n)
        f.pos_var = ar + np.searchsorted(hs, ar, side="left")  # the rows ending before variable i come first
        f.rowpos = np.full(m, -1, dtype=np.int64)
        f.rowpos[rs] = hs + 1 + np.arange(w)
        f.N = N = n + w
        rr, cc = f.pos_var[self.pr], f.pos_var[self.pc]
        if w:
            sel = f.rowpos[self.gr] >= 0
            gr, gc, gv = f.rowpos[self.gr[sel]], f.pos_var[self.G.indices[sel]], self.G.data[sel]
            kl = int(max(np.max(cc - rr), np.max(gr - gc) if gr.size else 0, 1))
        else:
            kl = int(max(np.max(cc - rr) if rr.size else 0, 1))
        f.kl = kl
        if 3 * kl + 1 > N:  # rows that are not local: no band to speak of (the caller falls back)
            f.lu, f.piv, f.ok = None, None, False
            return f
        ab = np.zeros((3 * kl + 1, N))
        flat = ab.reshape(-1)  # K[r, c] at ab[2 kl + r - c, c]: flat (2 kl + r - c) N + c
        d0 = 2 * kl * N
        flat[d0 + rr * N - cc * (N - 1)] = self.pv
        flat[d0 + cc * N - rr * (N - 1)] = self.pv
        if w:
            flat[d0 + gr * N - gc * (N - 1)] = gv
            flat[d0 + gc * N - gr * (N - 1)] = gv
            rp = f.rowpos[rs]
            flat[d0 + rp] = -self.delta
        f.lu, f.piv, info = GBTRF(ab, kl, kl, overwrite_ab=1)
        # singular also where rounding left a tiny pivot instead of an exact zero (contradictory
        # dependent warm-start rows: |u_ii| ratios of 1e-17; QP (1)'s factors: 2e-5 at least),
        # whose solves are noise (the active-set method then reported a feasible QP infeasible)
        u = np.abs(f.lu[2 * kl])
        f.ok = info == 0 and bool(u.min() > PIVOT_RATIO_MIN * u.max())
        return f


class KKTWorkingSet:
    """A working set W (rows of G, in the order an active-set method keeps them) and the KKT
    solves on it: ``[[P, G_W^T], [G_W, -delta I]] [x; lambda] = [r1; r2]``.

    Rows join with :meth:`add` and leave with :meth:`drop` (the last row takes the place of the
    one dropped, as :class:`~.dual_active_set.SchurWorkingSet` keeps them); each change costs one
    banded solve, and after ``kmax`` changes the set is factorised anew.
    """

    def __init__(self, kkt: InterleavedKKT, active, *, kmax: int = 32) -> None:
        self.kkt = kkt
        self.kmax = int(kmax)
        self.active: list[int] = [int(j) for j in active]
        self.refactor()

    @property
    def w(self) -> int:
        return len(self.active)

    @property
    def ok(self) -> bool:
        return self.base.ok

    def refactor(self) -> None:
        """Factorise the current set anew (no changes left)."""
        self.base = b = self.kkt.factor(np.array(self.active, dtype=np.int64))
        self.src = b.rowpos[np.array(self.active, dtype=np.int64)]  # where each row's multiplier is solved
        self.k = 0
        self._Y = np.zeros((b.N, self.kmax))
        self._S = np.zeros((self.kmax, self.kmax))
        self._crow: list[int] = []  # the row of each change
        self._cadd: list[bool] = []  # added (True) or a base row dropped (False)
        # the changes' columns V_i, flat: positions, values and the change of each entry (the
        # entries of one change kept together in their order; the changes in any order)
        self._fidx = np.zeros(0, dtype=np.int64)
        self._fval = np.zeros(0)
        self._fseg = np.zeros(0, dtype=np.int64)
        self._slu = None
        self._urow = None

    def rebind(self, kkt: InterleavedKKT, rows: np.ndarray) -> bool:
        """Move onto ``kkt``, the same QP with its rows renumbered and rows added or removed
        (the next round of QP (1) for the same durations): ``rows[j]`` is the new index of old
        row j (-1: gone). The rows kept must keep their data, and P must be the same: the factor
        is kept. False (nothing changed) where a row of the set or of its factor is gone."""
        b = self.base
        old_base = np.flatnonzero(b.rowpos >= 0)
        act = np.array(self.active, dtype=np.int64)
        crow = np.array(self._crow, dtype=np.int64)
        if kkt.n != self.kkt.n or rows.size != b.rowpos.size or any(
                (rows[a] < 0).any() for a in (old_base, act, crow)):
            return False
        rowpos = np.full(kkt.m, -1, dtype=np.int64)
        rowpos[rows[old_base]] = b.rowpos[old_base]
        b.rowpos = rowpos
        self.active = rows[act].tolist()
        self._crow = rows[crow].tolist()
        self.kkt = kkt
        self._urow = None
        return True

    # -- the bordered system
    def _vt(self, u: np.ndarray) -> np.ndarray:
        """V^T u over the changes (each change's entries summed in their order)."""
        return np.bincount(self._fseg, weights=u[self._fidx] * self._fval, minlength=self.k)

    def _new_change(self, j: int, added: bool) -> None:
        b, kkt = self.base, self.kkt
        if added:
            cols, vals = kkt.row(j)
            idx, val, c = b.pos_var[cols], vals, -kkt.delta
        else:
            idx, val, c = np.array([b.rowpos[j]]), np.ones(1), 0.0
        if added:
            y = -self._row_solve(j)  # the solve of the row's last direction, when it was
        else:
            v = np.zeros(b.N)
            v[idx] = val
            y = b.solve(v)
        k = self.k
        s = np.empty(k + 1)
        if k:
            s[:k] = -self._vt(y)
        s[k] = c - float(y[idx] @ val)
        self._Y[:, k] = y
        self._S[k, : k + 1] = s
        self._S[: k + 1, k] = s
        self._crow.append(j)
        self._cadd.append(added)
        self._fidx = np.concatenate([self._fidx, idx])
        self._fval = np.concatenate([self._fval, val])
        self._fseg = np.concatenate([self._fseg, np.full(idx.size, k, dtype=np.int64)])
        self.k = k + 1
        self._slu = None

    def _remove_change(self, i: int) -> None:
        last = self.k - 1
        N = self.base.N
        if i != last:
            self._Y[:, i] = self._Y[:, last]
            self._S[i, : last + 1] = self._S[last, : last + 1]
            self._S[: last + 1, i] = self._S[: last + 1, last]
            self._S[i, i] = self._S[last, last]
            for lst in (self._crow, self._cadd):
                lst[i] = lst[last]
            self.src[self.src == N + last] = N + i
        for lst in (self._crow, self._cadd):
            lst.pop()
        keep = self._fseg != i
        self._fidx, self._fval, self._fseg = self._fidx[keep], self._fval[keep], self._fseg[keep]
        if i != last:
            self._fseg[self._fseg == last] = i  # the last change's entries, now change i's
        self.k = last
        self._slu = None

    def add(self, j: int) -> None:
        """Row j joins W (at the end)."""
        j = int(j)
        b = self.base
        if b.rowpos[j] >= 0:  # a base row dropped before: its drop is undone
            self._remove_change(self._crow.index(j))
            pos = b.rowpos[j]
        else:
            self._new_change(j, True)
            pos = b.N + self.k - 1
        self.active.append(j)
        self.src = np.append(self.src, pos)
        if self.k >= self.kmax:
            self.refactor()

    def drop(self, k: int) -> None:
        """Row ``active[k]`` leaves W (the last row takes its place)."""
        j = self.active[k]
        last = self.w - 1
        if self.src[k] >= self.base.N:  # a row added since the factorisation
            self._remove_change(int(self.src[k]) - self.base.N)
        else:
            self._new_change(j, False)
        self.src[k] = self.src[last]
        self.active[k] = self.active[last]
        self.active.pop()
        self.src = self.src[:last]
        if self.k >= self.kmax:
            self.refactor()

    def drop_and_refactor(self, ks: list[int]) -> None:
        """:meth:`drop` of each ``active[k]`` for k in ``ks`` (in that order), then
        :meth:`refactor`: the set :meth:`drop` leaves, in its order, and its factor, without the
        bordered columns of the drops (the factorisation anew discards them)."""
        for k in ks:
            self.active[k] = self.active[-1]  # the last row takes its place, as drop() does
            self.active.pop()
        self.refactor()

    def solve(self, r1: np.ndarray, r2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(x, multipliers in the order of ``active``) of the KKT system."""
        b = self.base
        N = b.N
        full = np.zeros(N + self.k)
        full[b.pos_var] = r1
        if self.src.size:
            full[self.src] = r2
        return self._finish(b.solve(full[:N]), full[N:])

    def solve_row(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`solve` for ``r1 = -g_j``, ``r2 = 0``: the directions of an active-set step that
        adds row j. Its solve with the base factor is kept while the factor is, for the next
        direction of the same row (after a drop) and for the row's own column when it joins."""
        return self._finish(self._row_solve(int(j)), None)

    def _row_solve(self, j: int) -> np.ndarray:
        """K_b^-1 [-g_j; 0], kept for the last row asked."""
        b = self.base
        hit = self._urow
        if hit is None or hit[0] != j or hit[1] is not b:
            cols, vals = self.kkt.row(j)
            v = np.zeros(b.N)
            v[b.pos_var[cols]] = -vals
            self._urow = hit = (j, b, b.solve(v))
        return hit[2]

    def _finish(self, u: np.ndarray, c: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """The bordered system's solution from ``u = K_b^-1 rhs_b`` (not changed) and the
        changes' rhs ``c`` (None: zeros)."""
        b, k = self.base, self.k
        if k:
            if self._slu is None:
                self._slu = GETRF(self._S[:k, :k])[:2]
            vt = self._vt(u)
            mu = GETRS(self._slu[0], self._slu[1], -vt if c is None else c - vt, overwrite_b=1)[0]
            full = np.empty(b.N + k)
            np.subtract(u, self._Y[:, :k] @ mu, out=full[: b.N])
            full[b.N :] = mu
        else:
            full = u
        return full[b.pos_var], full[self.src]

    def solve_refined(self, r1: np.ndarray, r2: np.ndarray, *, refine: int = 3,
                      rtol: float = 1e-9) -> tuple[np.ndarray, np.ndarray, bool]:
        """:meth:`solve` refined against the unregularised system (up to ``refine`` steps, until the
        residual is at rounding level, as :meth:`~.kkt.BandedKKT.solve` does): ``(x, multipliers,
        ok)``, ok when the residual left is below ``rtol (1 + max |r|)`` (not: a singular or
        near-singular factor, e.g. dependent rows)."""
        x, lam = self.solve(r1, r2)
        kkt = self.kkt
        idx = np.array(self.active, dtype=np.int64)
        scale = 1.0 + max(float(np.abs(r1).max()) if r1.size else 0.0, float(np.abs(r2).max()) if r2.size else 0.0)
        lam_full = np.zeros(kkt.m)
        err = np.inf
        for it in range(refine + 1):
            lam_full[idx] = lam
            e1 = r1 - kkt.P @ x - kkt.GT @ lam_full
            e2 = r2 - kkt.gx(x)[idx]
            err = max(float(np.abs(e1).max()) if e1.size else 0.0, float(np.abs(e2).max()) if e2.size else 0.0)
            if err <= 1e-13 * scale or it == refine or not np.isfinite(err):
                break
            dx, dl = self.solve(e1, e2)
            x, lam = x + dx, lam + dl
        return x, lam, bool(err <= rtol * scale)


class BandedWorkingSet:
    """The working set of :func:`~.goldfarb_idnani.goldfarb_idnani` on a :class:`KKTWorkingSet`:
    each step's directions one solve of ``[[P, G_W^T], [G_W, 0]] [z; -r] = [-a_p; 0]``
    (:meth:`KKTWorkingSet.solve_row`), the result solved and refined on the final set and
    certified. ``quad``: ``b -> b^T P^-1 b`` (a banded Cholesky factor of P); ``kmax``: more
    rows than half of it dropped at once refactorise the set instead of bordering each drop.
    """

    def __init__(self, ws: KKTWorkingSet, quad, kmax: int) -> None:
        self.ws, self.kkt, self._quad, self._kmax = ws, ws.kkt, quad, int(kmax)
        self.gx = ws.kkt.gx
        self._e = np.zeros(ws.kkt.n)

    @property
    def active(self) -> list[int]:
        return self.ws.active

    @property
    def w(self) -> int:
        return len(self.ws.active)

    @property
    def ok(self) -> bool:
        return self.ws.base.ok

    def minimum(self, q: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        ws = self.ws
        if not ws.ok:
            return None
        x, lam = ws.solve(-q, h[ws.active])
        if not (np.isfinite(x).all() and np.isfinite(lam).all()):
            return None
        return x, lam

    def drop_rows(self, ks: list[int]) -> None:
        if len(ks) > self._kmax // 2:  # factorised anew: the drops' bordered columns would be discarded
            self.ws.drop_and_refactor(ks)
        else:
            for k in ks:
                self.ws.drop(k)

    def row(self, p: int) -> tuple[tuple[int, np.ndarray, np.ndarray], float]:
        cols, vals = self.kkt.row(p)
        e = self._e
        e[cols] = vals
        apzp = self._quad(e)
        e[cols] = 0.0
        return (p, cols, vals), apzp

    @staticmethod
    def row_dot(row, v: np.ndarray) -> float:
        return v[row[1]] @ row[2]

    def direction(self, row) -> tuple[np.ndarray, np.ndarray]:
        z, rneg = self.ws.solve_row(row[0])
        return z, -rneg

    def add(self, p: int, row) -> None:
        self.ws.add(p)

    def drop(self, k: int) -> None:
        self.ws.drop(k)

    def optimum(self, x: np.ndarray, q: np.ndarray, h: np.ndarray, tol: float) -> tuple[np.ndarray, bool]:
        """The minimum on the final set, solved and refined; certified only where the KKT
        residual is at rounding level, every row holds and every multiplier is non-negative (a
        working set made singular by rounding fails here)."""
        ws = self.ws
        x, lam, ok = ws.solve_refined(-q, h[ws.active])
        ok = ok and bool(np.all(self.kkt.gx(x) - h <= tol * (1.0 + np.abs(h)))) and (
            not lam.size or float(lam.min()) >= -1e-7 * max(1.0, float(np.abs(lam).max())))
        return x, ok
