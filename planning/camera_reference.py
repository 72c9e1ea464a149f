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

from .composition import elevation_terms, heading_terms
from .flight_plan import AngleBehaviour, AngleMode, FlightPlan, PlanError, WaypointType
from .polynomial import PiecewisePolynomial, extremum_candidates, poly_derivative, quintic_hermite_matrix
from .polynomial import polyval as _polyval  # the one Horner evaluation
from .polynomial_maxima import bernstein_matrix

__all__ = [
    "BLEND_SPEED",
    "BLEND_STEEP",
    "BLEND_DISTANCE",
    "CameraReference",
    "camera_reference",
    "window_reference",
    "reference_state",
    "camera_rate",
    "SMOOTH_PEAK_FACTOR",
    "SMOOTH_PEAK_FACTOR_QUINTIC",
]

#: below this speed [m/s] (horizontal for the heading) the tangent direction is blended
BLEND_SPEED = 0.05
#: the tangent heading is also blended where the horizontal speed is below this fraction of the
#: speed (a climb or descent steeper than about 76 deg), where the azimuth of a small drift spins
BLEND_STEEP = 0.25
#: below this distance [m] to the POI (horizontal for the heading) the POI direction is blended
BLEND_DISTANCE = 0.05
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
        object.__setattr__(self, "_derivs", np.stack([poly_derivative(self.coeffs, k) for k in (0, 1, 2)]))

    def eval(self, t: np.ndarray, derivative: int) -> np.ndarray:
        return _polyval(self._derivs[derivative], np.asarray(t) - self.origin)

    def eval_all(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        v = _polyval(self._derivs, (np.asarray(t) - self.origin)[..., None])  # the three at once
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
    c = _ptrim(np.asarray(coeffs, dtype=float))
    if c.size == 0 or (c.size == 1 and c[0] == 0):
        return 0.0, 0.0
    vals = _polyval(c, np.asarray(extremum_candidates(c, duration)))
    return float(np.max(vals)), float(np.min(vals))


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


def _ptrim(c: np.ndarray) -> np.ndarray:
    """``c`` without its trailing zero coefficients (at least one kept), as numpy.polynomial trims."""
    if c.size == 0 or c[-1] != 0:
        return c
    nz = np.flatnonzero(c)
    return c[: nz[-1] + 1] if nz.size else c[:1]


def _pmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``numpy.polynomial.polynomial.polymul`` of float arrays, value for value, without its checks."""
    return _ptrim(np.convolve(_ptrim(a), _ptrim(b)))


def _padd(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``polyadd`` (``polysub`` with ``-b``: x - y is x + (-y) in floating point), value for value."""
    a, b = _ptrim(a), _ptrim(b)
    if a.size < b.size:
        a, b = b, a
    out = a.copy()
    out[: b.size] += b
    return _ptrim(out)


def _pder(c: np.ndarray) -> np.ndarray:
    """``polyder`` (a constant's derivative: [0])."""
    return c[1:] * np.arange(1, c.size) if c.size > 1 else np.zeros(1)


def _newton_polish(w_high: list, dw_high: list, x: float, steps: int = 4) -> float:
    """``steps`` Newton steps on the polynomial of coefficients ``w_high`` (highest first; its
    derivative's ``dw_high``) from ``x``, a step skipped where the derivative is below 1e-300."""
    for _ in range(steps):
        den = dw_high[0] + x * 0
        for c in dw_high[1:]:
            den = c + den * x
        if abs(den) > 1e-300:
            w = w_high[0] + x * 0
            for c in w_high[1:]:
                w = c + w * x
            x = x - w / den
    return x


def _rate_critical_points(u0: np.ndarray, axis: str, T: float) -> np.ndarray:
    """Local times in [0, T] where the rate of the direction angle of ``u0(tau)`` (3, K) can
    have an extremum: the real parts of the roots of the rate's derivative numerator (and of
    its nearly real roots: every candidate is a real point, evaluated exactly by the caller).

    heading psi = atan2(u_y, u_x): psi' = N / D with N = u_x u_y' - u_y u_x', D = u_x^2 + u_y^2,
    critical where N' D - N D' = 0. elevation theta = atan2(u_z, ||u_xy||): with H = ||u_xy||^2,
    F = ||u||^2, G = u_xy . u_xy' and M = u_z' H - u_z G, theta' = M / (F sqrt(H)) and
    (theta'^2)' is proportional to M (2 M' F H - M (2 F' H + F H')): the second factor's roots.
    Computed in the scaled time sigma = tau / T, whose power basis stays well conditioned.
    """
    sc = T ** np.arange(u0.shape[1])
    x0, y0, z0 = (np.asarray(u0[k], dtype=float) * sc for k in range(3))
    x1, y1, z1 = (_pder(c) for c in (x0, y0, z0))
    if axis == "heading":
        N = _padd(_pmul(x0, y1), -_pmul(y0, x1))
        Dn = _padd(_pmul(x0, x0), _pmul(y0, y0))
        W = _padd(_pmul(_pder(N), Dn), -_pmul(N, _pder(Dn)))
    else:
        H = _padd(_pmul(x0, x0), _pmul(y0, y0))
        F = _padd(H, _pmul(z0, z0))
        G = _padd(_pmul(x0, x1), _pmul(y0, y1))
        M = _padd(_pmul(z1, H), -_pmul(z0, G))
        W = _padd(2.0 * _pmul(_pmul(_pder(M), F), H),
                  -_pmul(M, _padd(2.0 * _pmul(_pder(F), H), _pmul(F, _pder(H)))))
    W = _ptrim(np.asarray(W, dtype=float))  # an all-zero W: [0], no roots below
    if W.size < 2:
        return np.zeros(0)
    # W's Bernstein coefficients on [0, 1] all of one sign (beyond their rounding): W has no root
    # there, the rate is monotone between the blends (the elevation's only other critical
    # points, theta' = 0, are minima of |theta'|), and its maximum is at an interval's end,
    # which the caller evaluates anyway; the roots would only add lower candidates
    B = bernstein_matrix(W.size) @ W
    margin = 1e-9 * float(np.sum(np.abs(W)))
    if np.all(B > margin) or np.all(B < -margin):
        return np.zeros(0)
    scale = np.max(np.abs(W))
    if not scale > 0:
        return np.zeros(0)
    W = W / scale
    # drop leading coefficients that vanish against the others (a degree drop)
    while W.size > 2 and abs(W[-1]) < 1e-13:
        W = W[:-1]
    r = np.roots(W[::-1])
    r = r[np.abs(r.imag) <= 0.05 * (1.0 + np.abs(r.real))].real
    r = r[(r > -0.01) & (r < 1.01)]
    # the eigenvalues of a degree-14 (heading) or -26 (elevation) companion matrix can be off by
    # 1e-4 in sigma (measured: a rate maximum missed by 6.7e-6 of itself on an AMD EPYC's LAPACK),
    # so each root is polished by Newton steps on W; both points stay candidates (each is a
    # real point, evaluated exactly by the caller: a bad step can only add a lower candidate)
    # (Horner's steps of numpy's polyval in Python floats: the same IEEE operations, so the same
    # values, without an array operation per coefficient for the few roots there are)
    x = [_newton_polish(W[::-1].tolist(), _pder(W)[::-1].tolist(), xi) for xi in r.tolist()]
    x = np.array(x, dtype=float)
    r = np.concatenate([r, x[np.isfinite(x)]])
    r = r[(r > 0.0) & (r < 1.0)]
    return r * T


class _Direction:
    """Tangent or POI angle on one trajectory segment, blended where the direction is undefined.

    Where the speed (the horizontal speed for the heading, which is also blended on flights
    steeper than ``BLEND_STEEP``) or the POI distance is below its threshold, the direction's
    angle is replaced by a quintic in time (``_Poly``) that joins the angle, rate and
    acceleration on both sides: the reference stays C2 and its rate there is the quintic's.
    A slow stretch at the leg's start starts from the previous leg's end state ``prev``, or
    (``from_rest``: the leg starts at a stop, where the drone departs in a definite direction,
    or after a smooth transition, which itself aims at this leg's start) from rest at an eased
    value ``start = b_angle - b_rate * b / 2``; one at the leg's end eases to rest
    (``end = a + rate * tau / 2``); a leg slow throughout eases from ``prev`` to rest.
    """

    def __init__(
        self,
        coeffs: np.ndarray,
        t0: float,
        T: float,
        kind: AngleMode,
        axis: str,
        poi: np.ndarray | None,
        prev: tuple[float, float, float],
        wrap: bool,
        from_rest: bool = False,
        frame: tuple[float, float] | None = None,
    ) -> None:
        self.t0, self.T, self.kind, self.axis, self.wrap = float(t0), float(T), kind, axis, wrap
        # composed framing (planning/composition.py): the POI at an image point, not the centre
        self.frame = None if frame is None or kind is not AngleMode.POI else (float(frame[0]), float(frame[1]))
        # u(tau) and its derivatives, each (3, K) lowest first
        if kind is AngleMode.TANGENT:
            u = [poly_derivative(coeffs, k) for k in (1, 2, 3)]
            thr = BLEND_SPEED
        else:
            u0 = -np.asarray(coeffs, dtype=float).copy()
            u0[:, 0] += poi
            u = [u0, poly_derivative(u0, 1), poly_derivative(u0, 2)]
            thr = BLEND_DISTANCE
        self._u = u
        self._U = np.stack(u)  # (3 derivatives, 3 axes, K): evaluated at once
        sq = [np.convolve(u[0][a], u[0][a]) for a in range(3)]
        if axis == "heading":
            q = sq[0] + sq[1]
            if kind is AngleMode.TANGENT:  # also blend where the flight is steeper than BLEND_STEEP
                q = (1.0 - BLEND_STEEP**2) * q - BLEND_STEEP**2 * sq[2]
        else:
            q = sq[0] + sq[1] + sq[2]
        self._low = self._low_intervals(q, thr * thr)
        pv, pr, pa = (float(x) for x in prev)
        self._bridges: list[tuple[float, float, _Poly]] = []  # (a, b, quintic) in local time
        for a, b in self._low:
            if a <= 0.0 and b >= self.T:
                st = (pv, 0.0, 0.0) if from_rest else (pv, pr, pa)
                en = (st[0] + 0.5 * st[1] * (b - a), 0.0, 0.0)
            elif a <= 0.0:
                en = self._raw_state(b)
                if wrap:
                    en = (_near(en[0], pv), en[1], en[2])
                st = (en[0] - 0.5 * en[1] * b, 0.0, 0.0) if from_rest else (pv, pr, pa)
            elif b >= self.T:
                st = self._raw_state(a)
                en = (st[0] + 0.5 * st[1] * (b - a), 0.0, 0.0)
            else:
                st, en = self._raw_state(a), self._raw_state(b)
                if wrap:
                    en = (st[0] + _wrap_pi(en[0] - st[0]), en[1], en[2])
            self._bridges.append((a, b, _hermite_quintic(a, *st, *en, b - a)))
        self._shift = 0.0
        self._grid = None
        self._prev_value = pv

    def _unwrap_grid(self) -> None:
        """The unwrapped angle on a fine grid (built on first evaluation: rates need none)."""
        n = int(min(20000, max(64, math.ceil(self.T / 0.01)))) + 1
        self._grid = np.linspace(0.0, self.T, n)
        g = np.unwrap(self._held_angle(self._grid))
        self._shift = TWO_PI * round((self._prev_value - g[0]) / TWO_PI)
        self._grid_values = g + self._shift

    def _raw_state(self, tau: float) -> tuple[float, float, float]:
        f, f1, f2 = self._raw(np.array([tau]))
        return float(f[0]), float(f1[0]), float(f2[0])

    def _low_intervals(self, q: np.ndarray, thr2: float) -> list[tuple[float, float]]:
        """Intervals of [0, T] where the polynomial ``q`` (lowest first) is below ``thr2``."""
        T = self.T
        c = _ptrim(np.asarray(q, dtype=float)).copy()
        if not np.any(c):
            return [(0.0, T)]
        c[0] -= thr2
        pts = [0.0, T]
        if c.size > 1:
            cs = c * T ** np.arange(c.size)  # scaled time: roots in (0, 1)
            if np.min(bernstein_matrix(c.size) @ cs) > 1e-9 * float(np.sum(np.abs(cs))):
                return []  # above the threshold throughout (its Bernstein coefficients): no slow stretch
            scale = np.max(np.abs(cs))
            r = np.roots(cs[::-1] / scale)
            r = r[np.abs(r.imag) <= 1e-9 * (1.0 + np.abs(r.real))].real
            pts.extend(float(x) * T for x in r if 0.0 < x < 1.0)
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
        U = _polyval(self._U, tau[..., None, None])  # (..., 3, 3)
        u = [U[..., 0, :], U[..., 1, :], U[..., 2, :]]  # each (..., 3)
        if self.axis == "heading":
            out = _atan2_derivs((u[0][..., 0], u[1][..., 0], u[2][..., 0]), (u[0][..., 1], u[1][..., 1], u[2][..., 1]))
            if self.frame is None:
                return out
            al, al1, al2 = self._elevation(u)          # psi = beta + g(alpha), by the chain rule
            g, g1, g2 = heading_terms(al, *self.frame)
            return out[0] + g, out[1] + g1 * al1, out[2] + g2 * al1 * al1 + g1 * al2
        al, al1, al2 = self._elevation(u)
        if self.frame is None:
            return al, al1, al2
        h, h1, h2 = elevation_terms(al, *self.frame)     # theta = h(alpha)
        return h, h1 * al1, h2 * al1 * al1 + h1 * al2

    @staticmethod
    def _elevation(u):
        """The direction's elevation and its two derivatives from u and its derivatives."""
        # elevation: atan2(u_z, h), h = ||u_xy||
        xy0, xy1, xy2 = u[0][..., :2], u[1][..., :2], u[2][..., :2]
        h = np.sqrt(np.sum(xy0 * xy0, axis=-1))
        ok = h > 1e-9
        hs = np.where(ok, h, 1.0)
        h1 = np.where(ok, np.sum(xy0 * xy1, axis=-1) / hs, 0.0)
        h2 = np.where(ok, (np.sum(xy1 * xy1, axis=-1) + np.sum(xy0 * xy2, axis=-1)) / hs - h1 * h1 / hs, 0.0)
        return _atan2_derivs((h, h1, h2), (u[0][..., 2], u[1][..., 2], u[2][..., 2]))

    def _held_angle(self, tau: np.ndarray) -> np.ndarray:
        """The first output of :meth:`_held` alone (the same values; no rates)."""
        u0 = _polyval(self._u[0], tau[..., None])
        if self.axis == "heading" and self.frame is None:
            f = np.array(np.arctan2(u0[..., 1], u0[..., 0]), dtype=float)
        else:
            f = np.array(self._raw(tau)[0], dtype=float)
        for a, b, bridge in self._bridges:
            m = (tau >= a) & (tau <= b)
            if np.any(m):
                f[m] = bridge.eval(tau[m], 0)
        return f

    def _held(self, tau: np.ndarray):
        f, f1, f2 = (np.array(x, dtype=float) for x in self._raw(tau))
        for a, b, bridge in self._bridges:
            m = (tau >= a) & (tau <= b)
            if np.any(m):
                f[m], f1[m], f2[m] = bridge.eval_all(tau[m])
        return f, f1, f2

    def eval_all(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        tau = np.clip(np.asarray(t, dtype=float) - self.t0, 0.0, self.T)
        f, f1, f2 = self._held(tau)
        if self.wrap:
            if self._grid is None:
                self._unwrap_grid()
            guide = np.interp(tau, self._grid, self._grid_values)
            f = f + TWO_PI * np.round((guide - f) / TWO_PI)
        return f, f1, f2

    def eval(self, t: np.ndarray, derivative: int) -> np.ndarray:
        return self.eval_all(t)[derivative]

    def max_abs_rate(self, t0: float, t1: float) -> float:
        """Exact max of |angle'| on the leg (``t0``, ``t1``: its knots, the whole segment).

        Blends: their quintics' exact maxima. Elsewhere: the rate at the interval ends and at
        every critical point of the rate (:func:`_rate_critical_points`), plus 24 points per
        interval as a guard against a root lost to rounding (every candidate a real point,
        evaluated exactly: the result is never above the true maximum, and equals it up to the
        roots' rounding).
        """
        best = 0.0
        for a, b, bridge in self._bridges:
            best = max(best, bridge.max_abs_rate(a, b))
        free, x = [], 0.0
        for a, b in self._low:
            if a > x:
                free.append((x, a))
            x = max(x, b)
        if x < self.T:
            free.append((x, self.T))
        if not free:
            return best
        if self.frame is None:
            cands = [_rate_critical_points(self._u[0], self.axis, self.T)]
            per = 24
        else:  # composed framing: the rate is no longer a ratio of polynomials; sampled every 5 ms
            cands, per = [], None
        for a, b in free:
            cands.append(np.linspace(a, b, per or max(24, int(math.ceil((b - a) / 0.005)) + 1)))
        tau = np.concatenate(cands)
        inside = np.zeros(tau.shape, dtype=bool)
        for a, b in free:
            inside |= (tau >= a) & (tau <= b)
        tau = tau[inside]
        if tau.size:
            best = max(best, float(np.max(np.abs(self._raw(tau)[1]))))
        return best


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


def _build_axis(plan: FlightPlan, traj: PiecewisePolynomial, axis: str, first: int = 0,
                start: tuple[float, float, float] | None = None, lead_s: float = 0.0) -> list:
    """The pieces of one axis on plan legs ``first .. first + S - 1`` (trajectory segment k is
    leg first + k). start: (angle, rate, acceleration) at the first knot (None: the plan's
    initial angle at rest). A smooth chain that would continue past the last segment ends
    there as a plan's last leg does (eases to rest).

    lead_s: the legs before ``first`` that share a smooth transition with it, collapsed into one
    leading segment of this duration (a smooth transition depends on its legs' durations only):
    ``traj``'s first segment is that lead (its coefficients unused), ``start`` the state at its
    start; the lead's piece comes first in the result.
    """
    wrap = axis == "heading"
    knots = traj.knots
    n = traj.n_segments
    bs = _behaviours(plan, axis)[first : first + n - (1 if lead_s else 0)]
    if lead_s:
        bs = [AngleBehaviour(AngleMode.SMOOTH)] + bs
        first -= 1  # the lead stands for leg first - 1 (a smooth leg: never a stop's tangent)
    pieces: list = [None] * n
    if start is None:
        prev_val, prev_rate, prev_acc = (plan.initial_heading if wrap else plan.initial_elevation), 0.0, 0.0
    else:
        prev_val, prev_rate, prev_acc = (float(x) for x in start)
    quintic = plan.smooth_order == 5

    def piece(i: int, prev: tuple[float, float, float], from_rest: bool = False):
        b = bs[i]
        t0, T = float(knots[i]), float(traj.durations[i])
        if b.mode is AngleMode.CONSTANT:
            v = _near(b.value, prev[0]) if wrap else b.value
            return _Poly(t0, np.array([v, 0.0, 0.0, 0.0]))
        if b.mode is AngleMode.RAMP:
            if b.start is None:
                a0 = prev[0]
                a1 = a0 + _wrap_pi(b.end - a0) if wrap else b.end
            else:
                a0 = _near(b.start, prev[0]) if wrap else b.start
                a1 = a0 + (b.end - b.start)
            return _Poly(t0, np.array([a0, (a1 - a0) / T, 0.0, 0.0]))
        if b.mode in (AngleMode.TANGENT, AngleMode.POI):
            # a leg from a stop starts at rest: its direction starts where the drone departs (a
            # step from the previous leg's end, if any, is the plan's: camera_rate.camera_steps)
            at_stop = first + i == 0 or plan.waypoints[first + i].type is WaypointType.STOP
            return _Direction(traj.coefficients[i], t0, T, b.mode, axis, b.poi_position, prev, wrap,
                              from_rest or at_stop, frame=getattr(b, "frame", None))
        raise AssertionError(b.mode)

    def end_state(pc, t: float) -> tuple[float, float, float]:
        f, f1, f2 = pc.eval_all(np.array([t]))
        return float(f[0]), float(f1[0]), float(f2[0])

    i = 0
    while i < n:
        b = bs[i]
        if b.mode is not AngleMode.SMOOTH:
            pieces[i] = piece(i, (prev_val, prev_rate, prev_acc))
            prev_val, prev_rate, prev_acc = end_state(pieces[i], float(knots[i + 1]))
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
            nxt = piece(j + 1, (prev_val, 0.0, 0.0), from_rest=True)
            a1, r1, q1 = end_state(nxt, tb)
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
            prev_val, prev_rate, prev_acc = end_state(nxt, float(knots[i + 1]))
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
    return window_reference(plan, trajectory, 0, None)


def window_reference(plan: FlightPlan, trajectory: PiecewisePolynomial, first: int,
                     start: dict | None) -> CameraReference:
    """The references on a window of the plan (receding horizon): segment k is leg ``first + k``;
    ``start`` = {"heading": (angle, rate, acc), "elevation": (...)} is their state at the window's
    first knot (None: the plan's initial angles at rest, for ``first`` 0). Knots are the
    trajectory's (from 0). A smooth chain running past the window's end eases to rest there.
    """
    n = trajectory.n_segments
    if first < 0 or first + n > plan.n_legs or (first > 0 and start is None):
        raise PlanError(f"a window of {n} segments from leg {first + 1} does not fit the plan's {plan.n_legs} legs"
                        + (" (and needs a start state)" if first > 0 and start is None else ""))
    knots = np.array(trajectory.knots, dtype=float)
    knots.setflags(write=False)
    st = start or {}
    return CameraReference(
        knots=knots,
        heading_pieces=tuple(_build_axis(plan, trajectory, "heading", first, st.get("heading"))),
        elevation_pieces=tuple(_build_axis(plan, trajectory, "elevation", first, st.get("elevation"))),
        heading_modes=tuple(b.mode for b in _behaviours(plan, "heading")[first : first + n]),
        elevation_modes=tuple(b.mode for b in _behaviours(plan, "elevation")[first : first + n]),
    )


def reference_state(ref: CameraReference, t: float) -> dict:
    """{"heading": (angle, rate, acc), "elevation": (...)} at time ``t`` (one-sided at a knot: the
    leg that ends there), the ``start`` of a window planned from ``t``."""
    i = int(np.clip(np.searchsorted(ref.knots, t, side="left") - 1, 0, ref.n_legs - 1))
    out = {}
    for axis, pieces in (("heading", ref.heading_pieces), ("elevation", ref.elevation_pieces)):
        f = pieces[i].eval_all(np.array([t]))
        out[axis] = tuple(float(x[0]) for x in f)
    return out


def __getattr__(name: str):
    """``max_rates`` and ``leg_min_durations`` moved to :mod:`.camera_rate` (still found here)."""
    if name in ("max_rates", "leg_min_durations"):
        from . import camera_rate

        return getattr(camera_rate, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
