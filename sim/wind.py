"""Wind: a mean wind plus seeded gusts (first-order filtered noise per axis, Dryden-like).

Each gust axis is an Ornstein-Uhlenbeck process with standard deviation ``intensity`` [m/s]
and correlation time ``time_constant`` [s], advanced with its exact discretisation
``g <- a g + sigma sqrt(1 - a^2) n``, ``a = exp(-dt / tau)``, ``n ~ N(0, 1)``: its statistics do
not depend on the step. Same seed, same step sequence: same wind, bit for bit.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["WindParams", "Wind"]


@dataclass(frozen=True)
class WindParams:
    """Wind model parameters.

    mean: mean wind velocity, world frame ENU [m/s], shape (3,).
    intensity: gust standard deviation per axis [m/s] (scalar or (3,)); 0 disables gusts.
    time_constant: gust correlation time per axis [s] (scalar or (3,)).
    seed: seed of the gusts' numpy Generator.
    """

    mean: tuple[float, float, float] = (0.0, 0.0, 0.0)
    intensity: float | tuple[float, float, float] = 0.0
    time_constant: float | tuple[float, float, float] = 2.0
    seed: int = 0

    def __post_init__(self) -> None:
        mean = np.asarray(self.mean, dtype=float)
        if mean.shape != (3,) or not np.all(np.isfinite(mean)):
            raise ValueError(f"WindParams.mean must be 3 finite numbers [m/s], got {self.mean!r}")
        sig = np.broadcast_to(np.asarray(self.intensity, dtype=float), (3,))
        tau = np.broadcast_to(np.asarray(self.time_constant, dtype=float), (3,))
        if np.any(~np.isfinite(sig)) or np.any(sig < 0):
            raise ValueError(f"WindParams.intensity must be >= 0 [m/s], got {self.intensity!r}")
        if np.any(~np.isfinite(tau)) or np.any(tau <= 0):
            raise ValueError(f"WindParams.time_constant must be > 0 [s], got {self.time_constant!r}")
        object.__setattr__(self, "mean", tuple(float(x) for x in mean))


class Wind:
    """Stateful wind: ``reset()``, then ``step(dt)`` returns the wind velocity (3,) [m/s]."""

    def __init__(self, params: WindParams | None = None) -> None:
        self.params = params if params is not None else WindParams()
        self._mean = np.array(self.params.mean, dtype=float)
        self._sigma = np.broadcast_to(np.asarray(self.params.intensity, float), (3,)).copy()
        self._tau = np.broadcast_to(np.asarray(self.params.time_constant, float), (3,)).copy()
        self._gusty = bool(np.any(self._sigma > 0))
        self.reset()

    _BLOCK = 1024  # normal draws are taken from the Generator in blocks of this many steps

    def reset(self) -> None:
        """Restart the gusts from the seed; the first gust sample is drawn from the stationary law."""
        self._rng = np.random.default_rng(self.params.seed)
        g0 = self._sigma * self._rng.standard_normal(3) if self._gusty else np.zeros(3)
        self._gust = g0.tolist()
        self._noise: list = []
        self._k = 0
        self._dt_cached = None
        self.t = 0.0
        self._v = self._mean + g0

    def velocity(self) -> np.ndarray:
        """Current wind velocity, world frame [m/s] (a view, updated in place: copy it to keep it)."""
        return self._v

    def step(self, dt: float) -> np.ndarray:
        """Advance the gusts by ``dt`` [s] and return the new wind velocity (3,) [m/s] (the same
        array, updated in place)."""
        self.t += dt
        if self._gusty:
            if dt != self._dt_cached:
                a = np.exp(-dt / self._tau)
                self._a = a.tolist()
                self._b = (self._sigma * np.sqrt(1.0 - a * a)).tolist()
                self._dt_cached = dt
            if self._k >= len(self._noise):
                self._noise = self._rng.standard_normal((self._BLOCK, 3)).tolist()
                self._k = 0
            n = self._noise[self._k]
            self._k += 1
            a, b, g, mean = self._a, self._b, self._gust, self.params.mean
            g0 = a[0] * g[0] + b[0] * n[0]
            g1 = a[1] * g[1] + b[1] * n[1]
            g2 = a[2] * g[2] + b[2] * n[2]
            self._gust = [g0, g1, g2]
            self._v[:] = (mean[0] + g0, mean[1] + g1, mean[2] + g2)
        return self._v
