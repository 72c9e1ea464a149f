"""The estimator on the flight loop: the vehicle's sensors sampled at their own rates and fused
by the error-state EKF (control/ekf.py); the estimate is what the controllers see.

:class:`EstimatorHook` runs first among the hooks: at control step k it hands the sensors the
true state (with the mean acceleration over the step that ended, for the accelerometer),
propagates the filter with the IMU and fuses whatever else arrived, and sets ``step.measured``
to the estimate (position, velocity, attitude; body rates: the gyro less its estimated bias).
The position/attitude cascade, the NMFC yaw stage and the wind observer all read
``step.measured``. It keeps the estimate of every row beside the truth: ``estimate_rows()`` for
flight.csv and ``summary()`` for metrics.json's ``flight.estimation``.
"""
from __future__ import annotations

import math

import numpy as np

from longtake.flight.loop import FlightLoop
from longtake.flight.step import Hook, Step

__all__ = ["EstimatorHook", "ESTIMATE_COLUMNS"]

#: flight.csv columns of the estimate (world ENU [m], [m/s]; attitude as yaw, pitch, roll [deg])
ESTIMATE_COLUMNS = ("est_x", "est_y", "est_z", "est_vx", "est_vy", "est_vz", "est_yaw_deg", "est_pitch_deg",
                    "est_roll_deg")


def _quat_of(R: np.ndarray) -> np.ndarray:
    import mujoco

    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).reshape(9))
    return q if q[0] >= 0 else -q


class EstimatorHook(Hook):
    """Sensors and the EKF: ``step.measured`` is the estimate.

    Args:
        suite: the sensors (``SensorSuite``), reset with the flight (the same draws each flight).
        ekf: the filter (``ErrorStateEkf``), started at the vehicle's reset state (the take-off
            point and attitude known: docs/sensors.md).
        ground_z: height of the ground [m] (range finder and optical flow).
    """

    def __init__(self, suite, ekf, ground_z: float = 0.0) -> None:
        self.suite, self.ekf, self.ground_z = suite, ekf, float(ground_z)
        self._rows: list = []

    def reset(self, loop: FlightLoop) -> None:
        from longtake.sim.vehicle import VehicleState  # noqa: F401  (MuJoCo is loaded by now)

        s = loop.state
        self.suite.reset()
        self.ekf.reset(s.position, s.velocity, s.R_world_body, s.t)
        self._dt = loop.control_dt
        self._v_prev = np.array(s.velocity, dtype=float)
        self._gyro = np.array(s.omega_body, dtype=float)
        self._rows = []

    def before_step(self, step: Step) -> None:
        from longtake.sim.sensors.truth import Truth
        from longtake.sim.vehicle import VehicleState

        s = step.state
        ekf = self.ekf
        if not step.final:
            acc = (s.velocity - self._v_prev) / self._dt if step.k > 0 else np.zeros(3)
            readings = self.suite.step(step.k, Truth(step.t, s.position, s.velocity, s.R_world_body, s.omega_body,
                                                     acc, self.ground_z))
            if step.k > 0:
                ekf.predict(readings.imu.gyro, readings.imu.accel)
            ekf.fuse(readings, self.ground_z)
            self._gyro = readings.imu.gyro
            self._v_prev = np.array(s.velocity, dtype=float)
        R = ekf.R
        step.measured = VehicleState(step.t, ekf.p.copy(), ekf.v.copy(), _quat_of(R), self._gyro - ekf.b_g, R.copy())
        self._rows.append((step.measured, s))

    def _arrays(self):
        m = self._rows
        est = [np.array([x[0].position for x in m]).reshape(-1, 3), np.array([x[0].velocity for x in m]).reshape(-1, 3),
               np.array([x[0].R_world_body for x in m]).reshape(-1, 3, 3)]
        true = [np.array([x[1].position for x in m]).reshape(-1, 3), np.array([x[1].velocity for x in m]).reshape(-1, 3),
                np.array([x[1].R_world_body for x in m]).reshape(-1, 3, 3)]
        return est, true

    def estimate_rows(self) -> np.ndarray:
        """(N, 9) the estimate of each row (ESTIMATE_COLUMNS)."""
        (p, v, R), _ = self._arrays()
        ypr = np.degrees(_ypr_all(R))
        return np.concatenate([p, v, ypr], axis=1)

    def summary(self) -> dict:
        """metrics.json ``flight.estimation``: RMS and max error of the estimate over the rows
        (position [m], velocity [m/s], attitude and yaw [deg]) and the measurements the
        innovation gate rejected, by sensor."""
        if not self._rows:
            return {}
        (p, v, R), (pt, vt, Rt) = self._arrays()
        ep = np.linalg.norm(pt - p, axis=1)
        ev = np.linalg.norm(vt - v, axis=1)
        # attitude error: the angle of R_hat^T R
        c = np.clip(0.5 * (np.einsum("nij,nij->n", R, Rt) - 1.0), -1.0, 1.0)
        ea = np.arccos(c)
        ey = np.abs((_ypr_all(Rt)[:, 0] - _ypr_all(R)[:, 0] + np.pi) % (2 * np.pi) - np.pi)
        E = np.stack([ep, ev, ea, ey], axis=1)
        rms = np.sqrt(np.mean(E * E, axis=0))
        mx = np.max(E, axis=0)
        deg = math.degrees(1.0)
        return {"position_rms_m": float(rms[0]), "position_max_m": float(mx[0]),
                "velocity_rms_m_s": float(rms[1]), "velocity_max_m_s": float(mx[1]),
                "attitude_rms_deg": float(rms[2] * deg), "attitude_max_deg": float(mx[2] * deg),
                "yaw_rms_deg": float(rms[3] * deg), "yaw_max_deg": float(mx[3] * deg),
                "fused": dict(self.ekf.fused), "rejected": dict(self.ekf.rejected)}


def _ypr_all(R: np.ndarray) -> np.ndarray:
    """(N, 3) Z-Y-X Euler angles (yaw, pitch, roll) [rad] of (N, 3, 3) world-from-body rotations."""
    return np.stack([np.arctan2(R[:, 1, 0], R[:, 0, 0]), np.arcsin(np.clip(-R[:, 2, 0], -1.0, 1.0)),
                     np.arctan2(R[:, 2, 1], R[:, 2, 2])], axis=1)
