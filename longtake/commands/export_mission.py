"""``longtake export OUTDIR --format qgc|litchi --out FILE``: a planned flight as a QGroundControl or
Litchi mission."""
from __future__ import annotations

import argparse

from longtake.commands.args import home_arg, output_path, positive_float

__all__ = ["register", "run"]


def run(args: argparse.Namespace) -> int:
    from longtake.missions.export import export_mission
    from longtake.scenario.writer import recorded_scenario

    scenario = recorded_scenario(args.outdir, args.scenario)
    legs = export_mission(args.outdir, args.format, args.out, scenario, home=args.home, tolerance=args.tolerance)
    stops = sum(1 for w in legs if w.stop)
    print(f"wrote {args.out}: {len(legs)} waypoints ({stops} stops) within {args.tolerance:g} m of the planned "
          f"trajectory")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """``longtake export OUTDIR --format qgc|litchi --out FILE``."""
    p = sub.add_parser(
        "export", help="write a planned flight as a QGroundControl or Litchi mission",
        description="Write the flight planned into OUTDIR (by longtake plan or run: trajectory.json, samples.csv, "
        "scenario.yaml) as a mission: waypoints along the minimum-jerk trajectory within --tolerance of it, each "
        "leg's speed, heading or POI and gimbal pitch. Needs the scenario's geo.home or --home.")
    p.add_argument("outdir", metavar="OUTDIR", help="output folder of longtake plan or run")
    p.add_argument("--format", choices=("qgc", "litchi"), required=True)
    p.add_argument("--out", type=output_path, required=True, metavar="FILE", help="mission file to write (.plan or .csv)")
    p.add_argument("--home", type=home_arg, metavar="LAT,LON,ALT", help="geodetic home (default: the scenario's geo.home)")
    p.add_argument("--scenario", metavar="FILE", help="the scenario planned (default: OUTDIR/scenario.yaml)")
    p.add_argument("--tolerance", type=positive_float, default=0.3, metavar="M",
                   help="largest distance of the waypoint polyline from the trajectory, and the acceptance radius (0.3 m)")
    p.set_defaults(func=run)
