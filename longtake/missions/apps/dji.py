"""DJI's flight of a WPML (or Mobile SDK) waypoint mission (docs/app_flight_models.md, "DJI").

Path: straight legs. ``toPointAndStop*`` stops at the waypoint; ``coordinateTurn`` and
``toPointAndPass*`` turn early, the turn starting ``waypointTurnDampingDist`` before the
point and ending as far after it (modelled as a quadratic Bezier, so the path does not pass
through the point); a pass with no damping distance turns within ``pass_turn_m``.

Speed: each leg's (``waypointSpeed``, else the wayline's), lowered in turns to keep the
centripetal acceleration within ``turn_acc_max``. DJI publishes no acceleration, jerk or
corner-speed figure: the limits here are assumptions, each a parameter.

Heading (``waypointHeadingMode`` of the waypoint a leg leaves): ``followWayline`` along the
path; ``fixed`` turns to the angle when the leg starts and holds it; ``smoothTransition``
goes evenly over the leg (by distance) from the angle at its start to the next waypoint's;
``towardPOI`` the bearing of the POI from the aircraft's position; ``manually`` holds. Gimbal:
``gimbalRotate`` a step when the waypoint is reached, ``gimbalEvenlyRotate`` evenly over the
leg (by distance). The heading goes through the aircraft's yaw limits.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from longtake.angles import wrap_angle
from longtake.planning.flight_plan import AngleMode, WaypointType

from ..mission import Mission
from .common import bearing, check_nonnegative, check_positive, elevation_to, end_value, leg_speeds, positions, stops, turn_speed
from .path import build_path
from .reference import AppReference, motion_along, profile_pieces
from .yaw import limit_yaw, unwrap_near

__all__ = ["DJIParams", "fly_dji"]


@dataclass(frozen=True)
class DJIParams:
    """DJI's flight (docs/app_flight_models.md); every figure is an assumption DJI does not publish.

    acc_max [m/s^2], jerk_max [m/s^3]: the speed changes (assumed as PX4's defaults).
    turn_acc_max [m/s^2]: the centripetal acceleration of a turn. pass_turn_m [m]: the turn of
    a pass with no damping distance (the Mobile SDK's smallest corner radius, 0.2 m).
    climb_max, descent_max [m/s]: vertical speeds. yaw_rate_max [rad/s], yaw_acc_max
    [rad/s^2]: the aircraft's yaw limits. stop_dwell_s: the rest at a stop [s].
    """

    acc_max: float = 3.0
    jerk_max: float = 4.0
    turn_acc_max: float = 2.0
    pass_turn_m: float = 0.2
    climb_max: float = 5.0
    descent_max: float = 3.0
    yaw_rate_max: float = math.radians(90.0)
    yaw_acc_max: float = math.radians(180.0)
    stop_dwell_s: float = 1.0

    def __post_init__(self) -> None:
        check_positive(self, "acc_max", "jerk_max", "turn_acc_max", "pass_turn_m", "climb_max", "descent_max",
                       "yaw_rate_max", "yaw_acc_max")
        check_nonnegative(self, "stop_dwell_s")


def fly_dji(mission: Mission, params: DJIParams = DJIParams(), dt: float = 0.005, tail_s: float = 2.0) -> AppReference:
    """The reference DJI's waypoint engine commands for ``mission`` on the grid ``k dt``."""
    P = positions(mission)
    n = len(P)
    st = stops(mission)
    sizes: list = []
    for i, w in enumerate(mission.waypoints):
        if st[i]:
            sizes.append(None)
        elif w.type is WaypointType.AUTONEXT and w.radius:
            sizes.append(float(w.radius))
        else:  # a pass through the point (LOCK): the smallest turn
            sizes.append(params.pass_turn_m)
    path = build_path(P, sizes)
    legs = leg_speeds(mission, params.climb_max, params.descent_max)
    turns = {pc.waypoint: turn_speed(path, pc.waypoint, legs, params.turn_acc_max) for pc in path.pieces if pc.turn}
    pieces = profile_pieces(path, legs, st, turns, params.stop_dwell_s)
    m = motion_along(path, pieces, params.acc_max, params.jerk_max, dt, tail_s)
    k_st = np.minimum(np.searchsorted(m.s, path.stations - 1e-9), m.t.size - 1)
    t_st = m.t[k_st].copy()
    for i in range(1, n - 1):  # a leg leaving a stop starts after the rest
        if st[i]:
            t_st[i] += params.stop_dwell_s
    leg = np.clip(np.searchsorted(t_st, m.t, side="right") - 1, 0, n - 2)

    heading_cmd = np.zeros(m.t.size)
    elevation = np.zeros(m.t.size)
    poi = np.full((m.t.size, 3), np.nan)
    psi_prev, pitch_prev = float(mission.initial_heading), float(mission.initial_elevation)
    notes = []
    for i in range(1, n):
        sel = leg == i - 1
        if not np.any(sel):
            continue
        w = mission.waypoints[i]
        h, e = w.heading, w.elevation
        s0, s1 = path.stations[i - 1], path.stations[i]
        frac = np.clip((m.s[sel] - s0) / max(s1 - s0, 1e-9), 0.0, 1.0)  # evenly over the leg, by distance
        rule = w.heading_rule
        if h is not None and h.mode is AngleMode.POI:
            psi = bearing(m.p[sel], h.poi_position)
            if e is not None and e.mode is AngleMode.POI:
                poi[sel] = h.poi_position
        elif h is not None and h.mode is AngleMode.TANGENT:
            vv = m.v[sel]
            psi = np.where(np.hypot(vv[:, 0], vv[:, 1]) > 0.2, np.arctan2(vv[:, 1], vv[:, 0]), np.nan)
            psi = _hold_nan(psi, psi_prev)
        else:
            end = end_value(h, psi_prev)
            if end is None:  # manually: held
                psi = np.full(sel.sum(), psi_prev)
            elif rule == "fixed" or (rule is None and h.mode is AngleMode.CONSTANT):
                psi = np.full(sel.sum(), end)
            else:  # smoothTransition: evenly from the leg's start to the next waypoint's angle
                psi = psi_prev + frac * (end - psi_prev)
        if e is not None and e.mode is AngleMode.RAMP:  # gimbalEvenlyRotate
            ev = end_value(e, pitch_prev)
            el = pitch_prev + frac * (ev - pitch_prev)
        elif e is not None and e.mode is AngleMode.POI:
            el = elevation_to(m.p[sel], e.poi_position)
        else:  # gimbalRotate: a step when the leg starts
            ev = end_value(e, pitch_prev)
            el = np.full(sel.sum(), pitch_prev if ev is None else ev)
            if ev is not None and abs(ev - pitch_prev) > math.radians(2.0):
                notes.append(f"t = {m.t[sel][0]:.1f} s, {mission.waypoints[i - 1].name}: the gimbal steps "
                             f"{math.degrees(ev - pitch_prev):+.0f} deg (gimbalRotate)")
        psi = np.atleast_1d(psi).astype(float)
        jump = math.degrees(abs(wrap_angle(float(psi[0]) - psi_prev)))
        if i > 1 and jump > 5.0:
            notes.append(f"t = {m.t[sel][0]:.1f} s, {mission.waypoints[i - 1].name}: the heading steps {jump:.0f} deg")
        heading_cmd[sel] = psi_prev + wrap_angle(psi - psi_prev) if psi.size else psi
        elevation[sel] = el
        psi_prev = float(heading_cmd[sel][-1])
        pitch_prev = float(np.atleast_1d(el)[-1])
    heading_cmd = unwrap_near(heading_cmd, float(mission.initial_heading))
    heading = limit_yaw(heading_cmd, dt, params.yaw_rate_max, params.yaw_acc_max, psi0=float(mission.initial_heading))
    for i in range(1, n - 1):
        if st[i]:
            notes.append(f"t = {t_st[i] - params.stop_dwell_s:.1f} s, {mission.waypoints[i].name}: stops "
                         f"({params.stop_dwell_s:g} s)")
    return AppReference("dji", params, dt, m.t, m.p, m.v, m.a, m.j, m.s, leg, t_st[:-1].copy(), heading_cmd, heading,
                        elevation, poi, tuple(notes), path)


def _hold_nan(a: np.ndarray, first: float) -> np.ndarray:
    out = a.copy()
    last = first
    for k in range(out.size):
        if np.isnan(out[k]):
            out[k] = last
        else:
            last = out[k]
    return out
