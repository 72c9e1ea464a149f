"""Where the runs of a sweep (or the particles of a PSO swarm) are evaluated: a local process pool
or a Ray cluster, behind one small interface.

An engine maps a picklable function over items. ``unordered(fn, items)`` yields
``(index, ok, value)`` as each item ends (``ok`` False: ``value`` is the error, one line), so a
failure is a result, not an abort; ``map(fn, items)`` returns the values in order and raises the
first error. The function must be deterministic in its item for the engines to agree: neither
engine passes anything else to it.

- :class:`LocalEngine`: ``workers`` processes started with ``spawn`` (no state forked from the
  parent; MuJoCo and its GL context are set up afresh in each worker, which inherits
  ``MUJOCO_GL``); at most ``workers`` items are in flight. Each worker starts with
  :data:`WORKER_THREADS_ENV` (one BLAS / OpenMP thread) in its environment; the parent's is left
  as it is. The workers ignore Ctrl-C (it reaches the whole process group): the engine stops
  them (:meth:`LocalEngine.terminate`) when the iteration is interrupted or left with items in
  flight, so one Ctrl-C gives the command's one line. A worker that dies (a crash in native
  code) breaks the pool: it is started again and each item that was in flight is tried again
  alone; the one that kills its worker then is reported failed, the others run.
- :class:`RayEngine`: ``ray.init(address=...)`` connects to a running cluster (``"auto"``, or
  ``ray://host:10001``), or, with no address, starts a local Ray with ``workers`` CPUs. Each
  item is one task of one CPU; the function is put in the object store once. Needs the
  optional extra ``cluster`` (``pip install 'longtake[cluster]'``); on a cluster every node needs
  longtake installed, and the sweep's output folder on a file system they all see. Its workers
  get :data:`WORKER_THREADS_ENV` through the runtime environment (``env_vars``).

Why one thread: the engines run one item per core, and OpenBLAS (numpy's and scipy's) otherwise
starts a thread per core in every worker. On a large plan its second thread bought no wall time
for twice the CPU time, and a pool of such workers oversubscribes the cores (bench/README.md,
"Sweep workers' BLAS threads").
"""
from __future__ import annotations

import contextlib
import multiprocessing
import multiprocessing.context
import os
import signal
import threading
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Iterator, Sequence

from longtake.errors import LongtakeError

__all__ = ["Engine", "LocalEngine", "RayEngine", "make_engine", "ENGINES", "EngineError", "WORKER_THREADS_ENV"]

ENGINES = ("local", "ray")

#: the environment every worker process of an engine starts with: one thread for OpenMP, OpenBLAS
#: and MKL, read once as each library loads (before a worker's first numpy import)
WORKER_THREADS_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


class EngineError(LongtakeError):
    """An engine that cannot start (Ray missing, a cluster that cannot be reached, bad workers)."""


def _one_line(err: BaseException) -> str:
    text = " ".join(str(err).split())
    return f"{type(err).__name__}: {text}" if text else type(err).__name__


class Engine:
    """The interface: ``unordered`` and ``map``; a context manager that releases its workers."""

    name = "engine"
    workers = 1

    def unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, bool, Any]]:
        raise NotImplementedError

    def map(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> list:
        """``[fn(x) for x in items]`` on the engine's workers, in order; the first error is raised
        (as :class:`EngineError` carrying its one-line message)."""
        out: list = [None] * len(items)
        results = self.unordered(fn, items)
        try:
            for i, ok, value in results:
                if not ok:
                    raise EngineError(f"item {i} failed on the {self.name} engine: {value}")
                out[i] = value
        finally:
            results.close()   # now, not when collected: the items still in flight are stopped
        return out

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


_ENVIRON_LOCK = threading.Lock()


@contextlib.contextmanager
def _environ(values: dict[str, str]):
    """``os.environ`` with ``values`` set, restored on exit (a lock keeps two spawns apart)."""
    with _ENVIRON_LOCK:
        saved = {k: os.environ.get(k) for k in values}
        os.environ.update(values)
        try:
            yield
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v


@contextlib.contextmanager
def _sigint_deferred():
    """Hold a SIGINT that arrives in the block and deliver it to the previous handler after it
    (main thread only: elsewhere Python runs no signal handler, and the block runs as it is)."""
    held: list[int] = []
    try:
        previous = signal.signal(signal.SIGINT, lambda signum, frame: held.append(signum))
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if held:
            if callable(previous):
                previous(signal.SIGINT, None)      # default_int_handler: KeyboardInterrupt
            elif previous == signal.SIG_DFL:
                signal.raise_signal(signal.SIGINT)


class _WorkerProcess(multiprocessing.context.SpawnProcess):
    """A spawned process whose interpreter starts with :data:`WORKER_THREADS_ENV` set.

    The child's environment is copied from ``os.environ`` when it is executed, so the values are
    set for the instant of that call only: nothing imported in the child (its unpickling imports
    numpy before any pool initializer runs) can see another value, and the parent's own
    environment is back as it was once the child runs.
    """

    @staticmethod
    def _Popen(process_obj):
        # SIGINT blocked in this thread for the instant of the exec: the child starts with it
        # blocked (a Ctrl-C during its start-up cannot print a traceback there) and the pool's
        # initializer ignores it. (LocalEngine submits under _sigint_deferred, so a Ctrl-C
        # taken by another thread meanwhile is raised once the child is one of the pool's.)
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            with _environ(WORKER_THREADS_ENV):
                return multiprocessing.context.SpawnProcess._Popen(process_obj)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


class _WorkerContext(multiprocessing.context.SpawnContext):
    """The ``spawn`` context with :class:`_WorkerProcess` as its process."""

    Process = _WorkerProcess


def _preload(modules: tuple[str, ...]) -> None:
    """A worker's initializer: ignore Ctrl-C (the parent stops the pool, see
    :meth:`LocalEngine.terminate`), then import what its items will need once, before the first item."""
    import importlib

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})   # a pending one is dropped: ignored
    for name in modules:
        importlib.import_module(name)


def _noop() -> None:
    return None


class LocalEngine(Engine):
    """A pool of ``workers`` spawned processes (default: every core), kept until ``close``.

    Args:
        workers: processes (None: ``os.cpu_count()``).
        preload: modules every worker imports as it starts (e.g. ``("longtake.run",)`` for a
            sweep), so that the first item of each worker does not pay for them.
    """

    name = "local"

    def __init__(self, workers: int | None = None, preload: tuple[str, ...] = ()) -> None:
        n = (os.cpu_count() or 1) if workers is None else workers
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise EngineError(f"expected a whole number of workers >= 1, got {workers!r}", field="--workers")
        self.workers = n
        self.preload = tuple(preload)
        os.environ.setdefault("MUJOCO_GL", "egl")  # the spawned workers inherit it
        self._pool: ProcessPoolExecutor | None = None

    def _start(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(self.workers, mp_context=_WorkerContext(),
                                             initializer=_preload, initargs=(self.preload,))
        return self._pool

    def start(self) -> "LocalEngine":
        """Start every worker now (each runs ``preload``) rather than on the first items; returns
        the engine. ``unordered`` starts the pool itself when this was not called."""
        pool = self._start()
        # `workers` items submitted at once make the pool spawn `workers` processes
        try:
            with _sigint_deferred():
                futures = [pool.submit(_noop) for _ in range(self.workers)]
            for fut in futures:
                fut.result()
        except BaseException:
            self.terminate()
            raise
        return self

    def _reset(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None

    def unordered(self, fn, items):
        # At most `workers` items are in flight, so when a worker dies the items it may have been
        # running are known: each is then tried again alone, which finds the one that kills it.
        queue = deque(range(len(items)))
        suspects: deque[int] = deque()
        while queue or suspects:
            pool = self._start()
            if suspects:
                i = suspects.popleft()
                try:
                    with _sigint_deferred():
                        fut = pool.submit(fn, items[i])
                    value = fut.result()
                except BrokenProcessPool as e:
                    self._reset()
                    yield i, False, f"a worker process died running it ({_one_line(e)})"
                    continue
                except Exception as e:  # noqa: BLE001 - any failure of the item is its result
                    yield i, False, _one_line(e)
                    continue
                except BaseException:  # Ctrl-C while the suspect runs alone
                    self.terminate()
                    raise
                yield i, True, value
                continue
            inflight: dict = {}
            broken = False
            try:
                while (queue or inflight) and not broken:
                    while queue and len(inflight) < self.workers:
                        i = queue.popleft()
                        try:
                            with _sigint_deferred():  # a Ctrl-C is raised once the item is recorded
                                inflight[pool.submit(fn, items[i])] = i
                        except BrokenProcessPool:
                            queue.appendleft(i)
                            broken = True
                            break
                    if broken:
                        break
                    done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                    for fut in done:
                        i = inflight.pop(fut)
                        try:
                            value = fut.result()
                        except BrokenProcessPool:
                            broken = True
                            suspects.append(i)
                            continue
                        except Exception as e:  # noqa: BLE001 - any failure of the item is its result
                            yield i, False, _one_line(e)
                            continue
                        yield i, True, value
            except BaseException as e:
                # Ctrl-C, SIGTERM, an error of the caller's, or the caller closing this generator:
                # the workers ignore Ctrl-C and would fly their items to the end (an interrupt
                # may also come between a submit and its record in `inflight`)
                if inflight or not isinstance(e, GeneratorExit):
                    self.terminate()
                raise
            if broken:
                suspects.extend(sorted(inflight.values()))   # in flight when the pool broke
                self._reset()

    def terminate(self) -> None:
        """Stop every worker now (SIGTERM), the items in flight with them; a later item starts
        a new pool. The interrupt path: a worker ignores Ctrl-C, so that one Ctrl-C gives one
        line from the command, not a traceback from each worker."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        for proc in list(getattr(pool, "_processes", {}).values()):  # no public way before Python 3.14
            with contextlib.suppress(OSError, ValueError, AttributeError):
                proc.terminate()
        pool.shutdown(wait=True, cancel_futures=True)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __exit__(self, *exc) -> None:
        # leaving on an exception (Ctrl-C among them): stop the items in flight, do not wait for them
        self.terminate() if exc[0] is not None else self.close()


def _check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """Fail fast (one line) when a ``host:port`` or ``ray://host:port`` address refuses or does not
    answer a TCP connection within ``timeout_s``; Ray itself would retry for minutes. Other forms
    (``auto``, ``local``) are left to Ray."""
    import re
    import socket

    m = re.fullmatch(r"(?:ray://)?\[?([^\]\s/]+?)\]?:(\d+)/?", address.strip())
    if m is None:
        return
    host, port = m.group(1), int(m.group(2))
    try:
        socket.create_connection((host, port), timeout=timeout_s).close()
    except OSError as e:
        raise EngineError(f"cannot reach a Ray cluster at {address}: {e.strerror or e}", field="--address") from None


def _ray_call(fn, item):
    return fn(item)


class RayEngine(Engine):
    """Tasks on a Ray cluster, or on a local Ray started for the engine.

    Args:
        address: a running cluster's address (``"auto"``, ``"ray://host:10001"``); None starts a
            local Ray, stopped again by ``close``.
        workers: CPUs of the local Ray (None: every core); ignored with an address.
    """

    name = "ray"

    def __init__(self, address: str | None = None, workers: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise EngineError("the ray engine needs Ray: pip install 'longtake[cluster]'", field="--engine") from None
        self._ray = ray
        self._started = False
        env = {"env_vars": {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), **WORKER_THREADS_ENV}}
        if not ray.is_initialized():
            kw: dict[str, Any] = {"runtime_env": env, "include_dashboard": False, "logging_level": "warning",
                                  "log_to_driver": False}
            if address:
                _check_reachable(address)
                kw["address"] = address
            else:
                n = (os.cpu_count() or 1) if workers is None else workers
                if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                    raise EngineError(f"expected a whole number of workers >= 1, got {workers!r}", field="--workers")
                kw["num_cpus"] = n
            try:
                ray.init(**kw)
            except Exception as e:  # noqa: BLE001 - connection errors of every kind
                raise EngineError(f"cannot start or reach Ray{f' at {address}' if address else ''}: {_one_line(e)}",
                                  field="--address" if address else "--engine") from None
            self._started = True
        self.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        # the tasks' own runtime environment pins the threads on a Ray started by the caller too
        self._remote = ray.remote(num_cpus=1, max_retries=1,
                                  runtime_env={"env_vars": dict(WORKER_THREADS_ENV)})(_ray_call)

    def unordered(self, fn, items):
        ray = self._ray
        fn_ref = ray.put(fn)
        refs = {self._remote.remote(fn_ref, item): i for i, item in enumerate(items)}
        pending = list(refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    i = refs[ref]
                    try:
                        value = ray.get(ref)
                    except Exception as e:  # noqa: BLE001 - RayTaskError wraps the item's own error
                        cause = getattr(e, "cause", None)
                        yield i, False, _one_line(cause if isinstance(cause, BaseException) else e)
                        continue
                    yield i, True, value
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise

    def close(self) -> None:
        if self._started and self._ray.is_initialized():
            self._ray.shutdown()
            self._started = False


def make_engine(name: str, workers: int | None = None, address: str | None = None,
                preload: tuple[str, ...] = ()) -> Engine:
    """The engine called ``name`` (``local`` or ``ray``); ``address`` only for ``ray``; ``preload``
    only for ``local`` (see :class:`LocalEngine`)."""
    if name == "local":
        if address:
            raise EngineError("--address is for --engine ray", field="--address")
        return LocalEngine(workers, preload)
    if name == "ray":
        return RayEngine(address, workers)
    raise EngineError(f"unknown engine {name!r}; expected one of {', '.join(ENGINES)}", field="--engine")
