"""Error-state extended Kalman filter of the vehicle's state from its sensors (sim/sensors/).

Nominal state: position p and velocity v (world ENU), attitude R (world from body), gyro and
accelerometer biases b_g, b_a, and the GPS receiver's slowly varying position error b_p (its
correlated error, a first-order Gauss-Markov process: without it in the state the filter
would average a 60-second correlation as white noise and believe itself ten times too sure).
Error state (18): dx = (dp, dv, dtheta, db_g, db_a, db_p), the attitude error in the body
frame, R = R_hat Exp(dtheta) (Sola, "Quaternion kinematics for the error-state Kalman
filter", 2017, Sec. 6-7).

Propagation with the IMU at every control step T_S (omega = gyro - b_g, f = accel - b_a,
a = R f + g):

.. math::
    p \\leftarrow p + v T + \\tfrac12 a T^2, \\quad v \\leftarrow v + a T, \\quad
    R \\leftarrow R\\,\\mathrm{Exp}(\\omega T),

    F = I + T \\begin{bmatrix} \\cdot & I & & & & \\\\ & & -R[f]_\\times & & -R & \\\\
        & & -[\\omega]_\\times & -I & & \\\\ & & & & & \\\\ & & & & & \\\\
        & & & & & -I/\\tau \\end{bmatrix}, \\quad P \\leftarrow F P F^T + Q,

Q from the IMU's noise densities and bias random walks and the GPS error's drive.
Measurements, each fused when it arrives, with its innovation gated (normalised innovation
squared above the chi-square 99.9 % point of its dimension: rejected, counted):

- GPS position (measured ``d`` seconds ago, delivered now): h = p(t - d) + b_p, with the
  position of then from the filter's own history, H = [I, -d I, 0, 0, 0, I];
- GPS velocity: h = v(t - d), H = [0, I, 0...];
- barometer: h = p_z; range finder: h = (p_z - z_ground) / R_22;
- magnetometer: h = R^T m_world, H_theta = [R^T m_world]_x;
- optical flow: h = (R^T v)_xy / (p_z - z_ground).

The covariance update is (I - K H) P, symmetrised; the correction is injected into the nominal state (and the
position/velocity history), the error reset to zero.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["EkfParams", "ErrorStateEkf", "GATE_CHI2", "so3_exp", "so3_log", "skew"]

GRAVITY = np.array([0.0, 0.0, -9.81])
#: chi-square 99.9 % points by dimension (innovation gate)
GATE_CHI2 = {1: 10.828, 2: 13.816, 3: 16.266}
_I3 = np.eye(3)


def skew(w) -> np.ndarray:
    """[w]_x, the cross-product matrix of a 3-vector."""
    x, y, z = float(w[0]), float(w[1]), float(w[2])
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def so3_exp(w) -> np.ndarray:
    """Rotation matrix of the rotation vector ``w`` [rad] (Rodrigues), written out."""
    x, y, z = float(w[0]), float(w[1]), float(w[2])
    t2 = x * x + y * y + z * z
    if t2 < 1e-16:
        a, b = 1.0 - t2 / 6.0, 0.5 - t2 / 24.0
    else:
        th = math.sqrt(t2)
        a, b = math.sin(th) / th, (1.0 - math.cos(th)) / t2
    return np.array([[1.0 - b * (y * y + z * z), b * x * y - a * z, b * x * z + a * y],
                     [b * x * y + a * z, 1.0 - b * (x * x + z * z), b * y * z - a * x],
                     [b * x * z - a * y, b * y * z + a * x, 1.0 - b * (x * x + y * y)]])


def so3_log(R) -> np.ndarray:
    """Rotation vector [rad] of the rotation matrix ``R`` (angle below pi)."""
    c = max(-1.0, min(1.0, 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)))
    th = math.acos(c)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-8:
        return 0.5 * v
    return (th / (2.0 * math.sin(th))) * v


@dataclass(frozen=True)
class EkfParams:
    """What the filter believes of its sensors (the sensors' own parameters by default:
    :meth:`from_sensors`).

    gyro_noise, accel_noise: noise densities [rad/s/sqrt(Hz)], [m/s^2/sqrt(Hz)]; gyro_walk,
    accel_walk: bias random walks [rad/s^2/sqrt(Hz)], [m/s^3/sqrt(Hz)]; gyro_bias0, accel_bias0:
    prior standard deviations of the biases [rad/s], [m/s^2]; gps_bias_h, gps_bias_v,
    gps_tau: the GPS position error's standard deviations [m] and correlation time [s];
    gps_white [m], gps_vel_h, gps_vel_v [m/s]: GPS white noise; baro [m]; mag [G];
    field_world: the Earth's field [G] (3,); range [m]; flow [rad/s]; position0 [m],
    velocity0 [m/s], attitude0 [rad]: prior standard deviations of the start.
    """

    gyro_noise: float = 0.000339198
    gyro_walk: float = 0.000038765
    accel_noise: float = 0.004
    accel_walk: float = 0.006
    gyro_bias0: float = 0.0087
    accel_bias0: float = 0.196
    gps_bias_h: float = 1.0
    gps_bias_v: float = 2.0
    gps_tau: float = 60.0
    gps_white: float = 0.1
    gps_vel_h: float = 0.1
    gps_vel_v: float = 0.2
    baro: float = 0.1
    mag: float = 0.004
    field_world: tuple = (0.0, 0.21, -0.43)
    range: float = 0.02
    flow: float = 0.05
    position0: float = 0.01
    velocity0: float = 0.01
    attitude0: float = 0.005

    def __post_init__(self) -> None:
        for k, v in self.__dict__.items():
            if k == "field_world":
                continue
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"EkfParams.{k} must be a number >= 0, got {v!r}")
        if not self.gps_tau > 0:
            raise ValueError(f"EkfParams.gps_tau must be > 0 [s], got {self.gps_tau!r}")

    @classmethod
    def from_sensors(cls, sensors) -> "EkfParams":
        """The filter's beliefs from the sensors' parameters (``SensorsParams``)."""
        i, g, b, m, r, f = (sensors.imu, sensors.gps, sensors.barometer, sensors.magnetometer,
                            sensors.range_finder, sensors.optical_flow)
        kw = dict(gyro_noise=i.gyro_noise_density, gyro_walk=i.gyro_random_walk, accel_noise=i.accel_noise_density,
                  accel_walk=i.accel_random_walk, gyro_bias0=max(i.gyro_turn_on_bias, 1e-6),
                  accel_bias0=max(i.accel_turn_on_bias, 1e-6))
        if g is not None:
            kw.update(gps_bias_h=g.sigma_h_m, gps_bias_v=g.sigma_v_m, gps_tau=g.correlation_s,
                      gps_white=max(g.white_m, 1e-3), gps_vel_h=max(g.vel_sigma_h, 1e-3),
                      gps_vel_v=max(g.vel_sigma_v, 1e-3))
        if b is not None:
            # the drift is not a state: its growth over a minute counts as noise
            kw.update(baro=math.hypot(max(b.noise_m, 1e-3), b.drift_m_sqrt_s * math.sqrt(60.0)))
        if m is not None:
            kw.update(mag=max(m.noise_gauss, 1e-4), field_world=m.field_world)
        if r is not None:
            kw.update(range=max(r.noise_m, 1e-3))
        if f is not None:
            kw.update(flow=max(f.noise_rad_s, 1e-3))
        return cls(**kw)


class ErrorStateEkf:
    """``reset(p, v, R)``, then every control step ``predict(gyro, accel)`` and the updates of
    the readings that arrived (``fuse(readings, ground_z)``); ``p, v, R, b_g, b_a`` the
    estimate, ``P`` (18, 18) its covariance; ``rejected`` counts gated measurements by kind."""

    N = 18

    def __init__(self, params: EkfParams = EkfParams(), dt: float = 0.005, history_s: float = 1.0) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"ErrorStateEkf step must be > 0 [s], got {dt!r}")
        self.params = q = params
        self.dt = float(dt)
        self._m_world = np.asarray(q.field_world, dtype=float)
        self._phi_gps = math.exp(-self.dt / q.gps_tau)
        gb = np.array([q.gps_bias_h, q.gps_bias_h, q.gps_bias_v])
        self._Q = np.diag(np.concatenate([
            np.zeros(3), np.full(3, q.accel_noise ** 2 * dt), np.full(3, q.gyro_noise ** 2 * dt),
            np.full(3, q.gyro_walk ** 2 * dt), np.full(3, q.accel_walk ** 2 * dt),
            (1.0 - self._phi_gps ** 2) * gb ** 2]))
        self._P0 = np.diag(np.concatenate([
            np.full(3, q.position0 ** 2), np.full(3, q.velocity0 ** 2), np.full(3, q.attitude0 ** 2),
            np.full(3, q.gyro_bias0 ** 2), np.full(3, q.accel_bias0 ** 2), gb ** 2]))
        self._R_gps = np.diag([q.gps_white ** 2] * 3)
        self._R_vel = np.diag([q.gps_vel_h ** 2, q.gps_vel_h ** 2, q.gps_vel_v ** 2])
        self._R_mag = np.eye(3) * q.mag ** 2
        self._R_flow = np.eye(2) * q.flow ** 2
        self._n_hist = max(2, int(math.ceil(history_s / self.dt)) + 1)
        self._F = np.eye(self.N)
        self._F[0:3, 3:6] = _I3 * dt
        self._F[6:9, 9:12] = -_I3 * dt
        self._F[15:18, 15:18] = _I3 * self._phi_gps
        self._eye = np.eye(self.N)
        self.reset()

    def reset(self, p=(0.0, 0.0, 0.0), v=(0.0, 0.0, 0.0), R=None, t: float = 0.0) -> None:
        self.p = np.array(p, dtype=float)
        self.v = np.array(v, dtype=float)
        self.R = np.eye(3) if R is None else np.array(R, dtype=float)
        self.b_g = np.zeros(3)
        self.b_a = np.zeros(3)
        self.b_p = np.zeros(3)
        self.P = self._P0.copy()
        self.t = float(t)
        self.omega = np.zeros(3)
        # ring buffers of the filter's own past positions and velocities (the GPS is late)
        self._k = 0
        self._hp = np.zeros((self._n_hist, 3))
        self._hv = np.zeros((self._n_hist, 3))
        self._hp[0], self._hv[0] = self.p, self.v
        self.rejected = {"gps": 0, "gps_vel": 0, "baro": 0, "mag": 0, "range": 0, "flow": 0}
        self.fused = dict.fromkeys(self.rejected, 0)

    # ---------------------------------------------------------------- propagation
    def predict(self, gyro, accel) -> None:
        """One step T_S with the IMU's gyro [rad/s] and accel [m/s^2] (body)."""
        dt = self.dt
        w = np.asarray(gyro, dtype=float) - self.b_g
        f = np.asarray(accel, dtype=float) - self.b_a
        R = self.R
        Rf = R @ f
        a = Rf + GRAVITY
        self.p = self.p + self.v * dt + 0.5 * dt * dt * a
        self.v = self.v + a * dt
        self.R = R @ so3_exp(w * dt)
        self.omega = w
        self.t += dt
        F = self._F
        F[3:6, 6:9] = skew(Rf) @ R * -dt        # -R [f]x = -[R f]x R
        F[3:6, 12:15] = R * -dt
        F[6:9, 6:9] = so3_exp(w * -dt)
        P = F @ self.P @ F.T + self._Q
        self.P = 0.5 * (P + P.T)
        self._k += 1
        i = self._k % self._n_hist
        self._hp[i], self._hv[i] = self.p, self.v

    # ---------------------------------------------------------------- updates
    def _update(self, kind: str, y: np.ndarray, H: np.ndarray, Rm: np.ndarray) -> bool:
        P = self.P
        PHt = P @ H.T
        S = H @ PHt + Rm
        Si = np.linalg.inv(S)
        nis = float(y @ Si @ y)
        if nis > GATE_CHI2[y.size]:
            self.rejected[kind] += 1
            return False
        K = PHt @ Si
        dx = K @ y
        P = P - K @ PHt.T                    # (I - K H) P, symmetric up to rounding
        self.P = 0.5 * (P + P.T)
        self._inject(dx)
        self.fused[kind] += 1
        return True

    def _inject(self, dx: np.ndarray) -> None:
        dp, dv = dx[0:3], dx[3:6]
        self.p = self.p + dp
        self.v = self.v + dv
        self.R = self.R @ so3_exp(dx[6:9])
        self.b_g = self.b_g + dx[9:12]
        self.b_a = self.b_a + dx[12:15]
        self.b_p = self.b_p + dx[15:18]
        self._hp += dp                       # the history moves with the estimate it led to
        self._hv += dv

    def _at(self, t: float):
        """(p, v) of the filter at time ``t`` (the nearest step kept, at most ``history_s``
        back), and how long ago that is [s]."""
        back = min(max(int(round((self.t - t) / self.dt)), 0), min(self._k, self._n_hist - 1))
        i = (self._k - back) % self._n_hist
        return self._hp[i], self._hv[i], back * self.dt

    def fuse_gps(self, reading) -> None:
        p_then, v_then, d = self._at(reading.t)
        H = np.zeros((3, self.N))
        H[:, 0:3] = _I3
        H[:, 3:6] = -d * _I3
        H[:, 15:18] = _I3
        self._update("gps", reading.position - (p_then + self.b_p), H, self._R_gps)
        H = np.zeros((3, self.N))
        H[:, 3:6] = _I3
        p_then, v_then, d = self._at(reading.t)     # after the position update
        self._update("gps_vel", reading.velocity - v_then, H, self._R_vel)

    def fuse_baro(self, reading) -> None:
        H = np.zeros((1, self.N))
        H[0, 2] = 1.0
        self._update("baro", np.array([reading.altitude - self.p[2]]), H, np.array([[self.params.baro ** 2]]))

    def fuse_mag(self, reading) -> None:
        h = self.R.T @ self._m_world
        H = np.zeros((3, self.N))
        H[:, 6:9] = skew(h)
        self._update("mag", reading.field - h, H, self._R_mag)

    def fuse_range(self, reading, ground_z: float) -> None:
        c = float(self.R[2, 2])
        hz = float(self.p[2]) - ground_z
        if c < 0.5 or hz <= 0.0:
            return
        H = np.zeros((1, self.N))
        H[0, 2] = 1.0 / c
        H[0, 6:9] = (hz / (c * c)) * (self.R[2, :] @ skew((0.0, 0.0, 1.0)))
        self._update("range", np.array([reading.distance - hz / c]), H, np.array([[self.params.range ** 2]]))

    def fuse_flow(self, reading, ground_z: float) -> None:
        hg = float(self.p[2]) - ground_z
        if hg < 0.1:
            return
        vb = self.R.T @ self.v
        H = np.zeros((2, self.N))
        H[:, 2] = -vb[:2] / (hg * hg)
        H[:, 3:6] = self.R.T[:2, :] / hg
        H[:, 6:9] = skew(vb)[:2, :] / hg
        self._update("flow", reading.flow - vb[:2] / hg, H, self._R_flow)

    def fuse(self, readings, ground_z: float = 0.0) -> None:
        """The updates of one step's readings (``sim.sensors.suite.Readings``), in a fixed order."""
        for g in readings.gps:
            self.fuse_gps(g)
        if readings.baro is not None:
            self.fuse_baro(readings.baro)
        if readings.mag is not None:
            self.fuse_mag(readings.mag)
        if readings.range is not None:
            self.fuse_range(readings.range, ground_z)
        if readings.flow is not None:
            self.fuse_flow(readings.flow, ground_z)

    # ---------------------------------------------------------------- outputs
    def sigma(self) -> np.ndarray:
        """Standard deviations of the error state (18,)."""
        return np.sqrt(np.diag(self.P))

    def errors(self, p, v, R) -> np.ndarray:
        """The error of the estimate against a true state, (dp, dv, dtheta) (9,): true minus
        estimate, the attitude error in the body frame, Log(R_hat^T R)."""
        return np.concatenate([np.asarray(p) - self.p, np.asarray(v) - self.v, so3_log(self.R.T @ np.asarray(R))])

    def nees(self, p, v, R) -> float:
        """Normalised estimation error squared of (p, v, theta) against a true state (9 dof)."""
        e = self.errors(p, v, R)
        return float(e @ np.linalg.solve(self.P[:9, :9], e))
