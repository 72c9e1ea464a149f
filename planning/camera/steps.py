"""Steps of the camera reference between legs that the plan itself asks for (Sec. II): a constant at
one angle, then another; a ramp ending away from the next leg's tangent. :func:`camera_steps` finds
them on a planned reference, :func:`plan_camera_steps` on the straight-line geometry (for
``longtake check``), :func:`format_steps` writes the notes ``check`` and ``plan`` print.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from longtake.angles import wrap_angle  # the one angle wrapping

from ..flight_plan import FlightPlan
from .rate import straight_line
from .reference import CameraReference, behaviours

__all__ = ["STEP_TOL", "CameraStep", "camera_steps", "format_steps", "plan_camera_steps"]

#: a jump of the reference between legs larger than this [rad] is a step
STEP_TOL = math.radians(0.5)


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
        where = ("at the start of leg 1" if self.waypoint == 0 else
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
        bs = behaviours(plan, axis)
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


def plan_camera_steps(plan: FlightPlan) -> list[CameraStep]:
    """The steps a plan asks for, from the straight-line geometry (before planning): between two
    legs neither of which is a smooth transition, where the first leg's end angle differs from
    the second's start angle (a tangent after a lock or autonext starts along the bisector of
    the corner, at a stop along its leg, as :func:`leg_min_durations` assumes); and at W0,
    between its angles and the first leg's start."""
    out = []
    for a, axis in enumerate(("heading", "elevation")):
        bs = behaviours(plan, axis)
        ends = straight_line(plan, axis)[0]
        w0 = plan.initial_heading if axis == "heading" else plan.initial_elevation
        if ends[0] is not None:
            jump0 = ends[0][0] - w0
            if abs(wrap_angle(jump0) if axis == "heading" else jump0) > STEP_TOL:
                out.append(CameraStep(0, plan.waypoints[0].name, axis,
                                      float(wrap_angle(jump0) if axis == "heading" else jump0),
                                      f"{plan.waypoints[0].name}'s angle", bs[0].mode.value))
        for k in range(1, plan.n_legs):
            e0, s1 = ends[k - 1], ends[k]
            if e0 is None or s1 is None:
                continue
            jump = s1[0] - e0[1]
            if axis == "heading":
                jump = wrap_angle(jump)
            if abs(jump) > STEP_TOL:
                out.append(CameraStep(k, plan.waypoints[k].name, axis, float(jump), bs[k - 1].mode.value,
                                      bs[k].mode.value))
    return sorted(out, key=lambda s: (s.waypoint, s.axis))
