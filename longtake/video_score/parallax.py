"""The camera's rotation with the parallax of its translation taken out: one plane's homography
decomposed, the right decomposition chosen by the plane staying the same over the video.

A camera that moves by ``t`` between two frames while looking at a plane ``n^T X = d`` (its
normal ``n`` and distance ``d`` in the first frame's camera axes) maps the plane's image by
``H ~ K (R + t n^T / d) K^-1``. Taking ``R`` as the rotation nearest to ``K^-1 H K`` (pure
rotation, :mod:`.interframe`) then errs by about ``|t| / d`` per frame: 1 deg per frame for a
drone moving 0.1 m per frame at 5 m above the ground it films, tens of deg/s. The decomposition
of ``H`` (Malis and Vargas 2007) gives ``R``, ``t/d`` and ``n`` exactly, but twice (two
solutions may keep the points in front of the camera, often only one does): the true one has the plane's normal, which
moves slowly (the camera turns by a few degrees per frame at most), the other a normal that
follows the translation. So the choice is the path through the pairs' candidates whose normals
change least from pair to pair (a two-state dynamic programme, the cost of a step the angle
between the normals), over the pairs where the translation is measurable
(``|t/d| >= min_t_over_d``); on the others the two solutions agree to within about the
translation, and the pure-rotation estimate is kept.
"""
from __future__ import annotations

import numpy as np

__all__ = ["MIN_T_OVER_D", "resolve_parallax"]

#: the translation per frame over the plane's distance below which the pure-rotation estimate is kept
MIN_T_OVER_D = 0.002


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    c = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def resolve_parallax(pairs, min_t_over_d: float = MIN_T_OVER_D) -> tuple[np.ndarray, np.ndarray]:
    """Per-pair (yaw, pitch, roll) [rad] with the plane's parallax removed (module docstring).

    Args:
        pairs: the :class:`~longtake.video_score.interframe.PairMotion` of a video, in order.
        min_t_over_d: the translation per frame, over the plane's distance, from which the
            decomposition is used.

    Returns:
        (angles (N, 3), used (N,) bool): NaN rows where a pair failed; ``used`` where a
        decomposition replaced the pure-rotation estimate.
    """
    angles = np.array([p.angles for p in pairs], dtype=float).reshape(-1, 3)
    used = np.zeros(len(pairs), dtype=bool)
    idx = [i for i, p in enumerate(pairs)
           if p.ok and p.planes and min(np.linalg.norm(c[2]) for c in p.planes) >= min_t_over_d]
    if not idx:
        return angles, used
    # Viterbi over the candidates of each pair (one or two): cost[s] of the best path ending in s
    cost = np.zeros(len(pairs[idx[0]].planes))
    back: list[np.ndarray] = []
    for j in range(1, len(idx)):
        prev, cur = pairs[idx[j - 1]].planes, pairs[idx[j]].planes
        step = np.array([[_angle(a[1], b[1]) for b in cur] for a in prev])  # (from, to)
        tot = cost[:, None] + step
        back.append(np.argmin(tot, axis=0))
        cost = tot.min(axis=0)
    s = int(np.argmin(cost))
    choice = [s]
    for b in reversed(back):
        s = int(b[s])
        choice.append(s)
    choice.reverse()
    for i, c in zip(idx, choice):
        angles[i] = pairs[i].planes[c][0]
        used[i] = True
    return angles, used
