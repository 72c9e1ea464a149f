"""plan.png drawn in a process of its own, beside the planning (``longtake plan``).

Outside the planner, matplotlib's import and the figure are the largest part of ``longtake
plan``'s wall time (bench/results/horizon.md). Where a second core exists, a worker process is started once the planner is imported (started before, its
import competed with the command's own on a loaded machine); while this process plans, it
imports matplotlib and :mod:`longtake.reports.plan_figure` (not the planner: it is sent arrays and
strings) and makes the figure of what the flight plan alone fixes
(:class:`~longtake.reports.plan_figure.PlanFigure`: axes, labels, waypoints, names, corridors, tick
objects); once the plan is in, it adds the curves and saves plan.png while this process writes
the other outputs and report.html (which links plan.png as coming). The command waits for it
before the output set is put in place, so the folder is the same either way. With one core,
or where no process can be started, plan.png is drawn in this process. An error while drawing
is raised in this process too.

The worker is a plain ``python -c`` child on two pipes, messages pickled with a length in front
(not a :mod:`multiprocessing` process: a spawned process first imports the command's main
module, ``longtake.commands.main`` and all it imports, and the command would import
:mod:`multiprocessing` too). Once its figure is in, it is killed, not waited for.
"""
from __future__ import annotations

import os
import pickle
import struct
import subprocess
import sys
import threading
from pathlib import Path

__all__ = ["PlotWorker", "Drawing"]

_HEADER = struct.Struct("!Q")

#: the child's program: the parent's import path first (as multiprocessing's spawn passes it),
#: then the loop of :func:`_serve`
_BOOT = ("import sys, pickle, struct; n, = struct.unpack('!Q', sys.stdin.buffer.read(8)); "
         "sys.path[:] = pickle.loads(sys.stdin.buffer.read(n)); "
         "from longtake.reports.plot_worker import _serve; _serve()")


def _frame(obj) -> bytes:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    return _HEADER.pack(len(data)) + data


def _send(fh, obj) -> None:
    fh.write(_frame(obj))
    fh.flush()


def _read_exactly(fh, n: int) -> bytes:
    buf = bytearray()
    while len(buf) < n:
        chunk = fh.read(n - len(buf))
        if not chunk:
            raise EOFError
        buf += chunk
    return bytes(buf)


def _recv(fh):
    (n,) = _HEADER.unpack(_read_exactly(fh, _HEADER.size))
    return pickle.loads(_read_exactly(fh, n))


def _picklable(err: BaseException) -> BaseException:
    """``err`` if it survives pickling, else a RuntimeError naming it (the command's line)."""
    try:
        pickle.loads(pickle.dumps(err))
        return err
    except Exception:  # noqa: BLE001 - an exception that does not pickle still has to be told
        return RuntimeError(f"{type(err).__name__}: {err}")


def _serve() -> None:
    """The worker: read requests on stdin, answer on (the original) stdout.

    Requests (arrays, strings and numbers: this process imports matplotlib and
    :mod:`longtake.reports.plan_figure`, not the planner): ``("plan", sketch)`` (make the figure of what
    the :class:`~longtake.reports.plan_figure.PlanSketch` fixes), ``("draw", path, curves, sketch)``
    (finish it with the :class:`~longtake.reports.plan_figure.PlanCurves` and save it; ``sketch``: None
    for the figure made, else the one to make first; answered with None or the error), None
    (end). Ctrl-C is the command's to handle (it stops this process): ignored here, so that it
    prints no traceback of its own. What the libraries print goes to stderr, never into the
    answers."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    requests = sys.stdin.buffer
    answers = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    from longtake.reports.plan_figure import PlanFigure, pyplot

    pyplot()
    figure, failed = None, None
    while True:
        try:
            req = _recv(requests)
        except EOFError:
            return
        if req is None:
            return
        if req[0] == "plan":
            try:
                figure, failed = PlanFigure(req[1]).make_ticks(), None
            except BaseException as e:  # noqa: BLE001 - said when the figure is asked for
                figure, failed = None, e
            continue
        _, path, curves, sketch = req
        try:
            if sketch is not None:
                if figure is not None:
                    figure.close()
                figure, failed = PlanFigure(sketch), None
            if failed is not None:
                raise failed
            figure.finish(path, curves)
            _send(answers, None)
        except BaseException as e:  # noqa: BLE001 - the error goes back to the command, which raises it
            _send(answers, _picklable(e))
        figure, failed = None, None


class Drawing:
    """A figure being drawn by the worker; ``result()`` waits for it and raises its error."""

    def __init__(self, answers) -> None:
        self._answers = answers

    def result(self) -> None:
        try:
            err = _recv(self._answers)
        except (EOFError, OSError):
            raise OSError("the process drawing plan.png ended without it") from None
        if err is not None:
            raise err


class PlotWorker:
    """One worker process drawing plan.png: ``start()`` as early as can be, ``prepare(plan)``
    before planning, ``submit`` after.

    Use as a context manager: the process is stopped on exit (a Ctrl-C also reaches it: it is in
    the command's process group, and ignores it; the command's exit ends it).
    """

    def __init__(self) -> None:
        self._proc: subprocess.Popen | None = None
        self._plan = None
        self._sent = False
        self._writer: threading.Thread | None = None

    def start(self, plan=None) -> "PlotWorker":
        """Start the process now (its imports overlap what this process does meanwhile: its own
        imports, the planning); nothing on a single core. ``plan``: as :meth:`prepare`."""
        if (os.cpu_count() or 1) < 2 or self._proc is not None:
            if plan is not None:
                self.prepare(plan)
            return self
        env = dict(os.environ)
        env.setdefault("MPLBACKEND", "Agg")
        # one BLAS thread: the figure needs none, and numpy's OpenBLAS would start a pool of its
        # own beside the command's
        env.setdefault("OPENBLAS_NUM_THREADS", "1")
        try:
            proc = subprocess.Popen([sys.executable, *subprocess._args_from_interpreter_flags(), "-c", _BOOT],
                                    stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, close_fds=True)
        except OSError:
            return self
        self._proc = proc
        try:
            _send(proc.stdin, list(sys.path))  # a few hundred bytes: the pipe holds them
        except (OSError, ValueError):  # gone already: drawn here
            self.close()
            return self
        if plan is not None:
            self.prepare(plan)
        return self

    def prepare(self, plan) -> "PlotWorker":
        """The flight plan about to be planned: the worker makes its figure meanwhile (once; where
        no worker runs, nothing)."""
        if self._proc is None or self._writer is not None:
            return self
        from longtake.reports.plots import plan_sketch

        # pickled here, before the planning, not by the thread (which raced the planner filling
        # the plan's cached positions: "dictionary changed size during iteration")
        data = _frame(("plan", plan_sketch(plan)))
        stdin = self._proc.stdin

        def write() -> None:  # a plan of more than a pipe's 64 KiB waits for the worker to read it
            try:
                stdin.write(data)
                stdin.flush()
                self._sent = True
            except (OSError, ValueError):  # the worker is gone (or stopped): submit says so
                pass

        self._plan = plan
        self._writer = threading.Thread(target=write, name="longtake-plot-request", daemon=True)
        self._writer.start()
        return self

    def submit(self, path: Path, result, camera) -> Drawing | None:
        """plan.png of ``result`` and ``camera`` at ``path``, drawn by the worker (a
        :class:`Drawing` to wait for), or None where no worker runs (the caller draws it)."""
        if self._proc is None:
            return None
        if self._writer is not None:
            self._writer.join()
        from longtake.reports.plots import plan_curves, plan_sketch

        curves = plan_curves(result, camera)
        sketch = None if self._sent and result.plan is self._plan else plan_sketch(result.plan)
        try:
            _send(self._proc.stdin, ("draw", str(path), curves, sketch))
        except (OSError, ValueError):  # the worker is gone: draw it here
            self.close()
            return None
        return Drawing(self._proc.stdout)

    def close(self) -> None:
        """Stop the worker: it has nothing to finish once its answer is in (nor when the command
        fails or is interrupted: the output set's temporary folder, where it writes, is removed
        after this)."""
        proc, self._proc, self._plan = self._proc, None, None
        if proc is None:
            return
        if proc.poll() is None:
            proc.kill()
        if self._writer is not None:
            self._writer.join()
            self._writer = None
        for fh in (proc.stdin, proc.stdout):
            try:
                fh.close()
            except OSError:
                pass
        proc.wait()

    def __enter__(self) -> "PlotWorker":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
