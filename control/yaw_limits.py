"""The vehicle's yaw limits and the heading command limiter that keeps a reference within them.

A Bebop 2 turns at most at its *max rotation speed*, a setting of 10-200 deg/s (ARSDK
``ardrone3.SpeedSettings.MaxRotationSpeed``, whose state event reports the current value and its
range); 100 deg/s is taken as the default (mid-range; docs/sensors.md, "Yaw limits"). The yaw
acceleration is bounded by what the rotors' reaction torques give: at hover each rotor carries
m g / 4 = 1.23 N, so the yaw torque with the collective kept is at most
4 k T_hover = 4 (0.016 m)(1.23 N) = 0.079 N m, I_zz r_dot <= 0.079 N m, r_dot <= 23.5 rad/s^2
(1,350 deg/s^2); the default 1,000 deg/s^2 leaves a quarter of it to the roll/pitch torques.

:class:`HeadingLimiter` turns any heading command sequence (psi, r, r_dot) into one the vehicle
can follow: a command whose changes respect the limits over one step (|psi_k - psi_{k-1}|
<= r_max T_S, |r_k - r_{k-1}| <= a_max T_S, |r_k| <= r_max, |r_dot_k| <= a_max) passes
unchanged, bit for bit (a heading whole turns away from that, continuous with the last output:
the output stays continuous, unwrapped); a step, a jump of the rate or an out-of-range value is reached along a
rate- and acceleration-limited path (the time-optimal braking law
r = r_t + sign(e) min(sqrt(a_max |e|), k |e|), e the wrapped heading error, then the rate and
acceleration clipped to the limits), after which the command again passes unchanged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from longtake.angles import wrap_angle
from longtake.errors import LongtakeError

__all__ = ["YawLimits", "YawLimitsError", "HeadingLimiter", "BEBOP2_YAW_RATE_MAX_DEG_S", "BEBOP2_YAW_ACC_MAX_DEG_S2"]


class YawLimitsError(LongtakeError, ValueError):
    """Bad yaw limits or limiter step (a light module: the scenario loader imports it, and
    the heading model's scipy must not come with it)."""

#: the Bebop 2's max rotation speed setting, default of this model [deg/s] (its range 10-200)
BEBOP2_YAW_RATE_MAX_DEG_S = 100.0
#: yaw acceleration limit [deg/s^2]: 3/4 of the rotors' yaw authority at hover (module docstring)
BEBOP2_YAW_ACC_MAX_DEG_S2 = 1000.0


@dataclass(frozen=True)
class YawLimits:
    """rate_max: largest yaw rate [rad/s]; acc_max: largest yaw acceleration [rad/s^2]."""

    rate_max: float = math.radians(BEBOP2_YAW_RATE_MAX_DEG_S)
    acc_max: float = math.radians(BEBOP2_YAW_ACC_MAX_DEG_S2)

    def __post_init__(self) -> None:
        for name in ("rate_max", "acc_max"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise YawLimitsError(f"YawLimits.{name} must be a positive number, got {v!r}")
        object.__setattr__(self, "rate_max", float(self.rate_max))
        object.__setattr__(self, "acc_max", float(self.acc_max))

    @classmethod
    def from_deg(cls, rate_max_deg_s: float, acc_max_deg_s2: float) -> "YawLimits":
        """From degrees: rate [deg/s], acceleration [deg/s^2]."""
        return cls(math.radians(rate_max_deg_s), math.radians(acc_max_deg_s2))


class HeadingLimiter:
    """``reset(psi0)``, then ``step(psi, r, r_dot) -> (psi_c, r_c, r_dot_c)`` once per ``dt`` [s].

    ``limited`` tells whether the last output differs from its input (a path to the command
    was followed instead of the command itself).
    """

    def __init__(self, limits: YawLimits = YawLimits(), dt: float = 0.005) -> None:
        if not (math.isfinite(dt) and dt > 0.0):
            raise YawLimitsError(f"HeadingLimiter step must be positive [s], got {dt!r}")
        self.limits = limits
        self.dt = float(dt)
        # linear gain of the braking law near the target [1/s] (k dt = 1/2: a step closes half
        # the remaining error, never overshoots); the sqrt law (braking at a_max / 2) takes over
        # beyond |e| = a_max / k^2
        self._k = 0.5 / self.dt
        self.reset()

    def reset(self, psi0: float = 0.0, r0: float = 0.0) -> None:
        self._psi = float(psi0)
        self._r = float(r0)
        self.limited = False

    def step(self, psi: float, r: float, r_dot: float) -> tuple[float, float, float]:
        lim, dt = self.limits, self.dt
        r_max, a_max = lim.rate_max, lim.acc_max
        within = abs(r - self._r) <= a_max * dt and abs(r) <= r_max and abs(r_dot) <= a_max
        if within and abs(psi - self._psi) <= r_max * dt:
            self._psi, self._r, self.limited = psi, r, False
            return psi, r, r_dot
        e = wrap_angle(psi - self._psi)
        if within and abs(e) <= r_max * dt:
            # the same heading a whole number of turns away (a wrapped command): kept continuous
            self._psi, self._r, self.limited = self._psi + e, r, False
            return self._psi, r, r_dot
        # follow a limited path towards the command: the braking law, then the limits
        r_t = min(max(r, -r_max), r_max)
        ae = abs(e)
        approach = min(math.sqrt(a_max * ae), self._k * ae)
        r_des = r_t + math.copysign(approach, e)
        acc = (r_des - self._r) / dt
        acc = min(max(acc, -a_max), a_max)
        r_new = min(max(self._r + acc * dt, -r_max), r_max)
        acc = (r_new - self._r) / dt
        self._psi += 0.5 * (self._r + r_new) * dt
        self._r = r_new
        self.limited = True
        return self._psi, r_new, acc
