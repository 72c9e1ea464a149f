"""Measurement noise on the vehicle state the controllers see (DESIGN.md: "the controller sees
the true state (optionally noisy)").

White Gaussian noise, seeded: position and velocity get independent per-axis noise, the
attitude a random rotation (rotation vector with per-axis standard deviation ``attitude``,
applied in the body frame), the body rates per-axis noise. Draws come from one
``numpy.random.Generator`` in blocks, so two runs with the same seed see the same noise.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the scenario loader imports SensorNoise: no MuJoCo for `longtake check`
    from longtake.sim.vehicle import VehicleState

__all__ = ["SensorNoise", "NoisySensor"]


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations: position [m], velocity [m/s], attitude [rad], rate [rad/s]."""

    position: float = 0.0
    velocity: float = 0.0
    attitude: float = 0.0
    rate: float = 0.0

    def __post_init__(self) -> None:
        for name in ("position", "velocity", "attitude", "rate"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"SensorNoise.{name} must be >= 0, got {v!r}")

    @property
    def enabled(self) -> bool:
        """Whether any noise is added (all zero: the controllers see the true state)."""
        return any(v > 0 for v in (self.position, self.velocity, self.attitude, self.rate))


def _rotvec_to_matrix(w: np.ndarray) -> np.ndarray:
    """Rodrigues' formula, exact for any angle."""
    th = math.sqrt(float(w @ w))
    K = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if th < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + (math.sin(th) / th) * K + ((1 - math.cos(th)) / th**2) * (K @ K)


def _matrix_to_quat_wxyz(R: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z), w >= 0, of a rotation matrix (Shepperd's method)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s])
    else:
        i = int(np.argmax([R[0, 0], R[1, 1], R[2, 2]]))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = np.empty(4)
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    return q if q[0] >= 0 else -q


class NoisySensor:
    """``reset()``, then ``measure(state) -> VehicleState`` with noise added (one draw per call)."""

    _BLOCK = 512

    def __init__(self, noise: SensorNoise, seed: int = 0) -> None:
        self.noise = noise
        self.seed = int(seed)
        self._sigma = np.repeat([noise.position, noise.velocity, noise.attitude, noise.rate], 3)
        self.reset()

    def reset(self) -> None:
        self._rng = np.random.default_rng([self.seed, 0x5E05])
        self._block = np.empty((0, 12))
        self._i = 0

    def measure(self, s: VehicleState) -> VehicleState:
        if self._i >= self._block.shape[0]:
            self._block = self._rng.standard_normal((self._BLOCK, 12)) * self._sigma
            self._i = 0
        e = self._block[self._i]
        self._i += 1
        R = s.R_world_body
        if self.noise.attitude > 0:
            R = R @ _rotvec_to_matrix(e[6:9])
            quat = _matrix_to_quat_wxyz(R)
        else:
            quat = s.quat_wxyz
        return type(s)(s.t, s.position + e[0:3], s.velocity + e[3:6], quat, s.omega_body + e[9:12], R)
