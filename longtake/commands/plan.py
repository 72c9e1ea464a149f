"""``longtake plan SCENARIO``: plan only, write the plan's files and print a table per leg."""
from __future__ import annotations

import argparse
import sys

from longtake.commands.args import (RESTARTS_HELP, add_budget_argument, default_out, horizon_arg, load_scenario_arg,
                                    output_path, warn_violations)
from longtake.errors import EXIT_OK

__all__ = ["register", "run"]


def run(args: argparse.Namespace) -> int:
    from longtake.planned import plan_to
    from longtake.reports.plots import format_leg_table

    scn = load_scenario_arg(args.scenario, args.budget)
    out = args.out or default_out(args.scenario)
    # (plan_to starts the plot worker once the planner is imported: started before, its import
    # would compete with this process's on a loaded machine)
    planned, metrics = plan_to(out, scn, args.horizon, restarts=args.restarts, plot=not args.no_plot, progress=True,
                               allow_violations=args.allow_violations, camera_rounds=args.camera_rounds)
    m = metrics["plan"]
    print(f"{scn.name}: {m['duration_s']:.2f} s over {m['n_legs']} legs, planned in {m['compute_s'] * 1e3:.0f} ms "
          f"({m['qp_solves']} QP solves, horizon {m['horizon'] if m['horizon'] else 'whole plan'})")
    print(format_leg_table(planned.result))
    print(f"max |v| {m['max_speed']:.2f} m/s, max drag-aware acc {m['max_acc']:.2f} m/s^2 (limit "
          f"{m['limits']['acc_max']:g}), max jerk {m['max_jerk']:.2f} m/s^3 (limit {m['limits']['jerk_max']:g}), "
          f"corridor excursion {m['corridor_excursion_m']:.3f} m, camera rate {m['max_camera_rate_deg_s']:.1f} deg/s")
    print(f"wrote {out}/trajectory.json, samples.csv, metrics.json" + ("" if args.no_plot else ", plan.png") + ", report.html")
    warn_violations(args.scenario, m)
    from longtake.planning.camera import format_steps

    for line in format_steps(args.scenario, list(planned.result.camera_steps)):
        print(line, file=sys.stderr)
    return EXIT_OK


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plan", help="plan the trajectory only (no simulation) and export it",
        description="Plan the minimum-jerk trajectory and camera references of a scenario; write "
        "trajectory.json, samples.csv, metrics.json and plan.png; print a table per leg.")
    p.add_argument("scenario", metavar="SCENARIO", help="scenario YAML file")
    p.add_argument("--out", type=output_path, metavar="DIR", help="output folder (default: renders/<scenario>)")
    p.add_argument("--horizon", type=horizon_arg, metavar="N",
                   help="receding waypoint horizon N_H, overriding the scenario's (0: the whole plan)")
    p.add_argument("--restarts", action="store_true", help=RESTARTS_HELP)
    p.add_argument("--allow-violations", action="store_true",
                   help="where no times of flight meet a limit, write the plan anyway with a warning "
                   "(default: exit 2 naming the leg and the limit)")
    p.add_argument("--camera-rounds", type=horizon_arg, metavar="K",
                   help="re-plans with stretched legs after the exact camera-rate check (default 4)")
    p.add_argument("--no-plot", action="store_true", help="skip plan.png")
    add_budget_argument(p)
    p.set_defaults(func=run)
