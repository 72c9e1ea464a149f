"""The camera-rate limit of (2) on the reference the camera will follow (Secs. II, III-B).

- :func:`max_rates`: each leg's largest camera rate, exact in continuous time in every mode
  (constant, ramp, tangent, POI, smooth; heading and elevation), from
  :mod:`.camera_reference`'s pieces.
- :func:`camera_ratio_function`: that maximum over ``limits.camera_rate_max`` per leg of a QP (1)
  solution, the camera-rate constraint of (2) in :mod:`.times_of_flight`. A smooth transition
  spanning several legs is one polynomial: each of its legs gets the transition's largest rate,
  so (2) stretches them jointly.
- :func:`camera_steps`: where the plan itself asks for a step between legs (a constant at one
  angle, then another; a ramp ending away from the next leg's tangent), on a planned reference;
  :func:`plan_camera_steps` the same from the straight-line geometry, for ``longtake check``.
- :func:`leg_min_durations`: the straight-line lower bound of each leg's time of flight.

The limit applies per axis, ``max(|psi'|, |theta'|)`` (see :mod:`.camera_reference`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .camera_reference import (SMOOTH_PEAK_FACTOR, SMOOTH_PEAK_FACTOR_QUINTIC, CameraReference, _behaviours,
                               _build_axis, _near, _wrap_pi)
from .flight_plan import AngleMode, FlightPlan, WaypointType
from .polynomial import PiecewisePolynomial

__all__ = ["max_rates", "joint_max_rates", "camera_ratio_function", "with_lead", "CameraStep", "camera_steps",
           "plan_camera_steps", "format_steps", "leg_min_durations", "STEP_TOL"]

#: a jump of the reference between legs larger than this [rad] is a step
STEP_TOL = math.radians(0.5)


def max_rates(ref: CameraReference, rate_hz: float | None = None, per_axis: bool = False) -> np.ndarray:
    """Largest camera rate on each leg [rad/s]: (N,) ``max(|psi'|, |theta'|)``, or (N, 2) per axis.

    Exact in continuous time on every mode: constant, ramp and smooth legs by their rate
    polynomials' roots; tangent and POI legs by the roots of their rate's derivative (a
    polynomial numerator) and their blends' quintics. ``rate_hz`` is accepted for
    compatibility and ignored (nothing is sampled).
    """
    out = np.zeros((ref.n_legs, 2))
    for i in range(ref.n_legs):
        t0, t1 = float(ref.knots[i]), float(ref.knots[i + 1])
        for a, pieces in enumerate((ref.heading_pieces, ref.elevation_pieces)):
            out[i, a] = pieces[i].max_abs_rate(t0, t1)
    return out if per_axis else out.max(axis=1)


AXES = ("heading", "elevation")


def _joint_rates(pieces, knots: np.ndarray, first: int = 0) -> np.ndarray:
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
    return np.maximum(_joint_rates(ref.heading_pieces, ref.knots), _joint_rates(ref.elevation_pieces, ref.knots))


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
    behaviours = {axis: _behaviours(plan, axis) for axis in AXES}

    def still(axis: str, S: int, lead: float) -> bool:
        """The axis does not move on the window: all constant, or one smooth transition without a
        target starting at rest, which the window's end eases to rest at the same angle."""
        bs = behaviours[axis][first : first + S]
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
            pieces = _build_axis(plan, full, axis, first, starts.get(axis), lead_s=lead)
            out = np.maximum(out, _joint_rates(pieces, full.knots, 1 if lead else 0))
        return out / lim

    return ratios


def with_lead(traj: PiecewisePolynomial, lead_s: float) -> PiecewisePolynomial:
    """``traj`` after a leading segment of ``lead_s`` [s] at rest (the collapsed legs of
    :func:`camera_ratio_function`'s prefixes)."""
    c = traj.coefficients
    return PiecewisePolynomial(np.concatenate([[lead_s], traj.durations]),
                               np.concatenate([np.zeros((1,) + c.shape[1:]), c]))


@dataclass(frozen=True)
class CameraStep:
    """A jump of the camera reference at waypoint ``waypoint`` (index; the end of leg
    ``waypoint``, the start of leg ``waypoint + 1``, 1-based legs): ``axis``, ``jump`` [rad]."""

    waypoint: int
    name: str
    axis: str
    jump: float
    before: str
    after: str

    def line(self) -> str:
        where = (f"at the start of leg 1" if self.waypoint == 0 else
                 f"between legs {self.waypoint} and {self.waypoint + 1}")
        return (f"{self.name}: the {self.axis} reference steps by {math.degrees(self.jump):+.1f} deg {where} "
                f"({self.before}, then {self.after}): the plan asks for it; "
                f"`{self.axis}: {{mode: smooth}}` on leg {self.waypoint + 1} turns there instead")


def _mode_label(b) -> str:
    return b.mode.value


def camera_steps(plan: FlightPlan, ref: CameraReference) -> list[CameraStep]:
    """Every jump of a planned reference between two legs (larger than ``STEP_TOL``)."""
    out = []
    for axis in ("heading", "elevation"):
        ends = ref.leg_end_values(axis)
        bs = _behaviours(plan, axis)
        w0 = plan.initial_heading if axis == "heading" else plan.initial_elevation
        jump0 = float(ends[0, 0] - w0)
        if abs(jump0) > STEP_TOL:  # from W0's angle
            out.append(CameraStep(0, plan.waypoints[0].name, axis, jump0, f"{plan.waypoints[0].name}'s angle",
                                  _mode_label(bs[0])))
        for k in range(1, ref.n_legs):
            jump = float(ends[k, 0] - ends[k - 1, 1])
            if abs(jump) > STEP_TOL:
                out.append(CameraStep(k, plan.waypoints[k].name, axis, jump, _mode_label(bs[k - 1]),
                                      _mode_label(bs[k])))
    return sorted(out, key=lambda s: (s.waypoint, s.axis))


def format_steps(path: str, steps: list[CameraStep], limit: int = 4) -> list[str]:
    """The lines ``check`` and ``plan`` print for ``steps`` (at most ``limit``, then a count)."""
    lines = [f"{path}: note: {s.line()}" for s in steps[:limit]]
    if len(steps) > limit:
        more = ", ".join(sorted({s.name for s in steps[limit:]}, key=lambda n: n))
        lines.append(f"{path}: note: {len(steps) - limit} more camera steps (at {more}); `smooth` turns instead")
    return lines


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
    exc = np.stack([_straight_line(plan, axis)[1] for axis in ("heading", "elevation")], axis=1)
    return exc.max(axis=1) / plan.limits.camera_rate_max


def _straight_line(plan: FlightPlan, axis: str) -> tuple[list, np.ndarray]:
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
            out[i] = (s, e)
            exc[i] = abs(e - s)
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
        exc[i : j + 1] = factor * abs(target - prev) * share
        prev = target
        i = j + 1
    return out, exc


def plan_camera_steps(plan: FlightPlan) -> list[CameraStep]:
    """The steps a plan asks for, from the straight-line geometry (before planning): between two
    legs neither of which is a smooth transition, where the first leg's end angle differs from
    the second's start angle (a tangent after a lock or autonext starts along the bisector of
    the corner, at a stop along its leg, as :func:`leg_min_durations` assumes); and at W0,
    between its angles and the first leg's start."""
    out = []
    for a, axis in enumerate(("heading", "elevation")):
        bs = _behaviours(plan, axis)
        ends = _straight_line(plan, axis)[0]
        w0 = plan.initial_heading if axis == "heading" else plan.initial_elevation
        if ends[0] is not None:
            jump0 = ends[0][0] - w0
            if abs(_wrap_pi(jump0) if axis == "heading" else jump0) > STEP_TOL:
                out.append(CameraStep(0, plan.waypoints[0].name, axis,
                                      float(_wrap_pi(jump0) if axis == "heading" else jump0),
                                      f"{plan.waypoints[0].name}'s angle", bs[0].mode.value))
        for k in range(1, plan.n_legs):
            e0, s1 = ends[k - 1], ends[k]
            if e0 is None or s1 is None:
                continue
            jump = s1[0] - e0[1]
            if axis == "heading":
                jump = _wrap_pi(jump)
            if abs(jump) > STEP_TOL:
                out.append(CameraStep(k, plan.waypoints[k].name, axis, float(jump), bs[k - 1].mode.value,
                                      bs[k].mode.value))
    return sorted(out, key=lambda s: (s.waypoint, s.axis))
