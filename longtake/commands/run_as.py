"""``longtake run MISSION --as APP``: the mission flown as that app would (longtake/missions/apps,
docs/app_flight_models.md); called by ``longtake run`` (:mod:`longtake.commands.run`) when
``--as`` is given. What ``longtake compare`` shares with it is here too."""
from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["run_as", "mission_file", "app_run_options", "APP_CHOICES"]

APP_CHOICES = ("litchi", "px4", "dji")


def mission_file(path: str) -> None:
    from longtake.errors import LongtakeError
    from longtake.missions import detect_format
    from longtake.missions.mission import read_limited

    if detect_format(path, read_limited(path)) is None:
        raise LongtakeError("--as flies a mission file (QGroundControl .plan, Litchi .csv, DJI .kmz/.wpml), "
                            "not a scenario", file=path, field="--as")


def app_run_options(args, **kw):
    from longtake.run import RunOptions

    return RunOptions(video=False if args.no_video else None, width=args.width, height=args.height, fps=args.fps,
                      quality=True if args.quality else None, progress=not args.no_progress, camera=args.camera, **kw)


def _fmt(x, spec: str = ".2f", unit: str = "") -> str:
    return "-" if x is None else format(x, spec) + (f" {unit}" if unit else "")


def run_as(args: argparse.Namespace) -> int:
    """``longtake run MISSION --as APP``: fly the mission as the app would; print the summary."""
    from longtake.errors import EXIT_OK, LongtakeError

    from longtake.missions.apps.flight import run_app

    for opt, bad in (("--controller", args.controller), ("--horizon", args.horizon), ("--online", args.online or None),
                     ("--rerun", args.rerun or None), ("--restarts", args.restarts or None)):
        if bad is not None:
            raise LongtakeError(f"does not apply with --as (the app's model flies its own reference and heading)",
                                field=opt)
    mission_file(args.scenario)
    out = args.out or str(Path("renders") / f"{Path(args.scenario).stem}_{args.as_app}")
    m = run_app(args.scenario, args.as_app, out, app_run_options(args))
    p, f = m["plan"], m["flight"]
    rows = [("flown as", f"{p['app']} (the app's model: docs/app_flight_models.md)", "reference", f"{p['duration_s']:.2f} s"),
            ("framing RMS", _fmt(f.get('framing_rms_deg'), unit="deg"), "framing max", _fmt(f.get('framing_max_deg'), unit="deg")),
            ("framing RMS (POI)", _fmt(f.get('framing_rms_deg_poi'), unit="deg"), "POI in frame",
             "-" if f.get("poi_in_frame_fraction") is None else f"{100 * f['poi_in_frame_fraction']:.0f} %"),
            ("jolt score", _fmt(f.get('jolt_score'), ".1f", "deg/s^3"), "tracking RMS", _fmt(f.get('tracking_rms_m'), ".3f", "m"))]
    w = [max(len(r[i]) for r in rows) for i in range(4)]
    print(f"{m['scenario']} [{f['controller']}]")
    for r in rows:
        print("  " + "  ".join(c.ljust(w[i]) for i, c in enumerate(r)))
    for n in p.get("notes", []):
        print(f"  {n}")
    print(f"wrote {out}/{{samples.csv, flight.csv, metrics.json, flight.png, report.html"
          f"{', onboard.mp4' if f.get('video') else ''}}}")
    return EXIT_OK
