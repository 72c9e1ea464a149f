"""The ``scenario.yaml`` a plan's output folder holds: the flight plan as it was planned, written
by :func:`record_scenario` and read back by :func:`recorded_scenario` (``longtake export``)."""
from __future__ import annotations

import math
from pathlib import Path

from longtake.errors import ScenarioError, printable_path
from longtake.outputs import atomic_write_text
from longtake.yaml_flow import angle_entry, flow

__all__ = ["SCENARIO_FILE", "record_scenario", "recorded_scenario"]

#: the scenario copy a plan's output folder holds
SCENARIO_FILE = "scenario.yaml"


def record_scenario(path: str | Path, scenario) -> Path:
    """Write the flight plan of ``scenario`` beside its outputs (:data:`SCENARIO_FILE`), as it was
    planned (a sweep's variant, a mission file's conversion): name, ``geo``, limits, mean wind,
    horizon, POIs and waypoints; what a run adds around the plan (render, sim, camera control,
    expect) stays in the source file, named in the first line."""
    plan = scenario.plan
    src = getattr(scenario, "path", None)
    lines = [f"{_FROM}{printable_path(Path(src).resolve()) if src is not None else '(not a file)'}",
             "# the flight plan as planned (longtake export reads it)",
             flow({"name": scenario.name}).strip("{}")]
    if scenario.description:
        lines.append(flow({"description": scenario.description}).strip("{}"))
    if scenario.geo_home is not None:
        lines += ["geo:", f"  home: {flow([float(x) for x in scenario.geo_home])}"]
    lim = plan.limits
    lines.append("limits: " + flow({"speed_max": lim.speed_max, "climb_max": lim.climb_max, "descent_max": lim.descent_max,
                                     "acc_max": lim.acc_max, "drag": lim.drag, "jerk_max": lim.jerk_max,
                                     "camera_rate_max_deg": round(math.degrees(lim.camera_rate_max), 9)}))
    lines.append("wind: " + flow([float(x) for x in plan.wind]))
    if plan.horizon is not None:
        lines.append(f"horizon: {int(plan.horizon)}")
    lines.append(f"smooth_transition: {'cubic' if plan.smooth_order == 3 else 'quintic'}")
    if plan.pois:
        lines.append("pois:")
        lines += [f"  {flow({k: [float(x) for x in v]}).strip('{}')}" for k, v in plan.pois.items()]
    lines.append("waypoints:")
    for i, w in enumerate(plan.waypoints):
        d: dict = {"name": w.name, "position": [float(x) for x in w.position], "type": w.type.value}
        if i == 0:
            d.update(heading_deg=round(math.degrees(plan.initial_heading), 9),
                         elevation_deg=round(math.degrees(plan.initial_elevation), 9))
        else:
            if w.radius is not None:
                d["radius"] = float(w.radius)
            d["speed"] = float(w.speed)
            if w.corridor is not None:
                d["corridor"] = float(w.corridor)
            d["heading"], d["elevation"] = angle_entry(w.heading), angle_entry(w.elevation)
        lines.append(f"  - {flow(d)}")
    return atomic_write_text(path, "\n".join(lines) + "\n")


#: the first line of a recorded scenario: the file it was planned from
_FROM = "# longtake: planned from "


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
