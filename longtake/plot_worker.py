"""plan.png drawn in a process of its own, beside the planning (``longtake plan``, issue 12 part 5).

Outside the planner, matplotlib's import (0.65 s on this 2-core machine) and the figure (about
0.9 s for 200 legs) are the largest part of ``longtake plan``'s wall time. Where a second core
exists, a spawned process imports matplotlib while the plan is computed and draws plan.png
while this process writes the other outputs; the command waits for it before report.html (which
links plan.png) and before the output set is put in place, so nothing changes for the reader
of the folder. With one core, or where no process can be started, plan.png is drawn here, as
before. An error while drawing is raised here, as it would have been.
"""
from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path

__all__ = ["PlotWorker"]


def _preload() -> None:
    """The worker's initializer: matplotlib (Agg) and longtake.report, before the first figure."""
    from longtake.report import _pyplot

    _pyplot()


def _plot_plan(path: str, result, camera) -> str:
    from longtake.report import plot_plan

    return str(plot_plan(path, result, camera))


class PlotWorker:
    """One spawned process drawing plan.png; ``start()`` before planning, ``submit`` after.

    Use as a context manager (the process is stopped on exit, at once on an error or Ctrl-C,
    which also reaches the worker: it is in the command's process group).
    """

    def __init__(self) -> None:
        self._pool: ProcessPoolExecutor | None = None

    def start(self) -> "PlotWorker":
        """Spawn the process now (its imports overlap the planning); nothing on a single core."""
        if (os.cpu_count() or 1) < 2:
            return self
        os.environ.setdefault("MPLBACKEND", "Agg")
        try:
            self._pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"), initializer=_preload)
            self._pool.submit(int)  # the first item makes the pool spawn its process
        except OSError:
            self._pool = None
        return self

    def submit(self, path: Path, result, camera) -> Future | None:
        """plan.png of ``result`` and ``camera`` at ``path``, drawn by the worker: its future, or
        None where no worker runs (the caller then draws it itself)."""
        if self._pool is None:
            return None
        try:
            return self._pool.submit(_plot_plan, str(path), result, camera)
        except RuntimeError:  # the pool broke (its process died): draw it here
            return None

    def close(self, wait: bool = True) -> None:
        """Stop the process (``wait``: after what it is drawing; else at once, on an error)."""
        if self._pool is not None:
            self._pool.shutdown(wait=wait, cancel_futures=True)
            self._pool = None

    def __enter__(self) -> "PlotWorker":
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.close(wait=exc_type is None)
