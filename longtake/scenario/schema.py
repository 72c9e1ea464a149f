"""The plan's schema, once: each field of ``limits:`` with its key in the file, its attribute
of :class:`~longtake.planning.flight_plan.Limits`, its unit in the file and the factor to SI,
its range and its meaning. The default is the dataclass's own (``Limits()``).

Read by the parser (:mod:`longtake.scenario.parser`: the keys, units and ranges), the scenario
writer (:mod:`longtake.scenario.writer`: the keys and the conversion back), the metrics
(``plan.limits`` of metrics.json, :mod:`longtake.planned`) and the report
(:mod:`longtake.reports.run_page`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Field", "LIMITS", "LIMIT_KEYS", "SPEED_RANGE", "limits_in_file_units"]

#: speeds (reference speeds, speed/climb/descent limits) [m/s]
SPEED_RANGE = (0.01, 100.0)
#: a degree in radians (the factor of the fields in degrees; they convert by math.radians/degrees)
_DEG = math.pi / 180.0


@dataclass(frozen=True)
class Field:
    """One field of the file: ``key`` in the file, ``attr`` of the typed object, ``unit`` in the
    file, ``to_si`` (the file's value times it is the SI value), the range [``low``, ``high``]
    in the file's unit (``low_open``: ``> low`` rather than ``>= low``), ``meaning``."""

    key: str
    attr: str
    unit: str
    to_si: float
    low: float
    high: float
    meaning: str
    low_open: bool = False

    def from_file(self, value: float) -> float:
        """The SI value of ``value`` as the file states it."""
        return math.radians(value) if self.to_si == _DEG else value * self.to_si

    def to_file(self, si: float) -> float:
        """``si`` in the file's unit."""
        return math.degrees(si) if self.to_si == _DEG else float(si) / self.to_si

    def default(self) -> float:
        """The value when the file leaves the field out, in the file's unit (the dataclass's)."""
        from longtake.planning.flight_plan import Limits

        return self.to_file(getattr(Limits(), self.attr))


#: ``limits:`` in the order the writer writes them
LIMITS = (
    Field("speed_max", "speed_max", "m/s", 1.0, *SPEED_RANGE, "lateral (horizontal) speed bound"),
    Field("climb_max", "climb_max", "m/s", 1.0, *SPEED_RANGE, "upward speed bound"),
    Field("descent_max", "descent_max", "m/s", 1.0, *SPEED_RANGE, "downward speed bound"),
    Field("acc_max", "acc_max", "m/s^2", 1.0, 0.01, 100.0, "a_max, the acceleration bound at zero airspeed"),
    Field("drag", "drag", "1/s", 1.0, 0.0, 10.0, "lambda, the first-order friction"),
    Field("jerk_max", "jerk_max", "m/s^3", 1.0, 0.01, 10_000.0, "j_max, the jerk bound"),
    Field("camera_rate_max_deg", "camera_rate_max", "deg/s", _DEG, 1e-3, 3600.0, "the camera's rotation speed bound"),
)
LIMIT_KEYS = tuple(f.key for f in LIMITS)


def limits_in_file_units(limits) -> dict[str, float]:
    """``limits`` keyed and valued as the file states them (``camera_rate_max_deg`` in deg/s)."""
    return {f.key: f.to_file(getattr(limits, f.attr)) for f in LIMITS}
