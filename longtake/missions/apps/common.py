"""What the three app models share: the mission's waypoints as arrays, the speed a leg may
fly under vertical limits, the speed a turn allows, the angle each leg asks for at its end.

Each app model (``litchi``, ``px4``, ``dji``) reads an imported
:class:`~longtake.missions.mission.Mission` (the importers' output: waypoints with their type,
radius, speed and camera behaviour per leg) and applies its app's own rules to it.
"""
from __future__ import annotations

import math

import numpy as np

from longtake.angles import wrap_angle
from longtake.planning.flight_plan import AngleBehaviour, AngleMode, WaypointType

from ..mission import Mission
from .path import Path

__all__ = ["positions", "leg_speeds", "turn_speed", "bearing", "elevation_to", "leg_of_time", "stops", "poi_of_leg",
           "check_positive", "check_nonnegative"]


def check_positive(obj, *names: str) -> None:
    """A parameter dataclass's ``names`` must be finite and > 0 (one line naming the field)."""
    from longtake.errors import LongtakeError

    for n in names:
        v = getattr(obj, n)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise LongtakeError(f"{type(obj).__name__}.{n}: expected a number > 0, got {v!r}")


def check_nonnegative(obj, *names: str) -> None:
    """A parameter dataclass's ``names`` must be finite and >= 0 (one line naming the field)."""
    from longtake.errors import LongtakeError

    for n in names:
        v = getattr(obj, n)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            raise LongtakeError(f"{type(obj).__name__}.{n}: expected a number >= 0, got {v!r}")


def positions(mission: Mission) -> np.ndarray:
    return np.array([w.position for w in mission.waypoints], dtype=float)


def stops(mission: Mission) -> np.ndarray:
    """Per waypoint: the vehicle stops there (a stop waypoint, the first and the last)."""
    out = np.array([w.type is WaypointType.STOP for w in mission.waypoints])
    out[0] = out[-1] = True
    return out


def leg_speeds(mission: Mission, climb_max: float, descent_max: float) -> np.ndarray:
    """Per waypoint i >= 1: the speed of the leg reaching it [m/s], lowered so its vertical
    part stays within ``climb_max`` / ``descent_max`` [m/s] (index 0: unused, 0)."""
    P = positions(mission)
    out = np.zeros(len(P))
    for i, w in enumerate(mission.waypoints[1:], start=1):
        d = P[i] - P[i - 1]
        L = float(np.linalg.norm(d))
        v = float(w.speed)
        if L > 0 and abs(d[2]) > 0:
            vz = climb_max if d[2] > 0 else descent_max
            v = min(v, vz * L / abs(d[2]))
        out[i] = v
    return out


def turn_speed(path: Path, i: int, legs: np.ndarray, lateral_acc: float) -> float:
    """The speed through the turn at waypoint i: the slower adjacent leg's, at most what keeps
    the centripetal acceleration within ``lateral_acc`` [m/s^2] on its tightest point."""
    pc = next(p for p in path.pieces if p.turn and p.waypoint == i)
    v = min(legs[i], legs[i + 1] if i + 1 < len(legs) else legs[i])
    return float(min(v, math.sqrt(lateral_acc * pc.radius_min())))


def bearing(frm: np.ndarray, to: np.ndarray) -> np.ndarray:
    """Heading [rad] (ENU, from +x counter-clockwise) from points ``frm`` to ``to`` (broadcast)."""
    d = np.asarray(to, dtype=float) - np.asarray(frm, dtype=float)
    return np.arctan2(d[..., 1], d[..., 0])


def elevation_to(frm: np.ndarray, to: np.ndarray) -> np.ndarray:
    """Elevation [rad] of ``to`` seen from ``frm`` (positive up)."""
    d = np.asarray(to, dtype=float) - np.asarray(frm, dtype=float)
    return np.arctan2(d[..., 2], np.hypot(d[..., 0], d[..., 1]))


def leg_of_time(t: np.ndarray, leg_start_t: np.ndarray) -> np.ndarray:
    return np.clip(np.searchsorted(leg_start_t, t, side="right") - 1, 0, leg_start_t.size - 1)


def poi_of_leg(mission: Mission, i: int) -> np.ndarray | None:
    """The POI both camera angles of leg i (reaching waypoint i) point at, or None."""
    w = mission.waypoints[i]
    h, e = w.heading, w.elevation
    if h is not None and h.mode is AngleMode.POI:
        if e is None or (e.mode is AngleMode.POI and np.allclose(e.poi_position, h.poi_position)):
            return np.asarray(h.poi_position, dtype=float)
    return None


def end_value(b: AngleBehaviour | None, prev: float) -> float | None:
    """The angle a constant, ramp or smooth-to behaviour ends at (continuous from ``prev``:
    a ramp keeps its signed excursion), None for tangent, POI or a free smooth."""
    if b is None:
        return None
    if b.mode is AngleMode.CONSTANT:
        return prev + wrap_angle(b.value - prev)
    if b.mode is AngleMode.RAMP:
        if b.start is not None:
            return prev + wrap_angle(b.start - prev) + (b.end - b.start)
        return prev + wrap_angle(b.end - prev)
    if b.mode is AngleMode.SMOOTH and b.end is not None:
        return prev + wrap_angle(b.end - prev)
    return None
