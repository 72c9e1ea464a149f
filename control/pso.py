"""Particle Swarm Optimisation (Sec. V-A): a seeded, deterministic, parallel global-best PSO.

The swarm's costs are evaluated in parallel on every core: the particles are split into a fixed
sequence of chunks of at most ``SWARM_CHUNK`` particles (:func:`swarm_chunks`, whatever the
number of workers), mapped in order over a process pool whose workers hold the cost function
(installed once by the pool initialiser), and the results concatenated in the same order. All
randomness is drawn in the parent from one ``numpy.random.Generator``, so a seed gives the same
swarm, bit for bit, whatever the number of workers.
"""
from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from tqdm import tqdm

from longtake.control.virtual_model import HeadingControlError

CostFn = Callable[[np.ndarray], np.ndarray]
"""cost_fn(X) -> costs: X (P, d) positions, costs (P,) (lower is better)."""


@dataclass(frozen=True)
class PSOParams:
    """particles, iterations; inertia w, cognitive c1 and social c2 coefficients (Clerc's
    constriction values by default); v_max: velocity bound as a fraction of each range."""

    particles: int = 24
    iterations: int = 40
    inertia: float = 0.7298
    c_cognitive: float = 1.49618
    c_social: float = 1.49618
    v_max: float = 0.25

    def __post_init__(self) -> None:
        if int(self.particles) != self.particles or self.particles < 2:
            raise HeadingControlError(f"PSO needs at least 2 particles, got {self.particles}")
        if int(self.iterations) != self.iterations or self.iterations < 1:
            raise HeadingControlError(f"PSO needs at least 1 iteration, got {self.iterations}")
        if not 0.0 < self.v_max <= 1.0:
            raise HeadingControlError(f"v_max is a fraction of the search range in (0, 1], got {self.v_max}")


@dataclass(frozen=True)
class PSOResult:
    """x_best (d,), f_best, history: best cost after each iteration, evaluations: cost calls."""

    x_best: np.ndarray
    f_best: float
    history: np.ndarray
    evaluations: int = field(default=0)


_WORKER_FN: CostFn | None = None


def _install(fn: CostFn) -> None:
    global _WORKER_FN
    _WORKER_FN = fn


#: particles per chunk of the swarm. A cost function vectorised over its chunk's rows can round a
#: row differently with the number of rows (BLAS kernels block rows: on an AMD EPYC's OpenBLAS a
#: 6-particle chunk and two of 3 differed in the last bit), so the chunks do not depend on the
#: number of workers
SWARM_CHUNK = 8


def swarm_chunks(X: np.ndarray) -> list[np.ndarray]:
    """The swarm ``X`` (P, D) in consecutive chunks of at most :data:`SWARM_CHUNK` rows."""
    return np.array_split(X, max(1, -(-len(X) // SWARM_CHUNK)))


def _run_chunk(X: np.ndarray) -> np.ndarray:
    assert _WORKER_FN is not None
    return np.asarray(_WORKER_FN(X), dtype=float)


class ParallelEvaluator:
    """Evaluate a picklable cost function on chunks of particles, in a fixed order.

    workers: processes (None: every core; 1: in this process). Use as a context manager.
    """

    def __init__(self, fn: CostFn, workers: int | None = None) -> None:
        self.fn = fn
        self.workers = int(workers or os.cpu_count() or 1)
        if self.workers < 1:
            raise HeadingControlError(f"workers must be >= 1, got {workers}")
        self._pool: ProcessPoolExecutor | None = None

    def __enter__(self) -> "ParallelEvaluator":
        if self.workers > 1:
            self._pool = ProcessPoolExecutor(self.workers, initializer=_install, initargs=(self.fn,))
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def __call__(self, X: np.ndarray) -> np.ndarray:
        chunks = swarm_chunks(X)
        if self._pool is None:
            return np.concatenate([np.asarray(self.fn(c), dtype=float) for c in chunks])
        return np.concatenate(list(self._pool.map(_run_chunk, chunks)))


def pso_minimise(cost: CostFn, lower: np.ndarray, upper: np.ndarray, params: PSOParams,
                 rng: np.random.Generator, progress: tqdm | None = None) -> PSOResult:
    """Minimise cost over the box [lower, upper] with a global-best PSO.

    Positions leaving the box are clamped onto it and their velocity component zeroed.
    Non-finite costs count as +inf. ``progress``, when given, is advanced once per iteration.
    """
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    if lower.shape != upper.shape or lower.ndim != 1 or np.any(upper <= lower):
        raise HeadingControlError("PSO bounds must be 1-D arrays with upper > lower")
    d = lower.size
    span = upper - lower
    P = params.particles
    X = lower + rng.random((P, d)) * span
    V = (rng.random((P, d)) * 2.0 - 1.0) * params.v_max * span
    f = np.nan_to_num(cost(X), nan=np.inf)
    pbest, pbest_f = X.copy(), f.copy()
    g = int(np.argmin(pbest_f))
    gbest, gbest_f = pbest[g].copy(), float(pbest_f[g])
    history = np.empty(params.iterations)
    evaluations = P
    vmax = params.v_max * span
    for it in range(params.iterations):
        r1 = rng.random((P, d))
        r2 = rng.random((P, d))
        V = params.inertia * V + params.c_cognitive * r1 * (pbest - X) + params.c_social * r2 * (gbest - X)
        V = np.clip(V, -vmax, vmax)
        X = X + V
        out = (X < lower) | (X > upper)
        X = np.clip(X, lower, upper)
        V[out] = 0.0
        f = np.nan_to_num(cost(X), nan=np.inf)
        evaluations += P
        better = f < pbest_f
        pbest[better] = X[better]
        pbest_f[better] = f[better]
        g = int(np.argmin(pbest_f))
        if pbest_f[g] < gbest_f:
            gbest, gbest_f = pbest[g].copy(), float(pbest_f[g])
        history[it] = gbest_f
        if progress is not None:
            progress.update(1)
    return PSOResult(gbest, gbest_f, history, evaluations)
