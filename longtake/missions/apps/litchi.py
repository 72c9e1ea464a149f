"""Litchi's flight of a waypoint mission (docs/app_flight_models.md, "Litchi").

Path: straight lines between waypoints; an interior waypoint with ``curvesize`` > 0 is rounded
by a quadratic Bezier whose ends lie ``curvesize`` before and after it on the two legs
("Curved turns", litchiutilities.com/docs/splines.php), so the path does not pass through it;
a waypoint with curvesize 0 is a stop. Speed: each leg's (speed 0 is the cruise speed: the
importer has applied it), lowered in turns to keep the centripetal acceleration within
``turn_acc_max``; jerk-limited speed changes (Litchi publishes no acceleration: assumed).

Camera (litchiutilities.com/docs/why.php): the heading and the gimbal pitch are worked out *at
each waypoint*: the row's heading, or, for a focus-POI row, the bearing and the pitch from the
waypoint to its POI; between waypoints both are interpolated linearly, by distance along the
path (``interpolate_by="time"``: by time). So between two waypoints at different distances from
the POI the camera does not follow it: the POI drifts from the centre of the frame. The heading
Litchi commands then goes through the aircraft's yaw limits (``yaw_rate_max``, ``yaw_acc_max``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from longtake.angles import wrap_angle
from longtake.errors import LongtakeError
from longtake.planning.flight_plan import AngleMode

from ..mission import Mission
from .common import bearing, check_nonnegative, check_positive, elevation_to, end_value, leg_speeds, poi_of_leg, positions, stops, turn_speed
from .path import build_path
from .reference import AppReference, motion_along, profile_pieces
from .yaw import limit_yaw, unwrap_near

__all__ = ["LitchiParams", "fly_litchi"]


@dataclass(frozen=True)
class LitchiParams:
    """Litchi's flight (documented values and assumptions: docs/app_flight_models.md).

    interpolate_by: ``distance`` (a forum's reading of Litchi's behaviour) or ``time``: how
    the heading and pitch go from one waypoint's value to the next.
    heading_mode: ``custom`` (each row's heading, Litchi's "Custom"; the importer's
    ``interpolate``) or ``auto`` (along the path).
    acc_max [m/s^2], jerk_max [m/s^3]: the speed changes (assumed; Litchi publishes none).
    turn_acc_max [m/s^2]: the centripetal acceleration a curve is flown at, at most (assumed).
    climb_max, descent_max [m/s]: the vertical speed (assumed, DJI's usual 5 and 3).
    yaw_rate_max [rad/s], yaw_acc_max [rad/s^2]: the aircraft's yaw limits (assumed).
    stop_dwell_s: how long the aircraft rests at a stop waypoint [s] (assumed 1 s).
    """

    interpolate_by: str = "distance"
    heading_mode: str = "custom"
    acc_max: float = 2.0
    jerk_max: float = 4.0
    turn_acc_max: float = 2.0
    climb_max: float = 5.0
    descent_max: float = 3.0
    yaw_rate_max: float = math.radians(90.0)
    yaw_acc_max: float = math.radians(180.0)
    stop_dwell_s: float = 1.0

    def __post_init__(self) -> None:
        if self.interpolate_by not in ("distance", "time"):
            raise LongtakeError(f"LitchiParams.interpolate_by: expected distance or time, got {self.interpolate_by!r}")
        if self.heading_mode not in ("custom", "auto"):
            raise LongtakeError(f"LitchiParams.heading_mode: expected custom or auto, got {self.heading_mode!r}")
        check_positive(self, "acc_max", "jerk_max", "turn_acc_max", "climb_max", "descent_max", "yaw_rate_max",
                       "yaw_acc_max")
        check_nonnegative(self, "stop_dwell_s")


def waypoint_angles(mission: Mission, params: LitchiParams = LitchiParams()) -> tuple[np.ndarray, np.ndarray, list]:
    """The heading and the pitch Litchi works out at each waypoint [rad] (the heading
    unwrapped along the mission, each ramp keeping its signed excursion), and the POI of each
    leg (None where the leg has none)."""
    P = positions(mission)
    n = len(P)
    head = np.zeros(n)
    pitch = np.zeros(n)
    head[0], pitch[0] = mission.initial_heading, mission.initial_elevation
    pois: list = [None] * n
    for i in range(1, n):
        w = mission.waypoints[i]
        poi = poi_of_leg(mission, i)
        pois[i] = poi
        if poi is not None:
            head[i] = head[i - 1] + wrap_angle(float(bearing(P[i], poi)) - head[i - 1])
            pitch[i] = float(elevation_to(P[i], poi))
            continue
        h = end_value(w.heading, head[i - 1])
        head[i] = head[i - 1] if h is None else h
        if w.heading is not None and w.heading.mode is AngleMode.POI:  # heading on a POI, pitch its own
            head[i] = head[i - 1] + wrap_angle(float(bearing(P[i], w.heading.poi_position)) - head[i - 1])
        e = end_value(w.elevation, pitch[i - 1])
        if w.elevation is not None and w.elevation.mode is AngleMode.POI:
            e = float(elevation_to(P[i], w.elevation.poi_position))
        pitch[i] = pitch[i - 1] if e is None else e
    return head, pitch, pois


def fly_litchi(mission: Mission, params: LitchiParams = LitchiParams(), dt: float = 0.005,
               tail_s: float = 2.0) -> AppReference:
    """The reference Litchi commands for ``mission`` on the grid ``k dt`` (module docstring),
    resting ``tail_s`` at the end."""
    P = positions(mission)
    n = len(P)
    st = stops(mission)
    sizes = [None if st[i] else mission.waypoints[i].radius for i in range(n)]
    path = build_path(P, sizes)
    legs = leg_speeds(mission, params.climb_max, params.descent_max)
    turns = {pc.waypoint: turn_speed(path, pc.waypoint, legs, params.turn_acc_max) for pc in path.pieces if pc.turn}
    pieces = profile_pieces(path, legs, st, turns, params.stop_dwell_s)
    m = motion_along(path, pieces, params.acc_max, params.jerk_max, dt, tail_s)
    head_wp, pitch_wp, pois = waypoint_angles(mission, params)

    # each waypoint's station in time: the first time the reference gets there
    k_st = np.minimum(np.searchsorted(m.s, path.stations - 1e-9), m.t.size - 1)
    t_st = m.t[k_st]
    x = m.s if params.interpolate_by == "distance" else m.t
    x_st = path.stations if params.interpolate_by == "distance" else t_st
    if params.heading_mode == "auto":
        v = m.v
        heading_cmd = unwrap_near(np.where(np.hypot(v[:, 0], v[:, 1]) > 0.2, np.arctan2(v[:, 1], v[:, 0]), np.nan), head_wp[0])
        heading_cmd = _fill_nan(heading_cmd, head_wp[0])
    else:
        heading_cmd = np.interp(x, x_st, head_wp)
    elevation = np.interp(x, x_st, pitch_wp)
    leg = np.clip(np.searchsorted(t_st, m.t, side="right") - 1, 0, n - 2)
    poi = np.full((m.t.size, 3), np.nan)
    for i in range(1, n):
        if pois[i] is not None:
            poi[leg == i - 1] = pois[i]
    heading = limit_yaw(heading_cmd, dt, params.yaw_rate_max, params.yaw_acc_max, psi0=float(heading_cmd[0]))
    notes = _drift_notes(mission, m, poi, heading_cmd, leg)
    return AppReference("litchi", params, dt, m.t, m.p, m.v, m.a, m.j, m.s, leg, t_st[:-1].copy(), heading_cmd,
                        heading, elevation, poi, tuple(notes), path)


def _fill_nan(a: np.ndarray, first: float) -> np.ndarray:
    a = a.copy()
    last = first
    for k in range(a.size):
        if np.isnan(a[k]):
            a[k] = last
        else:
            last = a[k]
    return unwrap_near(a, first)


def _drift_notes(mission: Mission, m, poi: np.ndarray, heading_cmd: np.ndarray, leg: np.ndarray) -> list[str]:
    """The largest heading drift off the POI on each focus-POI leg (what the video shows)."""
    notes = []
    ok = np.isfinite(poi[:, 0])
    if not np.any(ok):
        return notes
    true = bearing(m.p[ok], poi[ok])
    drift = np.degrees(np.abs(wrap_angle(heading_cmd[ok] - true)))
    legs = leg[ok]
    for i in np.unique(legs):
        sel = legs == i
        k = int(np.argmax(drift[sel]))
        name = mission.waypoints[i + 1].name
        notes.append(f"leg to {name}: the interpolated heading is up to {drift[sel][k]:.1f} deg off the POI "
                     f"(at t = {m.t[ok][sel][k]:.1f} s): the POI drifts from the frame's centre")
    return notes
