"""Control allocation for the X quadrotor: collective thrust and body torques <-> rotor thrusts.

Rotor ``i`` at body position ``(x_i, y_i, 0)`` pushes ``T_i`` along body +z and, by its spin
direction ``s_i = +-1``, yields the yaw moment ``s_i k T_i`` (``k`` the yaw moment coefficient
[m], i.e. [N m / N]). Hence, rows (f, tau_x, tau_y, tau_z) and one column per rotor::

    f     = sum T_i
    tau_x = sum  y_i T_i
    tau_y = sum -x_i T_i
    tau_z = sum  s_i k T_i

Saturation keeps what matters most for flying first (collective and roll/pitch), then yaw:
the yaw torque is reduced first, then the roll/pitch torques are scaled down, and what is
still out of range is clipped to ``[thrust_min, thrust_max]``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["MixerParams", "allocation_matrix", "mix", "wrench"]

BEBOP2_ROTOR_XY = ((0.088, 0.115), (0.088, -0.115), (-0.088, 0.115), (-0.088, -0.115))
BEBOP2_YAW_SIGNS = (-1.0, 1.0, 1.0, -1.0)


@dataclass(frozen=True)
class MixerParams:
    """rotor_xy: rotor positions (fl, fr, rl, rr) in the body frame [m];
    yaw_signs: +1 for a rotor whose reaction moment is about +z, -1 about -z;
    yaw_coefficient: k, yaw moment per newton of thrust [m];
    thrust_min, thrust_max: rotor thrust range [N]."""

    rotor_xy: tuple = BEBOP2_ROTOR_XY
    yaw_signs: tuple = BEBOP2_YAW_SIGNS
    yaw_coefficient: float = 0.016
    thrust_min: float = 0.0
    thrust_max: float = 3.0
    _inverse_rows: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        xy = np.asarray(self.rotor_xy, dtype=float)
        s = np.asarray(self.yaw_signs, dtype=float)
        if xy.shape != (4, 2) or s.shape != (4,) or not np.all(np.abs(s) == 1.0):
            raise ValueError("MixerParams: rotor_xy must be (4, 2) [m] and yaw_signs four +-1")
        if not (self.yaw_coefficient > 0.0):
            raise ValueError(f"MixerParams.yaw_coefficient must be > 0 [m], got {self.yaw_coefficient!r}")
        if not (0.0 <= self.thrust_min < self.thrust_max):
            raise ValueError(f"MixerParams: need 0 <= thrust_min < thrust_max [N], got "
                             f"{self.thrust_min!r}, {self.thrust_max!r}")
        A = _allocation(xy, s, self.yaw_coefficient)
        if abs(np.linalg.det(A)) < 1e-12:
            raise ValueError("MixerParams: the rotor layout gives a singular allocation matrix")
        object.__setattr__(self, "rotor_xy", tuple(map(tuple, xy.tolist())))
        object.__setattr__(self, "yaw_signs", tuple(s.tolist()))
        object.__setattr__(self, "_inverse_rows", tuple(map(tuple, np.linalg.inv(A).tolist())))


def _allocation(xy: np.ndarray, s: np.ndarray, k: float) -> np.ndarray:
    return np.vstack([np.ones(4), xy[:, 1], -xy[:, 0], s * k])


def allocation_matrix(params: MixerParams) -> np.ndarray:
    """The (4, 4) matrix A with ``[f, tau_x, tau_y, tau_z] = A @ T`` (rotors fl, fr, rl, rr)."""
    return _allocation(np.asarray(params.rotor_xy), np.asarray(params.yaw_signs), params.yaw_coefficient)


def wrench(rotor_thrusts, params: MixerParams) -> np.ndarray:
    """Collective thrust [N] and body torques [N m] produced by ``rotor_thrusts`` (4,) [N]."""
    return allocation_matrix(params) @ np.asarray(rotor_thrusts, dtype=float)


def _largest_scale(u, d, lo: float, hi: float) -> float:
    """Largest ``s`` in [0, 1] with ``lo <= u_i + s d_i <= hi`` for all i (``u`` feasible)."""
    s = 1.0
    for ui, di in zip(u, d):
        if di > 0.0:
            lim = (hi - ui) / di
        elif di < 0.0:
            lim = (lo - ui) / di
        else:
            continue
        if lim < s:
            s = lim
    return max(s, 0.0)


def mix(thrust: float, torque_body, params: MixerParams) -> np.ndarray:
    """Rotor thrusts (4,) [N] for collective ``thrust`` [N] and ``torque_body`` (3,) [N m].

    Exact when feasible. Otherwise: yaw torque scaled down first (as little as needed), then the
    roll/pitch torques (with no yaw), then clipped to the rotor range.
    """
    tx, ty, tz = torque_body[0], torque_body[1], torque_body[2]
    lo, hi = params.thrust_min, params.thrust_max
    (a0, x0, y0, z0), (a1, x1, y1, z1), (a2, x2, y2, z2), (a3, x3, y3, z3) = params._inverse_rows
    u0 = a0 * thrust + x0 * tx + y0 * ty
    u1 = a1 * thrust + x1 * tx + y1 * ty
    u2 = a2 * thrust + x2 * tx + y2 * ty
    u3 = a3 * thrust + x3 * tx + y3 * ty
    o0, o1, o2, o3 = u0 + z0 * tz, u1 + z1 * tz, u2 + z2 * tz, u3 + z3 * tz
    if lo <= o0 <= hi and lo <= o1 <= hi and lo <= o2 <= hi and lo <= o3 <= hi:
        return np.array((o0, o1, o2, o3))       # the common case: no saturation
    u = [u0, u1, u2, u3]
    if min(u) >= lo and max(u) <= hi:
        yw = [z0 * tz, z1 * tz, z2 * tz, z3 * tz]
        a = _largest_scale(u, yw, lo, hi)
        out = [x + a * y for x, y in zip(u, yw)]
    else:
        base = [a0 * thrust, a1 * thrust, a2 * thrust, a3 * thrust]
        if min(base) >= lo and max(base) <= hi:
            rp = [x - b for x, b in zip(u, base)]
            b = _largest_scale(base, rp, lo, hi)
            out = [x + b * y for x, y in zip(base, rp)]
        else:
            out = u
    return np.array([lo if x < lo else (hi if x > hi else x) for x in out])
