"""Tangent and POI camera angles on one trajectory segment (Sec. II), blended where the direction
is undefined (:class:`DirectionPiece`), with the exact largest rate of the angle: the roots of
its rate's derivative numerator (:func:`rate_critical_points`). Angles [rad], times [s].
"""
from __future__ import annotations

import math

import numpy as np

from longtake.angles import wrap_angle  # the one angle wrapping

from ..flight_plan import AngleMode
from ..polynomial import poly_derivative, polyval
from ..polynomial_maxima import bernstein_matrix
from .pieces import TWO_PI, AnglePoly, hermite_quintic, near, ptrim

__all__ = ["BLEND_DISTANCE", "BLEND_SPEED", "BLEND_STEEP", "DirectionPiece", "rate_critical_points"]

#: below this speed [m/s] (horizontal for the heading) the tangent direction is blended
BLEND_SPEED = 0.05
#: the tangent heading is also blended where the horizontal speed is below this fraction of the
#: speed (a climb or descent steeper than about 76 deg), where the azimuth of a small drift spins
BLEND_STEEP = 0.25
#: below this distance [m] to the POI (horizontal for the heading) the POI direction is blended
BLEND_DISTANCE = 0.05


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




def _pmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``numpy.polynomial.polynomial.polymul`` of float arrays, value for value, without its checks."""
    return ptrim(np.convolve(ptrim(a), ptrim(b)))


def _padd(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``polyadd`` (``polysub`` with ``-b``: x - y is x + (-y) in floating point), value for value."""
    a, b = ptrim(a), ptrim(b)
    if a.size < b.size:
        a, b = b, a
    out = a.copy()
    out[: b.size] += b
    return ptrim(out)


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


def rate_critical_points(u0: np.ndarray, axis: str, T: float) -> np.ndarray:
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
    W = ptrim(np.asarray(W, dtype=float))  # an all-zero W: [0], no roots below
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


class DirectionPiece:
    """Tangent or POI angle on one trajectory segment, blended where the direction is undefined.

    Where the speed (the horizontal speed for the heading, which is also blended on flights
    steeper than ``BLEND_STEEP``) or the POI distance is below its threshold, the direction's
    angle is replaced by a quintic in time (``AnglePoly``) that joins the angle, rate and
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
    ) -> None:
        self.t0, self.T, self.kind, self.axis, self.wrap = float(t0), float(T), kind, axis, wrap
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
        self._bridges: list[tuple[float, float, AnglePoly]] = []  # (a, b, quintic) in local time
        for a, b in self._low:
            if a <= 0.0 and b >= self.T:
                st = (pv, 0.0, 0.0) if from_rest else (pv, pr, pa)
                en = (st[0] + 0.5 * st[1] * (b - a), 0.0, 0.0)
            elif a <= 0.0:
                en = self._raw_state(b)
                if wrap:
                    en = (near(en[0], pv), en[1], en[2])
                st = (en[0] - 0.5 * en[1] * b, 0.0, 0.0) if from_rest else (pv, pr, pa)
            elif b >= self.T:
                st = self._raw_state(a)
                en = (st[0] + 0.5 * st[1] * (b - a), 0.0, 0.0)
            else:
                st, en = self._raw_state(a), self._raw_state(b)
                if wrap:
                    en = (st[0] + wrap_angle(en[0] - st[0]), en[1], en[2])
            self._bridges.append((a, b, hermite_quintic(a, *st, *en, b - a)))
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
        c = ptrim(np.asarray(q, dtype=float)).copy()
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
            if polyval(c, np.array(0.5 * (a + b))) < 0.0:
                if out and out[-1][1] >= a:
                    out[-1] = (out[-1][0], b)
                else:
                    out.append((a, b))
        return out

    def _raw(self, tau: np.ndarray):
        U = polyval(self._U, tau[..., None, None])  # (..., 3, 3)
        u = [U[..., 0, :], U[..., 1, :], U[..., 2, :]]  # each (..., 3)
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

    def _held_angle(self, tau: np.ndarray) -> np.ndarray:
        """The first output of :meth:`_held` alone (the same values; no rates)."""
        u0 = polyval(self._u[0], tau[..., None])
        if self.axis == "heading":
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
        every critical point of the rate (:func:`rate_critical_points`), plus 24 points per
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
        crit = rate_critical_points(self._u[0], self.axis, self.T)
        cands = [crit]
        for a, b in free:
            cands.append(np.linspace(a, b, 24))
        tau = np.concatenate(cands)
        inside = np.zeros(tau.shape, dtype=bool)
        for a, b in free:
            inside |= (tau >= a) & (tau <= b)
        tau = tau[inside]
        if tau.size:
            best = max(best, float(np.max(np.abs(self._raw(tau)[1]))))
        return best

