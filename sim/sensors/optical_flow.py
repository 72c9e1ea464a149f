"""Downward optical flow: the ground's apparent motion, de-rotated with the gyroscope, i.e. the
body's horizontal velocity over its height, flow = (R^T v)_xy / (z - z_ground) + n [rad/s],
valid within [min_m, max_m] of the ground and below max_tilt."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._params import check_fields, seeded
from .truth import Truth

__all__ = ["OpticalFlowParams", "FlowReading", "OpticalFlow"]


@dataclass(frozen=True)
class OpticalFlowParams:
    """rate_hz [Hz] (a divisor of the control rate; the Bebop 2's vertical camera runs faster,
    docs/sensors.md); noise_rad_s [rad/s]; min_m, max_m: the
    heights it works at [m]; max_tilt_deg [deg]. Assumptions: docs/sensors.md."""

    rate_hz: float = 25.0
    noise_rad_s: float = 0.05
    min_m: float = 0.3
    max_m: float = 5.0
    max_tilt_deg: float = 30.0

    def __post_init__(self) -> None:
        check_fields(self, positive=("rate_hz", "max_m", "max_tilt_deg"), nonnegative=("noise_rad_s", "min_m"))
        if not self.min_m < self.max_m:
            raise ValueError(f"OpticalFlowParams: need min_m < max_m, got {self.min_m}, {self.max_m}")


@dataclass(frozen=True, slots=True)
class FlowReading:
    """t [s]; flow [rad/s] (2,): body x, y velocity over the height."""

    t: float
    flow: np.ndarray


class OpticalFlow:
    TAG = 6

    def __init__(self, params: OpticalFlowParams = OpticalFlowParams(), seed: int = 0) -> None:
        self.params = params
        self.seed = int(seed)
        self._cos_max = math.cos(math.radians(params.max_tilt_deg))
        self.reset()

    def reset(self) -> None:
        self._rng = seeded(self.seed, self.TAG)

    def sample(self, s: Truth) -> FlowReading | None:
        n = self._rng.standard_normal(2)
        if float(s.R_world_body[2, 2]) < self._cos_max:
            return None
        h = float(s.position[2]) - s.ground_z
        if not (self.params.min_m <= h <= self.params.max_m):
            return None
        vb = s.R_world_body.T @ s.velocity
        return FlowReading(s.t, vb[:2] / h + self.params.noise_rad_s * n)
