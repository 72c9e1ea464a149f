"""The polynomial pieces of a camera reference (Sec. II): constant, ramp and smooth legs are
polynomials in time (:class:`AnglePoly`, degree 0, 1, 3 or 5), a smooth transition a Hermite
cubic (the paper's) or quintic (:func:`hermite_cubic`, :func:`hermite_quintic`), each with its
exact largest rate on an interval. Angles [rad], times [s].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..polynomial import extremum_candidates, poly_derivative, polyval, quintic_hermite_matrix

__all__ = ["AnglePoly", "SMOOTH_PEAK_FACTOR", "SMOOTH_PEAK_FACTOR_QUINTIC", "TWO_PI", "hermite_cubic",
           "hermite_quintic", "near", "ptrim"]

#: a cubic from rest to rest peaks at 1.5 times its mean rate
SMOOTH_PEAK_FACTOR = 1.5
#: peak-to-mean rate ratio of a rest-to-rest quintic (the quintic smooth transition)
SMOOTH_PEAK_FACTOR_QUINTIC = 1.875

TWO_PI = 2.0 * math.pi


def near(angle: float, ref: float) -> float:
    """The 2 pi-equivalent of ``angle`` nearest ``ref``."""
    return angle + TWO_PI * round((ref - angle) / TWO_PI)



def ptrim(c: np.ndarray) -> np.ndarray:
    """``c`` without its trailing zero coefficients (at least one kept), as numpy.polynomial trims."""
    if c.size == 0 or c[-1] != 0:
        return c
    nz = np.flatnonzero(c)
    return c[: nz[-1] + 1] if nz.size else c[:1]



@dataclass(frozen=True)
class AnglePoly:
    """A polynomial in ``t - origin`` (constant, ramp, smooth: degree 0, 1, 3 or 5)."""

    origin: float
    coeffs: np.ndarray  # lowest first

    def __post_init__(self) -> None:
        object.__setattr__(self, "_derivs", np.stack([poly_derivative(self.coeffs, k) for k in (0, 1, 2)]))

    def eval(self, t: np.ndarray, derivative: int) -> np.ndarray:
        return polyval(self._derivs[derivative], np.asarray(t) - self.origin)

    def eval_all(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        v = polyval(self._derivs, (np.asarray(t) - self.origin)[..., None])  # the three at once
        return v[..., 0], v[..., 1], v[..., 2]

    def max_abs_rate(self, t0: float, t1: float) -> float:
        """Exact max of |angle'| on [t0, t1] (polynomial roots, at the ends or where angle'' = 0)."""
        r = self._derivs[1]
        T = t1 - t0
        # re-centre the rate polynomial on t0 so the interval is [0, T]
        shifted = _shift_poly(r, t0 - self.origin)
        hi, lo = _max_min_on_interval(shifted, T)
        return float(max(abs(hi), abs(lo)))


def _max_min_on_interval(coeffs: np.ndarray, duration: float) -> tuple[float, float]:
    """(max, min) of a polynomial on [0, duration]: ``poly_max_on_interval`` of ``coeffs`` and
    of ``-coeffs`` (whose candidates are the same points), value for value, one root-finding."""
    c = ptrim(np.asarray(coeffs, dtype=float))
    if c.size == 0 or (c.size == 1 and c[0] == 0):
        return 0.0, 0.0
    vals = polyval(c, np.asarray(extremum_candidates(c, duration)))
    return float(np.max(vals)), float(np.min(vals))


def _shift_poly(c: np.ndarray, a: float) -> np.ndarray:
    """Coefficients of ``p(tau + a)`` from those of ``p(tau)`` (lowest first)."""
    c = np.asarray(c, dtype=float)
    out = np.zeros_like(c)
    for n in range(c.size):
        for k in range(n + 1):
            out[k] += c[n] * math.comb(n, k) * a ** (n - k)
    return out


def hermite_cubic(origin: float, a0: float, r0: float, a1: float, r1: float, T: float) -> AnglePoly:
    """Cubic with angle/rate (a0, r0) at ``origin`` and (a1, r1) at ``origin + T``."""
    d = a1 - a0
    c2 = (3.0 * d - (2.0 * r0 + r1) * T) / T**2
    c3 = (-2.0 * d + (r0 + r1) * T) / T**3
    return AnglePoly(origin, np.array([a0, r0, c2, c3]))


def hermite_quintic(origin: float, a0: float, r0: float, q0: float, a1: float, r1: float, q1: float,
                     T: float) -> AnglePoly:
    """Quintic with angle, rate and acceleration (a0, r0, q0) at ``origin`` and (a1, r1, q1) at
    ``origin + T``: a smooth transition whose acceleration is continuous too (beyond the paper's
    cubic, whose acceleration steps at both ends are jolts in the video)."""
    return AnglePoly(origin, quintic_hermite_matrix(T) @ np.array([a0, r0, q0, a1, r1, q1]))

