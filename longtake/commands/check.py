"""``longtake check FILE...``: validate scenario files, a summary of each valid one."""
from __future__ import annotations

import argparse
import sys
import traceback

from longtake.commands.args import add_budget_argument, error_line, internal_line, load_scenario_arg
from longtake.errors import EXIT_INTERNAL_ERROR, EXIT_OK, LongtakeError

__all__ = ["register", "run"]


def _summary(scn) -> list[str]:
    """A few lines describing a valid scenario."""
    import numpy as np

    from longtake.planning.camera import leg_min_durations

    plan = scn.plan
    P = plan.positions
    length = float(np.sum(np.linalg.norm(np.diff(P, axis=0), axis=1)))
    types = [w.type.value for w in plan.waypoints]
    counts = {t: types.count(t) for t in ("stop", "lock", "autonext") if t in types}
    modes = [
        f"{(w.heading.mode.value if w.heading else 'smooth')}/{(w.elevation.mode.value if w.elevation else 'smooth')}"
        for w in plan.waypoints[1:]
    ]
    straight_time = float(sum(np.linalg.norm(P[i + 1] - P[i]) / plan.waypoints[i + 1].speed for i in range(plan.n_legs)))
    cam = leg_min_durations(plan)
    lines = [
        f"{scn.name}: {len(plan.waypoints)} waypoints, {plan.n_legs} legs "
        f"({', '.join(f'{v} {k}' for k, v in counts.items())}), straight-line length {length:.1f} m",
        f"  horizon: {plan.horizon if plan.horizon is not None else 'whole plan'}; "
        f"POIs: {', '.join(plan.pois) if plan.pois else 'none'}; "
        f"wind: {np.round(scn.wind.mean, 2).tolist()} m/s"
        + (f" + gusts {scn.wind.gust_intensity:g} m/s RMS" if scn.wind.has_gusts else ""),
        f"  straight line at the reference speeds: {straight_time:.1f} s; "
        f"camera-rate lower bound: {cam.sum():.1f} s (largest on leg {int(np.argmax(cam)) + 1}: {cam.max():.1f} s)",
    ]
    if len(modes) <= 8:
        lines.append(f"  camera (heading/elevation) per leg: {', '.join(modes)}")
    if not plan.limits.drag > 0 and scn.sim.wind_estimate == "none":
        lines.append("  wind estimate: none (limits.drag is 0: the wind does not act on the model, so there is "
                     "nothing to observe)")
    bounds = scn.expect.bounds()
    if bounds:
        lines.append("  expect: " + ", ".join(f"{k} {v:g}" for k, v in bounds.items()))
    return lines


def run(args: argparse.Namespace) -> int:
    from longtake.planned import check_scenario_budget

    rc = EXIT_OK
    for f in args.files:
        try:
            scn = load_scenario_arg(f, args.budget)
            check_scenario_budget(scn)
            scn.check_flight()
        except LongtakeError as e:
            print(error_line(e.located(file=f)), file=sys.stderr)
            rc = max(rc, e.exit_code)
            continue
        except KeyboardInterrupt:
            raise
        except Exception as e:  # a bug; said per file, so the others are still checked
            if args.debug:
                traceback.print_exc()
            print(internal_line(e, f), file=sys.stderr)
            rc = EXIT_INTERNAL_ERROR
            continue
        if not args.quiet:
            from longtake.planning.camera import format_steps, plan_camera_steps

            print(f"{f}: ok")
            for line in _summary(scn):
                print(f"  {line}")
            for line in format_steps(f, plan_camera_steps(scn.plan)):
                print(f"  {line}")
    return rc


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "check",
        help="validate scenario files and explain what is wrong",
        description="Validate scenario files. A valid file gets a short summary; a bad one one line "
        "on stderr naming the file, the field and what was expected (exit code 2).",
    )
    p.add_argument("files", nargs="+", metavar="FILE", help="scenario YAML file(s)")
    p.add_argument("-q", "--quiet", action="store_true", help="print only errors")
    add_budget_argument(p)
    p.set_defaults(func=run)
