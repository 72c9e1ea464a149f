"""Inertial measurement unit: a 3-axis gyroscope and accelerometer (the Kalibr / RotorS model).

.. math::
    \\tilde\\omega = \\omega + b_g + n_g, \\quad \\tilde f = R^T (a - g) + b_a + n_a,

with white noise of density sigma (discrete standard deviation sigma / sqrt(dt)) and biases
that random-walk (b += sigma_b sqrt(dt) N(0, 1)) from a turn-on value drawn once per flight.
The accelerometer reads the mean specific force over the sample period (the acceleration from
the velocity change of the vehicle over it), the gyroscope the rate at the sample.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._params import check_fields, seeded
from .truth import Truth

__all__ = ["ImuParams", "ImuReading", "Imu", "GRAVITY"]

GRAVITY = np.array([0.0, 0.0, -9.81])


@dataclass(frozen=True)
class ImuParams:
    """Noise densities and bias random walks of the ADIS16448, RotorS's default IMU
    (rotors_gazebo_plugins gazebo_imu_plugin.h; docs/sensors.md).

    gyro_noise_density [rad/s/sqrt(Hz)], gyro_random_walk [rad/s^2/sqrt(Hz)],
    gyro_turn_on_bias [rad/s] (standard deviation of the bias at start), accel_noise_density
    [m/s^2/sqrt(Hz)], accel_random_walk [m/s^3/sqrt(Hz)], accel_turn_on_bias [m/s^2]; rate_hz:
    the sample rate [Hz] (None: the control rate).
    """

    gyro_noise_density: float = 0.000339198
    gyro_random_walk: float = 0.000038765
    gyro_turn_on_bias: float = 0.0087
    accel_noise_density: float = 0.004
    accel_random_walk: float = 0.006
    accel_turn_on_bias: float = 0.196
    rate_hz: float | None = None

    def __post_init__(self) -> None:
        check_fields(self, nonnegative=("gyro_noise_density", "gyro_random_walk", "gyro_turn_on_bias",
                                        "accel_noise_density", "accel_random_walk", "accel_turn_on_bias"))
        if self.rate_hz is not None:
            check_fields(self, positive=("rate_hz",))


@dataclass(frozen=True, slots=True)
class ImuReading:
    """t [s]; gyro [rad/s] (3,) and accel [m/s^2] (3,), body frame."""

    t: float
    gyro: np.ndarray
    accel: np.ndarray


class Imu:
    """``reset()``, then ``sample(truth) -> ImuReading`` once per sample period ``dt`` [s]."""

    TAG = 1

    def __init__(self, params: ImuParams = ImuParams(), dt: float = 0.005, seed: int = 0) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"Imu sample period must be > 0 [s], got {dt!r}")
        self.params = params
        self.dt = float(dt)
        self.seed = int(seed)
        p = params
        self._sig = np.array([p.gyro_noise_density] * 3 + [p.accel_noise_density] * 3) / math.sqrt(self.dt)
        self._walk = np.array([p.gyro_random_walk] * 3 + [p.accel_random_walk] * 3) * math.sqrt(self.dt)
        self.reset()

    _BLOCK = 512

    def reset(self) -> None:
        p = self.params
        self._rng = seeded(self.seed, self.TAG)
        self.bias = self._rng.standard_normal(6) * np.repeat([p.gyro_turn_on_bias, p.accel_turn_on_bias], 3)
        self._block = np.empty((0, 12))
        self._i = 0

    def sample(self, s: Truth) -> ImuReading:
        if self._i >= self._block.shape[0]:        # draws in blocks: one call per 512 samples
            self._block = self._rng.standard_normal((self._BLOCK, 12))
            self._i = 0
        n = self._block[self._i]
        self._i += 1
        self.bias = self.bias + self._walk * n[6:]
        e = self.bias + self._sig * n[:6]
        a = s.accel_world
        R = s.R_world_body
        f0, f1, f2 = a[0] - GRAVITY[0], a[1] - GRAVITY[1], a[2] - GRAVITY[2]
        f = np.array([R[0, 0] * f0 + R[1, 0] * f1 + R[2, 0] * f2, R[0, 1] * f0 + R[1, 1] * f1 + R[2, 1] * f2,
                      R[0, 2] * f0 + R[1, 2] * f1 + R[2, 2] * f2])
        return ImuReading(s.t, s.omega_body + e[:3], f + e[3:])
