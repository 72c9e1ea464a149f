"""Three-axis magnetometer: the Earth's field in the body frame, m = R^T m_world + n."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._params import check_fields, seeded
from .truth import Truth

__all__ = ["MagnetometerParams", "MagReading", "Magnetometer"]


@dataclass(frozen=True)
class MagnetometerParams:
    """rate_hz [Hz]; noise_gauss: white noise per axis [G] (PX4 SITL's density 0.4 mG/sqrt(Hz) at
    100 Hz); field_world: the field, world ENU [G] (assumption: 0.21 G north, 0.43 G down, a
    mid-latitude field of inclination 64 deg, declination ignored)."""

    rate_hz: float = 50.0
    noise_gauss: float = 0.004
    field_world: tuple = (0.0, 0.21, -0.43)

    def __post_init__(self) -> None:
        check_fields(self, positive=("rate_hz",), nonnegative=("noise_gauss",))
        f = np.asarray(self.field_world, dtype=float)
        if f.shape != (3,) or not np.all(np.isfinite(f)) or np.linalg.norm(f[:2]) < 1e-3:
            raise ValueError(f"MagnetometerParams.field_world must be three finite numbers [G] with a horizontal "
                             f"part, got {self.field_world!r}")
        object.__setattr__(self, "field_world", tuple(float(x) for x in f))


@dataclass(frozen=True, slots=True)
class MagReading:
    """t [s]; field [G] (3,), body frame."""

    t: float
    field: np.ndarray


class Magnetometer:
    TAG = 4

    def __init__(self, params: MagnetometerParams = MagnetometerParams(), seed: int = 0) -> None:
        self.params = params
        self.seed = int(seed)
        self._m = np.asarray(params.field_world)
        self.reset()

    def reset(self) -> None:
        self._rng = seeded(self.seed, self.TAG)

    def sample(self, s: Truth) -> MagReading:
        return MagReading(s.t, s.R_world_body.T @ self._m + self.params.noise_gauss * self._rng.standard_normal(3))
