"""The command line of the app models: ``longtake run MISSION --as APP`` (:func:`run_as`, called by
``run``) and ``longtake compare MISSION --out DIR [--as APP ...]`` (registered in
``longtake.cli``)."""
from __future__ import annotations

import argparse

from pathlib import Path

__all__ = ["run_as", "add_compare_command", "APP_CHOICES"]

APP_CHOICES = ("litchi", "px4", "dji")


def _mission_file(path: str) -> None:
    from longtake.errors import LongtakeError
    from longtake.missions import detect_format
    from longtake.missions.mission import read_limited

    if detect_format(path, read_limited(path)) is None:
        raise LongtakeError("--as flies a mission file (QGroundControl .plan, Litchi .csv, DJI .kmz/.wpml), "
                            "not a scenario", file=path, field="--as")


def _run_options(args, **kw):
    from longtake.run import RunOptions

    return RunOptions(video=False if args.no_video else None, width=args.width, height=args.height, fps=args.fps,
                      quality=True if args.quality else None, progress=not args.no_progress, **kw)


def _fmt(x, spec: str = ".2f") -> str:
    return "-" if x is None else format(x, spec)


def run_as(args: argparse.Namespace) -> int:
    """``longtake run MISSION --as APP``: fly the mission as the app would; print the summary."""
    from longtake.errors import EXIT_OK, LongtakeError

    from .flight import run_app

    for opt, bad in (("--controller", args.controller), ("--horizon", args.horizon), ("--online", args.online or None),
                     ("--rerun", args.rerun or None), ("--restarts", args.restarts or None)):
        if bad is not None:
            raise LongtakeError(f"does not apply with --as (the app's model flies its own reference and heading)",
                                field=opt)
    _mission_file(args.scenario)
    out = args.out or str(Path("renders") / f"{Path(args.scenario).stem}_{args.as_app}")
    m = run_app(args.scenario, args.as_app, out, _run_options(args))
    p, f = m["plan"], m["flight"]
    rows = [("flown as", f"{p['app']} (the app's model: docs/app_flight_models.md)", "reference", f"{p['duration_s']:.2f} s"),
            ("framing RMS", f"{_fmt(f.get('framing_rms_deg'))} deg", "framing max", f"{_fmt(f.get('framing_max_deg'))} deg"),
            ("framing RMS (POI)", f"{_fmt(f.get('framing_rms_deg_poi'))} deg", "POI in frame",
             "-" if f.get("poi_in_frame_fraction") is None else f"{100 * f['poi_in_frame_fraction']:.0f} %"),
            ("jolt score", f"{_fmt(f.get('jolt_score'), '.1f')} deg/s^3", "tracking RMS", f"{_fmt(f.get('tracking_rms_m'), '.3f')} m")]
    w = [max(len(r[i]) for r in rows) for i in range(4)]
    print(f"{m['scenario']} [{f['controller']}]")
    for r in rows:
        print("  " + "  ".join(c.ljust(w[i]) for i, c in enumerate(r)))
    for n in p.get("notes", []):
        print(f"  {n}")
    print(f"wrote {out}/{{samples.csv, flight.csv, metrics.json, flight.png, report.html"
          f"{', onboard.mp4' if f.get('video') else ''}}}")
    return EXIT_OK


def _run_compare(args: argparse.Namespace) -> int:
    from longtake.errors import EXIT_OK

    from .compare import compare_mission

    _mission_file(args.mission)
    apps = args.as_apps or None
    opts = _run_options(args, max_duration_s=args.max_duration)
    doc = compare_mission(args.mission, args.out, apps, opts)
    keys = ("duration_s", "framing_rms_deg", "framing_rms_deg_poi", "poi_in_frame_fraction", "jolt_score", "tracking_rms_m")
    head = ["flight"] + list(keys)
    rows = [[n] + [_fmt(fl.get(k), ".3g") for k in keys] for n, fl in doc["flights"].items()]
    w = [max(len(str(r[i])) for r in rows + [head]) for i in range(len(head))]
    for r in [head] + rows:
        print("  " + "  ".join(str(c).rjust(w[i]) if i else str(c).ljust(w[i]) for i, c in enumerate(r)))
    print(f"wrote {args.out}/{{compare.json, report.html, {', '.join(doc['flights'])}/}}")
    return EXIT_OK


def add_compare_command(sub: argparse._SubParsersAction) -> None:
    """``longtake compare MISSION --out DIR [--as APP ...]``."""
    from longtake.cli_args import output_path, positive_float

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
    p.add_argument("--width", type=int, help="video width [px] (even)")
    p.add_argument("--height", type=int, help="video height [px] (even)")
    p.add_argument("--fps", type=int, help="video frame rate")
    p.add_argument("--quality", action="store_true", help="shadows, reflections and multisampling (slow on a CPU)")
    p.add_argument("--max-duration", type=positive_float, metavar="S", help="stop every flight after S seconds")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_run_compare)


