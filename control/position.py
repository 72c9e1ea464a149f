"""Position loop with trajectory feedforward (acceleration with drag compensation, jerk).

The translational model (the paper's first-order friction model, Sec. III-B) is
``m a = f R e_3 - m g e_3 - m lambda (v - v_wind)``. The desired force is

.. math::
    F_d = m \\big(a_r + \\lambda (v_r - \\hat v_{wind}) + g e_3
          + K_p e_p + K_d e_v + K_i \\textstyle\\int e_p\\big),
    \\quad e_p = p_r - p, \\; e_v = v_r - v,

with the integral clamped (anti wind-up) and the tilt of ``F_d`` limited. The jerk of the
reference gives the body-rate feedforward (differential flatness, Mellinger and Kumar 2011):
``h = (m / |F_d|) (j_f - (b_3 . j_f) b_3)``, ``p_d = -h . b_2``, ``q_d = h . b_1`` with
``j_f = j_r + lambda a_r`` (the derivative of the feedforward acceleration, wind held).

All arithmetic is on Python floats: this runs at the control rate inside a loop that must stay
tens of times faster than real time, where small numpy operations cost more than the math.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["PositionGains", "PositionController", "desired_attitude", "body_rate_feedforward", "gain_triple"]


def gain_triple(x, name: str, positive: bool = True) -> tuple[float, float, float]:
    """A per-axis gain (x, y, z) from a scalar or three values, checked finite and > 0 (>= 0 when
    not ``positive``); ValueError naming ``name`` otherwise."""
    t = (float(x),) * 3 if isinstance(x, (int, float)) else tuple(float(v) for v in x)
    if len(t) != 3 or not all(math.isfinite(v) for v in t) or any(v < 0 for v in t) \
            or (positive and any(v <= 0 for v in t)):
        raise ValueError(f"{name} must be {'> 0' if positive else '>= 0'} (scalar or 3), got {x!r}")
    return t


@dataclass(frozen=True)
class PositionGains:
    """Mass-normalised position gains, per world axis (x, y, z) or one scalar for all.

    kp: position gain [1/s^2]; kd: velocity gain [1/s]; ki: integral gain [1/s^3];
    integral_limit: bound on each axis of the position-error integral [m s];
    tilt_max_rad: largest tilt the desired force may ask for [rad];
    thrust_min_ratio: lowest vertical force as a fraction of the weight (keeps b_3 up).
    """

    kp: float | tuple = (10.0, 10.0, 12.0)
    kd: float | tuple = (6.0, 6.0, 7.0)
    ki: float | tuple = (4.0, 4.0, 6.0)
    integral_limit: float | tuple = 0.5
    tilt_max_rad: float = math.radians(40.0)
    thrust_min_ratio: float = 0.2

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", gain_triple(self.kp, "PositionGains.kp [1/s^2]"))
        object.__setattr__(self, "kd", gain_triple(self.kd, "PositionGains.kd [1/s]"))
        object.__setattr__(self, "ki", gain_triple(self.ki, "PositionGains.ki [1/s^3]", positive=False))
        object.__setattr__(self, "integral_limit",
                           gain_triple(self.integral_limit, "PositionGains.integral_limit [m s]", positive=False))
        if not (0.0 < self.tilt_max_rad < math.pi / 2):
            raise ValueError(f"PositionGains.tilt_max_rad must be in (0, pi/2), got {self.tilt_max_rad!r}")
        if not (0.0 < self.thrust_min_ratio < 1.0):
            raise ValueError(f"PositionGains.thrust_min_ratio must be in (0, 1), got {self.thrust_min_ratio!r}")
        for i in range(3):
            if self.ki[i] >= self.kp[i] * self.kd[i]:
                raise ValueError(f"PositionGains: axis {i} is unstable (needs ki < kp * kd, "
                                 f"got ki={self.ki[i]}, kp={self.kp[i]}, kd={self.kd[i]})")


class PositionController:
    """Desired force [N] (world) and its time derivative from the reference and the state.

    Args:
        gains: the gains.
        mass: the mass the controller believes [kg]; drag: lambda it believes [1/s];
        gravity: [m/s^2]; dt: control period [s] (integral update).
    """

    def __init__(self, gains: PositionGains, *, mass: float, drag: float, gravity: float, dt: float) -> None:
        self.gains, self.mass, self.drag, self.gravity, self.dt = gains, mass, drag, gravity, dt
        self._tan_tilt = math.tan(gains.tilt_max_rad)
        self.reset()

    def reset(self) -> None:
        self.integral = [0.0, 0.0, 0.0]

    def step(self, p, v, p_ref, v_ref, a_ref, j_ref, v_wind) -> tuple[list, list]:
        """Return ``(F_d, j_f)``: desired force (3,) [N] world, feedforward jerk (3,) [m/s^3].

        All inputs are sequences of 3 floats (world frame, SI).
        """
        g = self.gains
        kp, kd, ki, lim = g.kp, g.kd, g.ki, g.integral_limit
        lam, dt = self.drag, self.dt
        I = self.integral
        ep0, ep1, ep2 = p_ref[0] - p[0], p_ref[1] - p[1], p_ref[2] - p[2]
        s0, s1, s2 = I[0] + ep0 * dt, I[1] + ep1 * dt, I[2] + ep2 * dt
        # anti wind-up: clamp each axis of the integral to +-integral_limit
        s0 = lim[0] if s0 > lim[0] else (-lim[0] if s0 < -lim[0] else s0)
        s1 = lim[1] if s1 > lim[1] else (-lim[1] if s1 < -lim[1] else s1)
        s2 = lim[2] if s2 > lim[2] else (-lim[2] if s2 < -lim[2] else s2)
        self.integral = [s0, s1, s2]
        ax = a_ref[0] + lam * (v_ref[0] - v_wind[0]) + kp[0] * ep0 + kd[0] * (v_ref[0] - v[0]) + ki[0] * s0
        ay = a_ref[1] + lam * (v_ref[1] - v_wind[1]) + kp[1] * ep1 + kd[1] * (v_ref[1] - v[1]) + ki[1] * s1
        az = (a_ref[2] + lam * (v_ref[2] - v_wind[2]) + kp[2] * ep2 + kd[2] * (v_ref[2] - v[2]) + ki[2] * s2
              + self.gravity)
        jf = [j_ref[0] + lam * a_ref[0], j_ref[1] + lam * a_ref[1], j_ref[2] + lam * a_ref[2]]
        # Keep the vertical force above a floor and the tilt under tilt_max (scale horizontal).
        zmin = g.thrust_min_ratio * self.gravity
        if az < zmin:
            az = zmin
        h2 = ax * ax + ay * ay
        hmax = az * self._tan_tilt
        if h2 > hmax * hmax:
            s = hmax / math.sqrt(h2)
            ax *= s
            ay *= s
        m = self.mass
        return [m * ax, m * ay, m * az], jf


def desired_attitude(F, psi: float):
    """Desired body axes from the desired force ``F`` (3,) and heading ``psi`` [rad].

    ``b3 = F / |F|``; ``b1 = y_c x b3 / |.|`` with ``y_c = (-sin psi, cos psi, 0)``;
    ``b2 = b3 x b1``. Then ``b1`` is orthogonal to the horizontal ``y_c``, so it lies in the
    vertical plane of the heading: the body x axis (the camera's neutral axis) points exactly
    at heading ``psi`` however the vehicle tilts (Lee et al.'s ``b2 = b3 x b1c`` instead gives
    the heading only approximately when tilted). Returns ``(b1, b2, b3, |F|)`` (lists, N).
    """
    fn = math.sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2])
    b3 = [F[0] / fn, F[1] / fn, F[2] / fn]
    c, s = math.cos(psi), math.sin(psi)
    # (-s, c, 0) x b3
    x, y, z = c * b3[2], s * b3[2], -s * b3[1] - c * b3[0]
    n = math.sqrt(x * x + y * y + z * z)
    b1 = [x / n, y / n, z / n]
    b2 = [b3[1] * b1[2] - b3[2] * b1[1], b3[2] * b1[0] - b3[0] * b1[2], b3[0] * b1[1] - b3[1] * b1[0]]
    return b1, b2, b3, fn


def body_rate_feedforward(b1, b2, b3, fn: float, mass: float, jf, psi_rate: float,
                          psi_acc: float = 0.0):
    """Desired body rates (p, q, r) [rad/s] and rate derivative about z from the jerk.

    ``h = (m / |F|)(j_f - (b3 . j_f) b3)``, ``p = -h . b2``, ``q = h . b1``,
    ``r = psi_rate * b3_z`` (heading rate seen about body z), ``r_dot = psi_acc * b3_z``.
    """
    k = mass / fn
    d = b3[0] * jf[0] + b3[1] * jf[1] + b3[2] * jf[2]
    h = [k * (jf[0] - d * b3[0]), k * (jf[1] - d * b3[1]), k * (jf[2] - d * b3[2])]
    p = -(h[0] * b2[0] + h[1] * b2[1] + h[2] * b2[2])
    q = h[0] * b1[0] + h[1] * b1[1] + h[2] * b1[2]
    return p, q, psi_rate * b3[2], psi_acc * b3[2]
