"""Piecewise-polynomial trajectories with exact derivatives and exact maxima.

A trajectory is a sequence of segments; segment ``i`` lasts ``durations[i]`` seconds and holds,
for each of the three axes (x, y, z, world frame ENU, metres), the coefficients of a polynomial
in the *local* time ``tau`` in ``[0, durations[i]]``, power basis, lowest order first::

    p_axis(tau) = c[0] + c[1] tau + c[2] tau^2 + ...

Limit checks are exact in continuous time (docs/design.md, "Key decisions"): a norm such as
``||a(t) + lambda (v(t) - v_wind)||^2`` is itself a polynomial on each segment, so its maximum is
attained at a segment end or at a real root of its derivative.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "PiecewisePolynomial",
    "SegmentMaxima",
    "hermite_matrices",
    "quintic_hermite",
    "quintic_hermite_matrix",
    "poly_derivative",
    "extremum_candidates",
    "poly_max_on_interval",
    "polyval",
]

BASIS = "power, local time from 0, lowest order first"


def poly_derivative(coeffs: np.ndarray, order: int = 1) -> np.ndarray:
    """Coefficients of the ``order``-th derivative along the last axis (lowest order first).

    The result keeps the same length (trailing zeros), so shapes stay aligned.
    """
    c = np.asarray(coeffs, dtype=float)
    if order == 0:
        return c.copy()
    k = c.shape[-1]
    out = np.zeros_like(c)
    for n in range(order, k):
        # d^order/dt^order t^n = n!/(n-order)! t^(n-order)
        out[..., n - order] = c[..., n] * (math.factorial(n) / math.factorial(n - order))
    return out


def polyval(coeffs: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Horner evaluation; ``coeffs`` (..., K) lowest first, ``tau`` broadcastable to (...)."""
    c = np.asarray(coeffs, dtype=float)
    K = c.shape[-1]
    if K == 0:
        return np.zeros(np.broadcast(c[..., 0], tau).shape)
    out = tau * 0.0 + c[..., K - 1]  # the first step from 0, as 0 * tau + c
    for n in range(K - 2, -1, -1):
        out = out * tau
        out += c[..., n]
    return out


def extremum_candidates(c: np.ndarray, duration: float) -> list[float]:
    """Where a scalar polynomial ``c`` (lowest order first, trailing zeros trimmed) can have its
    extrema on ``[0, duration]``: both ends and the real roots of its derivative inside
    (``numpy.roots`` on the companion matrix; roots within 1e-9 of the real axis taken as real)."""
    cands = [0.0, float(duration)]
    if c.size > 2:
        d = np.trim_zeros(poly_derivative(c)[: c.size - 1], "b")
        if d.size > 1:
            scale = np.max(np.abs(d))
            if scale > 0:
                r = np.roots(d[::-1] / scale)
                r = r[np.abs(r.imag) <= 1e-9 * (1.0 + np.abs(r.real))].real
                cands.extend(float(x) for x in r if 0.0 < x < duration)
    return cands


def poly_max_on_interval(coeffs: np.ndarray, duration: float) -> tuple[float, float]:
    """Exact maximum of a scalar polynomial (lowest order first) on ``[0, duration]``.

    Returns ``(max_value, argmax_tau)``. Candidates are both ends and the real roots of the
    derivative inside the interval (``numpy.roots`` on the companion matrix; roots within
    1e-9 of the real axis are taken as real, then each candidate is evaluated exactly).
    """
    c = np.trim_zeros(np.asarray(coeffs, dtype=float), "b")
    cands_a = np.asarray(extremum_candidates(c, duration))
    vals = polyval(c, cands_a) if c.size else np.zeros_like(cands_a)
    i = int(np.argmax(vals))
    return float(vals[i]), float(cands_a[i])


_HERMITE_NUM = np.array([[-10.0, -6.0, -1.5, 10.0, -4.0, 0.5],
                         [15.0, 8.0, 1.5, -15.0, 7.0, -1.0],
                         [-6.0, -3.0, -0.5, 6.0, -3.0, 0.5]])
_HERMITE_POW = np.array([[3, 2, 1, 3, 2, 1], [4, 3, 2, 4, 3, 2], [5, 4, 3, 5, 4, 3]]) - 1  # columns of Tp


def hermite_matrices(durations) -> np.ndarray:
    """(S, 6, 6) matrices M with coefficients = M @ (p0, v0, a0, p1, v1, a1) of a quintic on [0, T_s].

    The quintic Hermite parametrisation (docs/design.md, after the paper's ref. [2]): fixing position,
    velocity and acceleration at both ends determines the quintic, so continuity up to the
    acceleration at every knot holds by construction. Vectorised over the durations; the one
    home of the Hermite constants (:func:`quintic_hermite_matrix` is its single-segment form).

    Raises:
        ValueError: a duration that is not > 0.
    """
    T = np.asarray(durations, dtype=float).reshape(-1)
    if not (T > 0).all():
        raise ValueError(f"segment durations must be > 0, got {T}")
    out = np.zeros((T.size, 6, 6))
    Tp = np.empty((T.size, 5))  # T^1..T^5
    Tp[:, 0], Tp[:, 1], Tp[:, 2], Tp[:, 3], Tp[:, 4] = T, T**2, T**3, T**4, T**5
    out[:, 0, 0] = 1.0
    out[:, 1, 1] = 1.0
    out[:, 2, 2] = 0.5
    # c3, c4, c5 from the end conditions: each entry a constant over a power of T
    out[:, 3:, :] = _HERMITE_NUM[None] / Tp[:, _HERMITE_POW]
    return out


def quintic_hermite_matrix(duration: float) -> np.ndarray:
    """6x6 matrix M with coefficients = M @ (p0, v0, a0, p1, v1, a1) for a quintic on [0, T]
    (:func:`hermite_matrices` for one duration)."""
    T = float(duration)
    if not T > 0:
        raise ValueError(f"segment duration must be > 0, got {T}")
    return hermite_matrices(T)[0]


def quintic_hermite(p0, v0, a0, p1, v1, a1, duration: float) -> np.ndarray:
    """Coefficients (3, 6) of the quintic joining (p0, v0, a0) to (p1, v1, a1) in ``duration``."""
    M = quintic_hermite_matrix(duration)
    X = np.stack([np.asarray(x, dtype=float).reshape(3) for x in (p0, v0, a0, p1, v1, a1)])
    return (M @ X).T


@dataclass(frozen=True)
class SegmentMaxima:
    """Per-segment exact maxima of a vector norm: ``values[i]`` at local time ``taus[i]``."""

    values: np.ndarray
    taus: np.ndarray

    @property
    def max(self) -> float:
        return float(np.max(self.values)) if self.values.size else 0.0


@dataclass(frozen=True)
class PiecewisePolynomial:
    """C^k piecewise polynomial in 3-D.

    durations: (S,) segment durations [s], all > 0.
    coefficients: (S, 3, K) power-basis coefficients in local time, lowest order first.
    """

    durations: np.ndarray
    coefficients: np.ndarray
    knots: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        # (array methods rather than numpy's functions: a receding window builds one per
        # evaluation of (2), where their Python wrappers were a third of this)
        d = np.asarray(self.durations, dtype=float).reshape(-1)
        c = np.asarray(self.coefficients, dtype=float)
        if c.ndim != 3 or c.shape[0] != d.size or c.shape[1] != 3:
            raise ValueError(
                f"coefficients must have shape (segments, 3, order+1) with {d.size} segments, got {c.shape}"
            )
        if d.size == 0:
            raise ValueError("a trajectory needs at least one segment")
        if not (np.isfinite(d).all() and (d > 0).all()):
            raise ValueError(f"segment durations must be finite and > 0, got {d}")
        if not np.isfinite(c).all():
            raise ValueError("trajectory coefficients must be finite")
        d.setflags(write=False)
        c = c.copy()
        c.setflags(write=False)
        object.__setattr__(self, "durations", d)
        object.__setattr__(self, "coefficients", c)
        k = np.empty(d.size + 1)
        k[0] = 0.0
        np.cumsum(d, out=k[1:])
        k.setflags(write=False)
        object.__setattr__(self, "knots", k)

    # ----------------------------------------------------------------- basics
    @property
    def n_segments(self) -> int:
        return int(self.durations.size)

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return float(self.knots[-1])

    @property
    def order(self) -> int:
        return int(self.coefficients.shape[-1] - 1)

    def segment_index(self, t) -> np.ndarray:
        """Index of the segment holding time ``t`` (clamped to the trajectory)."""
        t = np.asarray(t, dtype=float)
        i = np.searchsorted(self.knots, t, side="right") - 1
        return np.clip(i, 0, self.n_segments - 1)

    def __call__(self, t, derivative: int = 0) -> np.ndarray:
        return self.evaluate(t, derivative)

    def evaluate(self, t, derivative: int = 0) -> np.ndarray:
        """Exact value of the ``derivative``-th derivative at global time(s) ``t``: shape (..., 3).

        Times outside ``[0, duration]`` are clamped (the trajectory holds its end states).
        """
        t = np.asarray(t, dtype=float)
        tc = np.clip(t, 0.0, self.duration)
        i = self.segment_index(tc)
        tau = tc - self.knots[i]
        c = poly_derivative(self.coefficients, derivative)[i]  # (..., 3, K)
        out = polyval(c, tau[..., None])
        if derivative > 0:
            outside = (t < 0.0) | (t > self.duration)
            if np.any(outside):
                out = np.where(outside[..., None], 0.0, out)
        return out

    def segment_end_state(self, i: int, derivative: int) -> np.ndarray:
        """Value of a derivative at the end of segment ``i`` (local time = its duration)."""
        c = poly_derivative(self.coefficients[i], derivative)
        return polyval(c, np.full(3, self.durations[i]))

    def segment(self, i: int) -> "PiecewisePolynomial":
        return PiecewisePolynomial(self.durations[i : i + 1], self.coefficients[i : i + 1])

    @staticmethod
    def concatenate(parts: list["PiecewisePolynomial"]) -> "PiecewisePolynomial":
        k = max(p.coefficients.shape[-1] for p in parts)
        cs = [np.pad(p.coefficients, ((0, 0), (0, 0), (0, k - p.coefficients.shape[-1]))) for p in parts]
        return PiecewisePolynomial(np.concatenate([p.durations for p in parts]), np.concatenate(cs))

    # ------------------------------------------------------ exact norm maxima
    def combination_coeffs(self, weights: dict[int, float], offset=None) -> np.ndarray:
        """Coefficients (S, 3, K) of ``sum_k weights[k] * p^(k)(t) + offset``."""
        out = np.zeros_like(self.coefficients)
        for k, w in weights.items():
            if w != 0.0:
                out = out + w * poly_derivative(self.coefficients, k)
        if offset is not None:
            out = out.copy()
            out[:, :, 0] += np.asarray(offset, dtype=float).reshape(3)
        return out

    def norm_maxima(self, weights: dict[int, float], offset=None, axes=(0, 1, 2)) -> SegmentMaxima:
        """Exact per-segment maximum of ``|| sum_k w_k p^(k)(t) + offset ||_2`` over the given axes."""
        q = self.combination_coeffs(weights, offset)
        vals = np.empty(self.n_segments)
        taus = np.empty(self.n_segments)
        for i in range(self.n_segments):
            sq = np.zeros(2 * q.shape[-1] - 1)
            for a in axes:
                sq = sq + np.convolve(q[i, a], q[i, a])
            v, tau = poly_max_on_interval(sq, self.durations[i])
            vals[i] = math.sqrt(max(v, 0.0))
            taus[i] = tau
        return SegmentMaxima(vals, taus)

    def axis_extrema(self, derivative: int, axis: int) -> tuple[np.ndarray, np.ndarray]:
        """Exact per-segment (max, min) of one axis' ``derivative``-th derivative."""
        c = poly_derivative(self.coefficients[:, axis, :], derivative)
        mx = np.array([poly_max_on_interval(c[i], self.durations[i])[0] for i in range(self.n_segments)])
        mn = np.array([-poly_max_on_interval(-c[i], self.durations[i])[0] for i in range(self.n_segments)])
        return mx, mn

    def speed_maxima(self) -> SegmentMaxima:
        """Exact per-segment max of ||v(t)|| [m/s]."""
        return self.norm_maxima({1: 1.0})

    def acceleration_maxima(self, drag: float = 0.0, wind=None) -> SegmentMaxima:
        """Exact per-segment max of the drag-aware acceleration ||a + lambda (v - v_wind)|| [m/s^2] (Sec. III-B)."""
        offset = None
        if wind is not None and drag != 0.0:
            offset = -drag * np.asarray(wind, dtype=float)
        return self.norm_maxima({2: 1.0, 1: float(drag)}, offset)

    def jerk_maxima(self) -> SegmentMaxima:
        """Exact per-segment max of ||j(t)|| [m/s^3]."""
        return self.norm_maxima({3: 1.0})

    def jerk_cost(self) -> float:
        """Exact integral of ||j(t)||^2 over the whole trajectory [m^2/s^5] (the cost of QP (1))."""
        q = poly_derivative(self.coefficients, 3)
        total = 0.0
        for i in range(self.n_segments):
            sq = np.zeros(2 * q.shape[-1] - 1)
            for a in range(3):
                sq = sq + np.convolve(q[i, a], q[i, a])
            n = np.arange(sq.size)
            total += float(np.sum(sq * self.durations[i] ** (n + 1) / (n + 1)))
        return total

    # ---------------------------------------------------------------- export
    def sample(self, rate_hz: float) -> np.ndarray:
        """Sample times at a fixed rate from 0 to the end (inclusive)."""
        if not rate_hz > 0:
            raise ValueError(f"rate must be > 0 Hz, got {rate_hz}")
        n = int(math.floor(self.duration * rate_hz + 1e-9))
        t = np.arange(n + 1) / rate_hz
        if t[-1] < self.duration - 1e-12:
            t = np.append(t, self.duration)
        return t

    def to_json(self) -> dict:
        """The trajectory.json layout of docs/design.md."""
        return {
            "segments": [
                {"duration": float(d), "coefficients": [[float(x) for x in ax] for ax in c]}
                for d, c in zip(self.durations, self.coefficients)
            ],
            "basis": BASIS,
        }

    @staticmethod
    def from_json(doc: dict) -> "PiecewisePolynomial":
        if doc.get("basis", BASIS) != BASIS:
            raise ValueError(f"unsupported basis {doc.get('basis')!r}, expected {BASIS!r}")
        segs = doc["segments"]
        k = max(len(ax) for s in segs for ax in s["coefficients"])
        c = np.zeros((len(segs), 3, k))
        for i, s in enumerate(segs):
            for a, ax in enumerate(s["coefficients"]):
                c[i, a, : len(ax)] = ax
        return PiecewisePolynomial(np.array([s["duration"] for s in segs]), c)
