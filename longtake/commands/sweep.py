"""``longtake sweep FILE --out DIR [--engine local|ray] [--workers N] [--address ADDR]``."""
from __future__ import annotations

import argparse
import dataclasses

from longtake.commands.args import output_path
from longtake.sweep.engines import ENGINES

__all__ = ["register", "run", "add_engine_arguments"]


def _workers(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {n}")
    return n


def add_engine_arguments(p: argparse.ArgumentParser, workers: bool = True) -> None:
    """``--engine``, ``--workers`` (unless the command has its own), ``--address`` (shared by
    ``sweep`` and ``tune``)."""
    p.add_argument("--engine", choices=ENGINES, default="local",
                   help="local: a process pool on this machine (default); ray: a Ray cluster (extra 'cluster')")
    if workers:
        p.add_argument("--workers", type=_workers, default=None, metavar="N",
                       help="worker processes of the local pool, or CPUs of a local Ray (default: every core)")
    p.add_argument("--address", metavar="ADDR", default=None,
                   help="a running Ray cluster to connect to (ray.init(address=ADDR), e.g. auto or ray://host:10001); "
                        "without it --engine ray starts a local Ray")


def run(args: argparse.Namespace) -> int:
    from longtake.sweep.engines import make_engine
    from longtake.sweep.runner import RUN_MODULES, run_sweep
    from longtake.sweep.spec import expand_runs, load_sweep

    spec = load_sweep(args.file)
    if args.repeats is not None:
        spec = dataclasses.replace(spec, repeats=args.repeats)
    expand_runs(spec)  # every resolved scenario valid before any worker starts
    with make_engine(args.engine, args.workers, args.address, RUN_MODULES) as engine:
        res = run_sweep(spec, args.out, engine, progress=not args.no_progress)
    print(res.summary_line)
    if res.ran:
        rate = f", {res.flown_s / res.wall_s:.1f} flown s per wall s" if res.wall_s > 0 else ""
        print(f"  ran {res.ran} on {engine.name} ({engine.workers} workers) in {res.wall_s:.1f} s{rate}")
    print(f"wrote {args.out}/results.csv, summary.csv, summary.md, plots/, report.html, runs/<id>/")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep", help="fly a study: scenarios x axes of their fields x repeats, on a process pool or Ray",
        description="Expand a sweep file (scenarios, axes over scenario field paths, random fields, repeats) "
        "into runs, fly each headless (or with video) into DIR/runs/<id>/ (id: a hash of the resolved scenario; "
        "finished runs are skipped), and write DIR/results.csv, summary.csv, summary.md and plots/. A failed "
        "run is a row with its error; the exit code is 0 when every run ended.")
    p.add_argument("file", metavar="FILE", help="sweep YAML file")
    p.add_argument("--out", type=output_path, metavar="DIR", required=True, help="output folder")
    add_engine_arguments(p)
    p.add_argument("--repeats", type=_workers, default=None, metavar="K",
                   help="override the file's repeats (a reduced study: the first K repeats, the same runs and ids)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
