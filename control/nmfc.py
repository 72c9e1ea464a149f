"""Nominal Model Following Control of the yaw axis, Sec. IV-A, Fig. 6.

Two stages: the nominal (virtual) model, run by the reference chain of ``control/heading.py``,
supplies the reference (psi_ref, r_ref, r_dot_ref) and the feedforward; a stiff feedback stage on
the real yaw (psi, r) rejects disturbances:

.. math::

    \\tau_z = I_{zz} \\left( \\dot r_{ref} + k_r (r_{ref} - r) + k_\\psi (\\psi_{ref} - \\psi)
              + k_i \\int (\\psi_{ref} - \\psi) \\, dt \\right).

On the rigid yaw axis I_zz r_dot = tau_z + d the tracking error e = psi_ref - psi obeys
e''' + k_r e'' + k_psi e' + k_i e = -d'/I_zz, independent of the reference: the reference
response is the nominal model's (smooth, ~1 s) while disturbances are rejected with the
feedback's dynamics. ``NMFCGains.from_bandwidth`` places the three poles at -omega_fb; the
default gains are omega_fb = 20 rad/s (k_psi = 1200 s^-2, k_r = 60 s^-1, k_i = 8000 s^-3).
With a first-order motor lag tau_m the loop is stable for
tau_m < (k_r - k_i / k_psi) / k_psi = 44 ms (Routh-Hurwitz). Measured on the MuJoCo Bebop 2
(20 ms motor lag, C's attitude loop taking tau_z): a 0.02 N m yaw-torque step is back within
5 % of its peak error (0.35 deg) after 0.38 s, against the 1.0 s (95 %) reference response;
omega_fb = 25 and 30 rad/s ring (settling 0.66 s and 2 s) because of the motor lag, though on a
lag-free rigid axis they are faster. The NMFC-controlled simulated yaw identifies as the nominal
model (omega_n 6.03 rad/s, zeta 1.005 for 6, 1).

The vehicle's yaw limits (``limits``, :class:`~longtake.control.yaw_limits.YawLimits`) bound
what the stage asks. The law above is the rate loop
``r_dot = r_dot_ref + k_r (r_sp - r)`` around the rate set-point
``r_sp = r_ref + (k_psi e + k_i int e) / k_r``; ``r_sp`` is clipped to +-rate_max (and the
feedforward r_dot_ref dropped where it pushes further out), then the acceleration to
+-acc_max, and the integral is held while either limit acts (anti-windup). Within the limits
the torque is the law above, bit for bit. Without them a heading error of 90 deg asked 6 N m,
the rotors gave their whole yaw authority and the body spun up to 30 rad/s (3.7 s into a
flight the vehicle hit the ground: the roll/pitch loop does not hold at that spin).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from longtake.angles import wrap_angle
from longtake.control.virtual_model import HeadingControlError
from longtake.control.yaw_limits import YawLimits

I_ZZ_BEBOP2 = 3.34e-3
"""Yaw inertia of the Bebop 2 [kg m^2] (docs/design.md)."""


@dataclass(frozen=True)
class NMFCGains:
    """Feedback gains of the NMFC stage.

    k_psi [1/s^2], k_r [1/s], k_i [1/s^3] (0: no integral), i_zz: yaw inertia [kg m^2],
    tau_max: yaw torque saturation [N m] (None: none); the integral is frozen while saturated.
    """

    k_psi: float = 3.0 * 20.0 ** 2
    k_r: float = 3.0 * 20.0
    k_i: float = 20.0 ** 3
    i_zz: float = I_ZZ_BEBOP2
    tau_max: float | None = None

    def __post_init__(self) -> None:
        for name in ("k_psi", "k_r", "i_zz"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0.0):
                raise HeadingControlError(f"NMFC gain {name} must be positive, got {v}")
        if not (np.isfinite(self.k_i) and self.k_i >= 0.0):
            raise HeadingControlError(f"NMFC gain k_i must be non-negative, got {self.k_i}")
        if self.k_i > 0.0 and self.k_r * self.k_psi <= self.k_i:
            raise HeadingControlError("NMFC gains unstable: need k_r k_psi > k_i (Routh-Hurwitz)")
        if self.tau_max is not None and not (np.isfinite(self.tau_max) and self.tau_max > 0.0):
            raise HeadingControlError(f"tau_max must be positive or None, got {self.tau_max}")

    @classmethod
    def from_bandwidth(cls, omega_fb: float, i_zz: float = I_ZZ_BEBOP2, integral: bool = True,
                       tau_max: float | None = None) -> "NMFCGains":
        """Poles at -omega_fb [rad/s]: triple with the integral, double (critical) without."""
        w = float(omega_fb)
        if integral:
            return cls(3.0 * w * w, 3.0 * w, w ** 3, i_zz, tau_max)
        return cls(w * w, 2.0 * w, 0.0, i_zz, tau_max)

    def characteristic_polynomial(self, motor_tau: float = 0.0) -> np.ndarray:
        """Closed-loop error polynomial (highest power first), with a first-order motor lag [s]."""
        base = np.array([1.0, self.k_r, self.k_psi, self.k_i]) if self.k_i > 0 else \
            np.array([1.0, self.k_r, self.k_psi])
        if motor_tau <= 0.0:
            return base
        # (motor_tau s + 1) s^m + (k_r s^(m-1) + ...): multiply the open-loop denominator by the lag
        m = len(base) - 1
        den = np.zeros(m + 2)
        den[0] = motor_tau
        den[1] = 1.0
        num = np.concatenate([[0.0, 0.0], base[1:]])
        return den + num


class NMFCYaw:
    """The feedback stage; step(ref, psi, r) -> tau_z [N m], once per control step dt [s].

    limits: the vehicle's yaw rate and acceleration limits (None: unlimited, the law alone);
    ``limited`` tells whether they acted on the last step.
    """

    def __init__(self, gains: NMFCGains = NMFCGains(), dt: float = 0.005,
                 limits: YawLimits | None = YawLimits()) -> None:
        if not (np.isfinite(dt) and dt > 0.0):
            raise HeadingControlError(f"NMFC step must be positive [s], got {dt}")
        self.gains = gains
        self.dt = float(dt)
        self.limits = limits
        self.reset()

    def reset(self) -> None:
        self._integral = 0.0
        self.limited = False

    def step(self, psi_ref: float, r_ref: float, r_dot_ref: float, psi: float, r: float) -> float:
        """Yaw torque [N m] from the reference (rad, rad/s, rad/s^2) and the measured psi, r.

        The heading error is wrapped to [-pi, pi), so psi may be wrapped or not.
        """
        g = self.gains
        e = wrap_angle(psi_ref - psi)   # psi_ref is unwrapped, a measured yaw may be wrapped
        acc = r_dot_ref + g.k_r * (r_ref - r) + g.k_psi * e + g.k_i * (self._integral + e * self.dt)
        lim = self.limits
        self.limited = False
        if lim is not None:
            r_sp = r_ref + (g.k_psi * e + g.k_i * (self._integral + e * self.dt)) / g.k_r
            if abs(r_sp) > lim.rate_max or abs(acc) > lim.acc_max:
                self.limited = True
                if r_sp > lim.rate_max:
                    acc = min(r_dot_ref, 0.0) + g.k_r * (lim.rate_max - r)
                elif r_sp < -lim.rate_max:
                    acc = max(r_dot_ref, 0.0) + g.k_r * (-lim.rate_max - r)
                acc = min(max(acc, -lim.acc_max), lim.acc_max)
                tau = g.i_zz * acc            # the integral held
                if g.tau_max is not None:
                    tau = min(max(tau, -g.tau_max), g.tau_max)
                return float(tau)
        tau = g.i_zz * acc
        if g.tau_max is not None and abs(tau) > g.tau_max:
            tau = float(np.clip(tau, -g.tau_max, g.tau_max))   # anti-windup: hold the integral
        else:
            self._integral += e * self.dt
        return float(tau)
