"""The yaw setpoint an autopilot sends its attitude controller: the app's commanded heading,
followed under a rate and an acceleration limit.

:func:`limit_yaw` is a time-optimal follower of a target heading on the T_S grid: it turns at
most ``rate_max`` [rad/s] and changes its rate at most ``acc_max`` [rad/s^2], braking in time
(the speed at which it can still stop on the target, ``sqrt(2 acc_max |e|)``) and easing into
the target linearly within ``settle_s``. A step of the target (PX4 switching to the next
waypoint) becomes a turn at the rate limit, and a target that turns (an interpolated heading)
is followed with its own rate as feed-forward. The result is (psi, r, r_dot), the heading
state the NMFC yaw stage tracks.
"""
from __future__ import annotations

import math

import numpy as np

from longtake.angles import wrap_angle

__all__ = ["limit_yaw", "unwrap_near"]


def unwrap_near(angles: np.ndarray, start: float) -> np.ndarray:
    """``angles`` unwrapped into a continuous series starting within pi of ``start``."""
    a = np.unwrap(np.asarray(angles, dtype=float))
    return a + 2 * math.pi * np.round((start - a[0]) / (2 * math.pi)) if a.size else a


def limit_yaw(target: np.ndarray, dt: float, rate_max: float, acc_max: float, psi0: float | None = None,
              settle_s: float = 0.25) -> np.ndarray:
    """(n, 3) psi, r, r_dot following ``target`` (n,) [rad] on the grid ``k dt``.

    Args:
        target: the commanded heading (wrapped or not: each step turns the short way to it).
        dt: the grid step [s].
        rate_max: largest yaw rate [rad/s]; acc_max: largest yaw acceleration [rad/s^2].
        psi0: the heading at the start (default the first target).
        settle_s: the time constant of the last approach [s].
    """
    target = np.asarray(target, dtype=float)
    n = target.size
    out = np.zeros((n, 3))
    if n == 0:
        return out
    psi = float(target[0] if psi0 is None else psi0)
    r = 0.0
    prev_goal = psi + wrap_angle(float(target[0]) - psi)
    for k in range(n):
        goal = psi + wrap_angle(float(target[k]) - psi)
        ff = (goal - prev_goal) / dt if k > 0 else 0.0
        if abs(ff) > rate_max:  # a step of the target, not a turn: no feed-forward
            ff = 0.0
        prev_goal = goal
        e = goal - psi
        brake = math.sqrt(2.0 * acc_max * abs(e))
        r_fb = math.copysign(min(brake, abs(e) / settle_s), e)
        r_des = max(-rate_max, min(rate_max, ff + r_fb))
        r_dot = max(-acc_max, min(acc_max, (r_des - r) / dt))
        out[k] = (psi, r, r_dot)
        psi += r * dt + 0.5 * r_dot * dt * dt
        r += r_dot * dt
    return out
