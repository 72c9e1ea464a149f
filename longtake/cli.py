"""The ``longtake`` command line: one subcommand per task, user errors as one line, exit code 2.

Subcommands register themselves in :func:`build_parser` through an ``add_*_command`` function
that sets ``func`` (``args -> int``) on its subparser; ``main`` dispatches. A user's mistake
(a :class:`~longtake.errors.LongtakeError` or a :class:`~longtake.planning.PlanError`) is
printed as one line on stderr with exit code 2, never a traceback.
"""
from __future__ import annotations

import argparse
import sys
from typing import Sequence

import numpy as np

from . import __version__
from .errors import LongtakeError
from .planning.flight_plan import PlanError

__all__ = ["main", "build_parser", "add_check_command", "EXIT_OK", "EXIT_USER_ERROR"]

EXIT_OK = 0
EXIT_USER_ERROR = 2


def _error_line(err: BaseException) -> str:
    return " ".join(str(err).split())  # one line, whatever the message held


# --------------------------------------------------------------------------- check
def _summary(scn) -> list[str]:
    """A few lines describing a valid scenario."""
    from .planning.camera_reference import leg_min_durations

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
    bounds = scn.expect.bounds()
    if bounds:
        lines.append("  expect: " + ", ".join(f"{k} {v:g}" for k, v in bounds.items()))
    return lines


def _run_check(args: argparse.Namespace) -> int:
    from .scenario import load_scenario

    rc = EXIT_OK
    for f in args.files:
        try:
            scn = load_scenario(f)
        except LongtakeError as e:
            print(_error_line(e), file=sys.stderr)
            rc = EXIT_USER_ERROR
            continue
        except PlanError as e:  # not expected after the loader's checks; still one line
            print(f"{f}: {_error_line(e)}", file=sys.stderr)
            rc = EXIT_USER_ERROR
            continue
        if not args.quiet:
            print(f"{f}: ok")
            for line in _summary(scn):
                print(f"  {line}")
    return rc


def add_check_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "check",
        help="validate scenario files and explain what is wrong",
        description="Validate scenario files. A valid file gets a short summary; a bad one one line "
        "on stderr naming the file, the field and what was expected (exit code 2).",
    )
    p.add_argument("files", nargs="+", metavar="FILE", help="scenario YAML file(s)")
    p.add_argument("-q", "--quiet", action="store_true", help="print only errors")
    p.set_defaults(func=_run_check)


# --------------------------------------------------------------------------- main
def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="longtake",
        description="Autonomous aerial long takes: plan, fly and film cinematographic flight plans in MuJoCo.",
    )
    parser.add_argument("--version", action="version", version=f"longtake {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    add_check_command(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code (0 ok, 2 a user error, 130 interrupted)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse: --help, --version, or a usage error (code 2)
        return int(e.code) if isinstance(e.code, int) else (0 if e.code is None else EXIT_USER_ERROR)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_USER_ERROR
    try:
        return int(args.func(args))
    except (LongtakeError, PlanError) as e:
        print(_error_line(e), file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        print("longtake: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
