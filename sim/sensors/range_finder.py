"""Downward ultrasonic range finder: the distance to the ground along the body's -z axis,
d = (z - z_ground) / cos(tilt) + n, valid within [min_m, max_m] and below max_tilt."""
from __future__ import annotations

import math
from dataclasses import dataclass

from ._params import check_fields, seeded
from .truth import Truth

__all__ = ["RangeFinderParams", "RangeReading", "RangeFinder"]


@dataclass(frozen=True)
class RangeFinderParams:
    """rate_hz [Hz]; noise_m [m]; min_m, max_m: the valid range [m] (the Bebop 2's ultrasound
    measures to 8 m: docs/sensors.md); max_tilt_deg: beyond it the echo is lost [deg]."""

    rate_hz: float = 20.0
    noise_m: float = 0.02
    min_m: float = 0.1
    max_m: float = 8.0
    max_tilt_deg: float = 30.0

    def __post_init__(self) -> None:
        check_fields(self, positive=("rate_hz", "max_m", "max_tilt_deg"), nonnegative=("noise_m", "min_m"))
        if not self.min_m < self.max_m:
            raise ValueError(f"RangeFinderParams: need min_m < max_m, got {self.min_m}, {self.max_m}")


@dataclass(frozen=True, slots=True)
class RangeReading:
    """t [s]; distance [m] along the body -z axis to the ground."""

    t: float
    distance: float


class RangeFinder:
    TAG = 5

    def __init__(self, params: RangeFinderParams = RangeFinderParams(), seed: int = 0) -> None:
        self.params = params
        self.seed = int(seed)
        self._cos_max = math.cos(math.radians(params.max_tilt_deg))
        self.reset()

    def reset(self) -> None:
        self._rng = seeded(self.seed, self.TAG)

    def sample(self, s: Truth) -> RangeReading | None:
        n = float(self._rng.standard_normal())
        c = float(s.R_world_body[2, 2])
        if c < self._cos_max:
            return None
        d = (float(s.position[2]) - s.ground_z) / c
        if not (self.params.min_m <= d <= self.params.max_m):
            return None
        return RangeReading(s.t, d + self.params.noise_m * n)
