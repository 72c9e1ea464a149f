"""A mechanical three-axis gimbal (yaw, roll, pitch) for drones that carry one (docs/camera.md).

Each axis is a motor driving the camera's inertia (the research note's per-axis model)::

    I th'' = sat(Kp e + Ki int(e) + Kd (r' - w_m), tau_max) - b (th' - th_b') ,   e = r - th_m

th: the camera's angle about the axis in the world; th_b: the body's; b: the viscous coupling of
the joint to the body's rate (friction, cables); r: the reference, the commanded camera
orientation made rate- and acceleration-limited; th_m, w_m: the gimbal IMU's angle and rate, sampled
at ``imu_rate_hz`` with white noise and ``imu_delay_samples`` samples old. The joint angle
``th - th_b`` is held inside its limits (a hard stop: the camera then moves with the body).

The axes are nested as on a real gimbal, yaw outermost, then roll, then pitch: the camera's
forward-left-up frame is ``Rz(yaw) Rx(roll) Ry(pitch)`` and the body's angles are taken in the same
Z-X-Y order. Each axis is treated on its own in those angles (their coupling through the nesting is
second order in the body's roll and pitch, a few degrees in flight: ignored). Integrated with a
sub-step (default 1 ms) inside each control step, the body's angles interpolated linearly across
it; the damping term is integrated implicitly (b / I is large).

Defaults: PX4's simulated gimbal (PX4-gazebo-models models/gimbal/model.sdf: PID roll
0.8/0.035/0.02, pitch 0.8/0.01245/0.015, yaw 0.3/0.01245/0.015 N m per rad (s); torque limit 0.3 N m;
roll +-45 deg, pitch -135..+45 deg, yaw free; a camera IMU at 250 Hz): simulator tuning, not a
measured gimbal. Assumptions (no source): the inertia 2e-4 kg m^2 per axis, the coupling
0.002 N m s/rad, the IMU noise, one sample of IMU delay, the reference's acceleration limit
700 deg/s^2; the rate limit 120 deg/s is DJI's gimbal speed limit.
"""
from __future__ import annotations

import math
import numpy as np

from . import FLU_TO_CAM, CameraModelError, CameraPose, rot_x, rot_y, rot_z
from .params import GimbalAxisParams, MechanicalGimbalParams

__all__ = ["GimbalAxisParams", "MechanicalGimbalParams", "MechanicalGimbal", "euler_zxy"]


def euler_zxy(R: np.ndarray) -> tuple[float, float, float]:
    """(yaw, roll, pitch) [rad] of ``R = Rz(yaw) Rx(roll) Ry(pitch)``."""
    roll = math.asin(max(-1.0, min(1.0, R[2, 1])))
    return math.atan2(-R[0, 1], R[1, 1]), roll, math.atan2(-R[2, 0], R[2, 2])


class MechanicalGimbal:
    """``reset()``, then once per control step ``step(R_true, R_est, heading_cmd, elevation_cmd)``
    (``R_est`` unused: the gimbal has its own IMU). The camera starts on its reference, at rest.

    Args:
        params: the gimbal; dt: the control period T_S [s], a whole multiple of ``substep_s``
            (within 1e-9 relative; otherwise the nearest whole number of sub-steps is used).

    ``joint``: the last joint angles (yaw, roll, pitch) [rad]; ``angles``: the camera's.
    """

    name = "gimbal"

    def __init__(self, params: MechanicalGimbalParams = MechanicalGimbalParams(), dt: float = 0.005) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise CameraModelError(f"the gimbal's dt must be > 0 s, got {dt!r}")
        self.params, self.dt = params, float(dt)
        self.n_sub = max(1, int(round(self.dt / params.substep_s)))
        self.h = self.dt / self.n_sub
        self._axes = (params.yaw, params.roll, params.pitch)
        self.reset()

    def reset(self) -> None:
        self._rng = np.random.default_rng([self.params.seed, 0x61B])
        self._started = False
        self.angles = [0.0, 0.0, 0.0]
        self.joint = [0.0, 0.0, 0.0]

    def _start(self, body: list[float], ref: list[float]) -> None:
        self._started = True
        self.th = list(ref)
        self.w = [0.0, 0.0, 0.0]
        self.r, self.rv = list(ref), [0.0, 0.0, 0.0]
        self.integ = [0.0, 0.0, 0.0]
        self.body_prev = list(body)
        self.t_imu = 0.0
        self.t = 0.0
        self._imu: list[tuple[list[float], list[float]]] = []
        self._sample()

    def _sample(self) -> None:
        p = self.params
        n = self._rng.standard_normal(6)
        self._imu.append(([self.th[i] + p.imu_angle_noise * n[i] for i in range(3)],
                          [self.w[i] + p.imu_rate_noise * n[3 + i] for i in range(3)]))
        if len(self._imu) > p.imu_delay_samples + 1:
            del self._imu[0]

    def step(self, R_true: np.ndarray, R_est: np.ndarray, heading_cmd: float, elevation_cmd: float) -> CameraPose:
        p = self.params
        a, b, c = euler_zxy(np.asarray(R_true, dtype=float))
        ref = [float(heading_cmd), 0.0, -float(elevation_cmd)]
        if not self._started:
            a = ref[0] + math.remainder(a - ref[0], 2 * math.pi)
            self._start([a, b, c], ref)
        prev = self.body_prev
        a = prev[0] + math.remainder(a - prev[0], 2 * math.pi)
        body = [a, b, c]
        wb = [(body[i] - prev[i]) / self.dt for i in range(3)]
        h, n = self.h, self.n_sub
        period = 1.0 / p.imu_rate_hz
        clamped = False
        for j in range(1, n + 1):
            self.t += h
            if self.t >= self.t_imu + period - 1e-12:
                self.t_imu += period
                self._sample()
            th_m, w_m = self._imu[0]
            f = j / n
            for i in range(3):
                ax = self._axes[i]
                # the reference: towards its target within the rate limit and the braking curve
                d = ref[i] - self.r[i]
                v_des = math.copysign(min(p.rate_max, math.sqrt(2.0 * p.acc_max * abs(d))), d)
                v = self.rv[i]
                v = min(max(v_des, v - p.acc_max * h), v + p.acc_max * h)
                self.rv[i] = v
                self.r[i] += v * h
                e = self.r[i] - th_m[i]
                u = ax.kp * e + ax.ki * self.integ[i] + ax.kd * (v - w_m[i])
                if abs(u) < ax.torque_max:
                    self.integ[i] += e * h          # no wind-up while saturated
                tau = min(max(u, -ax.torque_max), ax.torque_max)
                k = h / ax.inertia
                w = (self.w[i] + k * (tau + ax.coupling * wb[i])) / (1.0 + k * ax.coupling)
                th = self.th[i] + h * w
                tb = prev[i] + f * (body[i] - prev[i])
                q = th - tb
                if q > ax.upper or q < ax.lower:
                    q = min(max(q, ax.lower), ax.upper)
                    th, w = tb + q, wb[i]
                    clamped = True
                self.th[i], self.w[i] = th, w
        self.body_prev = body
        self.angles = list(self.th)
        self.joint = [self.th[i] - body[i] for i in range(3)]
        R = rot_z(self.th[0]) @ rot_x(self.th[1]) @ rot_y(self.th[2]) @ FLU_TO_CAM
        return CameraPose(R, clamped, False)
