"""PX4's flight of a QGroundControl mission (docs/app_flight_models.md, "PX4").

Path: straight legs. A waypoint is reached when the vehicle enters its acceptance radius R (the
item's, else ``NAV_ACC_RAD``) and the next one becomes the target: the turn is flown inside
the radius, modelled as a quadratic Bezier from where the leg enters it to where the next leg
leaves it (PX4 aims its velocity at a look-ahead point instead: the same corner cut, not the
same curve). A hold, or ``autoContinue`` false, is a stop.

Speed (FlightTaskAuto, VelocitySmoothing): jerk-limited S-curves, at most ``MPC_XY_CRUISE`` (or
the mission's DO_CHANGE_SPEED, as imported), ``MPC_ACC_HOR`` and ``MPC_JERK_AUTO``, the vertical
part within ``MPC_Z_V_AUTO_UP`` / ``MPC_Z_V_AUTO_DN``; at a waypoint it flies through at most
``sqrt(MPC_XY_TRAJ_P * MPC_ACC_HOR * R * tan(alpha / 2))`` (alpha the angle between the legs,
180 deg straight on; TrajMath.hpp), and no faster than it can still stop at the waypoint after.

Yaw (MPC_YAW_MODE 0, the default): towards the current target waypoint, from the vehicle's
position: it steps at every waypoint switch, and the autopilot turns at ``MPC_YAWRAUTO_MAX``;
mode 3: along the velocity. A waypoint's own yaw (or CONDITION_YAW) is a step to it when its
leg starts. ROI (DO_SET_ROI_LOCATION): the yaw and the gimbal pitch are the bearing and the
elevation of the ROI from the vehicle's position, recomputed all along. Mount commands are
steps where the mission reaches them, smoothed by the gimbal's ``MNT_TAU``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from longtake.angles import wrap_angle
from longtake.errors import LongtakeError
from longtake.planning.flight_plan import AngleMode, WaypointType

from ..mission import Mission
from .common import bearing, check_nonnegative, check_positive, elevation_to, end_value, leg_speeds, positions, stops, turn_speed
from .path import build_path
from .profile import reachable_speed
from .reference import AppReference, motion_along, profile_pieces
from .yaw import limit_yaw, unwrap_near

__all__ = ["PX4Params", "fly_px4", "corner_speed"]


@dataclass(frozen=True)
class PX4Params:
    """PX4's multicopter parameters (their documented defaults; docs/app_flight_models.md).

    mpc_xy_cruise [m/s]: the speed where the mission sets none (the importer applies the plan's).
    mpc_acc_hor [m/s^2], mpc_jerk_auto [m/s^3]: the S-curve's limits.
    mpc_xy_traj_p: the corner-speed gain. nav_acc_rad [m]: the acceptance radius where an item
    gives 0. nav_mc_alt_rad [m]: the vertical acceptance. mpc_z_v_auto_up / _dn [m/s].
    mpc_yaw_mode: 0 towards the waypoint, 3 along the velocity. mpc_yawrauto_max [rad/s]: the
    yaw rate. yaw_acc_max [rad/s^2]: the yaw acceleration (assumed; not in the research).
    mnt_tau [s]: the gimbal's slew time constant. hold_s: the time a stop waypoint holds
    (the importer does not keep QGC's hold time; assumed 1 s).
    """

    mpc_xy_cruise: float = 5.0
    mpc_acc_hor: float = 3.0
    mpc_jerk_auto: float = 4.0
    mpc_xy_traj_p: float = 0.5
    nav_acc_rad: float = 2.0
    nav_mc_alt_rad: float = 0.8
    mpc_z_v_auto_up: float = 3.0
    mpc_z_v_auto_dn: float = 1.5
    mpc_yaw_mode: int = 0
    mpc_yawrauto_max: float = math.radians(60.0)
    yaw_acc_max: float = math.radians(120.0)
    mnt_tau: float = 0.3
    hold_s: float = 1.0

    def __post_init__(self) -> None:
        check_positive(self, "mpc_xy_cruise", "mpc_acc_hor", "mpc_jerk_auto", "mpc_xy_traj_p", "nav_acc_rad",
                       "nav_mc_alt_rad", "mpc_z_v_auto_up", "mpc_z_v_auto_dn", "mpc_yawrauto_max", "yaw_acc_max",
                       "mnt_tau")
        if self.mpc_yaw_mode not in (0, 3):
            raise LongtakeError(f"PX4Params.mpc_yaw_mode: expected 0 (towards the waypoint) or 3 (along the velocity), "
                                f"got {self.mpc_yaw_mode!r}")
        check_nonnegative(self, "hold_s")


def corner_speed(alpha: float, radius: float, params: PX4Params = PX4Params()) -> float:
    """The speed PX4 flies through a waypoint at [m/s]: ``sqrt(MPC_XY_TRAJ_P * MPC_ACC_HOR * R *
    tan(alpha / 2))``, alpha the angle between the legs [rad] (pi: straight on), R the
    acceptance radius [m] (TrajMath.hpp)."""
    return math.sqrt(params.mpc_xy_traj_p * params.mpc_acc_hor * radius * math.tan(0.5 * alpha))


def _leg_angle(P: np.ndarray, i: int) -> float:
    a, b = P[i - 1] - P[i], P[i + 1] - P[i]
    c = float(a @ b) / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-12)
    return math.acos(max(-1.0, min(1.0, c)))


def fly_px4(mission: Mission, params: PX4Params = PX4Params(), dt: float = 0.005, tail_s: float = 2.0) -> AppReference:
    """The reference PX4 commands for ``mission`` on the grid ``k dt`` (module docstring)."""
    P = positions(mission)
    n = len(P)
    st = stops(mission)
    radius = np.array([w.radius if (w.type is WaypointType.AUTONEXT and w.radius) else params.nav_acc_rad
                       for w in mission.waypoints])
    sizes = [None if st[i] else float(radius[i]) for i in range(n)]
    path = build_path(P, sizes)
    legs = leg_speeds(mission, params.mpc_z_v_auto_up, params.mpc_z_v_auto_dn)
    turns = {}
    for pc in path.pieces:
        if pc.turn:
            i = pc.waypoint
            v = min(turn_speed(path, i, legs, params.mpc_acc_hor), corner_speed(_leg_angle(P, i), radius[i], params))
            if i + 1 < n:  # it can still stop at the waypoint after next
                v = min(v, reachable_speed(0.0, float(np.linalg.norm(P[i + 1] - P[i])), params.mpc_acc_hor,
                                           params.mpc_jerk_auto))
            turns[i] = v
    pieces = profile_pieces(path, legs, st, turns, params.hold_s)
    m = motion_along(path, pieces, params.mpc_acc_hor, params.mpc_jerk_auto, dt, tail_s)

    # the target waypoint: it switches where the path enters the acceptance radius (the start of
    # the turn) or, at a stop, on arrival
    switch_s = np.array([path.stations[i] if sizes[i] is None or i == n - 1 else
                         next(path.starts[k] for k, pc in enumerate(path.pieces) if pc.turn and pc.waypoint == i)
                         for i in range(n)])
    k_sw = np.minimum(np.searchsorted(m.s, switch_s - 1e-9), m.t.size - 1)
    t_sw = m.t[k_sw]
    if st.any():  # at a stop the switch comes after the hold
        for i in range(1, n - 1):
            if st[i]:
                t_sw[i] += params.hold_s
    target = np.clip(np.searchsorted(t_sw, m.t, side="right"), 1, n - 1)  # index of the current target
    leg = target - 1
    heading_cmd = np.zeros(m.t.size)
    elevation = np.zeros(m.t.size)
    poi = np.full((m.t.size, 3), np.nan)
    psi_prev, pitch_prev = float(mission.initial_heading), float(mission.initial_elevation)
    notes = []
    for i in range(1, n):
        sel = target == i
        if not np.any(sel):
            continue
        w = mission.waypoints[i]
        h, e = w.heading, w.elevation
        if h is not None and h.mode is AngleMode.POI:
            psi = bearing(m.p[sel], h.poi_position)
            if e is not None and e.mode is AngleMode.POI:
                poi[sel] = h.poi_position
        else:
            v = end_value(h, psi_prev)
            if v is not None:
                psi = np.full(sel.sum(), v)
            elif params.mpc_yaw_mode == 3:
                vv = m.v[sel]
                psi = np.where(np.hypot(vv[:, 0], vv[:, 1]) > 0.5, np.arctan2(vv[:, 1], vv[:, 0]), psi_prev)
            else:
                d = P[i] - m.p[sel]
                near = np.hypot(d[:, 0], d[:, 1]) < 0.1
                psi = np.where(near, psi_prev, np.arctan2(d[:, 1], d[:, 0]))
        if e is not None and e.mode is AngleMode.POI:
            el = elevation_to(m.p[sel], e.poi_position)
        else:
            ev = end_value(e, pitch_prev)
            el = np.full(sel.sum(), pitch_prev if ev is None else ev)
        jump = math.degrees(abs(wrap_angle(float(np.atleast_1d(psi)[0]) - psi_prev)))
        if i > 1 and jump > 5.0:
            notes.append(f"t = {m.t[sel][0]:.1f} s, {mission.waypoints[i - 1].name}: the yaw setpoint steps "
                         f"{jump:.0f} deg (the next waypoint is the target)")
        heading_cmd[sel] = psi
        elevation[sel] = el
        psi_prev = float(np.atleast_1d(psi)[-1])
        pitch_prev = float(np.atleast_1d(el)[-1])
    heading_cmd = unwrap_near(heading_cmd, float(mission.initial_heading))
    heading = limit_yaw(heading_cmd, dt, params.mpc_yawrauto_max, params.yaw_acc_max, psi0=float(mission.initial_heading))
    # the gimbal's slew: a first-order lag of time constant MNT_TAU on the mount's steps (not on an ROI's track)
    a = dt / (params.mnt_tau + dt)
    lagged = elevation.copy()
    for k in range(1, lagged.size):
        lagged[k] = lagged[k - 1] + a * (elevation[k] - lagged[k - 1])
    roi = np.isfinite(poi[:, 0])
    elevation = np.where(roi, elevation, lagged)
    for i in range(1, n - 1):
        if st[i]:
            notes.append(f"t = {t_sw[i] - params.hold_s:.1f} s, {mission.waypoints[i].name}: stops and holds "
                         f"{params.hold_s:g} s")
    for i, v in turns.items():
        notes.append(f"{mission.waypoints[i].name}: flies through at {v:.2f} m/s (acceptance radius {radius[i]:g} m)")
    return AppReference("px4", params, dt, m.t, m.p, m.v, m.a, m.j, m.s, leg, np.concatenate([[0.0], t_sw[1:n - 1]]),
                        heading_cmd, heading, elevation, poi, tuple(notes), path)
