"""What an app commands for a mission, on the T_S grid: the reference the one flight loop flies.

:class:`AppReference` holds the tables an app model produces: position, velocity,
acceleration and jerk (p, v, a, j), the distance along the path, the leg flown, the heading the
app commands (``heading_cmd``) and the heading state its autopilot sends on after its yaw
limits (``heading``: psi, r, r_dot), the gimbal elevation, the POI it means to frame (NaN rows
where none) and one line per thing a viewer would notice (a heading step, a stop).

:attr:`AppReference.trajectory` and :attr:`AppReference.camera` are the views the flight
set-up reads (the interfaces of a planned ``PiecewisePolynomial`` and ``CameraReference``:
``duration``, ``evaluate(t, derivative)``, ``segment_index``, ``sample``; ``heading``,
``elevation``, ``heading_state``, ``poi_rows``), so an app's flight is built, flown and scored
by the same code as longtake's plan.

:func:`motion_along` turns a :class:`~longtake.missions.apps.path.Path` and its speed profile
into the p, v, a, j tables: ``v = T s'``, ``a = kappa s'^2 + T s''`` (T the unit tangent, kappa
the curvature vector), j the central difference of a.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .path import Path
from .profile import ProfilePiece, along_path_profile

__all__ = ["AppReference", "AppTrajectory", "AppCamera", "motion_along", "profile_pieces", "Motion", "JERK_CLIP"]

#: the jerk fed forward is at most this many times the speed profile's jerk limit
JERK_CLIP = 2.0


@dataclass(frozen=True)
class Motion:
    """The p, v, a, j tables (n, 3) on ``t`` (n,), the distance ``s`` and speed along the path."""

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray
    s: np.ndarray
    speed: np.ndarray


def profile_pieces(path: Path, leg_speed: np.ndarray, stops: np.ndarray, turn_speed: dict[int, float],
                   dwell_s: float = 0.0) -> list[ProfilePiece]:
    """The speed profile's pieces of ``path``: a line of leg i (reaching waypoint i) at most
    ``leg_speed[i]``, stopping (and dwelling ``dwell_s``) where it ends at a waypoint with
    ``stops[i]``; the turn at waypoint i at ``turn_speed[i]``."""
    out = []
    n = len(path.waypoints)
    for k, pc in enumerate(path.pieces):
        if pc.turn:
            out.append(ProfilePiece(pc.length, float(turn_speed[pc.waypoint]), turn=True))
            continue
        # the leg of a line: the waypoint its end is on or turns at
        i = int(np.argmin([np.linalg.norm(pc.p1 - w) for w in path.waypoints]))
        ends_at = np.linalg.norm(pc.p1 - path.waypoints[i]) < 1e-6
        if not ends_at:  # a line ending where a turn starts: its leg is the turn's waypoint
            i = _leg_of_line(path, pc)
        i = max(1, min(i, n - 1))
        nxt = path.pieces[k + 1] if k + 1 < len(path.pieces) else None
        # legs meeting at an angle with no turn between them: the velocity turns only at rest
        corner = nxt is not None and not nxt.turn and \
            float(np.dot(pc.p1 - pc.p0, nxt.p1 - nxt.p0)) < (1.0 - 1e-9) * pc.length * nxt.length
        stop = bool(ends_at and (stops[i] or corner))
        out.append(ProfilePiece(pc.length, float(leg_speed[i]), stop_after=stop, dwell_s=dwell_s if stop and i < n - 1 else 0.0))
    return out


def _leg_of_line(path: Path, pc) -> int:
    for k in range(1, len(path.waypoints)):
        a, b = path.waypoints[k - 1], path.waypoints[k]
        ab = b - a
        L2 = float(ab @ ab)
        if L2 <= 0:
            continue
        u0 = float((pc.p0 - a) @ ab) / L2
        u1 = float((pc.p1 - a) @ ab) / L2
        off = np.linalg.norm(a + u1 * ab - pc.p1) + np.linalg.norm(a + u0 * ab - pc.p0)
        if off < 1e-6 and -1e-9 <= u0 <= 1 + 1e-9 and -1e-9 <= u1 <= 1 + 1e-9:
            return k
    return len(path.waypoints) - 1


def motion_along(path: Path, pieces: list[ProfilePiece], a_max: float, j_max: float, dt: float,
                 tail_s: float = 0.0) -> Motion:
    """The p, v, a, j of flying ``path`` with the profile of ``pieces`` on the grid ``k dt``,
    then holding the end for ``tail_s``."""
    t, st, _ = along_path_profile(pieces, a_max, j_max, dt)
    if tail_s > 0:
        extra = int(math.ceil(tail_s / dt))
        t = np.arange(t.size + extra) * dt
        st = np.vstack([st, np.tile([st[-1, 0], 0.0, 0.0, 0.0], (extra, 1))])
    s, sd, sdd = st[:, 0], st[:, 1], st[:, 2]
    p, T, k = path.at(s)
    v = T * sd[:, None]
    a = k * (sd**2)[:, None] + T * sdd[:, None]
    j = np.gradient(a, dt, axis=0) if t.size > 2 else np.zeros_like(a)
    # where a line meets a turn the curvature, so the acceleration, steps: its jerk is a spike
    # of one grid step; the feed-forward gets it clipped to JERK_CLIP times the profile's limit
    nj = np.linalg.norm(j, axis=1, keepdims=True)
    j = j * np.minimum(1.0, JERK_CLIP * j_max / np.maximum(nj, 1e-12))
    return Motion(t, p, v, a, j, s, sd)


@dataclass(frozen=True)
class AppReference:
    """An app's commands for a mission on the grid ``t = k dt`` (see the module docstring).

    app: ``litchi``, ``px4`` or ``dji``; params: its parameter dataclass; leg (n,): the leg
    flown (0-based; leg i reaches waypoint i + 1); leg_start_t: when each leg starts [s];
    heading_cmd (n,): the heading the app commands [rad]; heading (n, 3): psi, r, r_dot after
    the autopilot's yaw limits; elevation (n,) [rad]; poi (n, 3): the POI the mission frames,
    NaN rows where none; notes: what a viewer would see, one line each.
    """

    app: str
    params: object
    dt: float
    t: np.ndarray = field(repr=False)
    p: np.ndarray = field(repr=False)
    v: np.ndarray = field(repr=False)
    a: np.ndarray = field(repr=False)
    j: np.ndarray = field(repr=False)
    s: np.ndarray = field(repr=False)
    leg: np.ndarray = field(repr=False)
    leg_start_t: np.ndarray = field(repr=False)
    heading_cmd: np.ndarray = field(repr=False)
    heading: np.ndarray = field(repr=False)
    elevation: np.ndarray = field(repr=False)
    poi: np.ndarray = field(repr=False)
    notes: tuple[str, ...] = ()
    path: Path | None = field(default=None, repr=False)

    @property
    def duration(self) -> float:
        """When the app's reference comes to rest at the last waypoint [s]."""
        return float(self.t[-1])

    @property
    def trajectory(self) -> "AppTrajectory":
        return AppTrajectory(self)

    @property
    def camera(self) -> "AppCamera":
        return AppCamera(self)

    def speed_at_waypoint(self, i: int) -> float:
        """The reference speed where the path is nearest waypoint i [m/s]."""
        k = int(np.argmin(np.abs(self.s - self.path.stations[i])))
        return float(np.linalg.norm(self.v[k]))

    def time_at_station(self, i: int) -> float:
        """When the reference is nearest waypoint i [s] (the first time it gets there)."""
        k = int(np.searchsorted(self.s, self.path.stations[i] - 1e-9))
        return float(self.t[min(k, self.t.size - 1)])


def _interp(tab: np.ndarray, t0: np.ndarray, t) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    flat = np.atleast_1d(t).ravel()
    if tab.ndim == 1:
        out = np.interp(flat, t0, tab)
    else:
        out = np.stack([np.interp(flat, t0, tab[:, i]) for i in range(tab.shape[1])], axis=-1)
    return out.reshape(t.shape + tab.shape[1:])


class AppTrajectory:
    """The reference trajectory of an :class:`AppReference` as the flight set-up reads a plan's:
    ``evaluate(t, derivative)`` (0-3: p, v, a, j, linear between grid points, the ends held),
    ``duration``, ``durations`` and ``n_segments`` (the legs), ``segment_index(t)``, ``sample``."""

    def __init__(self, ref: AppReference) -> None:
        self.ref = ref
        self._tabs = (ref.p, ref.v, ref.a, ref.j)

    @property
    def duration(self) -> float:
        return self.ref.duration

    @property
    def durations(self) -> np.ndarray:
        ends = np.append(self.ref.leg_start_t[1:], self.ref.duration)
        return ends - self.ref.leg_start_t

    @property
    def n_segments(self) -> int:
        return int(self.ref.leg_start_t.size)

    def evaluate(self, t, derivative: int = 0) -> np.ndarray:
        if derivative > 3:
            return np.zeros(np.shape(t) + (3,))
        out = _interp(self._tabs[derivative], self.ref.t, t)
        if derivative > 0:
            out = np.where((np.asarray(t, dtype=float) > self.ref.duration)[..., None], 0.0, out)
        return out

    def __call__(self, t, derivative: int = 0) -> np.ndarray:
        return self.evaluate(t, derivative)

    def segment_index(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return np.clip(np.searchsorted(self.ref.leg_start_t, t, side="right") - 1, 0, self.n_segments - 1)

    def sample(self, rate_hz: float) -> np.ndarray:
        n = max(int(math.ceil(self.duration * rate_hz)), 1)
        return np.linspace(0.0, self.duration, n + 1)


class AppCamera:
    """The camera references of an :class:`AppReference` as the flight set-up reads a plan's:
    ``heading(t)`` and ``elevation(t)`` [rad] (derivative 1, 2: their rates), ``heading_state``
    (psi, r, r_dot after the autopilot's yaw limits), ``poi_rows(t)``."""

    def __init__(self, ref: AppReference) -> None:
        self.ref = ref

    @property
    def duration(self) -> float:
        return self.ref.duration

    @property
    def n_legs(self) -> int:
        return int(self.ref.leg_start_t.size)

    def leg_index(self, t) -> np.ndarray:
        return AppTrajectory(self.ref).segment_index(t)

    def heading_state(self, t) -> np.ndarray:
        return _interp(self.ref.heading, self.ref.t, t)

    def heading(self, t, derivative: int = 0):
        return _interp(self.ref.heading[:, derivative] if derivative < 3 else 0 * self.ref.t, self.ref.t, t)

    def elevation(self, t, derivative: int = 0):
        e = self.ref.elevation
        for _ in range(derivative):
            e = np.gradient(e, self.ref.dt) if e.size > 1 else 0 * e
        return _interp(e, self.ref.t, t)

    def elevation_state(self, t) -> np.ndarray:
        return np.stack([self.elevation(t, d) for d in range(3)], axis=-1)

    def poi_rows(self, t) -> np.ndarray | None:
        """(len(t), 3) the POI framed at each time (the nearest grid row), NaN where none; None
        when the mission frames none."""
        if not np.any(np.isfinite(self.ref.poi[:, 0])):
            return None
        k = np.clip(np.rint(np.asarray(t, dtype=float) / self.ref.dt).astype(int), 0, self.ref.t.size - 1)
        return self.ref.poi[k]
