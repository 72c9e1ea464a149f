"""Pre-processing of the flight plan's reference speeds (Sec. III).

"The reference velocity on each piece of trajectory is clamped so that the vertical component of
the speed vector lies within admissible bounds and so that the lateral velocity does not exceed a
given limitation." The speed vector of leg i is taken along the leg's direction
``d_i = W_i - W_{i-1}``.
"""
from __future__ import annotations

import numpy as np

from .flight_plan import FlightPlan

__all__ = ["clamp_leg_speeds"]


def clamp_leg_speeds(plan: FlightPlan) -> np.ndarray:
    """Clamped reference speeds v~_i [m/s], shape (N,), one per leg i = 1..N.

    v~_i = min(v_i, climb_max / u_z (u_z > 0), descent_max / -u_z (u_z < 0), speed_max / ||u_xy||)
    with u the unit direction of the leg: the vertical component v~ u_z stays within
    [-descent_max, climb_max] and the horizontal one v~ ||u_xy|| within speed_max.
    """
    lim = plan.limits
    P = plan.positions
    d = P[1:] - P[:-1]
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    v = np.array([w.speed for w in plan.waypoints[1:]], dtype=float)
    uz = u[:, 2]
    uxy = np.linalg.norm(u[:, :2], axis=1)
    with np.errstate(divide="ignore"):
        up = np.where(uz > 0, lim.climb_max / np.where(uz > 0, uz, 1.0), np.inf)
        down = np.where(uz < 0, lim.descent_max / np.where(uz < 0, -uz, 1.0), np.inf)
        lat = np.where(uxy > 0, lim.speed_max / np.where(uxy > 0, uxy, 1.0), np.inf)
    return np.minimum.reduce([v, up, down, lat])
