"""Barometric altimeter: the altitude with white noise and a slow drift (a random walk).

h = z + d + n, d_{k+1} = d_k + sigma_drift sqrt(dt) N(0, 1), n ~ N(0, sigma^2).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ._params import check_fields, seeded
from .truth import Truth

__all__ = ["BarometerParams", "BaroReading", "Barometer"]


@dataclass(frozen=True)
class BarometerParams:
    """rate_hz [Hz]; noise_m: white noise [m]; drift_m_sqrt_s: drift random walk [m/sqrt(s)]
    (docs/sensors.md: the MS5607's resolution, assumptions)."""

    rate_hz: float = 25.0
    noise_m: float = 0.1
    drift_m_sqrt_s: float = 0.005

    def __post_init__(self) -> None:
        check_fields(self, positive=("rate_hz",), nonnegative=("noise_m", "drift_m_sqrt_s"))


@dataclass(frozen=True, slots=True)
class BaroReading:
    """t [s]; altitude [m] (the world z it reads)."""

    t: float
    altitude: float


class Barometer:
    TAG = 3

    def __init__(self, params: BarometerParams = BarometerParams(), seed: int = 0) -> None:
        self.params = params
        self.seed = int(seed)
        self._walk = params.drift_m_sqrt_s * math.sqrt(1.0 / params.rate_hz)
        self.reset()

    def reset(self) -> None:
        self._rng = seeded(self.seed, self.TAG)
        self.drift = 0.0

    def sample(self, s: Truth) -> BaroReading:
        n = self._rng.standard_normal(2)
        self.drift += self._walk * float(n[0])
        return BaroReading(s.t, float(s.position[2]) + self.drift + self.params.noise_m * float(n[1]))
