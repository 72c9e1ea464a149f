"""White noise on the vehicle state the controllers see: the ``noisy_state`` estimator
(``sim.estimator``), kept bit for bit to reproduce earlier results (the realistic chain is the
sensors of this package fused by control/ekf.py).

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


def perturb_attitude(quat_wxyz: np.ndarray, rotvec_body: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The attitude turned by the body-frame rotation vector ``rotvec_body`` [rad]:
    ``q exp(rotvec / 2)`` (MuJoCo's mju_quatIntegrate), as (quat_wxyz with w >= 0, R_world_body)."""
    import mujoco  # here, not at the top: the scenario loader imports SensorNoise without MuJoCo

    q = np.array(quat_wxyz, dtype=float)
    mujoco.mju_quatIntegrate(q, np.asarray(rotvec_body, dtype=float), 1.0)
    if q[0] < 0.0:
        q = -q
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, q)
    return q, R.reshape(3, 3)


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
        R, quat = s.R_world_body, s.quat_wxyz
        if self.noise.attitude > 0:
            quat, R = perturb_attitude(quat, e[6:9])
        return type(s)(s.t, s.position + e[0:3], s.velocity + e[3:6], quat, s.omega_body + e[9:12], R)
