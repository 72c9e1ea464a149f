"""plan.png drawn in a process of its own, beside the planning (``longtake plan``, issue 12 part 5).

Outside the planner, matplotlib's import (0.65 s on this 2-core machine) and the figure (about
0.9 s for 200 legs) are the largest part of ``longtake plan``'s wall time. Where a second core
exists, a spawned process imports matplotlib while the plan is computed and draws plan.png
while this process writes the other outputs and report.html (which links plan.png as coming);
the command waits for it before the output set is put in place, so nothing changes for the
reader of the folder. With one core, or where no process can be started, plan.png is drawn here, as
before. An error while drawing is raised here, as it would have been.

The worker is a daemon :class:`multiprocessing.Process` on a pipe (not a process pool): once its
figure is in, it is not waited for (a pool's shutdown waited 0.26 s for the interpreter to end).
"""
from __future__ import annotations

import multiprocessing
import os
from pathlib import Path

__all__ = ["PlotWorker"]


def _serve(conn) -> None:
    """The worker: matplotlib (Agg) and longtake.report first, then one figure per request.

    Ctrl-C is the command's to handle (it stops this process): ignored here, so that it prints
    no traceback of its own."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from longtake.report import plot_plan, pyplot

    pyplot()
    while True:
        try:
            req = conn.recv()
        except EOFError:
            return
        if req is None:
            return
        path, result, camera = req
        try:
            plot_plan(path, result, camera)
            conn.send(None)
        except BaseException as e:  # noqa: BLE001 - the error goes back to the command, which raises it
            conn.send(e)


class Drawing:
    """A figure being drawn by the worker; ``result()`` waits for it and raises its error."""

    def __init__(self, conn) -> None:
        self._conn = conn

    def result(self) -> None:
        try:
            err = self._conn.recv()
        except EOFError:
            raise OSError("the process drawing plan.png ended without it") from None
        if err is not None:
            raise err


class PlotWorker:
    """One spawned process drawing plan.png; ``start()`` before planning, ``submit`` after.

    Use as a context manager: the process is stopped on exit (a Ctrl-C also reaches it: it is in
    the command's process group).
    """

    def __init__(self) -> None:
        self._proc = None
        self._conn = None

    def start(self) -> "PlotWorker":
        """Spawn the process now (its imports overlap the planning); nothing on a single core."""
        if (os.cpu_count() or 1) < 2 or self._proc is not None:
            return self
        os.environ.setdefault("MPLBACKEND", "Agg")
        try:
            ctx = multiprocessing.get_context("spawn")
            here, there = ctx.Pipe()
            proc = ctx.Process(target=_serve, args=(there,), daemon=True, name="longtake-plot")
            proc.start()
        except OSError:
            return self
        there.close()
        self._proc, self._conn = proc, here
        return self

    def submit(self, path: Path, result, camera) -> Drawing | None:
        """plan.png of ``result`` and ``camera`` at ``path``, drawn by the worker (a
        :class:`Drawing` to wait for), or None where no worker runs (the caller draws it)."""
        if self._proc is None:
            return None
        try:
            self._conn.send((str(path), result, camera))
        except (OSError, EOFError):  # the worker is gone: draw it here
            self.close()
            return None
        return Drawing(self._conn)

    def close(self) -> None:
        """Stop the worker without waiting for its interpreter to end."""
        if self._proc is not None:
            try:
                self._conn.send(None)
            except (OSError, EOFError):
                pass
            self._conn.close()
            if self._proc.is_alive():
                self._proc.terminate()
            self._proc = self._conn = None

    def __enter__(self) -> "PlotWorker":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
