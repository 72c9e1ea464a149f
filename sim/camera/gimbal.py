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

from . import CameraModelError, CameraPose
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
        self._axes = tuple((a.kp, a.ki, a.kd, a.inertia, a.torque_max, a.coupling, a.lower, a.upper)
                           for a in (params.yaw, params.roll, params.pitch))
        self._sigma = [params.imu_angle_noise] * 3 + [params.imu_rate_noise] * 3
        self.reset()

    def reset(self) -> None:
        self._rng = np.random.default_rng([self.params.seed, 0x61B])
        self._noise = np.empty((0, 6))
        self._noise_i = 0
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
        if self._noise_i >= self._noise.shape[0]:
            self._noise = self._rng.standard_normal((256, 6)) * self._sigma
            self._noise_i = 0
        n = self._noise[self._noise_i].tolist()
        self._noise_i += 1
        th, w = self.th, self.w
        self._imu.append(((th[0] + n[0], th[1] + n[1], th[2] + n[2]), (w[0] + n[3], w[1] + n[4], w[2] + n[5])))
        if len(self._imu) > p.imu_delay_samples + 1:
            del self._imu[0]

    def step(self, R_true: np.ndarray, R_est: np.ndarray, heading_cmd: float, elevation_cmd: float) -> CameraPose:
        # Scalar arithmetic on lists: this runs n_sub x 3 times per control step.
        p = self.params
        a, b, c = euler_zxy(np.asarray(R_true, dtype=float))
        ref = (float(heading_cmd), 0.0, -float(elevation_cmd))
        if not self._started:
            a = ref[0] + math.remainder(a - ref[0], 2 * math.pi)
            self._start([a, b, c], list(ref))
        prev = self.body_prev
        a = prev[0] + math.remainder(a - prev[0], 2 * math.pi)
        body = (a, b, c)
        inv_dt = 1.0 / self.dt
        wb = [(body[i] - prev[i]) * inv_dt for i in range(3)]
        h, n = self.h, self.n_sub
        period = 1.0 / p.imu_rate_hz
        rate_max, acc_h, two_acc = p.rate_max, p.acc_max * h, 2.0 * p.acc_max
        th, w, r, rv, integ = self.th, self.w, self.r, self.rv, self.integ
        axes = self._axes
        clamped = False
        for j in range(1, n + 1):
            self.t += h
            if self.t >= self.t_imu + period - 1e-12:
                self.t_imu += period
                self._sample()
            th_m, w_m = self._imu[0]
            f = j / n
            for i in range(3):
                kp, ki, kd, inertia, tmax, bc, lower, upper = axes[i]
                # the reference: towards its target within the rate limit and the braking curve
                d = ref[i] - r[i]
                v_des = math.copysign(min(rate_max, math.sqrt(two_acc * abs(d))), d)
                v = rv[i]
                v = min(max(v_des, v - acc_h), v + acc_h)
                rv[i] = v
                r[i] += v * h
                e = r[i] - th_m[i]
                u = kp * e + ki * integ[i] + kd * (v - w_m[i])
                if -tmax < u < tmax:
                    integ[i] += e * h          # no wind-up while saturated
                else:
                    u = tmax if u > 0 else -tmax
                k = h / inertia
                wi = (w[i] + k * (u + bc * wb[i])) / (1.0 + k * bc)
                ti = th[i] + h * wi
                tb = prev[i] + f * (body[i] - prev[i])
                q = ti - tb
                if q > upper or q < lower:
                    q = upper if q > upper else lower
                    ti, wi = tb + q, wb[i]
                    clamped = True
                th[i], w[i] = ti, wi
        self.body_prev = list(body)
        self.angles = list(th)
        self.joint = [th[i] - body[i] for i in range(3)]
        ca, sa = math.cos(th[0]), math.sin(th[0])
        cb, sb = math.cos(th[1]), math.sin(th[1])
        cc, sc = math.cos(th[2]), math.sin(th[2])
        # M = Rz(yaw) Rx(roll) Ry(pitch) (FLU); the camera frame is M @ FLU_TO_CAM: (-M_y, M_z, -M_x)
        m0 = (ca * cc - sa * sb * sc, sa * cc + ca * sb * sc, -cb * sc)
        m1 = (-sa * cb, ca * cb, sb)
        m2 = (ca * sc + sa * sb * cc, sa * sc - ca * sb * cc, cb * cc)
        R = np.array([[-m1[0], m2[0], -m0[0]], [-m1[1], m2[1], -m0[1]], [-m1[2], m2[2], -m0[2]]])
        return CameraPose(R, clamped, False)
