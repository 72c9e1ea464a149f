"""Camera references along a trajectory (Sec. II): heading and elevation, each independently per leg.

Modes (``AngleMode``), per leg ``i`` (trajectory segment ``i``, from the validation of W_i to
that of W_{i+1}; local time ``tau`` in ``[0, T_i]``):

- **constant**: ``value``; rate 0.
- **ramp**: linear in time from ``start`` (None: the previous leg's end value) to ``end``; with
  ``start`` given, ``end - start`` is the signed excursion (0 -> 2 pi is a full turn); without,
  the heading takes the short way to ``end``.
- **tangent**: along the trajectory's velocity: heading ``atan2(v_y, v_x)``, elevation
  ``atan2(v_z, ||v_xy||)``, derivatives analytic from the polynomial. Where the speed (horizontal
  speed for the heading) is below ``HOLD_SPEED`` the direction is undefined and the angle is
  held (the heading also where ``||v_xy||^2 < HOLD_SPEED^2 + HOLD_STEEP^2 ||v||^2``, a nearly
  vertical flight whose azimuth would spin; one polynomial inequality, so its ends are exact): at the last well-defined value of the leg, or, where the leg starts slow (after a stop),
  at its first well-defined value; a leg that is slow throughout holds the previous leg's end.
- **poi**: towards the point of interest from the trajectory position, ``d = poi - p(t)``.
- **smooth**: a polynomial in time joining the previous leg's end to the next leg's start, or to
  ``end`` at rest when ``end`` is given. ``plan.smooth_order = 3`` is the paper's cubic, with
  angle and rate continuity; ``5`` (the default, beyond the paper) a quintic that also makes the
  angular acceleration continuous, so the reference has no acceleration steps (jolts) at the
  leg boundaries. Consecutive smooth legs without ``end`` form one chain and share one
  cubic over their whole time span. A last leg without ``end`` eases to a stop:
  ``end = start + rate * T / 2`` with zero end rate (the cubic term vanishes).

The heading is unwrapped over the whole flight (no 2 pi jumps): a constant, POI or tangent
heading starts at the 2 pi-equivalent nearest the previous leg's end, a ramp or smooth heading
without an explicit excursion takes the short way. W0's heading and elevation are the angles
before the first leg. Jumps remain where the user asks for them (a constant after a tangent).

**Camera rate.** The bound ``camera_rate_max`` applies per axis: ``max(|psi'|, |theta'|)``. This
is the paper's reading (heading and elevation excursions each bound the time of flight), it
bounds the drone's yaw rate directly (the drone's heading follows the camera's), and it is
conservative against the axis' angular speed ``sqrt(psi'^2 cos^2 theta + theta'^2)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from longtake.angles import wrap_angle as _wrap_pi  # the one angle wrapping

from .flight_plan import AngleBehaviour, AngleMode, FlightPlan, PlanError, WaypointType
from .polynomial import PiecewisePolynomial, poly_derivative, poly_max_on_interval, quintic_hermite_matrix
from .polynomial import polyval as _polyval  # the one Horner evaluation

__all__ = [
    "HOLD_SPEED",
    "HOLD_STEEP",
    "CameraReference",
    "camera_reference",
    "camera_rate",
    "max_rates",
    "leg_min_durations",
    "SMOOTH_PEAK_FACTOR",
    "SMOOTH_PEAK_FACTOR_QUINTIC",
]

#: below this speed [m/s] (horizontal for the heading) the tangent direction is held
HOLD_SPEED = 0.05
#: the tangent heading is also held where the horizontal speed is below this fraction of the
#: speed (a climb or descent steeper than about 84 deg), where the azimuth would spin
HOLD_STEEP = 0.1
#: below this distance [m] to the POI (horizontal for the heading) the POI direction is held
HOLD_DISTANCE = 0.05
#: a cubic from rest to rest peaks at 1.5 times its mean rate
SMOOTH_PEAK_FACTOR = 1.5
#: peak-to-mean rate ratio of a rest-to-rest quintic (the quintic smooth transition)
SMOOTH_PEAK_FACTOR_QUINTIC = 1.875

TWO_PI = 2.0 * math.pi


def _near(angle: float, ref: float) -> float:
    """The 2 pi-equivalent of ``angle`` nearest ``ref``."""
    return angle + TWO_PI * round((ref - angle) / TWO_PI)


def camera_rate(heading_rate, elevation_rate) -> np.ndarray:
    """The camera rate the limit applies to: ``max(|psi'|, |theta'|)`` [rad/s] (module docstring)."""
    return np.maximum(np.abs(heading_rate), np.abs(elevation_rate))


# --------------------------------------------------------------------------- pieces
@dataclass(frozen=True)
class _Poly:
    """A polynomial in ``t - origin`` (constant, ramp, smooth: degree 0, 1, 3 or 5)."""

    origin: float
    coeffs: np.ndarray  # lowest first

    def __post_init__(self) -> None:
        object.__setattr__(self, "_derivs", tuple(poly_derivative(self.coeffs, k) for k in (0, 1, 2)))

    def eval(self, t: np.ndarray, derivative: int) -> np.ndarray:
        return _polyval(self._derivs[derivative], np.asarray(t) - self.origin)

    def eval_all(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tau = np.asarray(t) - self.origin
        return tuple(_polyval(c, tau) for c in self._derivs)

    def max_abs_rate(self, t0: float, t1: float) -> float:
        """Exact max of |angle'| on [t0, t1] (polynomial roots, at the ends or where angle'' = 0)."""
        r = self._derivs[1]
        T = t1 - t0
        # re-centre the rate polynomial on t0 so the interval is [0, T]
        shifted = _shift_poly(r, t0 - self.origin)
        hi = poly_max_on_interval(shifted, T)[0]
        lo = -poly_max_on_interval(-shifted, T)[0]
        return float(max(abs(hi), abs(lo)))


def _shift_poly(c: np.ndarray, a: float) -> np.ndarray:
    """Coefficients of ``p(tau + a)`` from those of ``p(tau)`` (lowest first)."""
    c = np.asarray(c, dtype=float)
    out = np.zeros_like(c)
    for n in range(c.size):
        for k in range(n + 1):
            out[k] += c[n] * math.comb(n, k) * a ** (n - k)
    return out


def _hermite_cubic(origin: float, a0: float, r0: float, a1: float, r1: float, T: float) -> _Poly:
    """Cubic with angle/rate (a0, r0) at ``origin`` and (a1, r1) at ``origin + T``."""
    d = a1 - a0
    c2 = (3.0 * d - (2.0 * r0 + r1) * T) / T**2
    c3 = (-2.0 * d + (r0 + r1) * T) / T**3
    return _Poly(origin, np.array([a0, r0, c2, c3]))


def _hermite_quintic(origin: float, a0: float, r0: float, q0: float, a1: float, r1: float, q1: float,
                     T: float) -> _Poly:
    """Quintic with angle, rate and acceleration (a0, r0, q0) at ``origin`` and (a1, r1, q1) at
    ``origin + T``: a smooth transition whose acceleration is continuous too (beyond the paper's
    cubic, whose acceleration steps at both ends are jolts in the video)."""
    return _Poly(origin, quintic_hermite_matrix(T) @ np.array([a0, r0, q0, a1, r1, q1]))


def _atan2_derivs(x, y):
    """atan2(y, x) and its first two time derivatives from (x, x', x'') and (y, y', y'')."""
    x0, x1, x2 = x
    y0, y1, y2 = y
    D = x0 * x0 + y0 * y0
    D = np.where(D > 0.0, D, 1.0)
    n1 = x0 * y1 - y0 * x1
    f = np.arctan2(y0, x0)
    f1 = n1 / D
    f2 = (x0 * y2 - y0 * x2) / D - 2.0 * n1 * (x0 * x1 + y0 * y1) / D**2
    return f, f1, f2


class _Direction:
    """Tangent or POI angle on one trajectory segment, with holds where it is undefined."""

    def __init__(
        self,
        coeffs: np.ndarray,
        t0: float,
        T: float,
        kind: AngleMode,
        axis: str,
        poi: np.ndarray | None,
        prev_value: float,
        wrap: bool,
    ) -> None:
        self.t0, self.T, self.kind, self.axis, self.wrap = float(t0), float(T), kind, axis, wrap
        # u(tau) and its derivatives, each (3, K) lowest first
        if kind is AngleMode.TANGENT:
            u = [poly_derivative(coeffs, k) for k in (1, 2, 3)]
            thr = HOLD_SPEED
        else:
            u0 = -np.asarray(coeffs, dtype=float).copy()
            u0[:, 0] += poi
            u = [u0, poly_derivative(u0, 1), poly_derivative(u0, 2)]
            thr = HOLD_DISTANCE
        self._u = u
        sq = [np.convolve(u[0][a], u[0][a]) for a in range(3)]
        if axis == "heading":
            q = sq[0] + sq[1]
            if kind is AngleMode.TANGENT:  # also hold where the flight is steeper than HOLD_STEEP
                q = (1.0 - HOLD_STEEP**2) * q - HOLD_STEEP**2 * sq[2]
        else:
            q = sq[0] + sq[1] + sq[2]
        self._low = self._low_intervals(q, thr * thr)
        self._holds: list[tuple[float, float, float]] = []  # (a, b, value) in local time
        for a, b in self._low:
            if a <= 0.0 and b >= self.T:
                value = prev_value
            elif a <= 0.0:
                value = float(self._raw(np.array([b]))[0][0])
            else:
                value = float(self._raw(np.array([a]))[0][0])
            self._holds.append((a, b, value))
        self._shift = 0.0
        if wrap:
            n = int(min(20000, max(64, math.ceil(self.T / 0.01)))) + 1
            self._grid = np.linspace(0.0, self.T, n)
            g = np.unwrap(self._held(self._grid)[0])
            self._shift = TWO_PI * round((prev_value - g[0]) / TWO_PI)
            self._grid_values = g + self._shift

    def _low_intervals(self, q: np.ndarray, thr2: float) -> list[tuple[float, float]]:
        """Intervals of [0, T] where the polynomial ``q`` (lowest first) is below ``thr2``."""
        T = self.T
        c = np.trim_zeros(np.asarray(q, dtype=float).copy(), "b")
        if c.size == 0:
            return [(0.0, T)]
        c[0] -= thr2
        pts = [0.0, T]
        if c.size > 1:
            scale = np.max(np.abs(c))
            r = np.roots(c[::-1] / scale)
            r = r[np.abs(r.imag) <= 1e-9 * (1.0 + np.abs(r.real))].real
            pts.extend(float(x) for x in r if 0.0 < x < T)
        pts = sorted(pts)
        out: list[tuple[float, float]] = []
        for a, b in zip(pts[:-1], pts[1:]):
            if b - a <= 0.0:
                continue
            if _polyval(c, np.array(0.5 * (a + b))) < 0.0:
                if out and out[-1][1] >= a:
                    out[-1] = (out[-1][0], b)
                else:
                    out.append((a, b))
        return out

    def _raw(self, tau: np.ndarray):
        u = [_polyval(c, tau[..., None]) for c in self._u]  # each (..., 3)
        if self.axis == "heading":
            return _atan2_derivs((u[0][..., 0], u[1][..., 0], u[2][..., 0]), (u[0][..., 1], u[1][..., 1], u[2][..., 1]))
        # elevation: atan2(u_z, h), h = ||u_xy||
        xy0, xy1, xy2 = u[0][..., :2], u[1][..., :2], u[2][..., :2]
        h = np.sqrt(np.sum(xy0 * xy0, axis=-1))
        ok = h > 1e-9
        hs = np.where(ok, h, 1.0)
        h1 = np.where(ok, np.sum(xy0 * xy1, axis=-1) / hs, 0.0)
        h2 = np.where(ok, (np.sum(xy1 * xy1, axis=-1) + np.sum(xy0 * xy2, axis=-1)) / hs - h1 * h1 / hs, 0.0)
        return _atan2_derivs((h, h1, h2), (u[0][..., 2], u[1][..., 2], u[2][..., 2]))

    def _held(self, tau: np.ndarray):
        f, f1, f2 = (np.array(x, dtype=float) for x in self._raw(tau))
        for a, b, value in self._holds:
            m = (tau >= a) & (tau <= b)
            f[m], f1[m], f2[m] = value, 0.0, 0.0
        return f, f1, f2

    def eval_all(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tau = np.clip(np.asarray(t, dtype=float) - self.t0, 0.0, self.T)
        f, f1, f2 = self._held(tau)
        if self.wrap:
            guide = np.interp(tau, self._grid, self._grid_values)
            f = f + TWO_PI * np.round((guide - f) / TWO_PI)
        return f, f1, f2

    def eval(self, t: np.ndarray, derivative: int) -> np.ndarray:
        return self.eval_all(t)[derivative]


# --------------------------------------------------------------------------- the reference
@dataclass(frozen=True)
class CameraReference:
    """Heading and elevation references over the flight [rad], with derivatives up to 2.

    knots: (N+1,) leg boundaries [s] (the trajectory's validation times).  Outside
    ``[0, knots[-1]]`` the angles hold their end values and the derivatives are 0.
    """

    knots: np.ndarray
    heading_pieces: tuple
    elevation_pieces: tuple
    heading_modes: tuple[AngleMode, ...]
    elevation_modes: tuple[AngleMode, ...]

    @property
    def n_legs(self) -> int:
        return len(self.heading_pieces)

    @property
    def duration(self) -> float:
        return float(self.knots[-1])

    def leg_index(self, t) -> np.ndarray:
        """Index of the leg holding time ``t`` (a knot belongs to the leg it starts)."""
        t = np.asarray(t, dtype=float)
        return np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, self.n_legs - 1)

    def _eval_all(self, pieces, t) -> np.ndarray:
        """(3, ...) angle, rate and acceleration at times ``t``."""
        t = np.asarray(t, dtype=float)
        tc = np.clip(t, 0.0, self.duration).reshape(-1)
        legs = self.leg_index(tc)
        out = np.zeros((3, tc.size))
        if tc.size and legs[0] == legs[-1] and np.all(legs == legs[0]):
            out[:] = pieces[int(legs[0])].eval_all(tc)
        else:
            for i in np.unique(legs):
                m = legs == i
                out[:, m] = pieces[int(i)].eval_all(tc[m])
        outside = ((t < 0.0) | (t > self.duration)).reshape(-1)
        out[1:, outside] = 0.0
        return out.reshape((3,) + t.shape)

    def _eval(self, pieces, t, derivative: int):
        if derivative not in (0, 1, 2):
            raise ValueError(f"derivative must be 0, 1 or 2, got {derivative}")
        out = self._eval_all(pieces, t)[derivative]
        return out[()] if out.ndim == 0 else out

    def heading(self, t, derivative: int = 0):
        """Heading psi [rad] (from +x, counter-clockwise, unwrapped), or its rate [rad/s], [rad/s^2]."""
        return self._eval(self.heading_pieces, t, derivative)

    def elevation(self, t, derivative: int = 0):
        """Elevation theta [rad] above the horizontal, or its rate [rad/s], [rad/s^2]."""
        return self._eval(self.elevation_pieces, t, derivative)

    def heading_state(self, t) -> np.ndarray:
        """The MPC reference z = (psi, r, r_dot) of Eq. (3): shape (..., 3)."""
        return np.moveaxis(self._eval_all(self.heading_pieces, t), 0, -1)

    def elevation_state(self, t) -> np.ndarray:
        """(theta, theta', theta''): shape (..., 3)."""
        return np.moveaxis(self._eval_all(self.elevation_pieces, t), 0, -1)

    def leg_end_values(self, axis: str, derivative: int = 0) -> np.ndarray:
        """(N, 2): each leg's own value at its start and at its end (one-sided at the knots)."""
        pieces = {"heading": self.heading_pieces, "elevation": self.elevation_pieces}[axis]
        out = np.empty((self.n_legs, 2))
        for i, p in enumerate(pieces):
            out[i] = p.eval(np.array([self.knots[i], self.knots[i + 1]]), derivative)
        return out


def _behaviours(plan: FlightPlan, axis: str) -> list[AngleBehaviour]:
    smooth = AngleBehaviour(AngleMode.SMOOTH)
    return [getattr(w, axis) or smooth for w in plan.waypoints[1:]]


def _build_axis(plan: FlightPlan, traj: PiecewisePolynomial, axis: str) -> list:
    wrap = axis == "heading"
    knots = traj.knots
    n = plan.n_legs
    bs = _behaviours(plan, axis)
    pieces: list = [None] * n
    prev_val = plan.initial_heading if wrap else plan.initial_elevation
    prev_rate = 0.0
    prev_acc = 0.0
    quintic = plan.smooth_order == 5

    def piece(i: int, prev: float):
        b = bs[i]
        t0, T = float(knots[i]), float(traj.durations[i])
        if b.mode is AngleMode.CONSTANT:
            v = _near(b.value, prev) if wrap else b.value
            return _Poly(t0, np.array([v, 0.0, 0.0, 0.0]))
        if b.mode is AngleMode.RAMP:
            if b.start is None:
                a0 = prev
                a1 = a0 + _wrap_pi(b.end - a0) if wrap else b.end
            else:
                a0 = _near(b.start, prev) if wrap else b.start
                a1 = a0 + (b.end - b.start)
            return _Poly(t0, np.array([a0, (a1 - a0) / T, 0.0, 0.0]))
        if b.mode in (AngleMode.TANGENT, AngleMode.POI):
            return _Direction(traj.coefficients[i], t0, T, b.mode, axis, b.poi_position, prev, wrap)
        raise AssertionError(b.mode)

    i = 0
    while i < n:
        b = bs[i]
        if b.mode is not AngleMode.SMOOTH:
            pieces[i] = piece(i, prev_val)
            prev_val, prev_rate, prev_acc = (float(pieces[i].eval(np.array(knots[i + 1]), d)) for d in (0, 1, 2))
            i += 1
            continue
        j = i  # the chain of smooth legs i..j
        while bs[j].end is None and j + 1 < n and bs[j + 1].mode is AngleMode.SMOOTH:
            j += 1
        ta, tb = float(knots[i]), float(knots[j + 1])
        nxt = None
        q1 = 0.0
        if bs[j].end is not None:
            a1 = prev_val + _wrap_pi(bs[j].end - prev_val) if wrap else bs[j].end
            r1 = 0.0
        elif j + 1 < n:
            nxt = piece(j + 1, prev_val)
            a1, r1, q1 = (float(nxt.eval(np.array(tb), d)) for d in (0, 1, 2))
        else:
            a1, r1 = prev_val + 0.5 * prev_rate * (tb - ta), 0.0
        if quintic:
            smooth = _hermite_quintic(ta, prev_val, prev_rate, prev_acc, a1, r1, q1, tb - ta)
        else:
            smooth = _hermite_cubic(ta, prev_val, prev_rate, a1, r1, tb - ta)
            q1 = float(smooth.eval(np.array(tb), 2))
        for k in range(i, j + 1):
            pieces[k] = smooth
        prev_val, prev_rate, prev_acc = a1, r1, q1
        i = j + 1
        if nxt is not None:
            pieces[i] = nxt
            prev_val, prev_rate, prev_acc = (float(nxt.eval(np.array(knots[i + 1]), d)) for d in (0, 1, 2))
            i += 1
    return pieces


def camera_reference(plan: FlightPlan, trajectory: PiecewisePolynomial) -> CameraReference:
    """Build the heading and elevation references of ``plan`` along ``trajectory`` (Sec. II).

    ``trajectory`` segment i is leg i (W_i -> W_{i+1}); its knots are the validation times.
    """
    if trajectory.n_segments != plan.n_legs:
        raise PlanError(
            f"the trajectory has {trajectory.n_segments} segments but the plan has {plan.n_legs} legs"
        )
    knots = np.array(trajectory.knots, dtype=float)
    knots.setflags(write=False)
    return CameraReference(
        knots=knots,
        heading_pieces=tuple(_build_axis(plan, trajectory, "heading")),
        elevation_pieces=tuple(_build_axis(plan, trajectory, "elevation")),
        heading_modes=tuple(b.mode for b in _behaviours(plan, "heading")),
        elevation_modes=tuple(b.mode for b in _behaviours(plan, "elevation")),
    )


#: most samples of a tangent or POI leg's rate in :func:`max_rates` (a leg of 200 s at 100 Hz)
MAX_RATE_SAMPLES = 20_001


def max_rates(ref: CameraReference, rate_hz: float = 100.0, per_axis: bool = False) -> np.ndarray:
    """Largest camera rate on each leg [rad/s]: (N,) ``max(|psi'|, |theta'|)``, or (N, 2) per axis.

    Exact on constant, ramp and smooth legs (ends and the vertex of the cubic's rate); sampled
    at ``rate_hz`` (at least 64 samples and both ends, at most ``MAX_RATE_SAMPLES`` a leg, so
    that nothing is allocated by the plan's duration) on tangent and POI legs.
    """
    if not rate_hz > 0:
        raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
    out = np.zeros((ref.n_legs, 2))
    for i in range(ref.n_legs):
        t0, t1 = float(ref.knots[i]), float(ref.knots[i + 1])
        n = min(max(64.0, math.ceil((t1 - t0) * rate_hz) + 1.0), MAX_RATE_SAMPLES)
        ts = None
        for a, pieces in enumerate((ref.heading_pieces, ref.elevation_pieces)):
            p = pieces[i]
            if isinstance(p, _Poly):
                out[i, a] = p.max_abs_rate(t0, t1)
            else:
                ts = np.linspace(t0, t1, int(n)) if ts is None else ts
                out[i, a] = float(np.max(np.abs(p.eval(ts, 1))))
    return out if per_axis else out.max(axis=1)


# --------------------------------------------------------------------------- straight-line bound
def _angles(vec: np.ndarray) -> tuple[float, float]:
    return math.atan2(vec[1], vec[0]), math.atan2(vec[2], math.hypot(vec[0], vec[1]))


def leg_min_durations(plan: FlightPlan) -> np.ndarray:
    """Camera-rate lower bound on each leg's time of flight [s], shape (N,) (Sec. III-B).

    Computed on the straight-line geometry, before any trajectory exists: each axis'
    excursion on the leg divided by ``limits.camera_rate_max`` (per-axis rate, module
    docstring), the larger axis deciding. constant: 0; ramp: ``|end - start|``; smooth:
    ``1.5 |end - start|`` (a cubic's peak rate is 1.5 times its mean), a chain of smooth legs
    sharing its excursion in proportion to the legs' lengths; tangent and POI: the direction
    change between the leg's end points, where the tangent at an intermediate waypoint that is
    not a stop is the bisector of its two legs (the trajectory rounds the corner, half on each
    leg) and at a stop or the ends the leg's own direction; POI directions from the waypoints.
    The paper's panorama: 120 deg at 5 deg/s gives 24 s.
    """
    P = plan.positions
    wps = plan.waypoints
    n = plan.n_legs
    u = P[1:] - P[:-1]
    u = u / np.linalg.norm(u, axis=1)[:, None]
    lengths = np.linalg.norm(P[1:] - P[:-1], axis=1)

    def tangent_at(k: int, leg: int) -> np.ndarray:
        """Tangent direction at waypoint k seen from leg ``leg`` (0-based)."""
        if 0 < k < n and wps[k].type is not WaypointType.STOP:
            b = u[k - 1] + u[k]
            if np.linalg.norm(b) > 1e-9:
                return b
        return u[leg]

    exc = np.zeros((n, 2))
    for a, axis in enumerate(("heading", "elevation")):
        wrap = axis == "heading"
        bs = _behaviours(plan, axis)
        prev = plan.initial_heading if wrap else plan.initial_elevation

        def ends(i: int, prev: float) -> tuple[float, float]:
            b = bs[i]
            if b.mode is AngleMode.CONSTANT:
                v = _near(b.value, prev) if wrap else b.value
                return v, v
            if b.mode is AngleMode.RAMP:
                if b.start is None:
                    return prev, (prev + _wrap_pi(b.end - prev) if wrap else b.end)
                a0 = _near(b.start, prev) if wrap else b.start
                return a0, a0 + (b.end - b.start)
            if b.mode is AngleMode.TANGENT:
                d0, d1 = tangent_at(i, i), tangent_at(i + 1, i)
            else:
                d0, d1 = b.poi_position - P[i], b.poi_position - P[i + 1]
            s, e = _angles(d0)[a], _angles(d1)[a]
            if wrap:
                s = _near(s, prev)
                e = s + _wrap_pi(e - s)
            return s, e

        i = 0
        while i < n:
            if bs[i].mode is not AngleMode.SMOOTH:
                s, e = ends(i, prev)
                exc[i, a] = abs(e - s)
                prev = e
                i += 1
                continue
            j = i
            while bs[j].end is None and j + 1 < n and bs[j + 1].mode is AngleMode.SMOOTH:
                j += 1
            if bs[j].end is not None:
                target = prev + _wrap_pi(bs[j].end - prev) if wrap else bs[j].end
            elif j + 1 < n:
                target = ends(j + 1, prev)[0]
            else:
                target = prev
            share = lengths[i : j + 1] / lengths[i : j + 1].sum()
            factor = SMOOTH_PEAK_FACTOR_QUINTIC if plan.smooth_order == 5 else SMOOTH_PEAK_FACTOR
            exc[i : j + 1, a] = factor * abs(target - prev) * share
            prev = target
            i = j + 1
    return exc.max(axis=1) / plan.limits.camera_rate_max
