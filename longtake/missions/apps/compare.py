"""``longtake compare MISSION --out DIR [--as APP ...]``: the mission flown as its app would and as
longtake plans it, on the same world, wind and seed, side by side.

Writes, as one set (nothing under DIR after an error or an interrupt):

- ``DIR/<app>/``: the run folder of each app's flight (``run --as APP``);
- ``DIR/longtake/``: the run folder of longtake's plan of the mission (``longtake run`` on what
  ``longtake import`` makes of it);
- ``DIR/compare.json``: per flight ``duration_s`` (the reference's, to rest at the last
  waypoint), ``flown_s``, ``framing_rms_deg``, ``framing_max_deg``, ``framing_rms_deg_poi``
  (against the direction to the POI, where the mission frames one), ``poi_in_frame_fraction``,
  ``jolt_score``, ``tracking_rms_m``, and with video the image scores (``image_jolt_score``,
  ``framing_rms_px_measured``);
- ``DIR/report.html``: both videos playing in sync, framing error and camera jerk of every
  flight on one clock, the paths in plan view (:mod:`.compare_report`).

Every flight is built on the same world: the buildings kept clear of every flight's path, not
only its own.
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

__all__ = ["compare_mission", "COMPARE_KEYS", "flight_summary"]

#: the per-flight numbers of compare.json, from the run folder's metrics.json ``flight``
COMPARE_KEYS = ("flown_s", "framing_rms_deg", "framing_max_deg", "framing_rms_deg_poi", "poi_in_frame_fraction",
                "jolt_score", "tracking_rms_m", "image_jolt_score")


def flight_summary(metrics: dict) -> dict:
    """compare.json's entry of one run folder's metrics."""
    f, p = metrics.get("flight") or {}, metrics.get("plan") or {}
    out = {"model": f"app {p['app']}" if p.get("source") == "app" else "longtake plan",
           "duration_s": p.get("duration_s"), "controller": f.get("controller")}
    out.update({k: f.get(k) for k in COMPARE_KEYS})
    img = f.get("image") or {}
    if img:
        out["framing_rms_px_measured"] = img.get("framing_rms_px_measured")
    out["notes"] = list(p.get("notes") or [])
    return out


def compare_mission(path, out_dir, apps=None, options=None, params: dict | None = None) -> dict:
    """Fly the mission file ``path`` as each of ``apps`` (default: the app its format is made for)
    and as longtake plans it; write ``out_dir`` (module docstring); return compare.json's object.

    Args:
        path: a QGroundControl, Litchi or WPML mission file.
        out_dir: the folder to write (replaced as a whole).
        apps: app names (``missions.apps.APPS``), or None.
        options: :class:`~longtake.run.RunOptions` of every flight (video, size, duration).
        params: app name -> its parameter dataclass (default: the app's defaults).
    """
    from longtake.errors import LongtakeError
    from longtake.missions import read_mission
    from longtake.outputs import atomic_write_text, output_set
    from longtake.planned import plan_scenario
    from longtake.run import RunOptions, run_scenario
    from longtake.scenario.parser import parse_scenario
    from longtake.scenario.writer import mission_scenario_yaml

    from . import APP_FORMATS, APPS
    from .compare_report import write_compare_report
    from .flight import app_planned, run_app

    options = options or RunOptions()
    params = params or {}
    mission = read_mission(path)
    apps = list(apps) if apps else [APP_FORMATS[mission.format]]
    for a in apps:
        if a not in APPS:
            raise LongtakeError(f"unknown app {a!r}: choose one of {', '.join(APPS)}", field="--as")
    if len(set(apps)) != len(apps):
        raise LongtakeError(f"an app named twice: {', '.join(apps)}", field="--as")
    scn = parse_scenario(mission_scenario_yaml(mission), file=str(path), base_dir=Path(path).parent)
    # every flight's world keeps clear of every path: the same buildings in every video
    planned = plan_scenario(scn, progress=options.progress)
    lt_path = planned.result.trajectory.evaluate(planned.result.trajectory.sample(2.0))
    app_paths = {}
    for a in apps:
        ap, _ = app_planned(path, a, params.get(a), mission=mission, scenario=scn)
        app_paths[a] = ap.result.trajectory.evaluate(ap.result.trajectory.sample(2.0))
    clear = (lt_path, *app_paths.values())
    opts = dataclasses.replace(options, keep_clear=clear)
    out_dir = Path(out_dir)
    with output_set(out_dir) as tmp:
        flights = {}
        for a in apps:
            m = run_app(path, a, tmp / a, opts, params.get(a), mission=mission, scenario=scn)
            flights[a] = flight_summary(m)
        res = run_scenario(scn, tmp / "longtake", opts)
        flights["longtake"] = flight_summary(res.metrics)
        doc = {"mission": str(path), "format": mission.format, "apps": apps, "seed": scn.seed,
               "wind": {"mean": [float(x) for x in scn.wind.mean], "gust_intensity": scn.wind.gust_intensity},
               "video": bool(res.metrics["flight"].get("video")), "flights": flights}
        atomic_write_text(tmp / "compare.json", json.dumps(_clean(doc), indent=2) + "\n")
        write_compare_report(tmp, doc, mission)
    return doc


def _clean(x):
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x
