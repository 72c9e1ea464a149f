"""The one writer of scenario files: what ``longtake import`` writes of a mission file
(:func:`mission_scenario_yaml`) and the ``scenario.yaml`` a plan's output folder records
(:func:`record_scenario`, read back by :func:`recorded_scenario` for ``longtake export``).

Both write one line per item through :func:`scenario_lines`: YAML in flow style, the limits
from the schema's table (:data:`longtake.scenario.schema.LIMITS`), camera behaviours as the
file's ``heading:`` / ``elevation:`` entries. A recorded plan keeps every number exact; an
imported mission is rounded as a person reads it and names each waypoint's source item.
"""
from __future__ import annotations

import math
from pathlib import Path

import yaml

from longtake.errors import ScenarioError, printable_path
from longtake.planning.flight_plan import AngleBehaviour, AngleMode, WaypointType
from longtake.scenario.schema import LIMITS

__all__ = ["SCENARIO_FILE", "scenario_lines", "record_scenario", "recorded_scenario", "mission_scenario_yaml",
           "flow", "angle_entry"]

#: the scenario copy a plan's output folder holds
SCENARIO_FILE = "scenario.yaml"
#: the first line of a recorded scenario: the file it was planned from
_FROM = "# longtake: planned from "
#: libyaml's emitter where PyYAML has it (the same text as the Python one, several times faster
#: on a plan of hundreds of waypoints)
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
_FORMAT_NAMES = {"qgc": "QGroundControl plan", "litchi": "Litchi CSV", "wpml": "DJI WPML (KMZ)"}


def flow(value) -> str:
    """``value`` (a dict, list or scalar) as one line of flow-style YAML, keys in their order."""
    return yaml.dump(value, Dumper=_DUMPER, default_flow_style=True, sort_keys=False, width=10**6).strip()


def _rounded(x: float, nd: int = 4) -> float:
    """``x`` rounded to ``nd`` decimals, without a negative zero."""
    v = round(float(x), nd)
    return 0.0 if v == 0 else v


def _deg(x: float, exact: bool) -> float:
    """An angle [rad] in degrees: to 9 decimals (exact: the text round-trips it), else to the thousandth."""
    return round(math.degrees(x), 9) if exact else _rounded(math.degrees(x), 3)


def angle_entry(b: AngleBehaviour | None, exact: bool = False):
    """A leg's camera behaviour as the scenario file writes it (``smooth``, ``tangent`` or a
    ``{mode: ...}`` mapping in degrees); None is the default, smooth."""
    if b is None or (b.mode is AngleMode.SMOOTH and b.end is None):
        return "smooth"
    if b.mode is AngleMode.TANGENT:
        return "tangent"
    if b.mode is AngleMode.CONSTANT:
        return {"mode": "constant", "deg": _deg(b.value, exact)}
    if b.mode is AngleMode.SMOOTH:
        return {"mode": "smooth", "to_deg": _deg(b.end, exact)}
    if b.mode is AngleMode.RAMP:
        d = {"mode": "ramp"}
        if b.start is not None:
            d["from_deg"] = _deg(b.start, exact)
        d["to_deg"] = _deg(b.end, exact)
        return d
    return {"mode": "poi", "poi": b.poi}


def scenario_lines(*, name: str, description: str, limits, waypoints, initial_heading: float | None,
                   initial_elevation: float, pois: dict, exact: bool, geo_home=None, wind=None,
                   horizon: int | None = None, smooth_order: int | None = None,
                   waypoint_comments: dict[str, str] | None = None,
                   poi_comments: dict[str, str] | None = None) -> list[str]:
    """The lines of a scenario file (without a header comment).

    Args:
        name, description: the scenario's (an empty description is left out).
        limits: a :class:`~longtake.planning.flight_plan.Limits`, written field by field from
            the schema's table.
        waypoints: W0 first; each has ``name``, ``position``, ``type``, ``radius``, ``speed``,
            ``heading``, ``elevation`` (and ``corridor``, where it has one).
        initial_heading, initial_elevation: the camera at W0 [rad] (heading None: none given).
        pois: name -> position [m].
        exact: every number as it is (a recorded plan); else rounded as a person reads them, and
            a radius only on autonext waypoints (an import).
        geo_home: (lat_deg, lon_deg, alt_m) or None; wind: the mean wind [m/s] or None;
            horizon: N_H or None; smooth_order: 3 or 5, or None to leave it out.
        waypoint_comments, poi_comments: a comment per waypoint or POI name (the source item
            it came from).
    """
    num = float if exact else _rounded

    def line(text: str, comments: dict[str, str] | None, key: str) -> str:
        c = (comments or {}).get(key)
        return f"{text}   # {c}" if c is not None else text

    lines = [flow({"name": name}).strip("{}")]
    if description:
        lines.append(flow({"description": description}).strip("{}"))
    if geo_home is not None:
        h = [float(x) for x in geo_home] if exact else [_rounded(geo_home[0], 9), _rounded(geo_home[1], 9),
                                                        _rounded(geo_home[2], 3)]
        lines += ["geo:", f"  home: {flow(h)}" + ("" if exact else "   # lat_deg, lon_deg, alt_m")]
    lines.append("limits:")
    for f in LIMITS:
        v = f.to_file(getattr(limits, f.attr))
        lines.append(f"  {f.key}: {flow(round(v, 9) if f.to_si != 1.0 else v) if exact else format(v, 'g')}")
    if wind is not None:
        lines.append("wind: " + flow([float(x) for x in wind]))
    if horizon is not None:
        lines.append(f"horizon: {int(horizon)}")
    if smooth_order is not None:
        lines.append(f"smooth_transition: {'cubic' if smooth_order == 3 else 'quintic'}")
    if pois:
        lines.append("pois:")
        lines += [line(f"  {flow({k: [num(x) for x in v]}).strip('{}')}", poi_comments, k) for k, v in pois.items()]
    lines.append("waypoints:")
    for i, w in enumerate(waypoints):
        d: dict = {"name": w.name, "position": [num(x) for x in w.position], "type": w.type.value}
        if i == 0:
            if initial_heading is not None:
                d["heading_deg"] = _deg(initial_heading, exact)
            d["elevation_deg"] = _deg(initial_elevation, exact)
        else:
            if w.radius is not None and (exact or w.type is WaypointType.AUTONEXT):
                d["radius"] = float(w.radius) if exact else _rounded(w.radius, 3)
            d["speed"] = float(w.speed) if exact else _rounded(w.speed, 3)
            if getattr(w, "corridor", None) is not None:
                d["corridor"] = num(w.corridor)
            d["heading"], d["elevation"] = angle_entry(w.heading, exact), angle_entry(w.elevation, exact)
        lines.append(line(f"  - {flow(d)}", waypoint_comments, w.name))
    return lines


def record_scenario(path: str | Path, scenario) -> Path:
    """Write the flight plan of ``scenario`` beside its outputs (:data:`SCENARIO_FILE`), as it was
    planned (a sweep's variant, a mission file's conversion): name, ``geo``, limits, mean wind,
    horizon, POIs and waypoints, every number exact; what a run adds around the plan (render,
    sim, camera control, expect) stays in the source file, named in the first line."""
    from longtake.outputs import atomic_write_text

    plan = scenario.plan
    src = getattr(scenario, "path", None)
    lines = [f"{_FROM}{printable_path(Path(src).resolve()) if src is not None else '(not a file)'}",
             "# the flight plan as planned (longtake export reads it)"]
    lines += scenario_lines(name=scenario.name, description=scenario.description, limits=plan.limits,
                            waypoints=plan.waypoints, initial_heading=plan.initial_heading,
                            initial_elevation=plan.initial_elevation, pois=plan.pois, exact=True,
                            geo_home=scenario.geo_home, wind=plan.wind, horizon=plan.horizon,
                            smooth_order=plan.smooth_order)
    return atomic_write_text(path, "\n".join(lines) + "\n")


def recorded_scenario(out_dir: str | Path, scenario_file: str | Path | None = None):
    """The scenario recorded in the output folder ``out_dir`` of ``longtake plan`` or ``run``
    (or ``scenario_file`` where given), loaded and validated.

    Raises:
        ScenarioError: ``out_dir`` is not a folder, or no scenario is recorded there.
    """
    from longtake.scenario.formats import load_scenario

    d = Path(out_dir)
    if not d.is_dir():
        raise ScenarioError("not a folder (expected the output folder of longtake plan or run)", file=str(out_dir))
    sf = Path(scenario_file) if scenario_file is not None else d / SCENARIO_FILE
    if not sf.is_file():
        raise ScenarioError("no scenario recorded here: plan it again with this version of longtake, or pass "
                            "--scenario FILE", file=str(sf))
    return load_scenario(sf)


def mission_scenario_yaml(mission) -> str:
    """The scenario file of a :class:`~longtake.missions.Mission` (``longtake import``): limits, the
    geodetic home (``geo.home``), POIs and one line per waypoint with a comment naming the source
    item it came from, numbers rounded as a person reads them."""
    h = mission.home
    fmt = _FORMAT_NAMES.get(mission.format, mission.format)
    lines = [
        f"# Imported by `longtake import` from {printable_path(mission.file)} ({fmt}).",
        f"# Local ENU frame about the home, lat {h.lat_deg:.8f}, lon {h.lon_deg:.8f} (WGS-84), heights relative",
        "# to home; the waypoint comments name the source item each came from.",
    ]
    lines += [f"# {c}" for c in mission.header]
    lines += [f"# {w.split(': warning: ', 1)[-1]}" if ": warning: " in w else f"# {w}" for w in mission.warnings]
    lines += scenario_lines(name=mission.name, description=f"{fmt} mission {printable_path(mission.file)}",
                            limits=mission.limits, waypoints=mission.waypoints,
                            initial_heading=mission.initial_heading, initial_elevation=mission.initial_elevation,
                            pois=mission.pois, exact=False, geo_home=(h.lat_deg, h.lon_deg, h.alt_m),
                            waypoint_comments={w.name: w.source for w in mission.waypoints},
                            poi_comments={k: mission.poi_sources.get(k, "") for k in mission.pois})
    return "\n".join(lines) + "\n"
