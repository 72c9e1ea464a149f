"""``longtake import`` (a mission file -> an editable scenario) and ``longtake export`` (a planned
flight -> a QGroundControl or Litchi mission). Registered in ``longtake.cli.build_parser``."""
from __future__ import annotations

import argparse
import sys

from ..cli_args import output_path, positive_float

__all__ = ["add_import_command", "add_export_command"]


def _home_arg(text: str):
    from ..errors import LongtakeError
    from .geodesy import parse_home

    try:
        return parse_home(text)
    except LongtakeError as e:
        raise argparse.ArgumentTypeError(e.message) from None


def _run_import(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..outputs import atomic_write_text
    from ..scenario import parse_scenario
    from . import read_mission, scenario_yaml

    mission = read_mission(args.file, args.format, home=args.home, heading=args.heading,
                           cruise_speed=args.cruise_speed)
    text = scenario_yaml(mission)
    scn = parse_scenario(text, file=args.out, base_dir=Path(args.out).parent)  # validated before it is written
    for w in mission.warnings:
        print(w, file=sys.stderr)
    atomic_write_text(args.out, text)
    types = [w.type.value for w in scn.plan.waypoints]
    counts = ", ".join(f"{types.count(t)} {t}" for t in ("stop", "lock", "autonext") if t in types)
    print(f"wrote {args.out}: {len(types)} waypoints ({counts}), {len(scn.plan.pois)} POI"
          f"{'s' if len(scn.plan.pois) != 1 else ''}, home {mission.home.lat_deg:.7f}, {mission.home.lon_deg:.7f}")
    return 0


def add_import_command(sub: argparse._SubParsersAction) -> None:
    """``longtake import FILE --out SCENARIO.yaml [--format ...] [--home LAT,LON,ALT]``."""
    p = sub.add_parser(
        "import", help="convert a QGroundControl, Litchi or DJI WPML mission into a scenario",
        description="Read a QGroundControl .plan, a Litchi CSV or a DJI WPML KMZ and write a scenario YAML a "
        "person can read and edit (each waypoint's comment names the source item). Coordinates become a local "
        "ENU frame about the home point; heights are relative to home. check, plan and run also take these "
        "files directly.")
    p.add_argument("file", metavar="FILE", help="mission file (.plan, .csv, .kmz)")
    p.add_argument("--out", type=output_path, required=True, metavar="SCENARIO.yaml", help="scenario file to write")
    p.add_argument("--format", choices=("qgc", "litchi", "wpml"), help="the file's format (default: detected)")
    p.add_argument("--home", type=_home_arg, metavar="LAT,LON,ALT",
                   help="ENU origin (default: the plan's home; Litchi, WPML: the first waypoint on the ground)")
    p.add_argument("--heading", choices=("interpolate", "tangent"), default="interpolate",
                   help="Litchi: each row's heading interpolated along the leg (default), or along the path")
    p.add_argument("--cruise-speed", type=positive_float, default=5.0, metavar="M/S",
                   help="Litchi: the speed of rows with speed 0 (default 5 m/s)")
    p.set_defaults(func=_run_import)


def _run_export(args: argparse.Namespace) -> int:
    from .export import export_mission

    legs = export_mission(args.outdir, args.format, args.out, home=args.home, scenario_file=args.scenario,
                          tolerance=args.tolerance)
    stops = sum(1 for w in legs if w.stop)
    print(f"wrote {args.out}: {len(legs)} waypoints ({stops} stops) within {args.tolerance:g} m of the planned "
          f"trajectory")
    return 0


def add_export_command(sub: argparse._SubParsersAction) -> None:
    """``longtake export OUTDIR --format qgc|litchi --out FILE``."""
    p = sub.add_parser(
        "export", help="write a planned flight as a QGroundControl or Litchi mission",
        description="Write the flight planned into OUTDIR (by longtake plan or run: trajectory.json, samples.csv, "
        "scenario.yaml) as a mission: waypoints along the minimum-jerk trajectory within --tolerance of it, each "
        "leg's speed, heading or POI and gimbal pitch. Needs the scenario's geo.home or --home.")
    p.add_argument("outdir", metavar="OUTDIR", help="output folder of longtake plan or run")
    p.add_argument("--format", choices=("qgc", "litchi"), required=True)
    p.add_argument("--out", type=output_path, required=True, metavar="FILE", help="mission file to write (.plan or .csv)")
    p.add_argument("--home", type=_home_arg, metavar="LAT,LON,ALT", help="geodetic home (default: the scenario's geo.home)")
    p.add_argument("--scenario", metavar="FILE", help="the scenario planned (default: OUTDIR/scenario.yaml)")
    p.add_argument("--tolerance", type=positive_float, default=0.3, metavar="M",
                   help="largest distance of the waypoint polyline from the trajectory, and the acceptance radius (0.3 m)")
    p.set_defaults(func=_run_export)
