"""What the subcommands share: argument types (argparse ``type=`` callables), the options
several take (``--budget``, ``--restarts``), the scenario they load and the default output folder."""
from __future__ import annotations

import argparse
import math
import sys

__all__ = ["error_line", "internal_line", "positive_float", "output_path", "horizon_arg", "add_budget_argument", "load_scenario_arg", "default_out",
           "warn_violations", "home_arg", "BUDGET_HELP", "RESTARTS_HELP"]


def error_line(err: BaseException) -> str:
    """An error's message on one line."""
    return " ".join(str(err).split())  # one line, whatever the message held


def internal_line(err: BaseException, file: str | None = None) -> str:
    """The line of an error that is a bug of longtake (exit 70)."""
    where = f"{file}: " if file else ""
    return (f"{where}internal error: {type(err).__name__}: {error_line(err)[:300]} (a bug of longtake, not of the "
            f"input: rerun with --debug for the traceback, and report it)")


def positive_float(text: str) -> float:
    """A finite number > 0 (``--planner-slowdown``, ``--cruise-speed``, ``--tolerance``)."""
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return v


def output_path(text: str) -> str:
    """A path to write to (``--out``, ``--figures``): not empty (an empty one would be the current
    folder, or the default, silently)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a path, got an empty one")
    return text


BUDGET_HELP = ("raise or lower a budget of the scenario's (samples_max, frames_max, physics_steps_max, "
                "bytes_max), e.g. --budget samples_max=5000000; repeatable")


def add_budget_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--budget", action="append", metavar="KEY=N", help=BUDGET_HELP)


def load_scenario_arg(path: str, budget_overrides: list[str] | None = None):
    """The scenario at ``path``, with the ``--budget`` overrides applied."""
    import dataclasses

    from longtake.budget import parse_budget_overrides
    from longtake.scenario import load_scenario

    scn = load_scenario(path)
    if budget_overrides:
        scn = dataclasses.replace(scn, budget=parse_budget_overrides(budget_overrides, scn.budget))
    return scn


def default_out(scenario_path: str) -> str:
    from pathlib import Path

    return str(Path("renders") / Path(scenario_path).stem)


def warn_violations(path: str, plan_metrics: dict) -> None:
    """One line on stderr per limit the plan breaks (planned with ``--allow-violations``, where
    no times of flight meet it); a plan without such a line meets every limit."""
    for v in plan_metrics.get("violations") or ():
        print(f"{path}: warning: {v}", file=sys.stderr)


RESTARTS_HELP = ("search the times of flight a second time where the first search leaves a leg far longer "
                  "than its first guess, keeping the shorter (random 200-leg plans: 5-6 %% shorter "
                  "flights, about 60 %% more planning time)")


def horizon_arg(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0 (0: the whole plan), got {v}")
    return v


def home_arg(text: str):
    """``--home LAT,LON,ALT``: a geodetic home point (:func:`longtake.missions.geodesy.parse_home`)."""
    from longtake.errors import LongtakeError
    from longtake.missions.geodesy import parse_home

    try:
        return parse_home(text)
    except LongtakeError as e:
        raise argparse.ArgumentTypeError(e.message) from None
