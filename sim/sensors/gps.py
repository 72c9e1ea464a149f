"""GNSS receiver: position and velocity at its rate, late by its latency, with correlated error.

The position error is a first-order Gauss-Markov process per axis (horizontal and vertical
standard deviations sigma_h, sigma_v, correlation time tau: e_{k+1} = phi e_k +
sqrt(1 - phi^2) sigma N(0, 1), phi = exp(-dt / tau), drawn stationary at the start), plus white
noise; the velocity has white noise. A sample taken at t is delivered at t + latency (rounded
to the control grid). Dropouts: at each sample an outage starts with probability
dropout_rate_hz / rate_hz and lasts dropout_s (no samples meanwhile).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from ._params import check_fields, seeded
from .truth import Truth

__all__ = ["GpsParams", "GpsReading", "Gps"]


@dataclass(frozen=True)
class GpsParams:
    """rate_hz [Hz] and latency_s [s] (PX4 SITL gazebo_gps_plugin: 5 Hz, 0.12 s); position error
    sigma_h_m, sigma_v_m [m] (correlated, time constant correlation_s [s]: PX4 SITL's 60 s) and
    white_m [m]; velocity noise vel_sigma_h, vel_sigma_v [m/s]; dropout_rate_hz: outages
    started per second, dropout_s: their length [s]. Sigmas: docs/sensors.md (assumptions)."""

    rate_hz: float = 5.0
    latency_s: float = 0.12
    sigma_h_m: float = 1.0
    sigma_v_m: float = 2.0
    correlation_s: float = 60.0
    white_m: float = 0.1
    vel_sigma_h: float = 0.1
    vel_sigma_v: float = 0.2
    dropout_rate_hz: float = 0.0
    dropout_s: float = 2.0

    def __post_init__(self) -> None:
        check_fields(self, positive=("rate_hz", "correlation_s", "dropout_s"),
                     nonnegative=("latency_s", "sigma_h_m", "sigma_v_m", "white_m", "vel_sigma_h", "vel_sigma_v",
                                  "dropout_rate_hz"))
        if self.dropout_rate_hz > self.rate_hz:
            raise ValueError(f"GpsParams.dropout_rate_hz must be at most rate_hz ({self.rate_hz}), "
                             f"got {self.dropout_rate_hz}")


@dataclass(frozen=True, slots=True)
class GpsReading:
    """t: when it was measured [s] (its delivery is ``latency`` later); position [m], velocity
    [m/s] world ENU (3,)."""

    t: float
    position: np.ndarray
    velocity: np.ndarray


class Gps:
    """``reset()``; ``sample(truth)`` at each sample instant; ``deliver(t)`` -> the readings due
    by ``t`` [s] (oldest first)."""

    TAG = 2

    def __init__(self, params: GpsParams = GpsParams(), seed: int = 0) -> None:
        self.params = params
        self.seed = int(seed)
        p = params
        self._sig = np.array([p.sigma_h_m, p.sigma_h_m, p.sigma_v_m])
        dt = 1.0 / p.rate_hz
        self._phi = math.exp(-dt / p.correlation_s)
        self._drive = math.sqrt(1.0 - self._phi ** 2) * self._sig
        self._vel = np.array([p.vel_sigma_h, p.vel_sigma_h, p.vel_sigma_v])
        self._p_drop = p.dropout_rate_hz / p.rate_hz
        self.reset()

    def reset(self) -> None:
        self._rng = seeded(self.seed, self.TAG)
        self.error = self._rng.standard_normal(3) * self._sig
        self._queue: deque = deque()
        self._out_until = -math.inf
        self.dropped = 0

    def sample(self, s: Truth) -> None:
        n = self._rng.standard_normal(10)
        self.error = self._phi * self.error + self._drive * n[:3]
        if s.t < self._out_until:
            self.dropped += 1
            return
        if self._p_drop > 0 and n[9] < _normal_quantile(self._p_drop):
            self._out_until = s.t + self.params.dropout_s
            self.dropped += 1
            return
        pos = s.position + self.error + self.params.white_m * n[3:6]
        vel = s.velocity + self._vel * n[6:9]
        self._queue.append(GpsReading(s.t, pos, vel))

    def deliver(self, t: float) -> list[GpsReading]:
        out = []
        lat = self.params.latency_s
        while self._queue and self._queue[0].t + lat <= t + 1e-9:
            out.append(self._queue.popleft())
        return out


def _normal_quantile(p: float) -> float:
    """x with P(N(0, 1) < x) = p (so a normal draw below it happens with probability p)."""
    from statistics import NormalDist

    return NormalDist().inv_cdf(min(max(p, 1e-15), 1 - 1e-15))
