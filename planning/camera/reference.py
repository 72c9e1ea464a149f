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

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from longtake.angles import wrap_angle  # the one angle wrapping

from ..flight_plan import AngleBehaviour, AngleMode, FlightPlan, PlanError, WaypointType
from ..polynomial import PiecewisePolynomial
from .direction import DirectionPiece
from .pieces import AnglePoly, hermite_cubic, hermite_quintic, near

__all__ = ["CameraReference", "behaviours", "build_axis", "camera_reference", "window_reference"]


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


def behaviours(plan: FlightPlan, axis: str) -> list[AngleBehaviour]:
    smooth = AngleBehaviour(AngleMode.SMOOTH)
    return [getattr(w, axis) or smooth for w in plan.waypoints[1:]]


def build_axis(plan: FlightPlan, traj: PiecewisePolynomial, axis: str, first: int = 0,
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
    bs = behaviours(plan, axis)[first : first + n - (1 if lead_s else 0)]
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
            v = near(b.value, prev[0]) if wrap else b.value
            return AnglePoly(t0, np.array([v, 0.0, 0.0, 0.0]))
        if b.mode is AngleMode.RAMP:
            if b.start is None:
                a0 = prev[0]
                a1 = a0 + wrap_angle(b.end - a0) if wrap else b.end
            else:
                a0 = near(b.start, prev[0]) if wrap else b.start
                a1 = a0 + (b.end - b.start)
            return AnglePoly(t0, np.array([a0, (a1 - a0) / T, 0.0, 0.0]))
        if b.mode in (AngleMode.TANGENT, AngleMode.POI):
            # a leg from a stop starts at rest: its direction starts where the drone departs (a
            # step from the previous leg's end, if any, is the plan's: camera_rate.camera_steps)
            at_stop = first + i == 0 or plan.waypoints[first + i].type is WaypointType.STOP
            return DirectionPiece(traj.coefficients[i], t0, T, b.mode, axis, b.poi_position, prev, wrap,
                              from_rest or at_stop)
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
            a1 = prev_val + wrap_angle(bs[j].end - prev_val) if wrap else bs[j].end
            r1 = 0.0
        elif j + 1 < n:
            nxt = piece(j + 1, (prev_val, 0.0, 0.0), from_rest=True)
            a1, r1, q1 = end_state(nxt, tb)
        else:
            a1, r1 = prev_val + 0.5 * prev_rate * (tb - ta), 0.0
        if quintic:
            smooth = hermite_quintic(ta, prev_val, prev_rate, prev_acc, a1, r1, q1, tb - ta)
        else:
            smooth = hermite_cubic(ta, prev_val, prev_rate, a1, r1, tb - ta)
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
        heading_pieces=tuple(build_axis(plan, trajectory, "heading", first, st.get("heading"))),
        elevation_pieces=tuple(build_axis(plan, trajectory, "elevation", first, st.get("elevation"))),
        heading_modes=tuple(b.mode for b in behaviours(plan, "heading")[first : first + n]),
        elevation_modes=tuple(b.mode for b in behaviours(plan, "elevation")[first : first + n]),
    )
