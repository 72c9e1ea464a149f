"""Assembly of the min-jerk QP (1) in the knot variables (pure functions of the problem and durations).

Parametrisation (docs/design.md, after the paper's ref. [2]): the unknowns are the position, velocity
and acceleration ``(p, v, a)`` at every knot; segment ``s`` is the quintic Hermite joining knot
``s`` to knot ``s + 1``. Continuity up to the acceleration holds by construction, and

* stop (and W0): ``p = W``, ``v = 0``, ``a = 0`` are fixed variables;
* lock: ``p = W`` is fixed;
* constrained (the receding-horizon start P_i, Sec. III-C): ``p, v, a`` given, fixed;
* autonext: ``p`` inside the ball of the waypoint's radius, through an inscribed polyhedron
  (``n . (p - W) <= rho`` for the face normals ``n``, every vertex on or inside the ball);
* corridor of a leg: at checkpoints (local times on the segment), the position satisfies a
  cutting plane tangent to the corridor's cylinder at the radial direction where the exact check
  found the excursion (or, for checkpoints given in advance, the regular polygon inscribed in
  the circle). A checkpoint position is linear in the knot variables, so these rows are linear;
* the ground (beyond the paper, :mod:`..ground`): at a cut's local time on a segment,
  ``z(tau) >= level``, a little above its leg's floor (:func:`..ground.ground_cut_levels`), one
  row, scaled to unit norm over its free variables (a cut next to a fixed state has tiny
  weights, which the QP's tolerance would otherwise not hold).

The cost ``int ||jerk||^2 dt = x^T H x`` is exact: each segment contributes the 6x6 jerk Gram
matrix of the quintic Hermite (per axis), so ``H`` is block-banded. Fixed variables are
eliminated: what is left is ``min 1/2 x_f^T P x_f + q^T x_f`` s.t. ``G x_f <= h`` (:class:`QPData`),
each inequality row with a stable key (its ball face, knot-speed cut or corridor checkpoint).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from longtake.qp.lazy import lazy_module
sp = lazy_module("scipy.sparse")

from longtake.qp import QuadraticProgram
from longtake.qp.interleaved_kkt import csr_row_spans

from ..corridor import ball_polyhedron, corridor_geometry, orthonormal_pair
from ..ground import ground_cut_levels
from ..polynomial import hermite_matrices
from .hermite import hermite_jerk_hessians, hermite_position_weights
from .problem import KnotKind, MinJerkError, MinJerkProblem

__all__ = [
    "CORRIDOR_KEY", "GROUND_KEY", "SPEED_CUT_MARGIN", "SPEED_CUT_TRIGGER", "SPEED_KEY", "DenseQP", "Layout", "QPData",
    "assemble_qp", "assemble_qp_dense", "hessian_values", "infeasible_error", "row_segments", "var_index",
]


@dataclass(frozen=True)
class QPData:
    """Reduced QP (1): min 1/2 x_f^T P x_f + q^T x_f s.t. G x_f <= h, the fixed variables eliminated.

    P_full: (n_f, n_f) symmetric, scipy CSC; P: its upper triangle (OSQP's form). G: (m, n_f) CSC.
    h: (m,). P_band: the upper band of P_full in the storage of ``scipy.linalg.solveh_banded``
    (knot-major ordering: the Hessian is block-tridiagonal, bandwidth <= 17). x_fixed: full-length
    vector with the fixed values (zeros at free positions); free: indices of the free variables;
    row_keys: a stable key per inequality row (ball face, knot-speed cut, corridor checkpoint face).
    """

    P_full: sp.csc_matrix
    P: sp.csc_matrix
    q: np.ndarray
    G: sp.csc_matrix
    h: np.ndarray
    free: np.ndarray
    x_fixed: np.ndarray
    row_keys: np.ndarray
    P_band: np.ndarray | None = None
    _parts: tuple = field(repr=False, compare=False, default=())

    def program(self) -> QuadraticProgram:
        """The reduced QP as a :class:`longtake.qp.QuadraticProgram` (validated)."""
        return QuadraticProgram(self.P_full, self.q, self.G, self.h)

    def p_values(self) -> dict:
        """What depends on the durations alone (:func:`hessian_values`' dict, kept for the next
        rounds of the same durations: a caller may keep its own results there); {} for a
        QPData built by hand."""
        return self._parts[1] if self._parts else {}

    def g_csr(self) -> tuple:
        """(G as scipy CSR, canonical; :func:`~longtake.qp.interleaved_kkt.csr_row_spans` of its
        pattern): G's entries scattered into a CSR pattern kept with the row structure (the
        arrays ``G.tocsr()`` gives, without the conversion)."""
        if not self._parts:
            Gc = self.G if sp.isspmatrix_csr(self.G) else sp.csr_matrix(self.G)
            if not Gc.has_canonical_format:
                Gc = Gc.copy()
                Gc.sum_duplicates()
            return Gc, csr_row_spans(Gc.indptr, Gc.indices)
        L, _, st, gvals = self._parts
        if "csr" not in st:
            _, inv, indices, indptr = csc_pattern(st["free_cols"], st["free_rows"], (L.nf, st["m"]))
            st["csr"] = (inv, indices, indptr, csr_row_spans(indptr, indices))
        inv, indices, indptr, spans = st["csr"]
        data = np.zeros(indices.size)
        data[inv] = gvals
        return sp.csr_matrix((data, indices, indptr), shape=(st["m"], L.nf)), spans


CORRIDOR_KEY = 1 << 40
GROUND_KEY = 1 << 41  # row keys of the ground cuts: GROUND_KEY + (segment * 4096 + cut) * 64
SPEED_KEY = 1 << 39  # row keys of the knot-speed cuts (a group per knot, apart from its ball)
SPEED_CUT_MARGIN = 1e-2  # knot-speed cuts sit this fraction inside the bound: the exact speed stays below it
SPEED_CUT_TRIGGER = 5e-3  # a knot faster than (1 - this) of its bound gets a cut along its velocity


_AXES = np.arange(3)
_AXES.setflags(write=False)
# var_index(j // 3, j % 3, a) of a segment's local Hermite variable j (p0, v0, a0, p1, v1, a1) and axis a: (6, 3)
_CP_LOCAL = 9 * (np.arange(6)[:, None] // 3) + 3 * (np.arange(6)[:, None] % 3) + np.arange(3)[None, :]


def var_index(knot, deriv, axis):
    """Index of (knot, derivative 0..2, axis 0..2) in the full knot vector (knot-major)."""
    return 9 * np.asarray(knot) + 3 * np.asarray(deriv) + np.asarray(axis)


def csc_pattern(rows: np.ndarray, cols: np.ndarray, shape: tuple[int, int]):
    """CSC pattern of COO entries: (order of the unique entries, inverse map, indices, indptr)."""
    m, n = shape
    key = cols.astype(np.int64) * m + rows
    uniq, inv = np.unique(key, return_inverse=True)
    indices = (uniq % m).astype(np.int32)
    indptr = np.searchsorted(uniq // m, np.arange(n + 1)).astype(np.int32)
    return uniq, inv.ravel(), indices, indptr


def _speed_rows(pr: MinJerkProblem, cuts: dict[int, np.ndarray], r0: int):
    """Knot-speed cut rows ``n . v_k <= (1 - SPEED_CUT_MARGIN) knot_speed_max[k]`` (unit n), from
    row r0 on: (rows, cols, values, bounds, keys)."""
    ks = sorted(cuts)
    if not ks:
        z = np.zeros(0, dtype=np.int64)
        return z, z, np.zeros(0), np.zeros(0), z
    Fk = np.array([cuts[k].shape[0] for k in ks], dtype=np.int64)
    kr = np.repeat(np.array(ks, dtype=np.int64), Fk)  # the knot of each cut
    loc = np.arange(kr.size) - np.repeat(np.cumsum(Fk) - Fk, Fk)  # its index at the knot
    srows = np.repeat(r0 + np.arange(kr.size), 3)
    scols = ((9 * kr + 3)[:, None] + _AXES).reshape(-1)  # var_index(knot, 1, axis), axis-minor
    svals = np.concatenate([cuts[k] for k in ks]).reshape(-1)
    sub = (1.0 - SPEED_CUT_MARGIN) * pr.knot_speed_max[kr]
    return srows, scols, svals, sub, SPEED_KEY + kr * 64 + loc


#: problems of at most this many segments share their Hessian pattern (:func:`_hessian_pattern`:
#: the receding windows of a plan, a few knot-kind sequences; longer problems build their own)
PATTERN_CACHE_MAX_SEGMENTS = 12


@functools.lru_cache(maxsize=256)
def _hessian_pattern(S: int, fixed_bytes: bytes) -> dict:
    """The index arrays of :meth:`Layout._hessian_pattern` for S segments and the fixed knot
    variables (``Layout.fixed``'s bytes): COO pattern of the jerk Hessian, the reduced CSC
    pattern of P, its upper triangle and band, each entry's place in the (S, 6, 6) per-segment
    Hessians (read only: shared by every layout of the same fixed variables)."""
    fixed = np.frombuffer(fixed_bytes, dtype=bool)
    free = np.flatnonzero(~fixed)
    red = -np.ones(fixed.size, dtype=int)
    red[free] = np.arange(free.size)
    out = {}
    s, a, j, l = np.meshgrid(np.arange(S), np.arange(3), np.arange(6), np.arange(6), indexing="ij")
    out["h_rows"] = h_rows = var_index(s + j // 3, j % 3, a).reshape(-1)
    out["h_cols"] = h_cols = var_index(s + l // 3, l % 3, a).reshape(-1)
    rr, cc = red[h_rows], red[h_cols]
    out["ff"] = ff = (rr >= 0) & (cc >= 0)
    out["fc"] = fc = (rr >= 0) & (cc < 0)
    out["cc_mask"] = cm = (rr < 0) & (cc < 0)
    out["ff_r"], out["ff_c"] = rr[ff], cc[ff]
    out["fc_r"], out["fc_c"] = rr[fc], h_cols[fc]
    nf = free.size
    out["nf"] = nf
    uniq, out["p_inv"], out["p_indices"], out["p_indptr"] = csc_pattern(out["ff_r"], out["ff_c"], (nf, nf))
    pr_, pc_ = uniq % max(nf, 1), uniq // max(nf, 1)
    out["p_nnz"] = uniq.size
    up = pr_ <= pc_
    out["p_up"] = np.flatnonzero(up)
    _, _, out["pu_indices"], out["pu_indptr"] = csc_pattern(pr_[up], pc_[up], (nf, nf))
    out["bw"] = bw = int(np.max(pc_[up] - pr_[up])) if nf else 0
    out["band_idx"] = (bw + pr_[up] - pc_[up]) * nf + pc_[up]  # flat index in (bw + 1, nf)
    out["p_dense_idx"] = pr_ * nf + pc_  # flat index in the dense (nf, nf)
    # each entry's place in the (S, 6, 6) per-segment Hessians (the same for the 3 axes)
    hflat = (s * 36 + j * 6 + l).reshape(-1)
    out["ff_h"], out["fc_h"], out["cc_h"] = hflat[ff], hflat[fc], hflat[cm]
    for v in out.values():
        if isinstance(v, np.ndarray):
            v.setflags(write=False)
    return out


class Layout:
    """Index bookkeeping that depends only on the problem (not on the durations).

    The sparsity of P (and its upper triangle, and its banded storage) is fixed by the problem,
    so each solve only scatters the new values; the inequality rows' structure is cached per
    checkpoint set (it changes only when a checkpoint is added).
    """

    def __init__(self, pr: MinJerkProblem) -> None:
        self._fixed_variables(pr)
        self._hessian_pattern(pr)
        self._ball_rows(pr)
        self._pr = pr
        self._polygons = None  # the corridors' inscribed polygons (initial checkpoints only), made on first use
        self.corridor_geometry = corridor_geometry(pr)
        self.ground_levels = ground_cut_levels(pr)
        self._rows_key = None
        self._rows = None
        self._part_keys = [None, None]  # the speed-cut and checkpoint sets of the rows' parts kept in _parts
        self._parts: list = [None, None]
        self._p_key = None  # the durations of the last P assembled (kept for the next round)
        self._p_val = None

    def _fixed_variables(self, pr: MinJerkProblem) -> None:
        """Which of the 9 K knot variables are fixed (stop, lock, constrained) and to what."""
        K = pr.n_knots
        self.n = 9 * K
        fixed = np.zeros(self.n, dtype=bool)
        x_fixed = np.zeros(self.n)
        for k, kind in enumerate(pr.kinds):
            if kind is KnotKind.STOP:
                fixed[9 * k : 9 * k + 9] = True
                x_fixed[9 * k : 9 * k + 3] = pr.positions[k]
            elif kind is KnotKind.LOCK:
                fixed[9 * k : 9 * k + 3] = True
                x_fixed[9 * k : 9 * k + 3] = pr.positions[k]
            elif kind is KnotKind.CONSTRAINED:
                fixed[9 * k : 9 * k + 9] = True
                x_fixed[9 * k : 9 * k + 9] = pr.start_state.reshape(-1)
        self.fixed = fixed
        self.x_fixed = x_fixed
        self.free = np.flatnonzero(~fixed)
        self.red = -np.ones(self.n, dtype=int)
        self.red[self.free] = np.arange(self.free.size)

    def _hessian_pattern(self, pr: MinJerkProblem) -> None:
        """COO pattern of the jerk Hessian (segment, axis, local row and column); the reduced
        CSC pattern of P, its upper triangle and its band (:func:`_hessian_pattern`, shared by
        the problems of the same knot kinds), and the fixed values that enter q and the cost."""
        key = (pr.n_segments, self.fixed.tobytes())
        pat = (_hessian_pattern if pr.n_segments <= PATTERN_CACHE_MAX_SEGMENTS else _hessian_pattern.__wrapped__)(*key)
        for name, value in pat.items():
            setattr(self, name, value)
        self.fc_x = self.x_fixed[self.fc_c]
        self.cc_xr = self.x_fixed[self.h_rows[self.cc_mask]]
        self.cc_xc = self.x_fixed[self.h_cols[self.cc_mask]]

    def _ball_rows(self, pr: MinJerkProblem) -> None:
        """The autonext balls' polyhedron rows (independent of the durations); the knots with a
        speed bound."""
        N, f = ball_polyhedron(pr.ball_faces)
        rows, cols, vals, ub, keys = [], [], [], [], []
        r0 = 0
        for k, kind in enumerate(pr.kinds):
            if kind is not KnotKind.AUTONEXT:
                continue
            F = N.shape[0]
            rows.append(np.repeat(np.arange(r0, r0 + F), 3))
            cols.append(np.tile(var_index(k, 0, np.arange(3)), F))
            vals.append(N.reshape(-1))
            ub.append(N @ pr.positions[k] + f * pr.radii[k])
            keys.append(k * 64 + np.arange(F))
            r0 += F
        self.n_ball_rows = r0
        self.speed_knots = [k for k, kind in enumerate(pr.kinds)
                            if kind in (KnotKind.AUTONEXT, KnotKind.LOCK) and np.isfinite(pr.knot_speed_max[k])]
        self.speed_knots_arr = np.array(self.speed_knots, dtype=np.int64)
        # a knot faster than this gets a cut along its velocity (MinJerkSolver._add_speed_cuts)
        self.speed_trigger = (1.0 - SPEED_CUT_TRIGGER) * pr.knot_speed_max[self.speed_knots_arr]
        cat = (lambda z, dt: np.concatenate(z) if z else np.zeros(0, dtype=dt))
        self.ball_rows, self.ball_cols = cat(rows, int), cat(cols, int)
        self.ball_vals, self.ball_ub = cat(vals, float), cat(ub, float)
        self.ball_keys = cat(keys, np.int64)

    def _corridor_polygons(self, pr: MinJerkProblem) -> tuple[list, list]:
        """The polygon inscribed in each corridor's circle: normals (F, 3) and offsets."""
        if self._polygons is not None:
            return self._polygons
        self.corr_normals = []
        self.corr_offsets = []
        nfc = pr.corridor_faces
        ang = 2 * np.pi * np.arange(nfc) / nfc
        for s_ in range(pr.n_segments):
            A0, B0 = pr.corridor_axes[s_]
            u = B0 - A0
            u = u / np.linalg.norm(u)
            e1, e2 = orthonormal_pair(u)
            Nn = np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2
            self.corr_normals.append(Nn)
            r = pr.corridor_radii[s_]
            self.corr_offsets.append(Nn @ A0 + (r * math.cos(math.pi / nfc) if np.isfinite(r) else np.inf))
        self._polygons = (self.corr_normals, self.corr_offsets)
        return self._polygons

    def _corridor_rows(self, pr: MinJerkProblem, cps: list[np.ndarray], nb: int):
        """Corridor checkpoint rows, in segment order, from row ``nb`` on: a cutting plane tangent to
        the corridor's circle, orthogonal to the radial direction n of the excursion found there,
        ``n . (p - A) <= r`` (one row), or, for n = 0, the inscribed polygon (corridor_faces rows).

        Returns (R, seg, frac, rcp, cols (R, 6, 3), rows (R, 6, 3), normal entries (R, 6, 3),
        offsets (R,), keys (R,)): the checkpoint of each row ``rcp``, its segment and fraction.
        """
        used = [s_ for s_, cp in enumerate(cps) if cp.shape[0] and np.isfinite(pr.corridor_radii[s_])]
        ncp = int(sum(cps[s_].shape[0] for s_ in used))
        if not ncp:
            z3 = np.zeros((0, 6, 3), dtype=int)
            return 0, np.zeros(0), np.zeros(0), np.zeros(0, dtype=int), z3, z3, np.zeros((0, 6, 3)), np.zeros(0), \
                np.zeros(0, dtype=np.int64)
        allc = np.concatenate([cps[s_] for s_ in used])
        seg = np.repeat(np.array(used, dtype=np.int64), [cps[s_].shape[0] for s_ in used])
        cidx = np.concatenate([np.arange(cps[s_].shape[0]) for s_ in used])
        frac = allc[:, 0]
        nrm = allc[:, 1:]
        poly = ~(nrm != 0.0).any(axis=1)
        roff = np.einsum("ij,ij->i", nrm, pr.corridor_axes[seg, 0]) + pr.corridor_radii[seg]
        if poly.any():
            F = np.where(poly, pr.corridor_faces, 1)
            rcp = np.repeat(np.arange(ncp), F)
            local = np.arange(rcp.size) - np.repeat(np.cumsum(F) - F, F)  # face index within its checkpoint
            rn = nrm[rcp].copy()
            roff = roff[rcp]
            for c in np.flatnonzero(poly):  # the inscribed polygon (initial checkpoints only)
                normals, offsets = self._corridor_polygons(pr)
                sel = rcp == c
                rn[sel] = normals[seg[c]]
                roff[sel] = offsets[seg[c]]
        else:  # cutting planes only (the checkpoints found by the exact check): one row each
            rcp = np.arange(ncp)
            local = np.zeros(ncp, dtype=np.int64)
            rn = nrm
        rkeys = CORRIDOR_KEY + ((seg[rcp] * 4096 + cidx[rcp]) * 64 + local)
        R = rn.shape[0]
        rseg = seg[rcp]
        ccols = 9 * rseg[:, None, None] + _CP_LOCAL[None]  # (R, 6, 3): the variables of local j, axis a
        crows = np.repeat(nb + np.arange(R), 18).reshape(R, 6, 3)
        cvals_n = np.repeat(rn[:, None, :], 6, axis=1)  # normal component per entry
        return R, seg, frac, rcp, ccols, crows, cvals_n, roff, rkeys

    def rows(self, pr: MinJerkProblem, checkpoints: list[np.ndarray] | None,
             speed_cuts: dict[int, np.ndarray] | None = None, *, key=None,
             ground_cuts: list[np.ndarray] | None = None):
        """Structure of the inequality rows for a checkpoint, speed-cut and ground-cut set (cached
        while unchanged).

        key: a caller's key of the set, changed whenever the set changes (None: the set's bytes)."""
        if key is not None and ("given", key) == self._rows_key:
            return self._rows
        cps = [] if checkpoints is None else [np.asarray(c, dtype=float).reshape(-1, 4) for c in checkpoints]
        cuts = {} if speed_cuts is None else speed_cuts
        if key is not None:
            key = ("given", key)
        else:
            key = (tuple((s_, c.tobytes()) for s_, c in enumerate(cps)
                         if c.shape[0] and np.isfinite(pr.corridor_radii[s_])),
                   tuple((k, c.tobytes()) for k, c in sorted(cuts.items())),
                   tuple((s_, np.asarray(c).tobytes()) for s_, c in enumerate(ground_cuts or ()) if len(c)))
        if key == self._rows_key:
            return self._rows
        # a set changes by one kind of row at a time (a checkpoint, or a knot's speed cut): the
        # ball and speed rows, and the corridor rows (numbered from 0), are kept by their contents
        skey = tuple((k, c.tobytes()) for k, c in sorted(cuts.items()))
        if self._part_keys[0] != skey:
            srows, scols, svals, sub, skeys = _speed_rows(pr, cuts, self.n_ball_rows)
            self._parts[0] = (np.concatenate([self.ball_rows, srows]), np.concatenate([self.ball_cols, scols]),
                              np.concatenate([self.ball_vals, svals]), np.concatenate([self.ball_ub, sub]),
                              np.concatenate([self.ball_keys, skeys.astype(np.int64)]))
            self._part_keys[0] = skey
        pre_rows, pre_cols, pre_vals, pre_ub, pre_keys = self._parts[0]
        nb = pre_ub.size
        ckey = tuple((s_, c.tobytes()) for s_, c in enumerate(cps) if c.shape[0])
        if self._part_keys[1] != ckey:
            self._parts[1] = self._corridor_rows(pr, cps, 0)
            self._part_keys[1] = ckey
        R, seg, frac, rcp, ccols, crows, cvals_n, roff, rkeys = self._parts[1]
        crows = crows + nb
        gseg, gfrac, grows, gcols, gkeys = _ground_rows(pr, ground_cuts, nb + R)
        rows_all = np.concatenate([pre_rows, crows.reshape(-1), grows])
        cols_all = np.concatenate([pre_cols, ccols.reshape(-1), gcols])
        m = nb + R + gseg.size
        red = self.red[cols_all]
        isfree = red >= 0
        fx = ~isfree
        st = dict(m=m, R=R, seg=seg.astype(int), frac=frac, rcp=rcp, cvals_n=cvals_n.reshape(R, 18),
                  fixed_rows=rows_all[fx], fixed_x=self.x_fixed[cols_all[fx]],
                  ub=np.concatenate([pre_ub, roff, -self.ground_levels[gseg]]), isfree=isfree,
                  free_rows=rows_all[isfree], free_cols=red[isfree], rows_all=rows_all, cols_all=cols_all,
                  pre_vals=pre_vals, keys=np.concatenate([pre_keys, rkeys, gkeys]).astype(np.int64),
                  gseg=gseg, gfrac=gfrac, g_free=(self.red[gcols] >= 0).reshape(-1, 6))
        self._rows_key, self._rows = key, st
        return st


def hessian_values(pr: MinJerkProblem, L: Layout, T: np.ndarray) -> dict:
    """P's CSC data, its upper triangle's, the band, q and the fixed-fixed part of the cost for
    durations T (kept on the layout for the next rounds of a solve with the same durations)."""
    tkey = T.tobytes()
    if L._p_key == tkey:
        return L._p_val
    hs = hermite_jerk_hessians(T).reshape(-1)  # (S, 6, 6), the same for each axis
    pdata = np.bincount(L.p_inv, weights=2.0 * hs[L.ff_h], minlength=L.p_nnz)
    pu = pdata[L.p_up]
    band = np.zeros((L.bw + 1) * L.nf)
    band[L.band_idx] = pu
    q = np.bincount(L.fc_r, weights=2.0 * hs[L.fc_h] * L.fc_x, minlength=L.nf)
    fixed_cost = float((hs[L.cc_h] * L.cc_xr * L.cc_xc).sum())
    L._p_key, L._p_val = tkey, dict(pdata=pdata, pu=pu, band=band.reshape(L.bw + 1, L.nf), q=q,
                                    fixed_cost=fixed_cost, M=hermite_matrices(T))
    return L._p_val


def _ground_rows(pr: MinJerkProblem, ground_cuts: list[np.ndarray] | None, r0: int):
    """The ground cuts' rows from row ``r0`` on, in segment order (the entries of z of the
    segment's six Hermite variables): (segment (G,), fraction (G,), rows (6 G,), cols (6 G,), keys (G,))."""
    used = [s_ for s_, c in enumerate(ground_cuts or ()) if len(c) and np.isfinite(pr.ground_floor_m[s_])]
    if not used:
        z = np.zeros(0, dtype=np.int64)
        return z, np.zeros(0), z, z, z
    n = np.array([len(ground_cuts[s_]) for s_ in used], dtype=np.int64)
    seg = np.repeat(np.array(used, dtype=np.int64), n)
    frac = np.concatenate([np.asarray(ground_cuts[s_], dtype=float) for s_ in used])
    idx = np.arange(seg.size) - np.repeat(np.cumsum(n) - n, n)
    cols = (9 * seg[:, None] + _CP_LOCAL[None, :, 2]).reshape(-1)  # z of the local j
    rows = np.repeat(r0 + np.arange(seg.size), 6)
    return seg, frac, rows, cols, GROUND_KEY + (seg * 4096 + idx) * 64


def _row_values(pr: MinJerkProblem, L: Layout, T: np.ndarray, M: np.ndarray, checkpoints, speed_cuts,
                rows_key=None, ground_cuts=None):
    """(row structure, G's CSC data, h) for durations T (M: their Hermite matrices) and a
    checkpoint / speed-cut / ground-cut set."""
    st = L.rows(pr, checkpoints, speed_cuts, key=rows_key, ground_cuts=ground_cuts)
    parts, ub = [st["pre_vals"]], st["ub"]
    if st["R"]:
        seg = st["seg"]
        W = hermite_position_weights(st["frac"] * T[seg], T[seg], M[seg])  # (C, 6)
        parts.append((np.repeat(W[st["rcp"]], 3, axis=1) * st["cvals_n"]).reshape(-1))
    if st["gseg"].size:  # -z(tau) <= -floor, over the norm of its free weights
        seg = st["gseg"]
        W = hermite_position_weights(st["gfrac"] * T[seg], T[seg], M[seg])  # (G, 6)
        nrm = np.sqrt(np.sum(np.where(st["g_free"], W, 0.0) ** 2, axis=1))
        nrm = np.where(nrm > 0.0, nrm, 1.0)
        parts.append((-W / nrm[:, None]).reshape(-1))
        ub = ub.copy()
        ub[ub.size - seg.size :] /= nrm
    vals = np.concatenate(parts) if len(parts) > 1 else parts[0]
    isfree = st["isfree"]
    h = ub - np.bincount(st["fixed_rows"], weights=vals[~isfree] * st["fixed_x"], minlength=st["m"])
    return st, vals[isfree], h


def _check_durations(pr: MinJerkProblem, durations) -> np.ndarray:
    T = np.asarray(durations, dtype=float).reshape(-1)
    if T.size != pr.n_segments:
        raise MinJerkError(f"need {pr.n_segments} durations, got {T.size}")
    return T


def _sparse_qp(L: Layout, pv: dict, st: dict, gvals: np.ndarray, h: np.ndarray) -> QPData:
    """QPData from the Hessian values, the row structure, the rows' free entries (COO order) and h."""
    nf, m = L.nf, st["m"]
    if "inv" not in st:  # the rows' CSC pattern (kept with the structure)
        _, st["inv"], st["indices"], st["indptr"] = csc_pattern(st["free_rows"], st["free_cols"], (m, nf))
    adata = np.zeros(st["indices"].size)
    adata[st["inv"]] = gvals
    if "csc" not in pv:  # the same durations: the same matrices
        pv["csc"] = (sp.csc_matrix((pv["pdata"], L.p_indices, L.p_indptr), shape=(nf, nf)),
                     sp.csc_matrix((pv["pu"], L.pu_indices, L.pu_indptr), shape=(nf, nf)))
    P_full, P = pv["csc"]
    G = sp.csc_matrix((adata, st["indices"], st["indptr"]), shape=(m, nf))
    return QPData(P_full, P, pv["q"], G, h, L.free, L.x_fixed, st["keys"], pv["band"], (L, pv, st, gvals))


def assemble_qp(problem: MinJerkProblem, durations: np.ndarray, checkpoints: list[np.ndarray] | None = None,
                *, speed_cuts: dict[int, np.ndarray] | None = None, layout: Layout | None = None,
                rows_key=None, ground_cuts: list[np.ndarray] | None = None) -> QPData:
    """Assemble the reduced QP (1) for the given durations and corridor checkpoints (pure).

    checkpoints[s]: (C, 4) rows ``[fraction, n_x, n_y, n_z]`` of segment s: at local time
    ``fraction * T_s`` the position satisfies the cutting plane ``n . (p - A) <= r`` (n along the
    radial direction, orthogonal to the axis: tangent to the corridor's circle for a unit n,
    to the circle of radius ``r / |n|`` for ``|n| > 1``), or, for n = 0, lies in the polygon
    inscribed in the circle.
    speed_cuts[k]: (C, 3) unit normals n of cuts ``n . v_k <= (1 - SPEED_CUT_MARGIN) knot_speed_max[k]``
    on the velocity of knot k.
    ground_cuts[s]: (C,) fractions of segment s where ``z(fraction * T_s) >= level`` (the leg's
    floor and a margin, :func:`..ground.ground_cut_levels`; none where the floor is nan).
    layout: the problem's :class:`Layout` (kept by the solver across assemblies).
    rows_key: a key for the checkpoint, speed-cut and ground-cut set that changes whenever they
    change (the solver's count of changes), instead of comparing their bytes (None: compared).
    """
    pr = problem
    L = layout or Layout(pr)
    T = _check_durations(pr, durations)
    pv = hessian_values(pr, L, T)
    st, gvals, h = _row_values(pr, L, T, pv["M"], checkpoints, speed_cuts, rows_key, ground_cuts)
    return _sparse_qp(L, pv, st, gvals, h)


@dataclass(frozen=True, eq=False)
class DenseQP:
    """The numbers of :class:`QPData` in dense arrays, for problems of a few dozen free variables
    (a receding window), where building scipy.sparse matrices cost more than the solve.

    P_full: (n_f, n_f) ndarray, the same entries as QPData's (summed in the same order);
    G: (m, n_f) ndarray; q, h, free, x_fixed, row_keys, P_band as in :class:`QPData`;
    fixed_cost: the part of ``x^T H x`` from fixed-fixed pairs. :meth:`sparse` gives the
    :class:`QPData` of the same numbers (built on first use, for OSQP).
    """

    P_full: np.ndarray
    q: np.ndarray
    G: np.ndarray
    h: np.ndarray
    free: np.ndarray
    x_fixed: np.ndarray
    row_keys: np.ndarray
    P_band: np.ndarray
    fixed_cost: float
    _parts: tuple = field(repr=False, default=())
    _sparse: list = field(repr=False, default_factory=list)

    def p_values(self) -> dict:
        """What depends on the durations alone (:func:`hessian_values`' dict, kept for the
        next rounds of the same durations: a caller may keep its own results there)."""
        return self._parts[1]

    def sparse(self) -> QPData:
        """The same QP as scipy.sparse matrices (:class:`QPData`), built once."""
        if not self._sparse:
            self._sparse.append(_sparse_qp(*self._parts))
        return self._sparse[0]


def assemble_qp_dense(problem: MinJerkProblem, durations: np.ndarray, checkpoints: list[np.ndarray] | None = None,
                      *, speed_cuts: dict[int, np.ndarray] | None = None, layout: Layout | None = None,
                      rows_key=None, ground_cuts: list[np.ndarray] | None = None) -> DenseQP:
    """:func:`assemble_qp` into dense arrays (:class:`DenseQP`): the same entries, no sparse matrix.

    rows_key: a key for the checkpoint, speed-cut and ground-cut set that changes whenever they change
    (the solver's count of changes), instead of comparing their bytes (None: compared).
    """
    pr = problem
    L = layout or Layout(pr)
    T = _check_durations(pr, durations)
    pv = hessian_values(pr, L, T)
    nf = L.nf
    if "dense" not in pv:
        Pd = np.zeros(nf * nf)
        Pd[L.p_dense_idx] = pv["pdata"]
        pv["dense"] = Pd.reshape(nf, nf)
    st, gvals, h = _row_values(pr, L, T, pv["M"], checkpoints, speed_cuts, rows_key, ground_cuts)
    if "g_flat" not in st:
        st["g_flat"] = st["free_rows"].astype(np.int64) * nf + st["free_cols"]
    Gd = np.zeros(st["m"] * nf)
    Gd[st["g_flat"]] = gvals
    return DenseQP(pv["dense"], pv["q"], Gd.reshape(st["m"], nf), h, L.free, L.x_fixed, st["keys"], pv["band"],
                   pv["fixed_cost"], (L, pv, st, gvals, h))


def row_segments(keys: np.ndarray) -> np.ndarray:
    """The segment each inequality row belongs to, from its key (ball and speed rows: the segment
    that ends at their knot, knot 0's the first; corridor and ground rows: their segment)."""
    keys = np.asarray(keys, dtype=np.int64)
    corr = keys >= CORRIDOR_KEY
    spd = (keys >= SPEED_KEY) & ~corr
    knot = np.where(spd, keys - SPEED_KEY, keys) // 64
    cut = (keys - np.where(keys >= GROUND_KEY, GROUND_KEY, CORRIDOR_KEY)) // (64 * 4096)
    return np.where(corr, cut, np.maximum(knot - 1, 0))


def infeasible_error(qp: "QPData | DenseQP", err) -> MinJerkError:
    """The user's error for an infeasible QP (1) (``err``: the backend's ``InfeasibleError``):
    ``leg`` is the first segment (the problem's 0-based index; the callers add their offsets) of
    the rows that cannot all hold (the row the active-set method could not add and its working
    set), and the message says how many legs they span."""
    rows = [r for r in ((err.row,) if err.row is not None else ()) + err.rows if 0 <= r < qp.row_keys.size]
    segs = np.unique(row_segments(qp.row_keys[np.array(rows, dtype=np.int64)])) if rows else np.zeros(0, dtype=int)
    span = int(segs[-1] - segs[0]) + 1 if segs.size else 0
    where = "" if not span else " of this leg" if span == 1 else f" of this leg and the next {span - 1}"
    return MinJerkError("minimum-jerk QP is infeasible: the autonext balls, corridor checkpoints and ground cuts" + where
                        + " cannot all hold with the fixed waypoints; widen the corridor or the autonext radius, "
                        "or lower the reference speed", leg=int(segs[0]) if segs.size else None)
