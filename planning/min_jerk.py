"""Minimum-jerk trajectory for given times of flight: the QP (1) of Sec. III-A.

Parametrisation (DESIGN.md, after the paper's ref. [2]): the unknowns are the position, velocity
and acceleration ``(p, v, a)`` at every knot (knot ``k`` is the validation of waypoint ``k`` of
the problem); segment ``s`` is the quintic Hermite joining knot ``s`` to knot ``s + 1`` in
``durations[s]`` seconds. Continuity up to the acceleration holds by construction, and

* stop (and W0): ``p = W``, ``v = 0``, ``a = 0`` are fixed variables;
* lock: ``p = W`` is fixed;
* constrained (the receding-horizon start P_i, Sec. III-C): ``p, v, a`` given, fixed;
* autonext: ``p`` inside the ball of the waypoint's radius, through an inscribed polyhedron
  (``n . (p - W) <= rho`` for the face normals ``n``, ``rho`` chosen so that every vertex lies on
  or inside the ball);
* corridor of a leg: at checkpoints (local times on the segment), the position satisfies a
  cutting plane tangent to the corridor's cylinder (the line through the leg's two waypoints,
  radius r) at the radial direction where the exact check found the excursion (or, for
  checkpoints given in advance, the regular polygon inscribed in the circle). A checkpoint
  position is linear in the knot variables, so these rows are linear; the tangent planes are
  outer approximations, which the exact check and further cuts tighten to the tolerance, and
  never cut off a fixed state that lies inside the corridor.

The cost ``int ||jerk||^2 dt = x^T H x`` is exact: each segment contributes the 6x6 jerk Gram
matrix of the quintic Hermite (per axis), so ``H`` is block-banded. Fixed variables are
eliminated, so the equalities hold exactly; what is left is ``min 1/2 x_f^T P x_f + q^T x_f``
s.t. ``G x_f <= h``. Without inequalities, or when the equality-constrained optimum already
satisfies them, it is one banded Cholesky solve (knot-major ordering: P is block-tridiagonal,
bandwidth <= 17), cost linear in N. Otherwise the active set comes from the previous solve or
from OSQP (set up once per sparsity pattern, then updated and warm-started), and an exact polish
solves the KKT system on it (feasibility and multiplier signs checked, a few set corrections);
the dual active-set method of Goldfarb and Idnani is the exact fallback. An interior stop fixes
its knot's whole state, so the QP separates there into independent blocks, each solved alone.

Beyond the paper: after each solve the corridors are checked exactly (the squared distance to
the axis is a polynomial per segment, maximised from its derivative's roots) and a checkpoint
(cutting plane) is added at every excursion's argmax, then the QP is solved again, until no
excursion above ``corridor_tol_m`` is left.
"""
from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass
from enum import Enum

import numpy as np
import osqp
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .flight_plan import FlightPlan, PlanError, WaypointType
from .polynomial import PiecewisePolynomial, quintic_hermite_matrix

# LAPACK routines called directly (the same ones scipy.linalg's lu_factor / lu_solve /
# solveh_banded call, without their per-call validation, which dominated small solves)
_GETRF, _GETRS, _PBSV, _PBTRF, _PBTRS, _POTRF, _POTRS, _TRTRS = sla.get_lapack_funcs(
    ("getrf", "getrs", "pbsv", "pbtrf", "pbtrs", "potrf", "potrs", "trtrs"), (np.zeros((1, 1)),))


def _cho_factor(M: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor of a symmetric positive-definite M (LAPACK potrf; LinAlgError if not)."""
    c, info = _POTRF(M, lower=1, clean=1, overwrite_a=0)
    if info != 0:
        raise np.linalg.LinAlgError(f"potrf: info {info}")
    return c


def _cho_solve(c: np.ndarray, b: np.ndarray) -> np.ndarray:
    """M^-1 b from the lower factor of :func:`_cho_factor` (LAPACK potrs)."""
    return _POTRS(c, b, lower=1)[0]


def _tri_lower_solve(L: np.ndarray, b: np.ndarray) -> np.ndarray:
    """L^-1 b for a lower-triangular L (LAPACK trtrs)."""
    return _TRTRS(L, b, lower=1)[0]

__all__ = [
    "KnotKind",
    "MinJerkError",
    "MinJerkProblem",
    "MinJerkSolution",
    "MinJerkSolver",
    "QPData",
    "assemble_qp",
    "ball_polyhedron",
    "batch_poly_max",
    "hermite_jerk_hessians",
    "hermite_matrices",
    "hermite_position_weights",
    "problem_from_plan",
    "solve_min_jerk",
]


class MinJerkError(PlanError):
    """The minimum-jerk QP could not be solved (infeasible constraints or a solver failure)."""


class KnotKind(str, Enum):
    STOP = "stop"
    LOCK = "lock"
    AUTONEXT = "autonext"
    CONSTRAINED = "constrained"


# --------------------------------------------------------------------------- Hermite algebra
def _jerk_gram_unit() -> np.ndarray:
    """6x6 Hessian of int_0^1 j^2 in the Hermite variables (p0, v0, a0, p1, v1, a1), T = 1."""
    M = quintic_hermite_matrix(1.0)
    # j(tau) = 6 c3 + 24 c4 tau + 60 c5 tau^2; Gram of (6, 24 tau, 60 tau^2) on [0, 1]
    f = np.array([6.0, 24.0, 60.0])
    G = np.zeros((6, 6))
    for m in range(3):
        for n in range(3):
            G[3 + m, 3 + n] = f[m] * f[n] / (m + n + 1)
    return M.T @ G @ M


_H_UNIT = _jerk_gram_unit()


def hermite_matrices(durations: np.ndarray) -> np.ndarray:
    """Stack (S, 6, 6) of :func:`quintic_hermite_matrix` for every duration, vectorised."""
    T = np.asarray(durations, dtype=float).reshape(-1)
    if np.any(~(T > 0)):
        raise MinJerkError(f"segment durations must be > 0, got {T}")
    out = np.zeros((T.size, 6, 6))
    T2, T3, T4, T5 = T**2, T**3, T**4, T**5
    out[:, 0, 0] = 1.0
    out[:, 1, 1] = 1.0
    out[:, 2, 2] = 0.5
    for row, vals in ((3, (-10 / T3, -6 / T2, -1.5 / T, 10 / T3, -4 / T2, 0.5 / T)),
                      (4, (15 / T4, 8 / T3, 1.5 / T2, -15 / T4, 7 / T3, -1.0 / T2)),
                      (5, (-6 / T5, -3 / T4, -0.5 / T3, 6 / T5, -3 / T4, 0.5 / T3))):
        for col, v in enumerate(vals):
            out[:, row, col] = v
    return out


def hermite_jerk_hessians(durations: np.ndarray) -> np.ndarray:
    """(S, 6, 6) exact jerk-cost Hessians per segment and axis, Eq. (1): int_0^T j^2 = s^T H s.

    By time scaling, ``H(T) = D H(1) D / T^5`` with ``D = diag(1, T, T^2, 1, T, T^2)``.
    """
    T = np.asarray(durations, dtype=float).reshape(-1)
    D = np.stack([np.ones_like(T), T, T**2, np.ones_like(T), T, T**2], axis=1)
    return D[:, :, None] * _H_UNIT[None] * D[:, None, :] / T[:, None, None] ** 5


def hermite_position_weights(tau: np.ndarray, durations: np.ndarray) -> np.ndarray:
    """(C, 6) weights w with p(tau) = w . (p0, v0, a0, p1, v1, a1) on a segment of given duration."""
    tau = np.asarray(tau, dtype=float).reshape(-1)
    M = hermite_matrices(durations)
    powers = tau[:, None] ** np.arange(6)[None, :]
    return np.einsum("ck,ckj->cj", powers, M)


# --------------------------------------------------------------------------- exact maxima
@functools.lru_cache(maxsize=None)
def _bernstein_matrix(K: int) -> np.ndarray:
    """(K, K) B with ``b = B a``: the Bernstein coefficients on [0, 1] of the power coefficients a."""
    B = np.zeros((K, K))
    for j in range(K):
        for k in range(j + 1):
            B[j, k] = math.comb(j, k) / math.comb(K - 1, k)
    return B


SCREEN_MIN_ROWS = 64  # batches smaller than this skip the Bernstein screen (its own calls cost more there)


def batch_poly_max(coeffs: np.ndarray, durations: np.ndarray, *, interior: bool = False, screen: bool = True):
    """Exact maxima of S scalar polynomials (rows of ``coeffs``, lowest order first) on [0, T_s].

    Vectorised version of :func:`poly_max_on_interval`: in the scaled time ``sigma = tau / T``
    the candidates are both ends and the real parts of all roots of the derivative (eigenvalues
    of the companion matrices), clipped to [0, 1]. Every candidate is a point of the interval
    and is evaluated exactly, so the result is never above the true maximum and equals it up to
    the (second-order) effect of the roots' rounding. Returns ``(values, argmax_tau)``; with
    ``interior``, also the largest value at the derivative's real roots strictly inside the
    interval (the largest interior local maximum; -inf where there is none).
    screen: rows whose Bernstein coefficients certify the maximum at an end (or, with
    ``interior``, a monotone polynomial) skip the root-finding (the same results; False, or a
    batch of fewer than ``SCREEN_MIN_ROWS`` rows: every row by its roots).
    """
    c = np.asarray(coeffs, dtype=float)
    T = np.asarray(durations, dtype=float).reshape(-1)
    S, K = c.shape
    cs = c * T[:, None] ** np.arange(K)[None, :]
    if screen and K > 2 and S >= SCREEN_MIN_ROWS:
        # the convex-hull property of the Bernstein form on [0, 1]: where every Bernstein
        # coefficient is at most the larger end value, the maximum is that end value; where
        # they are monotone, so is the polynomial (no interior critical point). Such rows need
        # no root-finding; the others are solved exactly below.
        B = cs @ _bernstein_matrix(K).T
        ends = np.maximum(B[:, 0], B[:, -1])
        if interior:
            D = np.diff(B, axis=1)
            easy = np.all(D >= 0.0, axis=1) | np.all(D <= 0.0, axis=1)
        else:
            easy = np.max(B[:, 1:-1], axis=1) <= ends
        if np.any(easy):
            hard = np.flatnonzero(~easy)
            e = np.flatnonzero(easy)
            p1 = np.sum(cs[e], axis=1)  # p(1) in the scaled time
            top = np.where(p1 > cs[e, 0], p1, cs[e, 0])
            val = np.empty(S)
            arg = np.empty(S)
            val[e] = top
            arg[e] = np.where(p1 > cs[e, 0], T[e], 0.0)
            inn = np.full(S, -np.inf)
            if hard.size:
                res = batch_poly_max(c[hard], T[hard], interior=interior, screen=False)
                val[hard], arg[hard] = res[0], res[1]
                if interior:
                    inn[hard] = res[2]
            return (val, arg, inn) if interior else (val, arg)
    cands = [np.zeros((S, 1)), np.ones((S, 1))]
    if K > 2:
        d = cs[:, 1:] * np.arange(1, K)[None, :]  # derivative, degree K - 2
        scale = np.max(np.abs(d), axis=1, keepdims=True)
        scale[scale == 0] = 1.0
        d = d / scale
        n = d.shape[1] - 1
        lead = d[:, -1].copy()
        tiny = np.abs(lead) < 1e-12
        lead[tiny] = 1e-12  # a (near) degree drop becomes a far-away spurious root
        comp = np.zeros((S, n, n))
        if n > 1:
            idx = np.arange(n - 1)
            comp[:, idx + 1, idx] = 1.0
        comp[:, :, -1] = -d[:, :-1] / lead[:, None]
        roots = np.linalg.eigvals(comp)
        cands.append(np.clip(roots.real, 0.0, 1.0))
    sig = np.concatenate(cands, axis=1)
    vals = np.zeros_like(sig)
    for k in range(K - 1, -1, -1):
        vals = vals * sig + cs[:, k : k + 1]
    i = np.argmax(vals, axis=1)
    r = np.arange(S)
    if not interior:
        return vals[r, i], sig[r, i] * T
    inner = np.full(S, -np.inf)
    if K > 2:
        rv = roots.real
        ok = (rv > 1e-9) & (rv < 1.0 - 1e-9) & (np.abs(roots.imag) <= 1e-7 * np.maximum(1.0, np.abs(rv)))
        if np.any(ok):
            inner = np.max(np.where(ok, vals[:, 2:], -np.inf), axis=1)
    return vals[r, i], sig[r, i] * T, inner


def squared_norm_coeffs(q: np.ndarray) -> np.ndarray:
    """(S, 2K-1) coefficients of ||q(t)||^2 for vector polynomials q (S, 3, K)."""
    S, _, K = q.shape
    out = np.zeros((S, 2 * K - 1))
    for m in range(K):
        out[:, m : m + K] += np.einsum("sa,sak->sk", q[:, :, m], q)
    return out


# --------------------------------------------------------------------------- polyhedra
def ball_polyhedron(n_faces: int) -> tuple[np.ndarray, float]:
    """Face normals (F, 3) and offset factor f: {x : n . x <= f R} lies inside the ball of radius R.

    n_faces: 6 (cube), 14 (cube + octahedron: axis pairs and the 8 diagonals) or 26 (also the
    12 edge directions). f = 1 / (largest vertex norm of {n . x <= 1}), so the polyhedron is
    inscribed: its vertices lie on the sphere.
    """
    return _ball_normals(n_faces), _inscribed_factor(n_faces)


def _ball_normals(n_faces: int) -> np.ndarray:
    dirs = [np.array(v, dtype=float) for v in itertools.product((-1, 0, 1), repeat=3) if any(v)]
    by_kind = {1: [], 2: [], 3: []}
    for v in dirs:
        by_kind[int(np.count_nonzero(v))].append(v / np.linalg.norm(v))
    if n_faces == 6:
        normals = by_kind[1]
    elif n_faces == 14:
        normals = by_kind[1] + by_kind[3]
    elif n_faces == 26:
        normals = by_kind[1] + by_kind[3] + by_kind[2]
    else:
        raise ValueError(f"ball_faces must be 6, 14 or 26, got {n_faces}")
    return np.array(normals)


@functools.lru_cache(maxsize=None)
def _inscribed_factor(n_faces: int) -> float:
    N = _ball_normals(n_faces)
    return 1.0 / _circumradius(N)


def _circumradius(N: np.ndarray) -> float:
    """Largest vertex norm of the polytope {x : N x <= 1} (enumerating triples of faces)."""
    best = 0.0
    for i, j, k in itertools.combinations(range(len(N)), 3):
        A = N[[i, j, k]]
        if abs(np.linalg.det(A)) < 1e-9:
            continue
        x = np.linalg.solve(A, np.ones(3))
        if np.all(N @ x <= 1.0 + 1e-9):
            best = max(best, float(np.linalg.norm(x)))
    return best


def _orthonormal_pair(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(u, a)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(u, e1)


# --------------------------------------------------------------------------- the problem
@dataclass(frozen=True)
class MinJerkProblem:
    """Inputs of QP (1) for K knots / K - 1 segments (SI units).

    positions: (K, 3) waypoint positions (stop/lock targets, autonext ball centres).
    kinds: K knot kinds; knot 0 must be stop or constrained.
    radii: (K,) autonext radii [m] (nan elsewhere).
    corridor_radii: (K-1,) corridor radius per segment [m] (nan: no corridor).
    corridor_axes: (K-1, 2, 3) two points on each corridor's axis (the leg's waypoints).
    start_state: (3, 3) rows p, v, a of a constrained knot 0, else None.
    ball_faces: face count of the inscribed ball polyhedron (6, 14, 26).
    corridor_faces: side count of the polygon inscribed in a corridor's circle (>= 4).
    waypoint_index: (K,) index in the flight plan of each knot's waypoint.
    knot_speed_max: (K,) bound on the speed at each knot whose velocity is free (lock, autonext)
    [m/s], nan for none; a knot joins two legs, so the smaller of their reference speeds. Beyond
    the paper: QP (1) alone chooses the knot velocities with no regard for the legs' speeds, and
    for a slow leg between fast ones it chose knot speeds far above the slow leg's bound, which
    (2) could only answer by stretching the slow leg (up to 5 times its length / speed on long
    random plans). Enforced by cutting planes ``n . v_k <= (1 - SPEED_CUT_MARGIN) knot_speed_max[k]``
    along the knot's velocity, added by :class:`MinJerkSolver` where the exact speed comes
    within ``SPEED_CUT_TRIGGER`` of the bound (the exact knot speed stays a constraint of (2),
    "junction_speed").
    """

    positions: np.ndarray
    kinds: tuple[KnotKind, ...]
    radii: np.ndarray
    corridor_radii: np.ndarray
    corridor_axes: np.ndarray
    start_state: np.ndarray | None = None
    ball_faces: int = 14
    corridor_faces: int = 12
    waypoint_index: np.ndarray | None = None
    knot_speed_max: np.ndarray | None = None

    def __post_init__(self) -> None:
        P = np.array(self.positions, dtype=float)
        K = P.shape[0]
        if P.shape != (K, 3) or K < 2:
            raise MinJerkError(f"positions must be (K>=2, 3), got {P.shape}")
        kinds = tuple(KnotKind(k) for k in self.kinds)
        if len(kinds) != K:
            raise MinJerkError(f"need {K} knot kinds, got {len(kinds)}")
        if kinds[0] not in (KnotKind.STOP, KnotKind.CONSTRAINED):
            raise MinJerkError("knot 0 must be a stop or a constrained state")
        if any(k is KnotKind.CONSTRAINED for k in kinds[1:]):
            raise MinJerkError("only knot 0 may be a constrained state")
        radii = np.array(self.radii, dtype=float).reshape(K)
        for i, k in enumerate(kinds):
            if k is KnotKind.AUTONEXT and not radii[i] > 0:
                raise MinJerkError(f"knot {i}: an autonext knot needs a radius > 0, got {radii[i]}")
        cr = np.array(self.corridor_radii, dtype=float).reshape(K - 1)
        ca = np.array(self.corridor_axes, dtype=float).reshape(K - 1, 2, 3)
        ss = None
        if kinds[0] is KnotKind.CONSTRAINED:
            if self.start_state is None:
                raise MinJerkError("a constrained knot 0 needs a start_state (p, v, a)")
            ss = np.array(self.start_state, dtype=float).reshape(3, 3)
            if not np.all(np.isfinite(ss)):
                raise MinJerkError("start_state must be finite")
        if self.corridor_faces < 4:
            raise MinJerkError(f"corridor_faces must be >= 4, got {self.corridor_faces}")
        ball_polyhedron(self.ball_faces)  # validates
        wi = np.arange(K) if self.waypoint_index is None else np.asarray(self.waypoint_index, dtype=int)
        vk = np.full(K, np.nan) if self.knot_speed_max is None else np.array(self.knot_speed_max, dtype=float)
        if vk.shape != (K,) or np.any(vk[np.isfinite(vk)] <= 0) or np.any(np.isinf(vk)):
            raise MinJerkError(f"knot_speed_max must be {K} values > 0 [m/s] or nan, got {vk}")
        for name, v in (("positions", P), ("radii", radii), ("corridor_radii", cr), ("corridor_axes", ca),
                        ("start_state", ss), ("waypoint_index", wi), ("knot_speed_max", vk)):
            if v is not None:
                v.setflags(write=False)
                object.__setattr__(self, name, v)
        object.__setattr__(self, "kinds", kinds)

    @property
    def n_knots(self) -> int:
        return int(self.positions.shape[0])

    def part(self, a: int, b: int) -> "MinJerkProblem":
        """Knots a..b (segments a..b-1) as a problem of their own: a and b interior stops or the ends."""
        if not 0 <= a < b < self.n_knots:
            raise MinJerkError(f"part {a}..{b} is not inside knots 0..{self.n_knots - 1}")
        return MinJerkProblem(self.positions[a : b + 1], self.kinds[a : b + 1], self.radii[a : b + 1],
                              self.corridor_radii[a:b], self.corridor_axes[a:b], self.start_state if a == 0 else None,
                              self.ball_faces, self.corridor_faces, self.waypoint_index[a : b + 1],
                              self.knot_speed_max[a : b + 1])

    @property
    def n_segments(self) -> int:
        return self.n_knots - 1


def problem_from_plan(
    plan: FlightPlan,
    first: int = 0,
    last: int | None = None,
    *,
    start_state: np.ndarray | None = None,
    force_final_stop: bool = True,
    ball_faces: int = 14,
    corridor_faces: int = 12,
    speed_limits: np.ndarray | None = None,
) -> MinJerkProblem:
    """The QP inputs for waypoints ``first..last`` of ``plan`` (a receding-horizon window).

    start_state: (p, v, a) replacing waypoint ``first`` by a constrained state (Sec. III-C).
    force_final_stop: the last waypoint becomes a stop (every receding window, Sec. III-C, and
    the end of the whole plan, where the trajectory ends and the vehicle holds its position).
    The corridor of a leg keeps the axis through the leg's two waypoints, also when its first
    waypoint was replaced by a constrained state.
    speed_limits: (last - first,) the clamped reference speeds of the window's legs [m/s]; each
    interior knot's speed is then bounded by the smaller of its two legs' (``knot_speed_max``).
    """
    wps = plan.waypoints
    last = len(wps) - 1 if last is None else last
    if not 0 <= first < last <= len(wps) - 1:
        raise MinJerkError(f"window {first}..{last} is not inside waypoints 0..{len(wps) - 1}")
    sel = wps[first : last + 1]
    kinds = []
    for j, w in enumerate(sel):
        k = KnotKind(w.type.value)
        if j == 0:
            k = KnotKind.CONSTRAINED if start_state is not None else KnotKind.STOP
        elif j == len(sel) - 1 and force_final_stop:
            k = KnotKind.STOP
        kinds.append(k)
    radii = np.array([w.radius if (w.type is WaypointType.AUTONEXT and w.radius) else np.nan for w in sel])
    cr = np.array([w.corridor if w.corridor is not None else np.nan for w in sel[1:]])
    pos = np.stack([w.position for w in sel])
    axes = np.stack([pos[:-1], pos[1:]], axis=1)
    vk = None
    if speed_limits is not None:
        vl = np.asarray(speed_limits, dtype=float).reshape(-1)
        if vl.size != last - first:
            raise MinJerkError(f"need {last - first} speed limits for window {first}..{last}, got {vl.size}")
        vk = np.full(len(sel), np.nan)
        vk[1:-1] = np.minimum(vl[:-1], vl[1:])
    return MinJerkProblem(pos, tuple(kinds), radii, cr, axes, start_state, ball_faces, corridor_faces,
                          np.arange(first, last + 1), vk)


# --------------------------------------------------------------------------- assembly
@dataclass(frozen=True)
class QPData:
    """Reduced QP: min 1/2 x_f^T P x_f + q^T x_f s.t. A x_f <= u (l = -inf), fixed x_c eliminated.

    P_full: (n_f, n_f) symmetric, scipy CSC; P: its upper triangle (OSQP). A: CSC. P_band: the
    upper band of P_full in the storage of ``scipy.linalg.solveh_banded`` (knot-major ordering:
    the Hessian is block-tridiagonal, bandwidth <= 17). x_fixed: full-length vector with the fixed
    values (zeros at free positions); free: indices of the free variables; row_keys: a stable key
    per inequality row (ball face, corridor checkpoint face).
    """

    P_full: sp.csc_matrix
    P: sp.csc_matrix
    q: np.ndarray
    A: sp.csc_matrix
    l: np.ndarray
    u: np.ndarray
    free: np.ndarray
    x_fixed: np.ndarray
    row_keys: np.ndarray
    P_band: np.ndarray | None = None


_CORRIDOR_KEY = 1 << 40
_SPEED_KEY = 1 << 39  # row keys of the knot-speed cuts (a group per knot, apart from its ball)
SPEED_CUT_MARGIN = 1e-2  # knot-speed cuts sit this fraction inside the bound: the exact speed stays below it
SPEED_CUT_TRIGGER = 5e-3  # a knot faster than (1 - this) of its bound gets a cut along its velocity


def _var(knot, deriv, axis):
    return 9 * np.asarray(knot) + 3 * np.asarray(deriv) + np.asarray(axis)


def _csc_plan(rows: np.ndarray, cols: np.ndarray, shape: tuple[int, int]):
    """CSC pattern of COO entries: (order of the unique entries, inverse map, indices, indptr)."""
    m, n = shape
    key = cols.astype(np.int64) * m + rows
    uniq, inv = np.unique(key, return_inverse=True)
    indices = (uniq % m).astype(np.int32)
    indptr = np.searchsorted(uniq // m, np.arange(n + 1)).astype(np.int32)
    return uniq, inv.ravel(), indices, indptr


class _Layout:
    """Index bookkeeping that depends only on the problem (not on the durations).

    The sparsity of P (and its upper triangle, and its banded storage) is fixed by the problem,
    so each solve only scatters the new values; the inequality rows' structure is cached per
    checkpoint set (it changes only when a checkpoint is added).
    """

    def __init__(self, pr: MinJerkProblem) -> None:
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
        # Hessian COO pattern: segment s, axis a, local j (row) and l (column)
        S = pr.n_segments
        s, a, j, l = np.meshgrid(np.arange(S), np.arange(3), np.arange(6), np.arange(6), indexing="ij")
        self.h_rows = _var(s + j // 3, j % 3, a).reshape(-1)
        self.h_cols = _var(s + l // 3, l % 3, a).reshape(-1)
        rr, cc = self.red[self.h_rows], self.red[self.h_cols]
        self.ff = (rr >= 0) & (cc >= 0)
        self.fc = (rr >= 0) & (cc < 0)
        self.cc_mask = (rr < 0) & (cc < 0)
        self.ff_r, self.ff_c = rr[self.ff], cc[self.ff]
        self.fc_r, self.fc_c = rr[self.fc], self.h_cols[self.fc]
        nf = self.free.size
        self.nf = nf
        uniq, self.p_inv, self.p_indices, self.p_indptr = _csc_plan(self.ff_r, self.ff_c, (nf, nf))
        pr_, pc_ = uniq % max(nf, 1), uniq // max(nf, 1)
        self.p_nnz = uniq.size
        up = pr_ <= pc_
        self.p_up = np.flatnonzero(up)
        _, _, self.pu_indices, self.pu_indptr = _csc_plan(pr_[up], pc_[up], (nf, nf))
        self.bw = int(np.max(pc_[up] - pr_[up])) if nf else 0
        self.band_idx = (self.bw + pr_[up] - pc_[up]) * nf + pc_[up]  # flat index in (bw + 1, nf)
        self.fc_x = x_fixed[self.fc_c]
        # autonext rows (independent of durations)
        N, f = ball_polyhedron(pr.ball_faces)
        rows, cols, vals, ub, keys = [], [], [], [], []
        r0 = 0
        for k, kind in enumerate(pr.kinds):
            if kind is not KnotKind.AUTONEXT:
                continue
            F = N.shape[0]
            rows.append(np.repeat(np.arange(r0, r0 + F), 3))
            cols.append(np.tile(_var(k, 0, np.arange(3)), F))
            vals.append(N.reshape(-1))
            ub.append(N @ pr.positions[k] + f * pr.radii[k])
            keys.append(k * 64 + np.arange(F))
            r0 += F
        self.n_ball_rows = r0
        self.speed_knots = [k for k, kind in enumerate(pr.kinds)
                            if kind in (KnotKind.AUTONEXT, KnotKind.LOCK) and np.isfinite(pr.knot_speed_max[k])]
        self.speed_knots_arr = np.array(self.speed_knots, dtype=np.int64)
        cat = (lambda z, dt: np.concatenate(z) if z else np.zeros(0, dtype=dt))
        self.ball_rows, self.ball_cols = cat(rows, int), cat(cols, int)
        self.ball_vals, self.ball_ub = cat(vals, float), cat(ub, float)
        self.ball_keys = cat(keys, np.int64)
        # corridor polygon normals per segment (F, 3) and offsets
        self.corr_normals = []
        self.corr_offsets = []
        nfc = pr.corridor_faces
        ang = 2 * np.pi * np.arange(nfc) / nfc
        for s_ in range(S):
            A0, B0 = pr.corridor_axes[s_]
            u = B0 - A0
            u = u / np.linalg.norm(u)
            e1, e2 = _orthonormal_pair(u)
            Nn = np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2
            self.corr_normals.append(Nn)
            r = pr.corridor_radii[s_]
            self.corr_offsets.append(Nn @ A0 + (r * math.cos(math.pi / nfc) if np.isfinite(r) else np.inf))
        self._rows_key = None
        self._rows = None
        self._p_key = None  # the durations of the last P assembled (kept for the next round)
        self._p_val = None

    def rows(self, pr: MinJerkProblem, checkpoints: list[np.ndarray] | None,
             speed_cuts: dict[int, np.ndarray] | None = None):
        """Structure of the inequality rows for a checkpoint and speed-cut set (cached while unchanged)."""
        cps = [] if checkpoints is None else [np.asarray(c, dtype=float).reshape(-1, 4) for c in checkpoints]
        cuts = {} if speed_cuts is None else speed_cuts
        key = (tuple((s_, c.tobytes()) for s_, c in enumerate(cps) if c.shape[0] and np.isfinite(pr.corridor_radii[s_])),
               tuple((k, c.tobytes()) for k, c in sorted(cuts.items())))
        if key == self._rows_key:
            return self._rows
        # knot-speed cuts n . v_k <= (1 - SPEED_CUT_MARGIN) knot_speed_max[k] (unit n): after the balls
        r0 = self.n_ball_rows
        ks = sorted(cuts)
        if ks:
            Fk = np.array([cuts[k].shape[0] for k in ks], dtype=np.int64)
            kr = np.repeat(np.array(ks, dtype=np.int64), Fk)  # the knot of each cut
            loc = np.arange(kr.size) - np.repeat(np.cumsum(Fk) - Fk, Fk)  # its index at the knot
            srows = np.repeat(r0 + np.arange(kr.size), 3)
            scols = _var(np.repeat(kr, 3), 1, np.tile(np.arange(3), kr.size))
            svals = np.concatenate([cuts[k] for k in ks]).reshape(-1)
            sub = (1.0 - SPEED_CUT_MARGIN) * pr.knot_speed_max[kr]
            skeys = _SPEED_KEY + kr * 64 + loc
            r0 += int(kr.size)
        else:
            srows = scols = skeys = np.zeros(0, dtype=np.int64)
            svals = sub = np.zeros(0)
        pre_rows = np.concatenate([self.ball_rows, srows])
        pre_cols = np.concatenate([self.ball_cols, scols])
        pre_vals = np.concatenate([self.ball_vals, svals])
        pre_ub = np.concatenate([self.ball_ub, sub])
        pre_keys = np.concatenate([self.ball_keys, skeys.astype(np.int64)])
        # corridor checkpoints, in segment order: a cutting plane tangent to the corridor's
        # circle, orthogonal to the radial direction n of the excursion found there,
        # n . (p - A) <= r (one row), or, for n = 0, the inscribed polygon (corridor_faces rows)
        used = [s_ for s_, cp in enumerate(cps) if cp.shape[0] and np.isfinite(pr.corridor_radii[s_])]
        ncp = int(sum(cps[s_].shape[0] for s_ in used))
        nb = r0
        if ncp:
            allc = np.concatenate([cps[s_] for s_ in used])
            seg = np.repeat(np.array(used, dtype=np.int64), [cps[s_].shape[0] for s_ in used])
            cidx = np.concatenate([np.arange(cps[s_].shape[0]) for s_ in used])
            frac = allc[:, 0]
            nrm = allc[:, 1:]
            poly = ~np.any(nrm != 0.0, axis=1)
            F = np.where(poly, pr.corridor_faces, 1)
            rcp = np.repeat(np.arange(ncp), F)
            local = np.arange(rcp.size) - np.repeat(np.cumsum(F) - F, F)  # face index within its checkpoint
            rn = nrm[rcp].copy()
            roff = np.einsum("ij,ij->i", nrm, pr.corridor_axes[seg, 0]) + pr.corridor_radii[seg]
            roff = roff[rcp]
            for c in np.flatnonzero(poly):  # the inscribed polygon (initial checkpoints only)
                sel = rcp == c
                rn[sel] = self.corr_normals[seg[c]]
                roff[sel] = self.corr_offsets[seg[c]]
            rkeys = [_CORRIDOR_KEY + ((seg[rcp] * 4096 + cidx[rcp]) * 64 + local)]
            R = rn.shape[0]
            jj, aa = np.meshgrid(np.arange(6), np.arange(3), indexing="ij")  # (6, 3): local j, axis a
            rseg = seg[rcp]
            ccols = _var(rseg[:, None, None] + jj[None] // 3, jj[None] % 3, aa[None])  # (R, 6, 3)
            crows = np.broadcast_to(nb + np.arange(R)[:, None, None], ccols.shape)
            cvals_n = np.broadcast_to(rn[:, None, :], ccols.shape)  # normal component per entry
        else:
            R = 0
            seg = frac = np.zeros(0)
            rcp = np.zeros(0, dtype=int)
            ccols = crows = np.zeros((0, 6, 3), dtype=int)
            cvals_n = np.zeros((0, 6, 3))
            roff = np.zeros(0)
        rows_all = np.concatenate([pre_rows, crows.reshape(-1)])
        cols_all = np.concatenate([pre_cols, ccols.reshape(-1)])
        m = nb + R
        red = self.red[cols_all]
        isfree = red >= 0
        _, inv, indices, indptr = _csc_plan(rows_all[isfree], red[isfree], (m, self.nf))
        st = dict(m=m, R=R, seg=seg.astype(int), frac=frac, rcp=rcp, cvals_n=cvals_n.reshape(R, 18),
                  ub=np.concatenate([pre_ub, roff]), isfree=isfree, inv=inv, indices=indices,
                  indptr=indptr, rows_all=rows_all, cols_all=cols_all, pre_vals=pre_vals,
                  keys=np.concatenate([pre_keys] + (rkeys if ncp else [])).astype(np.int64),
                  pattern=(indptr.tobytes(), indices.tobytes()))
        self._rows_key, self._rows = key, st
        return st


def assemble_qp(problem: MinJerkProblem, durations: np.ndarray, checkpoints: list[np.ndarray] | None = None,
                *, speed_cuts: dict[int, np.ndarray] | None = None, _layout: _Layout | None = None) -> QPData:
    """Assemble the reduced QP (1) for the given durations and corridor checkpoints (pure).

    checkpoints[s]: (C, 4) rows ``[fraction, n_x, n_y, n_z]`` of segment s: at local time
    ``fraction * T_s`` the position satisfies the cutting plane ``n . (p - A) <= r`` (n along the
    radial direction, orthogonal to the axis: tangent to the corridor's circle for a unit n,
    to the circle of radius ``r / |n|`` for ``|n| > 1``), or, for n = 0, lies in the polygon
    inscribed in the circle.
    speed_cuts[k]: (C, 3) unit normals n of cuts ``n . v_k <= (1 - SPEED_CUT_MARGIN) knot_speed_max[k]``
    on the velocity of knot k.
    """
    pr = problem
    L = _layout or _Layout(pr)
    T = np.asarray(durations, dtype=float).reshape(-1)
    if T.size != pr.n_segments:
        raise MinJerkError(f"need {pr.n_segments} durations, got {T.size}")
    nf = L.nf
    tkey = T.tobytes()
    if L._p_key == tkey:  # the same durations as the last assembly (a later round of one solve)
        P_full, P, q, band = L._p_val
    else:
        Hs = hermite_jerk_hessians(T)  # (S, 6, 6)
        hv = np.broadcast_to(Hs[:, None], (pr.n_segments, 3, 6, 6)).reshape(-1)
        pdata = np.bincount(L.p_inv, weights=2.0 * hv[L.ff], minlength=L.p_nnz)
        P_full = sp.csc_matrix((pdata, L.p_indices, L.p_indptr), shape=(nf, nf))
        pu = pdata[L.p_up]
        P = sp.csc_matrix((pu, L.pu_indices, L.pu_indptr), shape=(nf, nf))
        band = np.zeros((L.bw + 1) * nf)
        band[L.band_idx] = pu
        q = np.bincount(L.fc_r, weights=2.0 * hv[L.fc] * L.fc_x, minlength=nf)
        L._p_key, L._p_val = tkey, (P_full, P, q, band)
    st = L.rows(pr, checkpoints, speed_cuts)
    m = st["m"]
    if st["R"]:
        seg = st["seg"]
        W = hermite_position_weights(st["frac"] * T[seg], T[seg])  # (C, 6)
        cv = (np.repeat(W[st["rcp"]], 3, axis=1) * st["cvals_n"]).reshape(-1)
        vals = np.concatenate([st["pre_vals"], cv])
    else:
        vals = st["pre_vals"]
    isfree = st["isfree"]
    adata = np.zeros(st["indices"].size)
    adata[st["inv"]] = vals[isfree]
    A = sp.csc_matrix((adata, st["indices"], st["indptr"]), shape=(m, nf))
    h = st["ub"] - np.bincount(st["rows_all"][~isfree], weights=vals[~isfree] * L.x_fixed[st["cols_all"][~isfree]],
                               minlength=m)
    return QPData(P_full, P, q, A, np.full(m, -np.inf), h, L.free, L.x_fixed, st["keys"],
                  band.reshape(L.bw + 1, nf))


# --------------------------------------------------------------------------- exact polish
DENSE_KKT_MAX = 400  # KKT systems up to this size are factorised densely (less overhead)


def kkt_on_active_set(P: sp.csc_matrix, q: np.ndarray, A: sp.csr_matrix, u: np.ndarray, idx: np.ndarray,
                      *, delta: float = 1e-10, refine: int = 3) -> tuple[np.ndarray, np.ndarray] | None:
    """min 1/2 x^T P x + q^T x s.t. A_W x = u_W: one sparse direct solve of the KKT system.

    ``[[P, A_W^T], [A_W, -delta I]]`` is factorised by SuperLU, or by a dense LU when small
    (at most ``DENSE_KKT_MAX`` rows), (quasi-definite: the small
    regularisation keeps it nonsingular when rows of W are dependent, e.g. several faces at a
    vertex of a ball's polyhedron) and iterative refinement against the exact (unregularised)
    system removes the regularisation's error. Returns ``(x, multipliers)``, or None when the
    factorisation fails.
    """
    n = P.shape[0]
    w = idx.size
    Aw = A[idx]
    rhs = np.concatenate([-q, u[idx]])
    dense = isinstance(P, np.ndarray)
    if dense or n + w <= DENSE_KKT_MAX:  # small (a block between stops, a receding window): dense LU
        K0 = np.zeros((n + w, n + w))
        K0[:n, :n] = P if dense else P.toarray()
        if w:
            Awd = Aw if isinstance(Aw, np.ndarray) else Aw.toarray()
            K0[n:, :n] = Awd
            K0[:n, n:] = Awd.T
        K = K0.copy()
        K[np.arange(n, n + w), np.arange(n, n + w)] = -delta
        lu, piv, info = _GETRF(K, overwrite_a=1)  # LAPACK getrf/getrs, as lu_factor/lu_solve call them
        if info < 0:
            return None
        z, info = _GETRS(lu, piv, rhs, trans=0, overwrite_b=0)
        tiny = 1e-13 * (1.0 + float(np.abs(rhs).max()))
        for _ in range(refine if w else 0):
            r = rhs - K0 @ z
            if float(np.abs(r).max()) <= tiny:
                break
            z = z + _GETRS(lu, piv, r, trans=0, overwrite_b=1)[0]
        if not np.all(np.isfinite(z)):
            return None
        return z[:n], z[n:]
    K0 = sp.bmat([[P, Aw.T], [Aw, None]], format="csc") if w else sp.csc_matrix(P)
    K = (K0 - sp.diags(np.concatenate([np.zeros(n), np.full(w, delta)]), format="csc")) if w else K0
    try:
        lu = spla.splu(K)
    except RuntimeError:
        return None
    z = lu.solve(rhs)
    for _ in range(refine if w else 0):
        z = z + lu.solve(rhs - K0 @ z)
    if not np.all(np.isfinite(z)):
        return None
    return z[:n], z[n:]


BANDED_KKT_MIN = 60  # a polish with at least this many variables and a narrow band of P: Schur complement


class _BandedKKT:
    """KKT solves on working sets through the banded Cholesky factor of P (factorised once).

    For ``[[P, A_W^T], [A_W, -delta I]]`` with P block-banded (QP (1) in knot-major order):
    ``Z = P^-1 A_W^T`` by banded solves, the small Schur complement ``A_W Z + delta I`` by a
    dense LU, and the same iterative refinement against the unregularised system as
    :func:`kkt_on_active_set`, so the result is the same KKT solution to rounding, at
    O(n bw^2 + n bw w + w^3) instead of O((n + w)^3).
    """

    def __init__(self, P: np.ndarray, bw: int) -> None:
        n = P.shape[0]
        ab = np.zeros((bw + 1, n))
        for d in range(bw + 1):
            ab[bw - d, d:] = np.diagonal(P, d)
        self.cf, info = _PBTRF(ab, lower=0, overwrite_ab=1)
        self.ok = info == 0
        self.P = P
        self.forget_columns()

    def forget_columns(self) -> None:
        """Drop the kept columns P^-1 a_i (rows whose data changed under the same key)."""
        self._zcache: dict[int, int] = {}
        self._zcols = np.zeros((self.cf.shape[1], 64))

    @classmethod
    def from_band(cls, band: np.ndarray, P) -> "_BandedKKT":
        """From the upper band storage of P (``QPData.P_band``); P (dense or sparse) for refinement."""
        self = cls.__new__(cls)
        self.cf, info = _PBTRF(band, lower=0, overwrite_ab=0)
        self.ok = info == 0
        self.P = P
        self.forget_columns()
        return self

    def _psolve(self, b: np.ndarray) -> np.ndarray:
        return _PBTRS(self.cf, b, lower=0)[0]

    def solve(self, q: np.ndarray, Ad: np.ndarray, u: np.ndarray, idx: np.ndarray, *, delta: float = 1e-10,
              refine: int = 3, keys: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray] | None:
        """KKT solve on the rows ``idx`` of ``Ad``. keys: stable keys of those rows (the row's data
        must not change while its key is the same, as for the rows of QP (1) at fixed durations):
        the columns P^-1 a_i are then kept across calls, and only new rows cost a banded solve."""
        n = q.size
        w = idx.size
        r1, r2 = -q, u[idx]
        if w == 0:
            x = self._psolve(r1[:, None])[:, 0]
            return (x, np.zeros(0)) if np.all(np.isfinite(x)) else None
        Aw = Ad[idx]
        if keys is None:
            Z = self._psolve(np.ascontiguousarray(Aw.T))
        else:
            cache = self._zcache
            kl = keys.tolist()
            new = [j for j, k in enumerate(kl) if k not in cache]
            if new:
                Zn = self._psolve(np.ascontiguousarray(Aw[new].T))
                c0 = len(cache)
                if c0 + len(new) > self._zcols.shape[1]:
                    grown = np.zeros((n, 2 * (c0 + len(new))))
                    grown[:, :c0] = self._zcols[:, :c0]
                    self._zcols = grown
                self._zcols[:, c0 : c0 + len(new)] = Zn
                for c_, j in enumerate(new):
                    cache[kl[j]] = c0 + c_
            Z = self._zcols[:, [cache[k] for k in kl]]
        Sm = Aw @ Z
        Sm[np.arange(w), np.arange(w)] += delta
        lu, piv, info = _GETRF(Sm, overwrite_a=1)
        if info < 0:
            return None

        def msolve(b1, b2):
            y = self._psolve(b1[:, None])[:, 0]
            lam = _GETRS(lu, piv, Aw @ y - b2, trans=0, overwrite_b=1)[0]
            return y - Z @ lam, lam

        x, lam = msolve(r1, r2)
        tiny = 1e-13 * (1.0 + max(float(np.abs(r1).max()) if n else 0.0, float(np.abs(r2).max())))
        for _ in range(refine):
            e1 = r1 - self.P @ x - Aw.T @ lam
            e2 = r2 - Aw @ x
            if max(float(np.abs(e1).max()), float(np.abs(e2).max())) <= tiny:
                break
            dx, dl = msolve(e1, e2)
            x, lam = x + dx, lam + dl
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(lam))):
            return None
        return x, lam


def _bandwidth(P) -> int:
    """Upper bandwidth of a square sparse (CSC) or dense matrix."""
    if isinstance(P, np.ndarray):
        r, c = np.nonzero(P)
    else:
        Pc = sp.csc_matrix(P)
        r = Pc.indices
        c = np.repeat(np.arange(Pc.shape[1]), np.diff(Pc.indptr))
    return int(np.max(np.abs(c - r))) if r.size else 0


def polish_active_set(P: sp.csc_matrix, q: np.ndarray, A, u: np.ndarray, working: np.ndarray,
                      *, groups: np.ndarray | None = None, max_iter: int = 8,
                      tol: float = 1e-9, factor: "_BandedKKT | None" = None,
                      keys: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, bool]:
    """Exact solution from a guessed active set (OSQP's, or the previous solve's): KKT solves.

    Solves the equality-constrained KKT system on the working set W (:func:`kkt_on_active_set`);
    the result is optimal when every row holds (``A x <= u + tol (1 + |u|)``) and every multiplier
    is non-negative (``>= -tol max(1, |lambda|)``). Otherwise the row with the most negative
    multiplier leaves W, or, with none negative, the most violated row of each violated group
    (``groups``: one ball or one corridor checkpoint; rows of a group are faces of one
    polyhedron) joins it, and the KKT system is solved again, at most ``max_iter`` times. Returns ``(x, working, ok)``; not ok:
    the caller falls back to :func:`active_set_qp`.
    factor: the banded factorisation of P (``_BandedKKT.from_band``) when the caller has it (the
    solver keeps one per set of durations, for all its polishes and rounds); keys: the rows'
    stable keys, with which the factor keeps P^-1 a_i per row across its polishes.
    """
    banded = None
    if factor is not None and factor.ok and P.shape[0] + A.shape[0] <= 2 * DENSE_KKT_MAX:
        banded = factor
        Acsr = A if isinstance(A, np.ndarray) else A.toarray()
    elif P.shape[0] + A.shape[0] <= 2 * DENSE_KKT_MAX:
        if P.shape[0] >= BANDED_KKT_MIN:
            bw = _bandwidth(P)
            if 4 * bw <= P.shape[0]:
                banded = bw
        P = P if isinstance(P, np.ndarray) else P.toarray()
        Acsr = A if isinstance(A, np.ndarray) else A.toarray()
        if banded is not None:
            banded = _BandedKKT(P, banded)
            if not banded.ok:
                banded = None
    else:
        Acsr = sp.csr_matrix(A)
    W = np.asarray(working, dtype=bool).copy()
    g = np.arange(u.size) if groups is None else np.asarray(groups)
    x = None
    for _ in range(max_iter):
        idx = np.flatnonzero(W)
        res = None
        if banded is not None:
            res = banded.solve(q, Acsr, u, idx, keys=None if keys is None or banded is not factor else keys[idx])
        if res is None:
            res = kkt_on_active_set(P, q, Acsr, u, idx)
        if res is None:
            break
        x, lam = res
        r = Acsr @ x - u
        viol = r > tol * (1.0 + np.abs(u))
        neg = lam < -tol * max(1.0, float(np.max(np.abs(lam)))) if lam.size else np.zeros(0, dtype=bool)
        if not np.any(viol) and not np.any(neg):
            return x, W, True
        if np.any(neg):
            # drop the most negative multiplier only (dropping several at once, next to
            # dependent rows such as the faces at a polyhedron's vertex, makes the set cycle)
            W[idx[int(np.argmin(lam))]] = False
        elif np.any(viol):
            vi = np.flatnonzero(viol)
            order = vi[np.argsort(-r[vi], kind="stable")]
            _, first = np.unique(g[order], return_index=True)
            W[order[first]] = True
    return (np.zeros(P.shape[0]) if x is None else x), W, False


# --------------------------------------------------------------------------- active set
class _WorkingSet:
    """Rows A_W, columns P^-1 A_W^T and the Cholesky factor of S = A_W P^-1 A_W^T of a working set.

    Preallocated buffers; a row is added with a rank-one extension of the factor (O(w^2)) and
    deleted by moving the last row into its place and refactoring (O(w^3) / 3).
    """

    def __init__(self, n: int, m: int) -> None:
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

    def _factor(self) -> None:
        w = self.w
        try:
            self._L = _cho_factor(self._S[:w, :w]) if w else np.zeros((0, 0))
        except np.linalg.LinAlgError:
            self._L = None  # dependent rows (warm start): least squares until the next change

    def reset(self, active, Aw, Zw) -> None:
        self.w = 0
        self._grow(len(active))
        self.w = len(active)
        self.active = [int(j) for j in active]
        self._Aw[: self.w], self._Zw[:, : self.w] = Aw, Zw
        self._S[: self.w, : self.w] = Aw @ Zw
        self._factor()

    def solve(self, b: np.ndarray) -> np.ndarray:
        if self._L is None:
            return np.linalg.lstsq(self._S[: self.w, : self.w], b, rcond=None)[0]
        return _cho_solve(self._L, b) if self.w else np.zeros(0)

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
            l = _tri_lower_solve(self._L, c) if w else np.zeros(0)
            d2 = d - float(l @ l)
            if d2 > 1e-14 * max(d, 1e-300):
                L = np.zeros((w + 1, w + 1))
                L[:w, :w] = self._L
                L[w, :w] = l
                L[w, w] = np.sqrt(d2)
                self._L = L
                return
        self._factor()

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
            self._factor()


def active_set_qp(P, q: np.ndarray, A, u: np.ndarray, working: np.ndarray,
                  *, groups: np.ndarray | None = None, max_iter: int = 0,
                  tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray, bool, int]:
    """Exact solution of min 1/2 x^T P x + q^T x s.t. A x <= u (P positive definite).

    Goldfarb-Idnani dual active-set method (finite, no cycling): from a dual-feasible start
    (the unconstrained minimum, or the minimum on a warm-start ``working`` set with every
    negative multiplier dropped), add the most violated row, moving primal and dual variables
    along the KKT directions with partial steps that drop a row whose multiplier reaches zero.
    P is factorised once (dense Cholesky for small problems, sparse LU else); the KKT systems
    of the working set W are solved through the Schur complement ``A_W P^-1 A_W^T`` (small).
    ``groups`` is accepted for interface stability and unused. Returns
    ``(x, working, converged, steps)``; converged means every row holds within
    ``tol (1 + |u|)`` with non-negative multipliers, i.e. optimal.
    """
    n = P.shape[0]
    m = A.shape[0]
    if isinstance(P, np.ndarray):
        cf = _cho_factor(P)
        psolve = lambda b: _cho_solve(cf, b)
        Ar = A if isinstance(A, np.ndarray) else A.toarray()
        row = lambda j: Ar[j]
        Amul = lambda x: Ar @ x
    else:
        lu = spla.splu(sp.csc_matrix(P))
        psolve = lu.solve
        Acsr = sp.csr_matrix(A)
        row = lambda j: Acsr[j].toarray().ravel()
        Amul = lambda x: Acsr @ x
    limit = max_iter if max_iter > 0 else 10 * m + 50
    x0 = psolve(-q)
    active = [int(j) for j in np.flatnonzero(np.asarray(working, dtype=bool))]
    ws = _WorkingSet(n, m)
    if active:
        Aw0 = Ar[active] if isinstance(P, np.ndarray) else Acsr[active].toarray()
        Zw0 = psolve(np.ascontiguousarray(Aw0.T)).reshape(n, len(active))
        ws.reset(active, Aw0, Zw0)
    steps = 0
    # dual-feasible start: the minimum on the warm-start set, dropping negative multipliers
    while True:
        steps += 1
        if ws.w:
            lam = ws.solve(ws.Aw @ x0 - u[ws.active])
            x = x0 - ws.Zw @ lam
        else:
            lam, x = np.zeros(0), x0.copy()
        if not ws.w or np.min(lam) >= 0.0:
            break
        for k in sorted(np.flatnonzero(lam < 0.0), reverse=True):  # any dual-feasible start will do
            ws.drop(int(k), refactor=False)
        ws._factor()  # once for all the rows dropped
    active = ws.active
    lam = np.maximum(lam, 0.0)
    while steps < limit:
        slack = u - Amul(x)
        if active:
            slack[np.asarray(active)] = np.inf
        p = int(np.argmin(slack)) if m else 0
        if m == 0 or slack[p] >= -tol * (1.0 + abs(u[p])):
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
            sp_ = float(u[p] - ap @ x)
            t2 = -sp_ / zn if zn > 1e-10 * float(ap @ zp) else np.inf
            t1, k = np.inf, -1
            if active:
                pos = rr > 1e-12 * max(1.0, float(np.max(np.abs(rr))))
                if np.any(pos):
                    ratios = np.where(pos, lam / np.where(pos, rr, 1.0), np.inf)
                    k = int(np.argmin(ratios))
                    t1 = float(ratios[k])
            if not np.isfinite(t1) and not np.isfinite(t2):
                raise MinJerkError("minimum-jerk QP is infeasible: the autonext balls and corridor checkpoints "
                                   "cannot all hold with the fixed waypoints")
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


# --------------------------------------------------------------------------- the solution
@dataclass(frozen=True)
class MinJerkSolution:
    """Solution of QP (1).

    trajectory: one quintic per segment.  knot_states: (K, 3, 3) rows p, v, a per knot.
    corridor_excursion_m: (S,) largest exact distance outside each segment's corridor (0: none).
    autonext_distance_m: (K,) exact distance of each autonext knot from its waypoint (nan else).
    n_checkpoints: corridor checkpoints in the last QP.  solves: linear/QP solves used.
    osqp_calls: how many of them were OSQP.  cost: int ||jerk||^2 dt.
    """

    trajectory: PiecewisePolynomial
    knot_states: np.ndarray
    corridor_excursion_m: np.ndarray
    autonext_distance_m: np.ndarray
    n_checkpoints: int
    solves: int
    osqp_calls: int
    cost: float

    @property
    def max_corridor_excursion_m(self) -> float:
        return float(np.max(self.corridor_excursion_m)) if self.corridor_excursion_m.size else 0.0


def trajectory_from_knots(x: np.ndarray, durations: np.ndarray) -> tuple[PiecewisePolynomial, np.ndarray]:
    """Quintic-Hermite trajectory (and its (S, 3, 6) coefficients) from the full knot vector."""
    T = np.asarray(durations, dtype=float)
    K = T.size + 1
    X = x.reshape(K, 3, 3)  # knot, deriv, axis
    loc = np.concatenate([X[:-1], X[1:]], axis=1)  # (S, 6, 3)
    coef = np.einsum("sij,sja->sai", hermite_matrices(T), loc)
    return PiecewisePolynomial(T, coef), coef


def corridor_excursions(problem: MinJerkProblem, coef: np.ndarray, durations: np.ndarray,
                        segments: np.ndarray | None = None):
    """Exact (excursion_m (S,), argmax_tau (S,)) of the distance to each corridor's axis minus its radius.

    segments: (S,) bool, only these segments are checked (the others get 0).

    A segment whose Bernstein control points (in its scaled time) all lie inside the corridor's
    cylinder lies inside it (the convex-hull property; the cylinder is convex): excursion 0,
    without the root-finding.
    """
    pr = problem
    S = pr.n_segments
    exc = np.zeros(S)
    taus = np.zeros(S)
    fin = np.isfinite(pr.corridor_radii)
    has = np.flatnonzero(fin if segments is None else fin & segments)
    if has.size == 0:
        return exc, taus
    T = np.asarray(durations, dtype=float)
    K = coef.shape[2]
    cs = coef[has] * T[has, None, None] ** np.arange(K)
    ctrl = np.einsum("jk,sak->saj", _bernstein_matrix(K), cs) - pr.corridor_axes[has, 0][:, :, None]
    ax = pr.corridor_axes[has, 1] - pr.corridor_axes[has, 0]
    ax = ax / np.linalg.norm(ax, axis=1, keepdims=True)
    d2 = np.sum(ctrl**2, axis=1) - np.einsum("saj,sa->sj", ctrl, ax) ** 2
    has = has[~np.all(d2 <= pr.corridor_radii[has, None] ** 2, axis=1)]
    if has.size == 0:
        return exc, taus
    A0 = pr.corridor_axes[has, 0]
    u = pr.corridor_axes[has, 1] - A0
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    r = coef[has].copy()
    r[:, :, 0] -= A0
    # distance^2 = ||r||^2 - (r . u)^2
    ru = np.einsum("sak,sa->sk", r, u)
    sq = squared_norm_coeffs(r)
    for m in range(ru.shape[1]):
        sq[:, m : m + ru.shape[1]] -= ru[:, m : m + 1] * ru
    vals, tau = batch_poly_max(sq, np.asarray(durations)[has], screen=False)  # screened above already
    exc[has] = np.maximum(np.sqrt(np.maximum(vals, 0.0)) - pr.corridor_radii[has], 0.0)
    taus[has] = tau
    return exc, taus


# --------------------------------------------------------------------------- the solver
class _OsqpState:
    """An OSQP set-up, its sparsity pattern and warm start (one per block solved alone)."""

    def __init__(self) -> None:
        self._osqp = None
        self._pattern = None
        self._warm = None


class MinJerkSolver:
    """Stateful solver of QP (1) for one problem: OSQP set up once, updated and warm-started.

    The corridor checkpoints it adds are kept (as fractions of their segment) for later calls
    with other durations, which keeps the QP's sparsity, so OSQP is only updated.

    corridor_tol_m: an excursion above this is fixed by a new checkpoint.  max_rounds: limit on
    the checkpoint-insertion rounds per solve.  eps: OSQP's absolute/relative tolerance (its
    solution is then polished, i.e. re-solved exactly on its active set).  corridor_margin: a new
    checkpoint's cut is tangent to the corridor's circle shrunk by this fraction of its radius
    (1 %: less conservative than the 12-gon inscribed in the circle, 3.4 %, used before; one row
    instead of twelve, and the bulge between checkpoints stays inside, so excursions settle in
    fewer rounds).  split_at_stops: a problem with interior stops is solved as one solver per
    stop-to-stop block (True: a block whose durations did not change is not touched), or as one
    QP whose array work spans every block and whose violated blocks are finished alone (False:
    what the lockstep parts of (2) use, one solve per round for all parts; the same solutions).
    """

    def __init__(self, problem: MinJerkProblem, *, corridor_tol_m: float = 1e-6, max_rounds: int = 30,
                 eps: float = 1e-4, initial_checkpoints: int = 0, corridor_margin: float = 0.01,
                 split_at_stops: bool = True) -> None:
        self.problem = problem
        self.corridor_tol_m = float(corridor_tol_m)
        self.max_rounds = int(max_rounds)
        self.osqp_max_iter = 400
        self.polish_iter = 6
        self.warm_polish_iter = 12
        # above this many free variables OSQP's ADMM was measured to stall on QP (1) (a long
        # chain of quintics is ill-conditioned: at ~1300 variables 4000 iterations did not reach
        # the active set), so large problems go from the previous active set to the exact
        # dual active-set method directly
        self.osqp_max_vars = 600
        self.eps = float(eps)
        if not 0.0 <= corridor_margin < 0.5:
            raise MinJerkError(f"corridor_margin must be in [0, 0.5), got {corridor_margin}")
        self.corridor_margin = float(corridor_margin)
        self._initial_checkpoints = int(initial_checkpoints)
        # an interior stop fixes the whole state of its knot, so QP (1) separates there into
        # independent blocks: each gets its own solver (small, well-conditioned QPs, warm starts
        # per block), and a block whose durations did not change is not solved again
        K = problem.n_knots
        cuts = [k for k in range(1, K - 1) if problem.kinds[k] is KnotKind.STOP] if split_at_stops else []
        self._blocks: list[tuple[int, int, MinJerkSolver]] = []
        if cuts:
            opts = dict(corridor_tol_m=corridor_tol_m, max_rounds=max_rounds, eps=eps,
                        initial_checkpoints=initial_checkpoints, corridor_margin=corridor_margin)
            for a, b in zip([0] + cuts, cuts + [K - 1]):
                self._blocks.append((a, b, MinJerkSolver(problem.part(a, b), **opts)))
        else:
            self._layout = _Layout(problem)
            # solved jointly (split_at_stops=False), the QP still separates at interior stops:
            # the block of each segment and free variable, so that only the blocks the direct
            # solution violates are finished, each alone (_qp_solve_joint)
            stops = np.zeros(K, dtype=np.int64)
            stops[1:-1] = [kind is KnotKind.STOP for kind in problem.kinds[1:-1]]
            self._seg_block = np.cumsum(stops)[:-1]  # segment s starts after the stops at knots 1..s
            self.n_blocks = int(self._seg_block[-1]) + 1 if K > 1 else 1
            knot_block = np.concatenate([[0], self._seg_block])  # knot k >= 1: the block of segment k - 1
            vb = knot_block[self._layout.free // 9]  # non-decreasing: the variables are knot-major
            self._var_block = vb
            self._block_nf = np.bincount(vb, minlength=self.n_blocks).astype(np.int64)
            self._block_v0 = np.concatenate([[0], np.cumsum(self._block_nf)[:-1]]).astype(np.int64)
            # where each entry of P (CSC order, fixed by the problem) goes in its block's dense matrix
            L = self._layout
            pc = np.repeat(np.arange(L.nf), np.diff(L.p_indptr))
            pb = vb[pc]
            self._p_off = np.concatenate([[0], np.cumsum(self._block_nf**2)]).astype(np.int64)
            self._p_flat = (self._p_off[pb] + (L.p_indices - self._block_v0[pb]) * self._block_nf[pb]
                            + (pc - self._block_v0[pb]))
            self._p_size = int(self._p_off[-1])
            bounds = np.searchsorted(self._seg_block, np.arange(self.n_blocks + 1))
            self._block_segs = [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]
        self.reset()

    def reset(self) -> None:
        """Forget checkpoints, the OSQP set-up and its warm start."""
        if self._blocks:
            for _, _, blk in self._blocks:
                blk.reset()
            self._cache: list = [None] * len(self._blocks)
            self._aggregate()
            return
        S = self.problem.n_segments
        base = (np.arange(1, self._initial_checkpoints + 1) / (self._initial_checkpoints + 1))
        self.checkpoints = [np.column_stack([base, np.zeros((base.size, 3))])
                            if np.isfinite(self.problem.corridor_radii[s]) else np.zeros((0, 4))
                            for s in range(S)]
        self.speed_cuts: dict[int, np.ndarray] = {}
        self._osqp = None
        self._pattern = None
        self._warm = None
        self._block_osqp: dict[int, _OsqpState] = {}
        self._block_active: dict[int, np.ndarray] = {}
        self._block_cache: dict[int, tuple] = {}
        self._ex_key = None
        self._ex = None
        self._rows_gen = 0  # bumped when rows change under the same keys (the block cache's key)
        self._active_keys = np.zeros(0, dtype=np.int64)
        self.total_active_set = 0
        self.refused_checkpoints = 0
        self.total_solves = 0
        self.total_osqp = 0
        self.total_polish = 0
        self.total_warm_polish = 0
        self.total_osqp_polish = 0

    # -- linear algebra
    def _direct(self, qp: QPData, factor: "_BandedKKT | None" = None) -> np.ndarray:
        """The equality-constrained minimum: one banded Cholesky solve (block-tridiagonal P), O(N)."""
        if qp.free.size == 0:
            return np.zeros(0)
        if factor is not None and factor.ok:
            return factor._psolve(-qp.q[:, None])[:, 0]
        band = qp.P_band
        if band.shape[0] > 2:  # LAPACK pbsv, as solveh_banded calls it (ptsv for a tridiagonal band)
            _, x, info = _PBSV(band, -qp.q, lower=0, overwrite_ab=0, overwrite_b=1)
            if info == 0:
                return x
            return spla.spsolve(qp.P_full, -qp.q)
        try:
            return sla.solveh_banded(band, -qp.q, lower=False, check_finite=False)
        except np.linalg.LinAlgError:
            return spla.spsolve(qp.P_full, -qp.q)

    def _osqp_solve(self, qp: QPData, x0: np.ndarray, state=None):
        """OSQP on the reduced QP, shifted to the equality-constrained minimum ``x0``.

        In ``d = x - x0`` the QP is ``min 1/2 d^T P d`` s.t. ``A d <= u - A x0`` (``P x0 + q = 0``):
        its data are of the size of the correction, not of the waypoints' coordinates, which
        OSQP's relative tolerances need. Set up once per sparsity pattern, then updated and
        warm-started (x and y of the last solve). Returns ``(x, y, status)``, x None on failure.
        state: where the OSQP object, its pattern and warm start are kept (default: this solver;
        a block solved alone keeps its own).
        """
        st = self if state is None else state
        pattern = (qp.A.indptr.tobytes(), qp.A.indices.tobytes())
        ub = qp.u - qp.A @ x0
        if st._osqp is None or pattern != st._pattern:
            st._osqp = osqp.OSQP()
            st._osqp.setup(qp.P, np.zeros(qp.q.size), qp.A, qp.l, ub, verbose=False, eps_abs=self.eps,
                           eps_rel=self.eps, polishing=False, max_iter=self.osqp_max_iter, scaling=10,
                           warm_starting=True)
            st._pattern = pattern
            if st._warm is not None and st._warm[0].size == qp.P.shape[0]:
                st._osqp.warm_start(x=st._warm[0] - x0)
        else:
            st._osqp.update(Px=qp.P.data, Ax=qp.A.data, u=ub)
            if st._warm is not None and st._warm[0].size == qp.P.shape[0]:
                st._osqp.warm_start(x=st._warm[0] - x0, y=st._warm[1])
        res = st._osqp.solve(raise_error=False)
        self.total_osqp += 1
        status = str(res.info.status)
        if res.x is not None and np.all(np.isfinite(res.x)) and "infeasible" not in status:
            x = res.x + x0
            st._warm = (x.copy(), res.y.copy())
            return x, res.y, status
        st._warm = None
        return None, None, status

    # -- main entry
    def _qp_solve(self, qp: QPData, x0: np.ndarray, factor: "_BandedKKT | None" = None,
                  T: np.ndarray | None = None) -> np.ndarray:
        """Exact QP solution when the equality-constrained minimum ``x0`` violates a row.

        1. The active set of the previous solve (the outer iterations of (2) change the
           durations a little, so it is usually still right) is tried by an exact KKT solve
           (:func:`polish_active_set`: sparse direct solve, feasibility and multiplier check,
           a few set corrections).
        2. Otherwise OSQP (moderate accuracy, warm-started) identifies the active set (rows with
           a positive multiplier) and the same exact polish finishes (problems of at most
           ``osqp_max_vars`` free variables).
        3. Should both fail, or OSQP stop without a solution, the dual active-set method
           (:func:`active_set_qp`), warm-started from OSQP's set, finishes exactly (and
           certifies infeasibility).

        A joint QP of several stop-separated blocks (``split_at_stops=False``) is finished block
        by block instead (:meth:`_qp_solve_joint`).
        """
        if self._blocks or self.n_blocks == 1:
            return self._qp_solve_one(qp, x0, factor)
        return self._qp_solve_joint(qp, x0, factor, T)

    def _row_blocks(self, keys: np.ndarray) -> np.ndarray:
        """The block of each inequality row, from its key (ball and speed rows: a knot; corridor rows: a segment)."""
        keys = np.asarray(keys, dtype=np.int64)
        corr = keys >= _CORRIDOR_KEY
        spd = (keys >= _SPEED_KEY) & ~corr
        knot = np.where(spd, keys - _SPEED_KEY, keys) // 64
        seg = np.where(corr, (keys - _CORRIDOR_KEY) // (64 * 4096), np.maximum(knot - 1, 0))
        return self._seg_block[seg]

    def _qp_solve_joint(self, qp: QPData, x0: np.ndarray, factor: "_BandedKKT | None",
                        T: np.ndarray | None = None) -> np.ndarray:
        """:meth:`_qp_solve` for a QP that separates at interior stops into several blocks.

        The blocks share no variable (the stops fix every state between them), so each block
        the equality-constrained minimum ``x0`` violates is finished alone, from its own
        previous active set, by the dual active-set method on its dense matrices (exact and
        finite; warm-started, it is cheaper on these small blocks than the polish, which can
        fail and fall back to OSQP: measured 0.79 against 1.23 s over the 744 block solves of
        an N = 200 plan); should it fail, as :meth:`_qp_solve_one` finishes a whole problem
        (OSQP warm-started per block, the polish, the active-set method from OSQP's set). A
        block whose durations and rows are those of its last solve keeps its last solution.
        Everything else of the solve (assembly, the banded factor and direct solve, trajectory,
        corridors, maxima) is one set of array operations over all blocks.
        """
        ex = self._extraction(qp)
        nf_b, v0 = self._block_nf, self._block_v0
        viol = qp.A @ x0 > qp.u + 1e-9 * (1 + np.abs(qp.u))
        todo = np.unique(ex["rb"][viol])
        x = x0.copy()
        Pbuf = Abuf = None
        for b in todo.tolist():
            rows = ex["rows"][b]
            keys_b = qp.row_keys[rows]
            a_, e_ = v0[b], v0[b] + nf_b[b]
            sig = (None if T is None else T[self._block_segs[b]].tobytes(), keys_b.tobytes(), self._rows_gen)
            hit = self._block_cache.get(b)
            if hit is not None and hit[0] == sig:
                x[a_:e_] = hit[1]
                continue
            if Pbuf is None:
                Pbuf = np.zeros(self._p_size)
                Pbuf[self._p_flat] = qp.P_full.data
                Abuf = np.zeros(ex["a_size"])
                Abuf[ex["a_flat"]] = qp.A.data
            n_b = int(nf_b[b])
            Pb = Pbuf[self._p_off[b] : self._p_off[b] + n_b * n_b].reshape(n_b, n_b)
            Ab = Abuf[ex["a_off"][b] : ex["a_off"][b] + rows.size * n_b].reshape(rows.size, n_b)
            qb, ub = qp.q[a_:e_], qp.u[rows]
            act = self._block_active.get(b)
            W0 = (np.any(keys_b[:, None] == act[None, :], axis=1) if act is not None and act.size
                  else np.zeros(rows.size, dtype=bool))  # membership (small arrays: cheaper than np.isin)
            try:
                xb, Wb, ok, _ = active_set_qp(Pb, qb, Ab, ub, W0, max_iter=20 * rows.size + 100)
            except (MinJerkError, np.linalg.LinAlgError):
                ok = False
            self.total_active_set += 1
            if not ok:
                Pc = sp.csc_matrix(Pb)
                sub = QPData(Pc, sp.triu(Pc, format="csc"), qb, sp.csc_matrix(Ab), np.full(rows.size, -np.inf), ub,
                         qp.free[a_:e_], qp.x_fixed, keys_b)
                xb, Wb = self._solve_reduced(sub, x0[a_:e_], None, W0, self._block_osqp.setdefault(b, _OsqpState()),
                                             polish_first=False)
            x[a_:e_] = xb
            self._block_active[b] = keys_b[Wb]
            self._block_cache[b] = (sig, xb.copy())
        self._active_keys = np.concatenate([self._block_active.get(b, np.zeros(0, dtype=np.int64))
                                            for b in range(self.n_blocks)])
        return x

    def _extraction(self, qp: QPData) -> dict:
        """Where each entry of A goes in its block's dense matrix (per row structure, cached)."""
        pat = (qp.A.indptr.tobytes(), qp.A.indices.tobytes(), qp.row_keys.tobytes())
        if self._ex_key == pat:
            return self._ex
        rb = self._row_blocks(qp.row_keys)
        m = rb.size
        order = np.argsort(rb, kind="stable")
        counts = np.bincount(rb, minlength=self.n_blocks)
        starts = np.concatenate([[0], np.cumsum(counts)])
        rows = [order[starts[b] : starts[b + 1]] for b in range(self.n_blocks)]
        rpos = np.zeros(m, dtype=np.int64)
        rpos[order] = np.arange(m) - starts[rb[order]]
        A = qp.A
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

    def _qp_solve_one(self, qp: QPData, x0: np.ndarray, factor: "_BandedKKT | None") -> np.ndarray:
        x, W = self._solve_reduced(qp, x0, factor, np.isin(qp.row_keys, self._active_keys) if self._active_keys.size
                                   else None, None)
        self._active_keys = qp.row_keys[W]
        return x

    def _solve_reduced(self, qp: QPData, x0: np.ndarray, factor: "_BandedKKT | None",
                       W0: np.ndarray | None, state, *, polish_first: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Steps 1-3 of :meth:`_qp_solve` from the warm-start set ``W0`` (None: none): ``(x, W)``.

        polish_first: False skips step 1 (a block the warm active-set method did not finish)."""
        groups = qp.row_keys // 64
        big = qp.P.shape[0] > self.osqp_max_vars
        if W0 is not None and polish_first:
            x, W, ok = polish_active_set(qp.P_full, qp.q, qp.A, qp.u, W0, groups=groups, factor=factor, keys=qp.row_keys,
                                         max_iter=2 if big else self.warm_polish_iter)
            self.total_polish += 1
            if ok:
                self.total_warm_polish += 1
                return x, W
        xo = None
        if not big:
            xo, yo, status = self._osqp_solve(qp, x0, state)
        if xo is not None:
            ymax = float(np.max(yo)) if yo.size else 0.0
            guess = yo > 1e-6 * max(ymax, 1e-12)
            x, W, ok = polish_active_set(qp.P_full, qp.q, qp.A, qp.u, guess, groups=groups, max_iter=self.polish_iter,
                                         factor=factor, keys=qp.row_keys)
            self.total_polish += 1
            if ok:
                self.total_osqp_polish += 1
                return x, W
        if W0 is not None:
            guess = W0  # a dual-feasible start from it is cheaper
        elif xo is None:
            guess = np.zeros(qp.row_keys.size, dtype=bool)
        small = qp.P.shape[0] <= DENSE_KKT_MAX  # dense factorisations: less overhead
        x, W, ok, _ = active_set_qp(qp.P_full.toarray() if small else qp.P_full, qp.q,
                                    qp.A.toarray() if small else qp.A, qp.u, guess,
                                    max_iter=20 * qp.A.shape[0] + 100)
        self.total_active_set += 1
        if not ok:
            raise MinJerkError("minimum-jerk QP: the active-set method did not converge")
        return x, W

    _COUNTERS = ("total_active_set", "refused_checkpoints", "total_solves", "total_osqp", "total_polish",
                 "total_warm_polish", "total_osqp_polish")

    def _aggregate(self) -> None:
        for name in self._COUNTERS:
            setattr(self, name, sum(getattr(blk, name) for _, _, blk in self._blocks))
        self.checkpoints = [c for _, _, blk in self._blocks for c in blk.checkpoints]

    def _solve_blocks(self, T: np.ndarray) -> MinJerkSolution:
        sols = []
        solves = osqp_calls = 0
        for i, (a, b, blk) in enumerate(self._blocks):
            Tb = T[a:b]
            hit = self._cache[i]
            if hit is not None and np.array_equal(hit[0], Tb):
                sols.append(hit[1])
                continue
            so = blk.solve(Tb)
            self._cache[i] = (Tb.copy(), so)
            solves += so.solves
            osqp_calls += so.osqp_calls
            sols.append(so)
        self._aggregate()
        traj = PiecewisePolynomial.concatenate([so.trajectory for so in sols])
        knots = np.concatenate([so.knot_states[:-1] for so in sols] + [sols[-1].knot_states[-1:]])
        dist = np.concatenate([so.autonext_distance_m[:-1] for so in sols] + [sols[-1].autonext_distance_m[-1:]])
        exc = np.concatenate([so.corridor_excursion_m for so in sols])
        return MinJerkSolution(traj, knots, exc, dist, int(sum(so.n_checkpoints for so in sols)), solves,
                               osqp_calls, float(sum(so.cost for so in sols)))

    def solve(self, durations: np.ndarray) -> MinJerkSolution:
        """Solve QP (1) for the given durations, adding corridor checkpoints until no excursion."""
        pr = self.problem
        if self._blocks:
            T = np.asarray(durations, dtype=float).reshape(-1)
            if T.size != pr.n_segments or np.any(~(T > 0)) or not np.all(np.isfinite(T)):
                raise MinJerkError(f"need {pr.n_segments} finite durations > 0, got {T}")
            return self._solve_blocks(T)
        L = self._layout
        T = np.asarray(durations, dtype=float).reshape(-1)
        if T.size != pr.n_segments or np.any(~(T > 0)) or not np.all(np.isfinite(T)):
            raise MinJerkError(f"need {pr.n_segments} finite durations > 0, got {T}")
        solves = 0
        osqp_calls0 = self.total_osqp
        new_cps: list = []
        cut_retry = False
        last_ok = None  # (qp, x, traj, exc) of the last corridor-checked solve; set before any retry uses it
        last_exc = (np.zeros(pr.n_segments), np.zeros(pr.n_segments))  # its excursions and their times
        factor = None
        for _ in range(self.max_rounds + 1):
            qp = assemble_qp(pr, T, self.checkpoints, speed_cuts=self.speed_cuts, _layout=L)
            if factor is None and L.nf >= BANDED_KKT_MIN and 4 * L.bw <= L.nf:
                # P depends on the durations only: one banded Cholesky factor for every round and polish
                factor = _BandedKKT.from_band(qp.P_band, qp.P_full)
            # the equality-constrained optimum is the solution when it satisfies every inequality
            x0 = self._direct(qp, factor)
            solves += 1  # one QP (1) solve per round: the direct solve, finished by _qp_solve if needed
            xf = x0
            if qp.A.shape[0] and np.any(qp.A @ x0 > qp.u + 1e-9 * (1 + np.abs(qp.u))):
                xf = None
            if xf is None:
                try:
                    xf = self._qp_solve(qp, x0, factor, T)
                except MinJerkError:
                    if not new_cps:
                        raise
                    if not cut_retry:
                        # a checkpoint just added cannot hold (e.g. next to a fixed start state
                        # inside the corridor's circle but outside the shrunk one): make them
                        # cuts tangent to the circle itself, which never exclude such a state
                        for s_, nrm_ in new_cps:
                            self.checkpoints[s_][-1, 1:] = nrm_
                        self._rows_gen += 1
                        if factor is not None:  # those rows keep their keys but not their data
                            factor.forget_columns()
                        cut_retry = True
                        continue
                    # still infeasible: drop them, keep the previous solution, report its excursion
                    for s_, _ in new_cps:
                        self.checkpoints[s_] = self.checkpoints[s_][:-1]
                    self._rows_gen += 1
                    if factor is not None:
                        factor.forget_columns()
                    self.refused_checkpoints += len(new_cps)
                    qp, x, traj, exc = last_ok
                    break
                cut_retry = False
            x = qp.x_fixed.copy()
            x[qp.free] = xf
            traj, coef = trajectory_from_knots(x, T)
            if last_ok is None:
                exc, taus = corridor_excursions(pr, coef, T)
            else:
                # a later round: only the segments whose knots moved can have moved in or out
                moved = np.any(x.reshape(-1, 9) != last_ok[1].reshape(-1, 9), axis=1)
                sel = moved[:-1] | moved[1:]
                e1, t1 = corridor_excursions(pr, coef, T, segments=sel)
                exc, taus = np.where(sel, e1, last_exc[0]), np.where(sel, t1, last_exc[1])
            last_exc = (exc, taus)
            last_ok = (qp, x, traj, exc)
            bad = np.flatnonzero(exc > self.corridor_tol_m)
            added = False
            new_cps = []
            for s_ in bad:
                frac = float(np.clip(taus[s_] / T[s_], 0.0, 1.0))
                # a point fixed by the knots cannot move: no checkpoint there
                w = hermite_position_weights(np.array([frac * T[s_]]), np.array([T[s_]]))[0]
                movable = any(L.red[_var(s_ + j // 3, j % 3, 0)] >= 0 and abs(w[j]) > 1e-9 for j in range(6))
                cp = self.checkpoints[s_]
                A0, B0 = pr.corridor_axes[s_]
                ax = (B0 - A0) / np.linalg.norm(B0 - A0)
                rad = traj.evaluate(traj.knots[s_] + frac * T[s_]) - A0
                rad = rad - (rad @ ax) * ax
                nrm = rad / np.linalg.norm(rad)
                # a cutting plane tangent to the circle shrunk by the margin, n . (p - A) <= r (1 - m),
                # stored as the normal n / (1 - m) (one row; the margin keeps the bulge between
                # checkpoints inside, so one cut usually settles an excursion); where that cannot
                # hold (a fixed state nearby between the two circles), the cut at the radius itself
                entry = np.concatenate([[frac], nrm / (1.0 - self.corridor_margin)])
                if movable and not np.any(np.all(np.abs(cp - entry) < 1e-9, axis=1)):
                    self.checkpoints[s_] = np.vstack([cp, entry])  # appended: row keys stay stable
                    new_cps.append((s_, nrm))
                    added = True
            # knot speeds: a cut along the velocity of every knot near or past its bound
            knots_v = x.reshape(-1, 3, 3)[:, 1]
            skn = L.speed_knots_arr
            sp_all = np.sqrt(np.sum(knots_v[skn] ** 2, axis=1))
            near = sp_all > (1.0 - SPEED_CUT_TRIGGER) * pr.knot_speed_max[skn]
            for k, sp_k in zip(skn[near].tolist(), sp_all[near].tolist()):
                C = self.speed_cuts.get(k, np.zeros((0, 3)))
                n_k = knots_v[k] / sp_k
                if C.shape[0] < 48 and not np.any(C @ n_k > 1.0 - 1e-9):
                    self.speed_cuts[k] = np.vstack([C, n_k])
                    added = True
            if not added:
                break
        self.total_solves += solves
        K = pr.n_knots
        knots = x.reshape(K, 3, 3)
        dist = np.full(K, np.nan)
        for k, kind in enumerate(pr.kinds):
            if kind is KnotKind.AUTONEXT:
                dist[k] = float(np.linalg.norm(knots[k, 0] - pr.positions[k]))
        H = qp.P_full
        xf = x[qp.free]
        cost = float(0.5 * xf @ (H @ xf) + qp.q @ xf + self._fixed_cost(x, T))
        ncp = int(sum(c.shape[0] for c in self.checkpoints))
        return MinJerkSolution(traj, knots.copy(), exc, dist, ncp, solves, self.total_osqp - osqp_calls0, cost)

    def _fixed_cost(self, x: np.ndarray, T: np.ndarray) -> float:
        """Part of x^T H x from fixed-fixed pairs (so that ``cost`` is the full jerk integral)."""
        L = self._layout
        Hs = hermite_jerk_hessians(T)
        hv = np.broadcast_to(Hs[:, None], (self.problem.n_segments, 3, 6, 6)).reshape(-1)
        cc = (L.red[L.h_rows] < 0) & (L.red[L.h_cols] < 0)
        return float(np.sum(hv[cc] * x[L.h_rows[cc]] * x[L.h_cols[cc]]))


def solve_min_jerk(problem: MinJerkProblem, durations: np.ndarray, **solver_options) -> MinJerkSolution:
    """One-shot QP (1): ``MinJerkSolver(problem, **solver_options).solve(durations)``."""
    return MinJerkSolver(problem, **solver_options).solve(durations)
