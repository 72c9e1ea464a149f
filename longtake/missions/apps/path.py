"""The geometric path of an app's mission: straight legs, joined at interior waypoints by a
quadratic Bezier turn, or meeting at the waypoint where the vehicle stops there.

A turn at waypoint W between legs of directions ``a`` (in) and ``b`` (out) starts at
``W - d a`` and ends at ``W + d b`` with W as its control point, d the turn's size (Litchi's
``curvesize``, DJI's ``waypointTurnDampingDist``, PX4's acceptance radius), capped at
``cap`` of each leg so two turns never overlap: the path does not pass through W; it comes
closest to it at the curve's middle ``B(1/2) = W + d (b - a) / 4``, ``d |b - a| / 4`` from W.

:class:`Path` gives position, unit tangent and curvature vector against the distance s along
it (arc length; the Bezier's is tabulated) and the *station* of each waypoint: the distance at
which the path is nearest it (B(1/2) on a turn, the waypoint itself elsewhere).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Path", "Piece", "build_path"]

_BEZIER_SAMPLES = 257


@dataclass(frozen=True)
class Piece:
    """A line (``c`` None) from p0 to p1, or a quadratic Bezier p0, c, p1; ``length`` [m];
    ``waypoint``: the index of the waypoint a turn rounds (None on lines)."""

    p0: np.ndarray
    p1: np.ndarray
    c: np.ndarray | None
    length: float
    waypoint: int | None = None
    _u: np.ndarray | None = None   # Bezier: parameter at the tabulated arc lengths
    _s: np.ndarray | None = None

    @property
    def turn(self) -> bool:
        return self.c is not None

    def radius_min(self) -> float:
        """Smallest radius of curvature [m] (inf on a line)."""
        if self.c is None:
            return math.inf
        u = np.linspace(0.0, 1.0, 101)
        _, d1, d2 = _bezier(self, u)
        cross = np.linalg.norm(np.cross(d1, d2), axis=1)
        sp = np.linalg.norm(d1, axis=1)
        with np.errstate(divide="ignore"):
            r = sp**3 / cross
        return float(np.min(r))

    def at(self, s: np.ndarray):
        """Position, unit tangent, curvature vector (d^2 p / ds^2) at distances ``s`` into it."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        if self.c is None:
            d = (self.p1 - self.p0) / max(self.length, 1e-12)
            p = self.p0 + s[:, None] * d
            return p, np.broadcast_to(d, p.shape).copy(), np.zeros_like(p)
        u = np.interp(s, self._s, self._u)
        p, d1, d2 = _bezier(self, u)
        sp = np.linalg.norm(d1, axis=1, keepdims=True)
        T = d1 / sp
        k = (d2 - np.sum(d2 * T, axis=1, keepdims=True) * T) / sp**2
        return p, T, k


def _bezier(pc: Piece, u: np.ndarray):
    u = np.asarray(u, dtype=float)[:, None]
    p0, c, p1 = pc.p0, pc.c, pc.p1
    p = (1 - u) ** 2 * p0 + 2 * u * (1 - u) * c + u**2 * p1
    d1 = 2 * (1 - u) * (c - p0) + 2 * u * (p1 - c)
    d2 = np.broadcast_to(2 * (p0 - 2 * c + p1), p.shape)
    return p, d1, d2


def _turn(p0, c, p1, waypoint: int) -> Piece:
    u = np.linspace(0.0, 1.0, _BEZIER_SAMPLES)
    _, d1, _ = _bezier(Piece(p0, p1, c, 0.0), u)
    sp = np.linalg.norm(d1, axis=1)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (sp[1:] + sp[:-1]) * np.diff(u))])
    return Piece(p0, p1, c, float(s[-1]), waypoint, u, s)


class Path:
    """The path of pieces; ``stations[i]``: the distance at which it is nearest waypoint i."""

    def __init__(self, pieces: list[Piece], stations: np.ndarray, waypoints: np.ndarray) -> None:
        self.pieces = pieces
        self.stations = np.asarray(stations, dtype=float)
        self.waypoints = np.asarray(waypoints, dtype=float)
        self.starts = np.concatenate([[0.0], np.cumsum([p.length for p in pieces])])
        self.length = float(self.starts[-1])

    def at(self, s: np.ndarray):
        """Position, unit tangent, curvature vector at distances ``s`` [m] along the path."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        out = [np.zeros((s.size, 3)) for _ in range(3)]
        idx = np.clip(np.searchsorted(self.starts, s, side="right") - 1, 0, len(self.pieces) - 1)
        for i, pc in enumerate(self.pieces):
            m = idx == i
            if np.any(m):
                for o, v in zip(out, pc.at(s[m] - self.starts[i])):
                    o[m] = v
        return tuple(out)

    def leg_of(self, s: np.ndarray) -> np.ndarray:
        """The leg (0-based, leg i reaches waypoint i + 1) flown at distance s: between the
        stations of its two waypoints."""
        return np.clip(np.searchsorted(self.stations, np.asarray(s, float), side="right") - 1, 0,
                       len(self.stations) - 2)


def build_path(points: np.ndarray, turn_size: list[float | None], cap: float = 0.5) -> Path:
    """The path through ``points`` (n, 3): at interior waypoint i a turn of size
    ``turn_size[i]`` [m] (None or 0: the legs meet at it, the vehicle stops there), capped at
    ``cap`` of each adjacent leg's length."""
    P = np.asarray(points, dtype=float)
    n = len(P)
    L = np.linalg.norm(np.diff(P, axis=0), axis=1)
    d = np.zeros(n)
    for i in range(1, n - 1):
        ts = turn_size[i]
        if ts is not None and ts > 0 and L[i - 1] > 1e-9 and L[i] > 1e-9:
            a = (P[i] - P[i - 1]) / L[i - 1]
            b = (P[i + 1] - P[i]) / L[i]
            if np.dot(a, b) < 1.0 - 1e-9:  # a straight pass needs no turn
                d[i] = min(ts, cap * L[i - 1], cap * L[i])
            else:
                d[i] = -1.0  # passes straight through without stopping
    pieces: list[Piece] = []
    stations = np.zeros(n)
    s = 0.0
    cur = P[0]
    for i in range(1, n):
        leg = P[i] - P[i - 1]
        u = leg / max(L[i - 1], 1e-12)
        end = P[i] - max(d[i], 0.0) * u if i < n - 1 else P[i]
        ln = float(np.linalg.norm(end - cur))
        if ln > 1e-9:
            pieces.append(Piece(cur.copy(), end.copy(), None, ln))
            s += ln
        if i < n - 1 and d[i] > 0:
            b = (P[i + 1] - P[i]) / L[i]
            t = _turn(end.copy(), P[i].copy(), P[i] + d[i] * b, i)
            stations[i] = s + float(np.interp(0.5, t._u, t._s))  # at the Bezier's middle
            pieces.append(t)
            s += t.length
            cur = t.p1
        else:
            stations[i] = s
            cur = end
    return Path(pieces, stations, P)
