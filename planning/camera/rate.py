"""The camera-rate limit of (2) on the reference the camera will follow (Secs. II, III-B).

- :func:`max_rates`: each leg's largest camera rate, exact in continuous time in every mode
  (constant, ramp, tangent, POI, smooth; heading and elevation), from the pieces of
  :mod:`.reference`.
- :func:`camera_ratio_function`: that maximum over ``limits.camera_rate_max`` per leg of a QP (1)
  solution, the camera-rate constraint of (2) in :mod:`longtake.planning.times_of_flight`. A
  smooth transition spanning several legs is one polynomial: each of its legs gets the
  transition's largest rate, so (2) stretches them jointly.
- :func:`leg_min_durations`: the straight-line lower bound of each leg's time of flight
  (:func:`straight_line`: each axis' angles and excursions on the straight-line geometry).

The limit applies per axis, ``max(|psi'|, |theta'|)`` (:func:`camera_rate`; see :mod:`.reference`).
"""
from __future__ import annotations

import math

import numpy as np

from longtake.angles import wrap_angle  # the one angle wrapping

from ..flight_plan import AngleMode, FlightPlan, WaypointType
from ..polynomial import PiecewisePolynomial
from .pieces import SMOOTH_PEAK_FACTOR, SMOOTH_PEAK_FACTOR_QUINTIC, near
from .reference import CameraReference, behaviours, build_axis

__all__ = ["AXES", "camera_rate", "max_rates", "joint_rates", "joint_max_rates", "camera_ratio_function",
           "with_lead", "leg_min_durations", "straight_line"]

AXES = ("heading", "elevation")


def camera_rate(heading_rate, elevation_rate) -> np.ndarray:
    """The camera rate the limit applies to: ``max(|psi'|, |theta'|)`` [rad/s] (module docstring)."""
    return np.maximum(np.abs(heading_rate), np.abs(elevation_rate))



def max_rates(ref: CameraReference, per_axis: bool = False) -> np.ndarray:
    """Largest camera rate on each leg [rad/s]: (N,) ``max(|psi'|, |theta'|)``, or (N, 2) per axis.

    Exact in continuous time on every mode: constant, ramp and smooth legs by their rate
    polynomials' roots; tangent and POI legs by the roots of their rate's derivative (a
    polynomial numerator) and their blends' quintics.
    """
    out = np.zeros((ref.n_legs, 2))
    for i in range(ref.n_legs):
        t0, t1 = float(ref.knots[i]), float(ref.knots[i + 1])
        for a, pieces in enumerate((ref.heading_pieces, ref.elevation_pieces)):
            out[i, a] = pieces[i].max_abs_rate(t0, t1)
    return out if per_axis else out.max(axis=1)


def joint_rates(pieces, knots: np.ndarray, first: int = 0) -> np.ndarray:
    """Largest |rate| of one axis on legs ``first..`` of ``pieces``: a piece shared by several legs
    (a smooth transition) gives each of them its largest rate over all of them, computed once."""
    n = len(pieces)
    out = np.zeros(n - first)
    span: dict[int, list[int]] = {}
    for i, p in enumerate(pieces):
        span.setdefault(id(p), [i, i])[1] = i
    done: dict[int, float] = {}
    for i in range(first, n):
        key = id(pieces[i])
        if key not in done:
            a, b = span[key]
            done[key] = pieces[i].max_abs_rate(float(knots[a]), float(knots[b + 1]))
        out[i - first] = done[key]
    return out


def joint_max_rates(ref: CameraReference) -> np.ndarray:
    """(N,) as :func:`max_rates`, but every leg of a smooth transition spanning several legs gets
    the transition's largest rate (what stretching any of them lowers)."""
    return np.maximum(joint_rates(ref.heading_pieces, ref.knots), joint_rates(ref.elevation_pieces, ref.knots))


def camera_ratio_function(plan: FlightPlan, first: int = 0, starts: dict | None = None,
                          prefixes: dict | None = None, legs: int | None = None):
    """The camera-rate constraint of (2) for a window of plan legs from ``first``: a function of
    a QP (1) solution (its S segments are legs first..first+S-1) returning (S,) each leg's
    largest camera rate over ``limits.camera_rate_max``, exact, on the reference the camera
    will follow.

    prefixes: per axis ("heading", "elevation"), the total duration [s] of the legs already kept
    before ``first`` that share a smooth transition with it on that axis (absent: none);
    starts: per axis the reference's state (angle, rate, acc) at that prefix's first knot (at
    ``first`` without a prefix; absent at W0: the initial angle at rest). An axis that does not
    move on the window (all constant, or one smooth transition from rest that the window's end
    eases to rest) contributes nothing and is not built.

    legs: the window's number of legs where the caller knows it: None is returned instead of a
    function when no axis moves on those legs (the constraint is zero there; a window of an
    all-lock plan without camera modes asked for 2441 such zeros, 20 ms of its planning).
    """
    lim = plan.limits.camera_rate_max
    starts, prefixes = starts or {}, prefixes or {}
    of_axis = {axis: behaviours(plan, axis) for axis in AXES}

    def still(axis: str, S: int, lead: float) -> bool:
        """The axis does not move on the window: all constant, or one smooth transition without a
        target starting at rest, which the window's end eases to rest at the same angle."""
        bs = of_axis[axis][first : first + S]
        if not lead and all(b.mode is AngleMode.CONSTANT for b in bs):
            return True
        st = starts.get(axis)
        return (all(b.mode is AngleMode.SMOOTH and b.end is None for b in bs)
                and (st is None or (st[1] == 0.0 and st[2] == 0.0)))

    leads = {axis: float(prefixes.get(axis) or 0.0) for axis in AXES}
    moving_of: dict[int, tuple[str, ...]] = {}

    def moving(S: int) -> tuple[str, ...]:
        """The axes that move on the window's S legs (the same for every solution of S legs)."""
        axes = moving_of.get(S)
        if axes is None:
            axes = moving_of[S] = tuple(axis for axis in AXES if not still(axis, S, leads[axis]))
        return axes

    if legs is not None and not moving(legs):
        return None

    def ratios(solution) -> np.ndarray:
        traj = solution.trajectory
        S = traj.n_segments
        out = np.zeros(S)
        for axis in moving(S):
            lead = leads[axis]
            full = traj if not lead else with_lead(traj, lead)
            pieces = build_axis(plan, full, axis, first, starts.get(axis), lead_s=lead)
            out = np.maximum(out, joint_rates(pieces, full.knots, 1 if lead else 0))
        return out / lim

    return ratios


def with_lead(traj: PiecewisePolynomial, lead_s: float) -> PiecewisePolynomial:
    """``traj`` after a leading segment of ``lead_s`` [s] at rest (the collapsed legs of
    :func:`camera_ratio_function`'s prefixes)."""
    c = traj.coefficients
    return PiecewisePolynomial(np.concatenate([[lead_s], traj.durations]),
                               np.concatenate([np.zeros((1,) + c.shape[1:]), c]))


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
    exc = np.stack([straight_line(plan, axis)[1] for axis in ("heading", "elevation")], axis=1)
    return exc.max(axis=1) / plan.limits.camera_rate_max


def straight_line(plan: FlightPlan, axis: str) -> tuple[list, np.ndarray]:
    """One axis on the straight-line geometry (:func:`leg_min_durations`): per leg its (start,
    end) angle (None on a smooth leg) and its excursion [rad] (a smooth leg: its share of its
    transition's, times the peak factor)."""
    P = plan.positions
    wps = plan.waypoints
    n = plan.n_legs
    u = P[1:] - P[:-1]
    u = u / np.linalg.norm(u, axis=1)[:, None]
    lengths = np.linalg.norm(P[1:] - P[:-1], axis=1)
    a = 0 if axis == "heading" else 1

    def tangent_at(k: int, leg: int) -> np.ndarray:
        """Tangent direction at waypoint k seen from leg ``leg`` (0-based)."""
        if 0 < k < n and wps[k].type is not WaypointType.STOP:
            b = u[k - 1] + u[k]
            if np.linalg.norm(b) > 1e-9:
                return b
        return u[leg]

    exc = np.zeros(n)
    out: list = [None] * n
    wrap = axis == "heading"
    bs = behaviours(plan, axis)
    prev = plan.initial_heading if wrap else plan.initial_elevation

    def ends(i: int, prev: float) -> tuple[float, float]:
        b = bs[i]
        if b.mode is AngleMode.CONSTANT:
            v = near(b.value, prev) if wrap else b.value
            return v, v
        if b.mode is AngleMode.RAMP:
            if b.start is None:
                return prev, (prev + wrap_angle(b.end - prev) if wrap else b.end)
            a0 = near(b.start, prev) if wrap else b.start
            return a0, a0 + (b.end - b.start)
        if b.mode is AngleMode.TANGENT:
            d0, d1 = tangent_at(i, i), tangent_at(i + 1, i)
        else:
            d0, d1 = b.poi_position - P[i], b.poi_position - P[i + 1]
        s, e = _angles(d0)[a], _angles(d1)[a]
        if wrap:
            s = near(s, prev)
            e = s + wrap_angle(e - s)
        return s, e

    i = 0
    while i < n:
        if bs[i].mode is not AngleMode.SMOOTH:
            s, e = ends(i, prev)
            out[i] = (s, e)
            exc[i] = abs(e - s)
            prev = e
            i += 1
            continue
        j = i
        while bs[j].end is None and j + 1 < n and bs[j + 1].mode is AngleMode.SMOOTH:
            j += 1
        if bs[j].end is not None:
            target = prev + wrap_angle(bs[j].end - prev) if wrap else bs[j].end
        elif j + 1 < n:
            target = ends(j + 1, prev)[0]
        else:
            target = prev
        share = lengths[i : j + 1] / lengths[i : j + 1].sum()
        factor = SMOOTH_PEAK_FACTOR_QUINTIC if plan.smooth_order == 5 else SMOOTH_PEAK_FACTOR
        exc[i : j + 1] = factor * abs(target - prev) * share
        prev = target
        i = j + 1
    return out, exc
