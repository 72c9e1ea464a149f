"""The scenario files longtake writes, one line per item: YAML in flow style, numbers rounded as
a person reads them, camera behaviours as the scenario's ``heading:`` / ``elevation:`` entries.

Both writers of scenario text use it: ``longtake import`` (:func:`longtake.missions.mission.scenario_yaml`)
and the ``scenario.yaml`` a plan's outputs record (:mod:`longtake.scenario.writer`); it sits below
both packages so that neither imports the other for it.
"""
from __future__ import annotations

import math

import yaml

from longtake.planning.flight_plan import AngleBehaviour, AngleMode

__all__ = ["flow", "angle_entry", "rounded", "rounded_deg"]

#: libyaml's emitter where PyYAML has it (the same text as the Python one, several times faster
#: on a plan of hundreds of waypoints)
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def flow(value) -> str:
    """``value`` (a dict, list or scalar) as one line of flow-style YAML, keys in their order."""
    return yaml.dump(value, Dumper=_DUMPER, default_flow_style=True, sort_keys=False, width=10**6).strip()


def rounded(x: float, nd: int = 4) -> float:
    """``x`` rounded to ``nd`` decimals, without a negative zero."""
    v = round(float(x), nd)
    return 0.0 if v == 0 else v


def rounded_deg(x: float) -> float:
    """An angle [rad] in degrees to the thousandth."""
    return rounded(math.degrees(x), 3)


def angle_entry(b: AngleBehaviour | None):
    """A leg's camera behaviour as the scenario file writes it (``smooth``, ``tangent`` or a
    ``{mode: ...}`` mapping in degrees); None is the default, smooth."""
    if b is None or (b.mode is AngleMode.SMOOTH and b.end is None):
        return "smooth"
    if b.mode is AngleMode.TANGENT:
        return "tangent"
    if b.mode is AngleMode.CONSTANT:
        return {"mode": "constant", "deg": rounded_deg(b.value)}
    if b.mode is AngleMode.SMOOTH:
        return {"mode": "smooth", "to_deg": rounded_deg(b.end)}
    if b.mode is AngleMode.RAMP:
        d = {"mode": "ramp"}
        if b.start is not None:
            d["from_deg"] = rounded_deg(b.start)
        d["to_deg"] = rounded_deg(b.end)
        return d
    return {"mode": "poi", "poi": b.poi}
