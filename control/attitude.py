"""Geometric attitude controller on SO(3) (Lee, Leok and McClamroch 2010).

.. math::
    e_R = \\tfrac12 (R_d^T R - R^T R_d)^\\vee, \\quad
    e_\\omega = \\omega - R^T R_d \\omega_d,

    \\tau = J\\big(-K_R e_R - K_\\omega e_\\omega + R^T R_d \\dot\\omega_d
            - \\omega \\times R^T R_d \\omega_d\\big) + \\omega \\times J \\omega,

with gains normalised by the inertia (``K_R`` [1/s^2], ``K_omega`` [1/s], per body axis).
The yaw channel: a given ``tau_z`` (the NMFC stage of the camera controller, Sec. IV-A)
replaces the z torque; otherwise the z row above is an internal yaw PD to the heading that
built ``R_d``, with the heading rate and acceleration as feedforward.

Python floats throughout (see :mod:`longtake.control.position`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .position import _triple

__all__ = ["AttitudeGains", "attitude_torque", "attitude_error"]


@dataclass(frozen=True)
class AttitudeGains:
    """k_R: attitude gain per body axis [1/s^2]; k_omega: rate gain per body axis [1/s]
    (both multiplied by the believed inertia)."""

    k_R: float | tuple = (300.0, 300.0, 40.0)
    k_omega: float | tuple = (30.0, 30.0, 10.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "k_R", _triple(self.k_R, "AttitudeGains.k_R [1/s^2]"))
        object.__setattr__(self, "k_omega", _triple(self.k_omega, "AttitudeGains.k_omega [1/s]"))


def attitude_error(R, b1, b2, b3):
    """``(e_R, M)`` for actual rotation ``R`` (3x3 nested sequence, world-from-body) and desired
    axes ``b1, b2, b3`` (world); ``M = R_d^T R`` with ``M[a][b] = b_a . r_b``."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R
    M = [[b[0] * r00 + b[1] * r10 + b[2] * r20,
          b[0] * r01 + b[1] * r11 + b[2] * r21,
          b[0] * r02 + b[1] * r12 + b[2] * r22] for b in (b1, b2, b3)]
    e = (0.5 * (M[2][1] - M[1][2]), 0.5 * (M[0][2] - M[2][0]), 0.5 * (M[1][0] - M[0][1]))
    return e, M


def attitude_torque(R, omega, b1, b2, b3, omega_d, omega_dot_d, gains: AttitudeGains,
                    inertia, tau_z: float | None = None):
    """Body torque (3,) [N m], Lee et al.'s law above.

    R: world-from-body rotation (3x3); omega: body rates (p, q, r) [rad/s];
    b1, b2, b3: desired body axes in the world; omega_d, omega_dot_d: desired body rates [rad/s]
    and their derivative [rad/s^2] in the desired frame; inertia: believed (Jxx, Jyy, Jzz)
    [kg m^2]; tau_z: z torque override [N m] (None: internal yaw PD).
    """
    e, M = attitude_error(R, b1, b2, b3)
    # W = R^T R_d = M^T; omega_dB = W omega_d.
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = M
    w0, w1, w2 = omega_d
    wd = (m00 * w0 + m10 * w1 + m20 * w2, m01 * w0 + m11 * w1 + m21 * w2, m02 * w0 + m12 * w1 + m22 * w2)
    w0, w1, w2 = omega_dot_d
    wdd = (m00 * w0 + m10 * w1 + m20 * w2, m01 * w0 + m11 * w1 + m21 * w2, m02 * w0 + m12 * w1 + m22 * w2)
    p, q, r = omega[0], omega[1], omega[2]
    # omega x omega_dB
    cx = (q * wd[2] - r * wd[1], r * wd[0] - p * wd[2], p * wd[1] - q * wd[0])
    J = inertia
    kR, kw = gains.k_R, gains.k_omega
    u = [J[i] * (-kR[i] * e[i] - kw[i] * (omega[i] - wd[i]) + wdd[i] - cx[i]) for i in range(3)]
    # gyroscopic term omega x J omega
    u[0] += q * J[2] * r - r * J[1] * q
    u[1] += r * J[0] * p - p * J[2] * r
    u[2] += p * J[1] * q - q * J[0] * p
    if tau_z is not None:
        u[2] = float(tau_z)
    return u
