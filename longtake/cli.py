"""The ``longtake`` command line: one subcommand per task, user errors as one line.

Subcommands register themselves in :func:`build_parser` through an ``add_*_command`` function
that sets ``func`` (``args -> int``) on its subparser; ``main`` dispatches, and catches once:

- a :class:`~longtake.errors.LongtakeError` (every error a user can cause, from any layer) is
  printed as one line on stderr, naming the file, the field or leg, what is wrong and the fix;
  the exit code is the error's (2: bad input or an infeasible plan, 3: the flight failed);
- Ctrl-C, and SIGTERM (handled like Ctrl-C), exit 130 in one line; the outputs of the command
  are written as a set that appears whole or not at all, so nothing is left under a final name;
- any other exception is a bug: one line, exit 70.

``--debug`` (before or after the command) prints the traceback as well.
"""
from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import traceback
from typing import Sequence

from . import __version__
from .errors import (
    EXIT_EXPECT_FAILED,
    EXIT_INTERNAL_ERROR,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_RUN_FAILED,
    EXIT_USER_ERROR,
    LongtakeError,
)
from .cli_args import output_path, positive_float
from .interrupts import sigints_counted

__all__ = ["main", "build_parser", "add_check_command", "EXIT_OK", "EXIT_USER_ERROR", "EXIT_RUN_FAILED",
           "EXIT_EXPECT_FAILED", "EXIT_INTERNAL_ERROR", "EXIT_INTERRUPTED"]

EXIT_FLIGHT_FAILED = EXIT_RUN_FAILED


def _error_line(err: BaseException) -> str:
    return " ".join(str(err).split())  # one line, whatever the message held


def _internal_line(err: BaseException, file: str | None = None) -> str:
    where = f"{file}: " if file else ""
    return (f"{where}internal error: {type(err).__name__}: {_error_line(err)[:300]} (a bug of longtake, not of the "
            f"input: rerun with --debug for the traceback, and report it)")


# --------------------------------------------------------------------------- check
def _summary(scn) -> list[str]:
    """A few lines describing a valid scenario."""
    import numpy as np

    from .planning.camera_rate import leg_min_durations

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


def _load(path: str, budget_overrides: list[str] | None = None):
    """The scenario at ``path``, with the ``--budget`` overrides applied."""
    import dataclasses

    from .budget import parse_budget_overrides
    from .scenario import load_scenario

    scn = load_scenario(path)
    if budget_overrides:
        scn = dataclasses.replace(scn, budget=parse_budget_overrides(budget_overrides, scn.budget))
    return scn


def _run_check(args: argparse.Namespace) -> int:
    from .pipeline import check_scenario_budget

    rc = EXIT_OK
    for f in args.files:
        try:
            scn = _load(f, args.budget)
            check_scenario_budget(scn)
        except LongtakeError as e:
            print(_error_line(e.located(file=f)), file=sys.stderr)
            rc = max(rc, e.exit_code)
            continue
        except KeyboardInterrupt:
            raise
        except Exception as e:  # a bug; said per file, so the others are still checked
            if args.debug:
                traceback.print_exc()
            print(_internal_line(e, f), file=sys.stderr)
            rc = EXIT_INTERNAL_ERROR
            continue
        if not args.quiet:
            from .planning.camera_rate import format_steps, plan_camera_steps

            print(f"{f}: ok")
            for line in _summary(scn):
                print(f"  {line}")
            for line in format_steps(f, plan_camera_steps(scn.plan)):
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
    _add_budget_arg(p)
    p.set_defaults(func=_run_check)


_BUDGET_HELP = ("raise or lower a budget of the scenario's (samples_max, frames_max, physics_steps_max, "
                "bytes_max), e.g. --budget samples_max=5000000; repeatable")


def _add_budget_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--budget", action="append", metavar="KEY=N", help=_BUDGET_HELP)


# --------------------------------------------------------------------------- plan
def _default_out(scenario_path: str) -> str:
    from pathlib import Path

    return str(Path("renders") / Path(scenario_path).stem)


def _run_plan(args: argparse.Namespace) -> int:
    from .pipeline import plan_to
    from .report import format_leg_table

    scn = _load(args.scenario, args.budget)
    out = args.out or _default_out(args.scenario)
    # (plan_to starts the plot worker once the planner is imported: started before, its import
    # competed with this process's on a loaded machine, 0.1-0.2 s more before the planning)
    planned, metrics = plan_to(out, scn, args.horizon, restarts=args.restarts, plot=not args.no_plot, progress=True,
                               allow_violations=args.allow_violations, camera_rounds=args.camera_rounds)
    m = metrics["plan"]
    print(f"{scn.name}: {m['duration_s']:.2f} s over {m['n_legs']} legs, planned in {m['compute_s'] * 1e3:.0f} ms "
          f"({m['qp_solves']} QP solves, horizon {m['horizon'] if m['horizon'] else 'whole plan'})")
    print(format_leg_table(planned.result))
    print(f"max |v| {m['max_speed']:.2f} m/s, max drag-aware acc {m['max_acc']:.2f} m/s^2 (limit "
          f"{m['limits']['acc_max']:g}), max jerk {m['max_jerk']:.2f} m/s^3 (limit {m['limits']['jerk_max']:g}), "
          f"corridor excursion {m['corridor_excursion_m']:.3f} m, camera rate {m['camera_rate_max_deg_s']:.1f} deg/s")
    print(f"wrote {out}/trajectory.json, samples.csv, metrics.json" + ("" if args.no_plot else ", plan.png") + ", report.html")
    _warn_camera_rate(args.scenario, m)
    from .planning.camera_rate import format_steps

    for line in format_steps(args.scenario, list(planned.result.camera_steps)):
        print(line, file=sys.stderr)
    return EXIT_OK


def _warn_camera_rate(path: str, plan_metrics: dict) -> None:
    """One line on stderr per limit the plan breaks (planned with ``--allow-violations``, where
    no times of flight meet it); a plan without such a line meets every limit."""
    for v in plan_metrics.get("violations") or ():
        print(f"{path}: warning: {v}", file=sys.stderr)


_RESTARTS_HELP = ("search the times of flight a second time where the first search leaves a leg far longer "
                  "than its first guess, keeping the shorter (random 200-leg plans: 5-6 %% shorter "
                  "flights, about 60 %% more planning time)")


def _horizon_arg(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0 (0: the whole plan), got {v}")
    return v


def add_plan_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plan", help="plan the trajectory only (no simulation) and export it",
        description="Plan the minimum-jerk trajectory and camera references of a scenario; write "
        "trajectory.json, samples.csv, metrics.json and plan.png; print a table per leg.")
    p.add_argument("scenario", metavar="SCENARIO", help="scenario YAML file")
    p.add_argument("--out", type=output_path, metavar="DIR", help="output folder (default: renders/<scenario>)")
    p.add_argument("--horizon", type=_horizon_arg, metavar="N",
                   help="receding waypoint horizon N_H, overriding the scenario's (0: the whole plan)")
    p.add_argument("--restarts", action="store_true", help=_RESTARTS_HELP)
    p.add_argument("--allow-violations", action="store_true",
                   help="where no times of flight meet a limit, write the plan anyway with a warning "
                   "(default: exit 2 naming the leg and the limit)")
    p.add_argument("--camera-rounds", type=_horizon_arg, metavar="K",
                   help="re-plans with stretched legs after the exact camera-rate check (default 4)")
    p.add_argument("--no-plot", action="store_true", help="skip plan.png")
    _add_budget_arg(p)
    p.set_defaults(func=_run_plan)


# --------------------------------------------------------------------------- run
def _run_run(args: argparse.Namespace) -> int:
    from .run import RunOptions, run_scenario

    scn = _load(args.scenario, args.budget)
    out = args.out or _default_out(args.scenario)
    opts = RunOptions(video=False if args.no_video else None, controller=args.controller, horizon=args.horizon,
                      restarts=args.restarts, width=args.width, height=args.height, fps=args.fps, quality=True if args.quality else None,
                      progress=not args.no_progress, rerun=args.rerun, online=args.online,
                      planner_slowdown=args.planner_slowdown, camera=args.camera)
    res = run_scenario(scn, out, opts)
    _print_summary(scn, res.metrics, out)
    if args.rerun:
        print(f"wrote {out}/flight.rrd (open it with: rerun {out}/flight.rrd)")
    _warn_camera_rate(args.scenario, res.metrics["plan"])
    bad = scn.expect.violations(res.metrics)
    if bad:
        for b in bad:
            print(f"{args.scenario}: expect: {b}", file=sys.stderr)
        return EXIT_EXPECT_FAILED if args.strict else EXIT_OK
    return EXIT_OK


def _fmt(x, spec: str = ".2f") -> str:
    return "-" if x is None else format(x, spec)


def _print_summary(scn, metrics: dict, out: str) -> None:
    p, f = metrics["plan"], metrics["flight"]
    on = p.get("online")
    # run --online: the plan part is the trajectory flown, the kept pieces of the windows planned in
    # flight (compute_s: their planning time), the offline plan's under "offline"; a flight cut short
    # before every window was planned kept the offline plan's outputs
    flown_online = p.get("source") == "online"
    if flown_online:
        first = ("plan duration", f"{p['duration_s']:.2f} s (flown online)", "planned in",
                 f"{p['compute_s'] * 1e3:.0f} ms (the windows)")
    else:
        first = ("offline plan" if on else "plan duration", f"{p['duration_s']:.2f} s", "planned in",
                 f"{p['compute_s'] * 1e3:.0f} ms")
    rows = [
        first,
        ("framing RMS", f"{_fmt(f.get('framing_rms_deg'))} deg", "framing max", f"{_fmt(f.get('framing_max_deg'))} deg"),
        ("framing RMS (POI)", f"{_fmt(f.get('framing_rms_px'), '.1f')} px", "jolt score", f"{_fmt(f.get('jolt_score'), '.1f')} deg/s^3"),
        ("tracking RMS", f"{_fmt(f.get('tracking_rms_m'), '.3f')} m", "real-time factor", f"{_fmt(f.get('real_time_factor'), '.1f')} x"),
    ]
    if f.get("min_height_m") is not None:
        rows.append(("lowest point", f"{f['min_height_m']:.3f} m above the ground", "at", f"{f['min_height_t_s']:.2f} s"))
    img = f.get("image")
    if img:
        rows.append(("marker vs projection", f"{img['marker_vs_projection_rms_px']:.2f} px RMS",
                     "measured framing", f"{img['framing_rms_px_measured']:.1f} px RMS"))
    if "image_jolt_score" in f:
        rows.append(("image jolt score", f"{f['image_jolt_score']:.1f} deg/s^2", "gimbal clamped",
                     f"{100 * (f.get('clamped_fraction') or 0):.1f} %"))
    if on:
        windows = f"{len(on['windows'])}, {on['interrupted']} interrupted, {on['deadline_misses']} late"
        if flown_online:
            rows.append(("offline plan", f"{on['offline_duration_s']:.2f} s, planned in "
                         f"{p['offline']['compute_s'] * 1e3:.0f} ms", "online / offline", f"{on['duration_ratio']:.3f} x"))
            rows.append(("windows", windows, "", ""))
        else:
            rows.append(("flown online", f"{on['duration_s']:.2f} s (cut short)", "windows", windows))
    w = [max(len(r[i]) for r in rows) for i in range(4)]
    print(f"{scn.name} [{f['controller']}]")
    for r in rows:
        print("  " + "  ".join(c.ljust(w[i]) for i, c in enumerate(r)))
    files = "trajectory.json, samples.csv, flight.csv, metrics.json, plan.png, flight.png, report.html"
    print(f"wrote {out}/{{{files}{', onboard.mp4' if f.get('video') else ''}}}")


def add_run_command(sub: argparse._SubParsersAction) -> None:
    from .control.controllers import CONTROLLERS as CONTROLLER_VARIANTS  # the one table, without the flight loop's imports

    p = sub.add_parser(
        "run", help="plan, fly, film and score a scenario",
        description="Plan the scenario, fly it in MuJoCo under the cascaded controller and the camera "
        "controller, render the onboard video and score framing and jolts. Writes onboard.mp4, "
        "flight.csv, metrics.json, trajectory.json, samples.csv, plan.png and flight.png.")
    p.add_argument("scenario", metavar="SCENARIO", help="scenario YAML file")
    p.add_argument("--out", type=output_path, metavar="DIR", help="output folder (default: renders/<scenario>)")
    p.add_argument("--no-video", action="store_true", help="fly headless (geometric scores only)")
    p.add_argument("--controller", choices=list(CONTROLLER_VARIANTS),
                   help="heading controller (default: the scenario's, else foh_mpc)")
    from .sim.camera import CAMERA_MODELS

    p.add_argument("--camera", choices=list(CAMERA_MODELS),
                   help="camera model (default: the scenario's camera.model, else eis; ideal: the paper's "
                        "virtual gimbal)")
    p.add_argument("--horizon", type=_horizon_arg, metavar="N", help="receding horizon override (0: whole plan)")
    p.add_argument("--restarts", action="store_true", help=_RESTARTS_HELP)
    p.add_argument("--width", type=int, help="video width [px] (even)")
    p.add_argument("--height", type=int, help="video height [px] (even)")
    p.add_argument("--fps", type=int, help="video frame rate")
    p.add_argument("--quality", action="store_true", help="shadows, reflections and multisampling (slow on a CPU)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--strict", action="store_true", help="exit 1 when a bound of the scenario's expect: block fails")
    p.add_argument("--rerun", action="store_true", help="also write flight.rrd, a Rerun recording (extra: longtake[rerun])")
    p.add_argument("--online", action="store_true",
                   help="plan the receding windows in flight, each when a waypoint is validated (Sec. III-C; "
                        "N_H: --horizon, else the scenario's, else 3)")
    p.add_argument("--planner-slowdown", type=positive_float, default=1.0, metavar="K",
                   help="online: a window costs its wall planning time times K in simulated time (default 1)")
    _add_budget_arg(p)
    p.set_defaults(func=_run_run)


# --------------------------------------------------------------------------- tune
def _int_list(text: str) -> list[int]:
    try:
        vals = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {text!r}") from None
    if not vals or any(v < 1 for v in vals):
        raise argparse.ArgumentTypeError(f"expected positive integers, got {text!r}")
    return vals


def _run_tune(args: argparse.Namespace) -> int:
    from .tune import run_tune

    from .control.tuning import TuningSpec
    from .control.virtual_model import VirtualModelParams

    from .outputs import check_writable

    if args.figures:  # refused before the search, which can take minutes
        check_writable(args.figures, folder=True, option="--figures")
    model = VirtualModelParams.third_order() if args.order == 3 else VirtualModelParams()
    kw = dict(hp_values=args.hp, hu_values=args.hu, particles=args.particles, iterations=args.iterations,
              seed=args.seed, out_path=args.out, workers=args.workers, show_progress=not args.no_progress,
              spec=TuningSpec(model=model))
    if args.engine == "local" and not args.address and args.workers == 1:
        res = run_tune(**kw)  # in this process
    else:  # the sweep's engines: the local pool kept over the whole grid, or Ray
        from .sweep.engines import make_engine

        with make_engine(args.engine, args.workers, args.address) as engine:
            res = run_tune(**kw, engine=engine)
    print(f"{'H_p':>4} {'H_u':>4} {'cost':>10} {'time [s]':>9}")
    for g in res.grid:
        print(f"{g.hp:>4} {g.hu:>4} {g.cost:>10.4g} {g.elapsed_s:>9.1f}")
    b = res.best
    print(f"best: {b.to_dict()} (cost {res.best_cost:.4g}), {res.elapsed_s:.1f} s in all")
    if res.out_path is not None:
        print(f"wrote {res.out_path}")
    if args.figures:
        from .figures import make_figures

        for path in make_figures(args.figures, b):
            print(f"wrote {path}")
    return EXIT_OK


def add_tune_command(sub: argparse._SubParsersAction) -> None:
    from .control import DEFAULT_TUNED_PATH

    p = sub.add_parser(
        "tune", help="PSO tuning of the heading MPC weights (Sec. V-A)",
        description="Tune the four MPC weights by particle swarm optimisation on ideal step and ramp "
        "responses, for each (H_p, H_u) of a grid; write the best settings (used by `run` by default).")
    p.add_argument("--hp", type=_int_list, default=[10], help="prediction horizons, e.g. 8,10,12 (default 10)")
    p.add_argument("--hu", type=_int_list, default=[3], help="control horizons, e.g. 2,3 (default 3)")
    p.add_argument("--particles", type=int, default=32)
    p.add_argument("--iterations", type=int, default=60)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--order", type=int, choices=(2, 3), default=2,
                   help="virtual heading model: 2 (psi, r; D != 0, the default) or 3 (psi, r, r_dot; D = 0)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: every core)")
    from .sweep.command import add_engine_arguments

    add_engine_arguments(p, workers=False)
    p.add_argument("--out", type=output_path, default=str(DEFAULT_TUNED_PATH), help=f"settings file (default {DEFAULT_TUNED_PATH})")
    p.add_argument("--figures", type=output_path, metavar="DIR", help="also write Fig. 8 and Fig. 9 as PNG into DIR")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_run_tune)


# --------------------------------------------------------------------------- main
def _debug_parent() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                   help="print the traceback of an error as well as its line")
    return p


class _Parser(argparse.ArgumentParser):
    """argparse with a usage error on one line (``longtake plan: --horizon: ... (see --help)``)."""

    def error(self, message: str):
        self.exit(EXIT_USER_ERROR, f"{self.prog}: {' '.join(message.split())} (see {self.prog} --help)\n")


#: every subcommand, in the order of ``--help``: the module (None: this one) and the function that
#: registers it. A command's module is imported when its parser is built: ``longtake plan`` builds
#: only its own (the sweep's engines import multiprocessing: about 0.05 s of the command's start).
_COMMANDS = {
    "check": (None, "add_check_command"),
    "plan": (None, "add_plan_command"),
    "run": (None, "add_run_command"),
    "tune": (None, "add_tune_command"),
    "sweep": ("longtake.sweep.command", "add_sweep_command"),
    "import": ("longtake.missions.cli", "add_import_command"),
    "export": ("longtake.missions.cli", "add_export_command"),
    "report": ("longtake.report_command", "add_report_command"),
}


def _command_of(argv: Sequence[str]) -> str | None:
    """The subcommand ``argv`` runs where the parser of that one alone parses it as the whole
    parser would: its first word, behind the main parser's own options only (no ``--help``)."""
    for a in argv:
        if a in ("--debug", "--version"):
            continue
        return a if a in _COMMANDS else None
    return None


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``longtake`` parser: every subcommand, or ``command``'s alone (what :func:`main`
    builds for a command line naming one: the others' modules are not imported)."""
    parser = _Parser(
        prog="longtake",
        description="Autonomous aerial long takes: plan, fly and film cinematographic flight plans in MuJoCo.",
        epilog="Exit codes: 0 ok, 1 an expect: bound failed (run --strict), 2 bad input or an infeasible plan, "
        "3 the flight failed, 70 a bug, 130 interrupted.",
    )
    parser.add_argument("--version", action="version", version=f"longtake {__version__}")
    parser.add_argument("--debug", action="store_true", help="print the traceback of an error as well as its line")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    # every subcommand takes --debug too (after its name); a subparser made by add_parser gets
    # the parent's arguments through ``parents=``, so patch add_parser once here
    add = sub.add_parser

    def add_parser(name, **kw):
        kw.setdefault("parents", []).append(_debug_parent())
        return add(name, **kw)

    sub.add_parser = add_parser
    import importlib

    for name, (module, function) in _COMMANDS.items():
        if command is None or name == command:
            register = globals()[function] if module is None else getattr(importlib.import_module(module), function)
            register(sub)
    return parser


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like Ctrl-C so that every cleanup runs."""


def _on_sigterm(signum, frame):
    raise _Terminated()


@contextlib.contextmanager
def _signals_as_interrupt(interrupts: list):
    """SIGTERM raises :class:`_Terminated`; a SIGINT is recorded in ``interrupts`` and raises
    KeyboardInterrupt (:func:`longtake.interrupts.sigints_counted`): a command's own lazy imports
    (scipy.sparse of a whole plan, matplotlib where the plot worker died) can turn a Ctrl-C into
    an ImportError, which is still the user's interrupt."""
    try:
        old = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: leave the signals as they are
        yield
        return
    try:
        with sigints_counted(interrupts):
            yield
    finally:
        signal.signal(signal.SIGTERM, old)


#: options whose value may start with a minus sign followed by a digit and a comma (a southern
#: latitude, ``--home -33.86,151.21,0``), which argparse would take for an option of its own
_SIGNED_LIST_OPTIONS = ("--home",)


def _join_signed_values(argv: Sequence[str]) -> list[str]:
    """``--home -33.8,151.2`` as ``--home=-33.8,151.2`` (argparse reads ``-33.8`` alone as a number
    but ``-33.8,151.2`` as an unknown option)."""
    out: list[str] = []
    it = iter(argv)
    for a in it:
        if a in _SIGNED_LIST_OPTIONS:
            nxt = next(it, None)
            if nxt is not None and len(nxt) > 1 and nxt[0] == "-" and (nxt[1].isdigit() or nxt[1] == "."):
                out.append(f"{a}={nxt}")
                continue
            out.append(a)
            if nxt is not None:
                out.append(nxt)
            continue
        out.append(a)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code (see ``build_parser``'s epilog and ``longtake.errors``)."""
    argv = _join_signed_values(sys.argv[1:] if argv is None else list(argv))
    parser = build_parser(_command_of(argv))
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse: --help, --version, or a usage error (code 2)
        return int(e.code) if isinstance(e.code, int) else (0 if e.code is None else EXIT_USER_ERROR)
    if not hasattr(args, "debug"):
        args.debug = False
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_USER_ERROR
    file = getattr(args, "scenario", None)
    interrupts: list[int] = []
    with _signals_as_interrupt(interrupts):
        try:
            return int(args.func(args))
        except LongtakeError as e:
            if args.debug:
                traceback.print_exc()
            print(_error_line(e.located(file=file)), file=sys.stderr)
            return e.exit_code
        except KeyboardInterrupt as e:
            if args.debug:
                traceback.print_exc()
            what = "terminated (SIGTERM)" if isinstance(e, _Terminated) else "interrupted"
            print(f"{file + ': ' if file else ''}{what}; nothing was written under a final name", file=sys.stderr)
            return EXIT_INTERRUPTED
        except BrokenPipeError:  # stdout closed early (longtake check ... | head)
            import os

            with contextlib.suppress(OSError, ValueError):
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, sys.stdout.fileno())  # so that the exit's flush does not fail again
            return EXIT_OK
        except Exception as e:
            if args.debug:
                traceback.print_exc()
            if interrupts:  # an error a Ctrl-C caused (an interrupted import): the interrupt
                print(f"{file + ': ' if file else ''}interrupted; nothing was written under a final name", file=sys.stderr)
                return EXIT_INTERRUPTED
            print(_internal_line(e, file), file=sys.stderr)
            return EXIT_INTERNAL_ERROR


def preload(argv: Sequence[str] | None = None) -> None:
    """Import what the command of ``argv`` runs on: numpy, scipy and the planner
    (``longtake.pipeline``) and the command's own module. :mod:`longtake.entry` calls it under
    its Ctrl-C guard, as when this module imported them all: a Ctrl-C there is one line and exit
    130, where one landing in an extension module's initialisation inside a command marks the
    interpreter to end by SIGINT (-2) whatever the command returns."""
    import importlib

    command = _command_of(_join_signed_values(sys.argv[1:] if argv is None else list(argv)))
    if command is None:  # --version, --help, no or an unknown command: nothing of the planner runs
        return
    importlib.import_module("longtake.pipeline")
    module = _COMMANDS.get(command, (None, None))[0]
    if module is not None:
        importlib.import_module(module)


def exit_process(code: int) -> None:
    """End the process with ``code`` once its command has returned, without the interpreter's
    teardown of every module (0.07-0.12 s of ``longtake plan`` after numpy and scipy): the exit
    handlers (``atexit``) run and the standard streams are flushed first, as at a normal exit.
    Where a thread other than the main one (and not a daemon) still runs, the usual exit, which
    waits for it."""
    import atexit
    import os
    import threading

    run_exit_handlers = getattr(atexit, "_run_exitfuncs", None)
    others = [t for t in threading.enumerate() if t is not threading.main_thread() and not t.daemon and t.is_alive()]
    if run_exit_handlers is None or others:
        sys.exit(code)
    run_exit_handlers()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # closed, or a reader gone (| head): nothing more to say
            pass
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    exit_process(main())
