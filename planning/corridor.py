"""Corridor and ball geometry of the min-jerk QP (1): inscribed polyhedra and exact excursions.

An autonext waypoint's ball is replaced by an inscribed polyhedron (``n . (p - W) <= f R`` for
the face normals n), a leg's corridor (the cylinder of radius r about the line through its two
waypoints) by cutting planes at checkpoints; the exact distance of a trajectory to a corridor's
axis is a polynomial per segment, maximised exactly (:func:`corridor_excursions`).
"""
from __future__ import annotations

import functools
import itertools
import math

import numpy as np

from .flight_plan import PlanError
from .polynomial_maxima import batch_poly_max, bernstein_matrix, squared_norm_coeffs

__all__ = ["SCREEN_PIECES", "ball_polyhedron", "corridor_excursions", "corridor_geometry", "orthonormal_pair",
           "subdivided_bernstein_matrix"]

#: the corridor screen splits each segment into this many equal pieces of its scaled time and
#: tests every piece's Bernstein control points (lock200 under N_H = 5: 96 % of the inside
#: segments that the whole segment's control points left to root-finding are certified; 98 % of
#: all the inside segments, against 50 % by the whole segment's)
SCREEN_PIECES = 32
#: a control point certifies only this far inside the cylinder (relative to r^2): the rounding
#: of the control points (~1e-16 of the coordinates) cannot make a certified segment touch it
SCREEN_MARGIN = 1e-9


def ball_polyhedron(n_faces: int) -> tuple[np.ndarray, float]:
    """Face normals (F, 3) and offset factor f: {x : n . x <= f R} lies inside the ball of radius R.

    n_faces: 6 (cube), 14 (cube + octahedron: axis pairs and the 8 diagonals) or 26 (also the
    12 edge directions). f = 1 / (largest vertex norm of {n . x <= 1}), so the polyhedron is
    inscribed: its vertices lie on the sphere.
    """
    return _ball_normals(n_faces), _inscribed_factor(n_faces)


@functools.lru_cache(maxsize=None)
def _ball_normals(n_faces: int) -> np.ndarray:
    """The face normals (read-only: made once per face count, every problem's Layout reads them)."""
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
        raise PlanError(f"ball_faces must be 6, 14 or 26, got {n_faces}")
    out = np.array(normals)
    out.setflags(write=False)
    return out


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


@functools.lru_cache(maxsize=None)
def subdivided_bernstein_matrix(K: int, n: int) -> np.ndarray:
    """(n K, K) the Bernstein coefficients of a polynomial of K power coefficients (lowest order
    first, on [0, 1]) on each of the n pieces ``[i / n, (i + 1) / n]``, piece by piece (read only).

    On piece i, ``p(i / n + s / n)`` has the power coefficients ``c'_j = sum_k C(k, j) (i / n)^(k - j)
    n^-j c_k``; :func:`~.polynomial_maxima.bernstein_matrix` maps them to the Bernstein form."""
    B = bernstein_matrix(K)
    k = np.arange(K)
    binom = np.array([[math.comb(kk, j) for kk in range(K)] for j in range(K)], dtype=float)  # (j, k)
    out = np.zeros((n * K, K))
    for i in range(n):
        a = i / n
        expo = k[None, :] - k[:, None]  # k - j
        shift = np.where(expo >= 0, binom * np.power(a, np.maximum(expo, 0)), 0.0) * (1.0 / n) ** k[:, None]
        out[i * K : (i + 1) * K] = B @ shift
    out.setflags(write=False)
    return out


def orthonormal_pair(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing the unit vector u to an orthonormal frame (u, e1, e2)."""
    a = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(u, a)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(u, e1)


def corridor_geometry(problem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What :func:`corridor_excursions` needs of a problem's corridors, computed once:
    (indices of the segments with a corridor, (S, 3) first axis points, (S, 3) unit axes)."""
    has = np.flatnonzero(np.isfinite(problem.corridor_radii))
    A0 = problem.corridor_axes[:, 0]
    ax = np.zeros((problem.n_segments, 3))
    if has.size:
        u = problem.corridor_axes[has, 1] - problem.corridor_axes[has, 0]
        ax[has] = u / np.linalg.norm(u, axis=1, keepdims=True)
    return has, A0, ax


def corridor_excursions(problem, coef: np.ndarray, durations: np.ndarray,
                        segments: np.ndarray | None = None, geometry=None):
    """Exact (excursion_m (S,), argmax_tau (S,)) of the distance to each corridor's axis minus its radius.

    problem: anything with ``n_segments``, ``corridor_radii`` (S,) [m] (nan: no corridor) and
    ``corridor_axes`` (S, 2, 3) (two points on each axis), as :class:`.min_jerk.problem.MinJerkProblem`.
    coef: (S, 3, K) the segments' power coefficients; durations: (S,) [s].
    segments: (S,) bool, only these segments are checked (the others get 0).
    geometry: ``corridor_geometry(problem)`` when the caller keeps it (the same numbers).

    A segment whose Bernstein control points on each of ``SCREEN_PIECES`` equal pieces of its
    scaled time all lie inside the corridor's cylinder (by a relative ``SCREEN_MARGIN`` of r^2)
    lies inside it (the convex-hull property on each piece; the cylinder is convex): excursion 0,
    without the root-finding (the exact maximum's answer there).
    """
    pr = problem
    S = pr.n_segments
    exc = np.zeros(S)
    taus = np.zeros(S)
    has, A0_all, ax_all = corridor_geometry(pr) if geometry is None else geometry
    if segments is not None:
        has = has[segments[has]]
    if has.size == 0:
        return exc, taus
    T = np.asarray(durations, dtype=float)
    K = coef.shape[2]
    cs = coef[has] * T[has, None, None] ** np.arange(K)
    ctrl = cs @ subdivided_bernstein_matrix(K, SCREEN_PIECES).T  # (n, 3, pieces K) control points
    ctrl -= A0_all[has][:, :, None]
    along = (ctrl * ax_all[has][:, :, None]).sum(axis=1)
    d2 = (ctrl * ctrl).sum(axis=1) - along * along
    out = ~(d2 <= (1.0 - SCREEN_MARGIN) * pr.corridor_radii[has, None] ** 2).all(axis=1)
    if not out.any():
        return exc, taus
    has = has[out]
    A0 = A0_all[has]
    u = ax_all[has]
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
