"""The camera's rotation with the parallax of its translation taken out, for a scene dominated by
one plane (the ground of an aerial shot).

A camera that moves by ``t`` between two frames while filming a plane ``n^T X = d`` (its normal
``n`` and distance ``d`` in the first frame's camera axes, OpenCV frame) maps the plane's points
as ``x_{k+1} ~ (R + w n^T) x_k`` with ``w = t / d``. The pure-rotation fit (:mod:`.interframe`)
then errs by about ``|w|`` per frame: 1 deg per frame for a drone moving 0.1 m per frame 5 m
above the ground it films, tens of deg/s. Fitting ``R``, ``w`` and ``n`` to each pair (the 8
degrees of freedom of a homography) is too loose for corners bunched in a band of the image, so
the normal is measured over many pairs and the rotation fitted with it held. The dominant plane
is taken to be the ground below the camera (aerial footage); a video without one keeps the
pure-rotation rates.

1. each pair's homography is decomposed (Malis and Vargas 2007, ``cv2.decomposeHomographyMat``)
   into the solutions that keep its inliers in front of the camera (one or two, the true one and
   one whose normal follows the translation); over the pairs whose translation is measurable
   (``|w| >= min_t_over_d``, above the 0.003-0.004 the decomposition gives on the rendered
   panorama, which has almost none) the solution is taken whose normal points down the image,
   the ground below an aerial camera (a steady climb or advance makes the false normal as steady
   as the true one, so continuity alone cannot choose: it chose wrong on the outdoor flight's
   climb, 33 deg/s RMS of pitch error);
2. the chosen normals are carried into the first frame's axes by the pure-rotation path and
   averaged over ``window_s`` around each pair, weighted by ``|w|`` (a plane fixed in the world
   has one normal there), and carried back;
3. each pair's ``R`` and ``w`` (6 unknowns) are fitted by least squares to its inliers'
   normalised image coordinates, ``n`` held, from the pure-rotation ``R`` and ``w = 0``.

Pairs with no measurable translation near them, or whose points the plane does not explain
better than the rotation alone, or whose rotation the plane leaves loose (criteria on the
residuals and on the standard errors: :func:`fit_rotation_with_plane`), keep the pure-rotation
estimate.
"""
from __future__ import annotations

import numpy as np

from longtake.video_score.interframe import angles_from_cv_rotation, cv_rotation_from_angles

__all__ = ["MIN_T_OVER_D", "MIN_DOWN", "WINDOW_S", "MAX_SD_RATIO", "resolve_parallax", "choose_normals", "fit_rotation_with_plane"]

#: the translation per frame over the plane's distance from which a pair's plane normal counts
MIN_T_OVER_D = 0.005
#: the least component of the plane's normal down the image (the ground is below the camera)
MIN_DOWN = 0.3
#: the span the plane normal is averaged over [s]
WINDOW_S = 2.0


def choose_normals(pairs, min_t_over_d: float = MIN_T_OVER_D,
                   min_down: float = MIN_DOWN) -> dict[int, tuple[np.ndarray, float]]:
    """Step 1: ``{pair index: (normal (3,), |t/d|)}`` over the pairs with a measurable
    translation: of each pair's decompositions the one whose normal points most down the image
    (OpenCV ``+y``), kept if that component is at least ``min_down`` (the ground below the camera)."""
    out = {}
    for i, p in enumerate(pairs):
        if not (p.ok and p.planes) or min(np.linalg.norm(c[2]) for c in p.planes) < min_t_over_d:
            continue
        best = max(p.planes, key=lambda c: c[1][1] / np.linalg.norm(c[1]))
        n = np.asarray(best[1], float) / np.linalg.norm(best[1])
        if n[1] >= min_down:
            out[i] = (n, float(np.linalg.norm(best[2])))
    return out


#: how much looser the rotation may be with the plane's translation free than without it: a plane
#: seen nearly face-on makes its translation look like a rotation (both shift every point alike),
#: and the fit then trades one for the other (the rendered panorama: 10-15x; the orbit: 0.8-2.4x)
MAX_SD_RATIO = 4.0


def _rotation_sd(jac, rss: float, m: int) -> np.ndarray:
    """Standard errors of the first three unknowns (the rotation) of a least-squares fit."""
    J = np.asarray(jac)
    cov = np.linalg.pinv(J.T @ J) * rss / max(m - J.shape[1], 1)
    return np.sqrt(np.maximum(np.diag(cov)[:3], 0.0))


def fit_rotation_with_plane(b0: np.ndarray, b1: np.ndarray, n: np.ndarray, R0: np.ndarray) -> np.ndarray | None:
    """Step 3: ``R`` of ``x1 ~ (R + w n^T) x0`` by least squares on normalised coordinates
    (``b = K^-1 u``, (N, 3) with z = 1), ``n`` held, from ``R0`` and ``w = 0``; None when the
    plane does not explain the points better than the rotation alone (by the Bayesian
    information criterion: the 3 more unknowns must lower ``2N log(RSS/2N)`` by more than
    ``3 log(2N)``; under noise alone the free ``w`` would bend the rotation instead), or when
    the rotation's standard errors grow more than :data:`MAX_SD_RATIO` times with ``w`` free
    (the translation confounded with the rotation)."""
    from scipy.optimize import least_squares
    from scipy.spatial.transform import Rotation

    target = b1[:, :2] / b1[:, 2:3]
    nb = b0 @ n                                                  # n^T x0 per point

    def residual(q):
        R = Rotation.from_rotvec(q[:3]).as_matrix() @ R0
        p = b0 @ R.T + np.outer(nb, q[3:])
        return (p[:, :2] / p[:, 2:3] - target).ravel()

    r_rot = least_squares(lambda q: residual(np.concatenate([q, np.zeros(3)])), np.zeros(3), method="lm",
                          x_scale=1e-2)
    sol = least_squares(residual, np.concatenate([r_rot.x, np.zeros(3)]), method="lm", x_scale=1e-2)
    m = 2 * len(b0)
    rss0, rss1 = 2 * r_rot.cost, 2 * sol.cost
    if not (rss1 > 0 and m * np.log(rss0 / rss1) > 3 * np.log(m)):
        return None
    sd0 = _rotation_sd(r_rot.jac, rss0, m)
    sd1 = _rotation_sd(sol.jac, rss1, m)
    if not np.max(sd1 / sd0) < MAX_SD_RATIO:
        return None
    return Rotation.from_rotvec(sol.x[:3]).as_matrix() @ R0


def resolve_parallax(pairs, K: np.ndarray, min_t_over_d: float = MIN_T_OVER_D,
                     window_s: float = WINDOW_S) -> tuple[np.ndarray, np.ndarray]:
    """Per-pair (yaw, pitch, roll) [rad] with the dominant plane's parallax removed (module docstring).

    Args:
        pairs: the :class:`~longtake.video_score.interframe.PairMotion` of a video, in order.
        K: the camera matrix.
        min_t_over_d: the translation per frame, over the plane's distance, from which a pair's
            normal counts.
        window_s: the span the normal is averaged over [s].

    Returns:
        (angles (N, 3), used (N,) bool): NaN rows where a pair failed; ``used`` where the plane
        fit replaced the pure-rotation estimate.
    """
    angles = np.array([p.angles for p in pairs], dtype=float).reshape(-1, 3)
    used = np.zeros(len(pairs), dtype=bool)
    normals = choose_normals(pairs, min_t_over_d)
    if not normals:
        return angles, used
    # the pure-rotation path: C[k] maps frame 0's directions to frame k's
    C = np.empty((len(pairs) + 1, 3, 3))
    C[0] = np.eye(3)
    for k, p in enumerate(pairs):
        a = p.angles if p.ok else np.zeros(3)
        C[k + 1] = cv_rotation_from_angles(a) @ C[k]
    t = np.array([0.5 * (p.t0 + p.t1) for p in pairs])
    ks = np.array(sorted(normals))
    m0 = np.array([C[k].T @ normals[k][0] for k in ks])         # normals in frame 0's axes
    wt = np.array([normals[k][1] for k in ks])
    Kinv = np.linalg.inv(K)
    for i, p in enumerate(pairs):
        if not p.ok or p.plane_points is None:
            continue
        near = np.abs(t[ks] - t[i]) <= 0.5 * window_s
        if not near.any():
            continue
        m = (wt[near, None] * m0[near]).sum(axis=0)
        if np.linalg.norm(m) == 0:
            continue
        n = C[i] @ (m / np.linalg.norm(m))
        x0, x1 = (np.column_stack([x.astype(float), np.ones(len(x))]) @ Kinv.T for x in p.plane_points)
        R = fit_rotation_with_plane(x0, x1, n, cv_rotation_from_angles(p.angles))
        if R is None:
            continue
        angles[i] = angles_from_cv_rotation(R)
        used[i] = True
    return angles, used
