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

from dataclasses import dataclass

from .position import gain_triple

__all__ = ["AttitudeGains", "attitude_torque", "attitude_error"]


@dataclass(frozen=True)
class AttitudeGains:
    """k_R: attitude gain per body axis [1/s^2]; k_omega: rate gain per body axis [1/s]
    (both multiplied by the believed inertia)."""

    k_R: float | tuple = (300.0, 300.0, 40.0)
    k_omega: float | tuple = (30.0, 30.0, 10.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "k_R", gain_triple(self.k_R, "AttitudeGains.k_R [1/s^2]"))
        object.__setattr__(self, "k_omega", gain_triple(self.k_omega, "AttitudeGains.k_omega [1/s]"))


def attitude_error(R, b1, b2, b3):
    """``(e_R, M)`` for actual rotation ``R`` (3x3 nested sequence, world-from-body) and desired
    axes ``b1, b2, b3`` (world); ``M = R_d^T R`` with ``M[a][b] = b_a . r_b``."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R
    x0, x1, x2 = b1
    y0, y1, y2 = b2
    z0, z1, z2 = b3
    M = ((x0 * r00 + x1 * r10 + x2 * r20, x0 * r01 + x1 * r11 + x2 * r21, x0 * r02 + x1 * r12 + x2 * r22),
         (y0 * r00 + y1 * r10 + y2 * r20, y0 * r01 + y1 * r11 + y2 * r21, y0 * r02 + y1 * r12 + y2 * r22),
         (z0 * r00 + z1 * r10 + z2 * r20, z0 * r01 + z1 * r11 + z2 * r21, z0 * r02 + z1 * r12 + z2 * r22))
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
    # W = R^T R_d = M^T; omega_dB = W omega_d, and the same for omega_dot_d.
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = M
    w0, w1, w2 = omega_d
    d0 = m00 * w0 + m10 * w1 + m20 * w2
    d1 = m01 * w0 + m11 * w1 + m21 * w2
    d2 = m02 * w0 + m12 * w1 + m22 * w2
    w0, w1, w2 = omega_dot_d
    a0 = m00 * w0 + m10 * w1 + m20 * w2
    a1 = m01 * w0 + m11 * w1 + m21 * w2
    a2 = m02 * w0 + m12 * w1 + m22 * w2
    p, q, r = omega[0], omega[1], omega[2]
    Jx, Jy, Jz = inertia
    (kx, ky, kz), (cx, cy, cz) = gains.k_R, gains.k_omega
    # J (-k_R e_R - k_omega e_omega + omega_dot_dB - omega x omega_dB) + omega x J omega
    u = [Jx * (-kx * e[0] - cx * (p - d0) + a0 - (q * d2 - r * d1)) + (Jz - Jy) * q * r,
         Jy * (-ky * e[1] - cy * (q - d1) + a1 - (r * d0 - p * d2)) + (Jx - Jz) * r * p,
         Jz * (-kz * e[2] - cz * (r - d2) + a2 - (p * d1 - q * d0)) + (Jy - Jx) * p * q]
    if tau_z is not None:
        u[2] = float(tau_z)
    return u
