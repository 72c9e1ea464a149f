"""``longtake compare MISSION --out DIR [--as APP ...]``: the mission flown as its app would and
as longtake plans it, side by side (:mod:`longtake.missions.apps.compare`)."""
from __future__ import annotations

import argparse

from longtake.commands.args import output_path, positive_float
from longtake.commands.run_as import APP_CHOICES, app_run_options, mission_file

__all__ = ["register", "run"]


def _fmt(x, spec: str = ".2f") -> str:
    return "-" if x is None else format(x, spec)


def run(args: argparse.Namespace) -> int:
    from longtake.errors import EXIT_OK

    from longtake.missions.apps.compare import compare_mission

    mission_file(args.mission)
    apps = args.as_apps or None
    opts = app_run_options(args, max_duration_s=args.max_duration)
    doc = compare_mission(args.mission, args.out, apps, opts)
    keys = ("duration_s", "framing_rms_deg", "framing_rms_deg_poi", "poi_in_frame_fraction", "jolt_score", "tracking_rms_m")
    head = ["flight"] + list(keys)
    rows = [[n] + [_fmt(fl.get(k), ".3g") for k in keys] for n, fl in doc["flights"].items()]
    w = [max(len(str(r[i])) for r in rows + [head]) for i in range(len(head))]
    for r in [head] + rows:
        print("  " + "  ".join(str(c).rjust(w[i]) if i else str(c).ljust(w[i]) for i, c in enumerate(r)))
    print(f"wrote {args.out}/{{compare.json, report.html, {', '.join(doc['flights'])}/}}")
    return EXIT_OK


def register(sub: argparse._SubParsersAction) -> None:
    """``longtake compare MISSION --out DIR [--as APP ...]``."""
    p = sub.add_parser(
        "compare", help="fly a mission as its app would and as longtake plans it, side by side",
        description="Fly a QGroundControl, Litchi or DJI WPML mission as the app would (PX4, Litchi, DJI: "
        "docs/app_flight_models.md) and as longtake plans it (longtake import), on the same world, wind and seed. "
        "Writes DIR/compare.json, DIR/report.html (both videos in sync, framing error and camera jerk on one clock, "
        "the paths in plan view) and a run folder per flight.")
    p.add_argument("mission", metavar="MISSION", help="mission file (.plan, .csv, .kmz)")
    p.add_argument("--out", type=output_path, required=True, metavar="DIR", help="output folder")
    p.add_argument("--as", dest="as_apps", action="append", choices=APP_CHOICES, metavar="APP",
                   help="an app model to fly (litchi, px4, dji; repeatable; default: the one of the file's format)")
    p.add_argument("--no-video", action="store_true", help="fly headless (geometric scores only)")
    from longtake.sim.camera import CAMERA_MODELS

    p.add_argument("--camera", choices=list(CAMERA_MODELS),
                   help="camera model of every flight (default: the scenario's camera.model, else eis; ideal: the "
                        "paper's virtual gimbal)")
    p.add_argument("--width", type=int, help="video width [px] (even)")
    p.add_argument("--height", type=int, help="video height [px] (even)")
    p.add_argument("--fps", type=int, help="video frame rate")
    p.add_argument("--quality", action="store_true", help="shadows, reflections and multisampling (slow on a CPU)")
    p.add_argument("--max-duration", type=positive_float, metavar="S", help="stop every flight after S seconds")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
