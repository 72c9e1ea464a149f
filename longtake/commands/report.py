"""``longtake report DIR...``: rebuild report.html of run, plan and sweep folders from their files.

A folder with a ``results.csv`` is a sweep (:mod:`longtake.reports.sweep_page`; the reports of its runs
under ``runs/`` are rebuilt too); one with a ``metrics.json`` a run or plan folder
(:mod:`longtake.reports.run_page`). Anything else is a user error: one line, exit code 2.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from longtake.errors import LongtakeError

__all__ = ["register", "run", "rebuild_report"]


def rebuild_report(folder: str | Path, *, runs: bool = True, progress: bool = False) -> list[Path]:
    """Rebuild the report of a run, plan or sweep folder; return the pages written.

    Args:
        folder: a ``longtake run``/``plan`` output folder or a ``longtake sweep`` folder.
        runs: for a sweep, also rebuild each run's report under ``runs/``.
        progress: a progress bar over a sweep's runs (on a terminal only).

    Raises:
        LongtakeError: ``folder`` is neither kind, or its files cannot be read.
    """
    from longtake.reports.run_page import write_run_report
    from longtake.reports.sweep_page import is_sweep_dir, write_sweep_report

    folder = Path(folder)
    if not folder.is_dir():
        raise LongtakeError(f"{folder}: no such folder")
    if is_sweep_dir(folder):
        written = []
        if runs and (folder / "runs").is_dir():
            run_dirs = sorted(p for p in (folder / "runs").iterdir() if (p / "metrics.json").is_file())
            if progress:
                from tqdm import tqdm

                run_dirs = tqdm(run_dirs, unit="run", desc=f"{folder.name}: run reports", leave=False, disable=None)
            for d in run_dirs:
                written.append(write_run_report(d))
        written.append(write_sweep_report(folder))  # last: its links point at the run reports
        return written
    if (folder / "metrics.json").is_file():
        return [write_run_report(folder)]
    raise LongtakeError(f"{folder}: neither a run or plan folder (metrics.json) nor a sweep folder (results.csv)")


def run(args: argparse.Namespace) -> int:
    for folder in args.folders:
        pages = rebuild_report(folder, runs=not args.no_runs, progress=not args.no_progress)
        print(f"wrote {pages[-1]}" + (f" (and {len(pages) - 1} run reports)" if len(pages) > 1 else ""))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Register ``longtake report`` on the CLI's subparsers."""
    p = sub.add_parser(
        "report", help="rebuild report.html of run, plan or sweep folders",
        description="Rebuild the self-contained report.html of a `longtake run` or `plan` output folder "
        "(from metrics.json, flight.csv, samples.csv, the plots and the video) or of a `longtake sweep` "
        "folder (from results.csv, summary.csv and plots/, with its runs' reports).")
    p.add_argument("folders", nargs="+", metavar="DIR", help="run, plan or sweep output folder(s)")
    p.add_argument("--no-runs", action="store_true", help="for a sweep, leave the runs' reports as they are")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
