"""``longtake import FILE --out SCENARIO.yaml``: a QGroundControl, Litchi or DJI WPML mission as an
editable scenario."""
from __future__ import annotations

import argparse
import sys

from longtake.commands.args import home_arg, output_path, positive_float

__all__ = ["register", "run"]


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from longtake.outputs import atomic_write_text
    from longtake.scenario import parse_scenario
    from longtake.missions import read_mission
    from longtake.scenario.writer import mission_scenario_yaml

    mission = read_mission(args.file, args.format, home=args.home, heading=args.heading,
                           cruise_speed=args.cruise_speed)
    text = mission_scenario_yaml(mission)
    scn = parse_scenario(text, file=args.out, base_dir=Path(args.out).parent)  # validated before it is written
    for w in mission.warnings:
        print(w, file=sys.stderr)
    atomic_write_text(args.out, text)
    types = [w.type.value for w in scn.plan.waypoints]
    counts = ", ".join(f"{types.count(t)} {t}" for t in ("stop", "lock", "autonext") if t in types)
    print(f"wrote {args.out}: {len(types)} waypoints ({counts}), {len(scn.plan.pois)} POI"
          f"{'s' if len(scn.plan.pois) != 1 else ''}, home {mission.home.lat_deg:.7f}, {mission.home.lon_deg:.7f}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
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
    p.add_argument("--home", type=home_arg, metavar="LAT,LON,ALT",
                   help="ENU origin (default: the plan's home; Litchi, WPML: the first waypoint on the ground)")
    p.add_argument("--heading", choices=("interpolate", "tangent"), default="interpolate",
                   help="Litchi: each row's heading interpolated along the leg (default), or along the path")
    p.add_argument("--cruise-speed", type=positive_float, default=5.0, metavar="M/S",
                   help="Litchi: the speed of rows with speed 0 (default 5 m/s)")
    p.set_defaults(func=run)
