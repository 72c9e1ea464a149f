"""Peer trajectory generators, brought to the same bounds by uniform time scaling.

A peer's trajectory ``p(t)`` on ``[0, T]`` is slowed uniformly to ``p_k(t) = p(t / k)`` on
``[0, k T]``: its velocity scales by ``1/k``, its acceleration by ``1/k^2`` and its jerk by
``1/k^3``. The drag-aware acceleration of Sec. III-B, ``||a/k^2 + lambda (v/k - v_wind)||``,
does not scale by a single power, so the smallest admissible ``k`` is found by bracketing and
bisection on the exact (or densely sampled) peak ratios, not in closed form.

The bounds are the vehicle's (``Limits``): horizontal speed <= ``speed_max``, vertical speed
within ``[-descent_max, climb_max]``, ``||a + lambda (v - v_wind)|| <= acc_max`` and
``||j|| <= jerk_max``. They are checked exactly (polynomial roots, via ``PiecewisePolynomial``)
wherever the peer gives polynomials, which all three adapters below do, and by sampling
otherwise (``SampledTrajectory``, 1 kHz by default).

The adapters import their package only when called, so this module (and its test) work without
the optional ``bench`` extra installed. No peer code is copied here: each adapter calls the
peer's public API and converts its output to ``PiecewisePolynomial``.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from longtake.planning import Limits, PiecewisePolynomial

__all__ = [
    "Bounds",
    "SampledTrajectory",
    "time_scaled",
    "batched_poly_max",
    "peak_ratios",
    "worst_ratio",
    "minimal_time_scale",
    "scale_to_bounds",
    "ScaledPeer",
    "leg_times",
    "waypoint_miss",
    "minsnap_trajectories_peer",
    "rotorpy_peer",
    "toppra_peer",
    "ruckig_peer",
    "PEER_PACKAGES",
]

PEER_PACKAGES = ("minsnap_trajectories", "rotorpy", "toppra", "ruckig")


# --------------------------------------------------------------------------- bounds
@dataclass(frozen=True)
class Bounds:
    """The bounds every trajectory of the comparison must respect, SI units.

    speed_max: horizontal speed [m/s]; climb_max / descent_max: vertical speed up / down [m/s];
    acc_max: bound on ``||a + drag (v - wind)||`` [m/s^2]; drag: lambda [1/s];
    jerk_max: bound on ``||j||`` [m/s^3]; wind: mean wind [m/s], world frame.
    """

    speed_max: float
    climb_max: float
    descent_max: float
    acc_max: float
    drag: float
    jerk_max: float
    wind: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("speed_max", "climb_max", "descent_max", "acc_max", "jerk_max"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"Bounds.{name} must be > 0, got {v}")
        if not (math.isfinite(self.drag) and self.drag >= 0):
            raise ValueError(f"Bounds.drag must be >= 0, got {self.drag}")
        object.__setattr__(self, "wind", tuple(float(x) for x in np.asarray(self.wind, float).reshape(3)))

    @staticmethod
    def from_limits(limits: Limits, wind=(0.0, 0.0, 0.0)) -> "Bounds":
        return Bounds(limits.speed_max, limits.climb_max, limits.descent_max, limits.acc_max,
                      limits.drag, limits.jerk_max, tuple(np.asarray(wind, float).reshape(3)))


# ------------------------------------------------------------- scalable trajectories
class Scalable(Protocol):
    """A trajectory that can be slowed uniformly and checked against ``Bounds``."""

    @property
    def duration(self) -> float: ...

    def scaled(self, k: float) -> "Scalable": ...

    def peaks(self, bounds: Bounds) -> dict[str, float]: ...


def time_scaled(traj: PiecewisePolynomial, k: float) -> PiecewisePolynomial:
    """``p_k(t) = p(t / k)``: durations times ``k``, the ``n``-th power coefficient over ``k^n``."""
    if not (math.isfinite(k) and k > 0):
        raise ValueError(f"time scale must be finite and > 0, got {k}")
    n = np.arange(traj.coefficients.shape[-1])
    return PiecewisePolynomial(traj.durations * k, traj.coefficients / float(k) ** n)


def batched_poly_max(coeffs: np.ndarray, durations: np.ndarray) -> np.ndarray:
    """Exact maximum of each scalar polynomial ``coeffs[s]`` (lowest order first) on ``[0, durations[s]]``.

    Candidates are both ends and the real parts of all roots of the derivative (companion-matrix
    eigenvalues, batched over segments), clipped into the interval. Every candidate is a point
    of the interval, so its value never exceeds the true maximum, and the real roots are among
    the candidates, so the largest value is the maximum (to rounding). Vectorised: the same
    answer as ``PiecewisePolynomial.norm_maxima`` at a fraction of its cost for many segments.
    """
    c = np.asarray(coeffs, float)
    T = np.asarray(durations, float)
    S, D = c.shape
    cands = np.zeros((S, max(D, 2)))
    cands[:, 1] = T
    if D > 2:
        d = c[:, 1:] * np.arange(1, D)  # derivative, (S, D-1)
        scale = np.max(np.abs(d), axis=1, keepdims=True)
        d = d / np.where(scale > 0, scale, 1.0)
        big = np.abs(d) > 1e-13
        deg = np.where(big.any(axis=1), D - 2 - np.argmax(big[:, ::-1], axis=1), 0)  # effective degree
        for m in np.unique(deg[deg >= 1]):
            sel = deg == m
            comp = np.zeros((int(sel.sum()), m, m))
            comp[:, 0, :] = -d[sel, m - 1 :: -1] / d[sel, m, None]
            if m > 1:
                comp[:, np.arange(1, m), np.arange(m - 1)] = 1.0
            r = np.linalg.eigvals(comp).real
            cands[sel, 2 : 2 + m] = np.clip(r, 0.0, T[sel, None])
    val = np.zeros_like(cands)
    for k in range(D - 1, -1, -1):
        val = val * cands + c[:, k : k + 1]
    return val.max(axis=1)


def _square_norm(q: np.ndarray, axes=(0, 1, 2)) -> np.ndarray:
    """Coefficients (S, 2K-1) of ``sum_axes q[:, axis](t)^2`` for q (S, 3, K)."""
    S, _, K = q.shape
    out = np.zeros((S, 2 * K - 1))
    for ax in axes:
        for i in range(K):
            out[:, i : i + K] += q[:, ax, i : i + 1] * q[:, ax, :]
    return out


def _exact_peaks(traj: PiecewisePolynomial, bounds: Bounds) -> dict[str, float]:
    """Exact continuous-time peaks (polynomial roots) of the bounded quantities."""
    T = traj.durations
    v = traj.combination_coeffs({1: 1.0})
    ad = traj.combination_coeffs({2: 1.0, 1: bounds.drag}, -bounds.drag * np.asarray(bounds.wind))
    j = traj.combination_coeffs({3: 1.0})
    return {
        "speed_h": math.sqrt(max(batched_poly_max(_square_norm(v, (0, 1)), T).max(), 0.0)),
        "climb": max(float(batched_poly_max(v[:, 2], T).max()), 0.0),
        "descent": max(float(batched_poly_max(-v[:, 2], T).max()), 0.0),
        "acc": math.sqrt(max(batched_poly_max(_square_norm(ad), T).max(), 0.0)),
        "jerk": math.sqrt(max(batched_poly_max(_square_norm(j), T).max(), 0.0)),
    }


@dataclass(frozen=True)
class _Exact:
    traj: PiecewisePolynomial

    @property
    def duration(self) -> float:
        return self.traj.duration

    def scaled(self, k: float) -> "_Exact":
        return _Exact(time_scaled(self.traj, k))

    def peaks(self, bounds: Bounds) -> dict[str, float]:
        return _exact_peaks(self.traj, bounds)


@dataclass(frozen=True)
class SampledTrajectory:
    """Samples of velocity, acceleration and jerk (n, 3) at times ``t`` (n,) of a trajectory.

    Scaling is exact on the samples (``v/k``, ``a/k^2``, ``j/k^3`` at times ``k t``); the peaks
    are those of the samples, so sample densely (1 kHz or finer) for a trustworthy check.
    """

    t: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def scaled(self, k: float) -> "SampledTrajectory":
        if not (math.isfinite(k) and k > 0):
            raise ValueError(f"time scale must be finite and > 0, got {k}")
        return SampledTrajectory(self.t * k, self.v / k, self.a / k**2, self.j / k**3)

    def peaks(self, bounds: Bounds) -> dict[str, float]:
        ad = self.a + bounds.drag * (self.v - np.asarray(bounds.wind))
        return {
            "speed_h": float(np.max(np.linalg.norm(self.v[:, :2], axis=1))),
            "climb": max(float(np.max(self.v[:, 2])), 0.0),
            "descent": max(float(-np.min(self.v[:, 2])), 0.0),
            "acc": float(np.max(np.linalg.norm(ad, axis=1))),
            "jerk": float(np.max(np.linalg.norm(self.j, axis=1))),
        }


def _as_scalable(traj) -> Scalable:
    if isinstance(traj, PiecewisePolynomial):
        return _Exact(traj)
    return traj


def peak_ratios(traj, bounds: Bounds) -> dict[str, float]:
    """Each bounded quantity's peak over its bound (<= 1 everywhere means admissible)."""
    p = _as_scalable(traj).peaks(bounds)
    return {
        "speed_h": p["speed_h"] / bounds.speed_max,
        "climb": p["climb"] / bounds.climb_max,
        "descent": p["descent"] / bounds.descent_max,
        "acc": p["acc"] / bounds.acc_max,
        "jerk": p["jerk"] / bounds.jerk_max,
    }


def worst_ratio(traj, bounds: Bounds) -> tuple[float, str]:
    """The largest peak ratio and the name of the quantity attaining it."""
    r = peak_ratios(traj, bounds)
    name = max(r, key=r.get)
    return r[name], name


def minimal_time_scale(ratio: Callable[[float], float], *, rtol: float = 1e-6,
                       k0: float = 1.0, max_iter: int = 200) -> float:
    """Smallest time scale ``k > 0`` with ``ratio(k) <= 1``, to relative tolerance ``rtol``.

    ``ratio(k)`` is the worst peak ratio of the trajectory slowed by ``k``. It tends to infinity
    as ``k -> 0`` and to 0 as ``k -> infinity`` for every bounded quantity here; speed and jerk
    ratios fall strictly with ``k``, and so does the drag-aware acceleration's except in
    contrived cases, so the feasible set is taken to be ``[k*, infinity)``. The bracket is found by
    halving / doubling from ``k0``, then bisected on a log scale. The returned value is the
    feasible end of the final bracket: ``ratio(k) <= 1`` holds for it, and ``ratio(k / (1 +
    rtol)) > 1``.
    """
    if not (k0 > 0 and rtol > 0):
        raise ValueError(f"need k0 > 0 and rtol > 0, got k0={k0}, rtol={rtol}")
    k = float(k0)
    if ratio(k) <= 1.0:
        hi = k
        lo = k / 2.0
        it = 0
        while ratio(lo) <= 1.0:
            hi, lo = lo, lo / 2.0
            it += 1
            if it > max_iter:
                raise RuntimeError("time scale search: the trajectory stays admissible at any speed-up"
                                   " (is it standing still?)")
    else:
        lo = k
        hi = 2.0 * k
        it = 0
        while ratio(hi) > 1.0:
            lo, hi = hi, 2.0 * hi
            it += 1
            if it > max_iter:
                raise RuntimeError("time scale search: no slowdown makes the trajectory admissible")
    it = 0
    while hi / lo - 1.0 > rtol:
        mid = math.sqrt(lo * hi)
        if ratio(mid) <= 1.0:
            hi = mid
        else:
            lo = mid
        it += 1
        if it > max_iter:
            break
    return hi


def scale_to_bounds(traj, bounds: Bounds, *, rtol: float = 1e-6) -> tuple[float, object]:
    """Slow (or speed up) ``traj`` uniformly to the smallest admissible scale: ``(k, scaled traj)``.

    ``traj`` is a ``PiecewisePolynomial`` (checked exactly) or a ``SampledTrajectory``.
    """
    s = _as_scalable(traj)
    k = minimal_time_scale(lambda kk: worst_ratio(s.scaled(kk), bounds)[0], rtol=rtol)
    out = s.scaled(k)
    return k, (out.traj if isinstance(out, _Exact) else out)


# --------------------------------------------------------------------------- peers
@dataclass(frozen=True)
class ScaledPeer:
    """One peer's trajectory as produced (``base``) and slowed to the bounds (``scaled``).

    scale: the time scale k (> 1: slowed, < 1: sped up); compute_s: the peer's own solve time [s];
    note: how the peer was set up (time allocation, options).
    """

    name: str
    base: PiecewisePolynomial | SampledTrajectory
    scaled: PiecewisePolynomial | SampledTrajectory
    scale: float
    compute_s: float
    note: str

    @property
    def duration(self) -> float:
        return float(self.scaled.duration)


def leg_times(positions: np.ndarray, speeds: np.ndarray, *, acc: float,
              allocation: str = "trapezoid") -> np.ndarray:
    """A peer's time allocation per leg [s]; only the ratios matter, the scale is fitted after.

    ``"distance"``: ``d_i / v_i``, constant speed on each leg. ``"trapezoid"``: the rest-to-rest
    time under speed ``v_i`` and acceleration ``acc``: ``d/v + v/acc`` when the cruise speed is
    reached, ``2 sqrt(d / acc)`` otherwise (a common heuristic that lengthens short legs).
    """
    d = np.linalg.norm(np.diff(np.asarray(positions, float), axis=0), axis=1)
    v = np.broadcast_to(np.asarray(speeds, float), d.shape)
    if allocation == "distance":
        return d / v
    if allocation == "trapezoid":
        reach = d >= v * v / acc
        return np.where(reach, d / v + v / acc, 2.0 * np.sqrt(d / acc))
    raise ValueError(f"unknown time allocation {allocation!r}: expected 'distance' or 'trapezoid'")


def waypoint_miss(traj, positions: np.ndarray, rate_hz: float = 1000.0) -> float:
    """Largest distance [m] from a waypoint to the trajectory (knots and ``rate_hz`` samples).

    A fairness check: every peer must pass through the waypoints it was given.
    """
    P = np.asarray(positions, float)
    if isinstance(traj, PiecewisePolynomial):
        t = np.union1d(traj.sample(rate_hz), traj.knots)
        X = traj.evaluate(t)
    else:
        raise TypeError("waypoint_miss needs a PiecewisePolynomial")
    d = np.linalg.norm(X[None, :, :] - P[:, None, :], axis=2)
    return float(np.max(np.min(d, axis=1)))


def _fit(name: str, base, bounds: Bounds, compute_s: float, note: str) -> ScaledPeer:
    k, scaled = scale_to_bounds(base, bounds)
    return ScaledPeer(name, base, scaled, k, compute_s, note)


def minsnap_trajectories_peer(positions: np.ndarray, durations: np.ndarray, bounds: Bounds, *,
                              minimise: str = "snap", stops: np.ndarray | None = None,
                              note: str = "") -> ScaledPeer:
    """minsnap-trajectories (Bry & Roy closed form) at fixed leg ``durations``, then scaled.

    minimise: ``"snap"`` (degree 7, continuous up to jerk) or ``"jerk"`` (degree 5, continuous up
    to acceleration). The ends are at rest (the package pins velocity and acceleration there);
    ``stops`` (bool per waypoint) also pins them to zero at interior waypoints.
    """
    import minsnap_trajectories as ms

    P = np.asarray(positions, float)
    t = np.concatenate([[0.0], np.cumsum(durations)])
    stops = np.zeros(len(P), bool) if stops is None else np.asarray(stops, bool)
    refs = []
    for i, (ti, p) in enumerate(zip(t, P)):
        if stops[i] and 0 < i < len(P) - 1:
            refs.append(ms.Waypoint(time=float(ti), position=p, velocity=np.zeros(3), acceleration=np.zeros(3)))
        else:
            refs.append(ms.Waypoint(time=float(ti), position=p))
    if minimise == "snap":
        kw = dict(degree=7, idx_minimized_orders=4, num_continuous_orders=4)
    elif minimise == "jerk":
        kw = dict(degree=5, idx_minimized_orders=3, num_continuous_orders=3)
    else:
        raise ValueError(f"minimise must be 'snap' or 'jerk', got {minimise!r}")
    t0 = time.perf_counter()
    out = ms.generate_trajectory(refs, algorithm="closed-form", **kw)
    dt = time.perf_counter() - t0
    # package layout: coefficients[piece, power, dim], local time, lowest power first
    base = PiecewisePolynomial(np.asarray(out.durations), np.transpose(out.coefficients, (0, 2, 1)))
    return _fit(f"minsnap-trajectories min-{minimise}", base, bounds, dt, note)


def rotorpy_peer(positions: np.ndarray, bounds: Bounds, *, v_avg: float, note: str = "") -> ScaledPeer:
    """rotorpy's ``MinSnap`` (7th-order, cvxopt QP, its own time allocation ``d_i / v_avg`` and
    its per-axis midpoint speed constraint ``v_max = speed_max``), then scaled."""
    from rotorpy.trajectories.minsnap import MinSnap

    P = np.asarray(positions, float)
    t0 = time.perf_counter()
    traj = MinSnap(P, v_max=bounds.speed_max, v_avg=float(v_avg), v_start=[0, 0, 0], v_end=[0, 0, 0],
                   verbose=False)
    dt = time.perf_counter() - t0
    if traj.null or P.shape[0] != traj.points.shape[0]:
        raise RuntimeError("rotorpy MinSnap dropped waypoints closer than 0.1 m; use distinct waypoints")
    # package layout: x_poly[segment, axis, power], highest power first (np.polyval order)
    base = PiecewisePolynomial(np.asarray(traj.delta_t), traj.x_poly[:, :, ::-1])
    return _fit("rotorpy MinSnap", base, bounds, dt, note)


def toppra_peer(positions: np.ndarray, bounds: Bounds, *, gridpoints: int | None = None,
                box_factor: float = 1.0, note: str = "") -> ScaledPeer:
    """toppra: time-optimal parametrisation along a cubic spline through the waypoints, then scaled.

    The path is toppra's ``SplineInterpolator`` (not-a-knot cubic in the chord length) through
    every waypoint. toppra bounds each axis separately, so the norm bounds become boxes scaled by
    ``box_factor``: per axis, horizontal speed ``speed_max``, vertical ``[-descent_max,
    climb_max]``, acceleration ``acc_max`` (1: optimistic boxes, 1/sqrt(3): inscribed in the norm
    balls; the uniform scaling restores the norms either way). Drag and jerk are not expressible
    in toppra's canonical second-order form and are left to the scaling. ``gridpoints``: number
    of evenly spaced gridpoints, to which the waypoints are added (the output interpolates the
    path at the gridpoints only, so without them it would cut the waypoints' corners); None:
    toppra's own, error-driven choice, a fine grid whose spline output has a large jerk. The output (``ParametrizeSpline``) is a cubic spline
    in time, converted exactly. It starts and ends at rest but, unlike the other peers, with a
    nonzero acceleration (the jerk impulse there is not counted).
    """
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    ta.setup_logging("WARNING")
    P = np.asarray(positions, float)
    ss = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    f = float(box_factor)
    if not f > 0:
        raise ValueError(f"box_factor must be > 0, got {box_factor}")
    vlim = f * np.array([[-bounds.speed_max, bounds.speed_max], [-bounds.speed_max, bounds.speed_max],
                         [-bounds.descent_max, bounds.climb_max]])
    alim = f * np.tile([[-bounds.acc_max, bounds.acc_max]], (3, 1))
    # the waypoints are gridpoints too, so the output spline passes through them
    grid = None if gridpoints is None else np.union1d(np.linspace(0.0, ss[-1], int(gridpoints)), ss)
    t0 = time.perf_counter()
    path = ta.SplineInterpolator(ss, P)
    inst = algo.TOPPRA([constraint.JointVelocityConstraint(vlim), constraint.JointAccelerationConstraint(alim)],
                       path, gridpoints=grid, parametrizer="ParametrizeSpline")
    jt = inst.compute_trajectory(0.0, 0.0)
    dt = time.perf_counter() - t0
    if jt is None:
        raise RuntimeError("toppra found no parametrisation")
    cs = jt.cspl  # scipy CubicSpline in time: c[power (highest first), piece, dim], x breakpoints
    base = PiecewisePolynomial(np.diff(cs.x), np.transpose(cs.c[::-1], (1, 2, 0)))
    return _fit("toppra", base, bounds, dt, note)


def ruckig_peer(positions: np.ndarray, bounds: Bounds, *, rate_hz: float = 1000.0,
                note: str = "") -> ScaledPeer:
    """Ruckig (community edition): time-optimal jerk-limited motion, state to state.

    Intermediate waypoints need Ruckig's cloud/Pro edition, so this peer stops at every
    waypoint: a weaker reference for lock/autonext plans, reported as such. Per-axis boxes
    inscribed in the norm bounds (3-D norms over sqrt(3), horizontal speed over sqrt(2)); the
    trajectory is sampled at ``rate_hz`` (jerk is piecewise constant, its samples exact).
    """
    import ruckig

    P = np.asarray(positions, float)
    ts, vs, as_, js = [], [], [], []
    t_off = 0.0
    compute = 0.0
    for p0, p1 in zip(P[:-1], P[1:]):
        inp = ruckig.InputParameter(3)
        inp.current_position, inp.current_velocity, inp.current_acceleration = list(p0), [0, 0, 0], [0, 0, 0]
        inp.target_position, inp.target_velocity, inp.target_acceleration = list(p1), [0, 0, 0], [0, 0, 0]
        vh = bounds.speed_max / math.sqrt(2.0)
        inp.max_velocity = [vh, vh, bounds.climb_max]
        inp.min_velocity = [-vh, -vh, -bounds.descent_max]
        inp.max_acceleration = [bounds.acc_max / math.sqrt(3.0)] * 3
        inp.max_jerk = [bounds.jerk_max / math.sqrt(3.0)] * 3
        traj = ruckig.Trajectory(3)
        t0 = time.perf_counter()
        res = ruckig.Ruckig(3).calculate(inp, traj)
        compute += time.perf_counter() - t0
        if res not in (ruckig.Result.Working, ruckig.Result.Finished):
            raise RuntimeError(f"ruckig failed: {res}")
        tl = np.arange(0.0, traj.duration, 1.0 / rate_hz)
        for tt in tl:
            _, v, a = traj.at_time(float(tt))
            vs.append(v)
            as_.append(a)
        # jerk: finite difference of the (piecewise-linear) acceleration over one sample
        a_leg = np.asarray(as_[len(as_) - tl.size:])
        j_leg = np.gradient(a_leg, 1.0 / rate_hz, axis=0) if tl.size > 1 else np.zeros_like(a_leg)
        js.extend(j_leg)
        ts.extend(tl + t_off)
        t_off += traj.duration
    ts.append(t_off)
    vs.append(np.zeros(3))
    as_.append(np.zeros(3))
    js.append(np.zeros(3))
    base = SampledTrajectory(np.asarray(ts), np.asarray(vs), np.asarray(as_), np.asarray(js))
    return _fit("ruckig (stops at every waypoint)", base, bounds, compute, note)
