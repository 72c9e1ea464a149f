"""`longtake tune`: PSO tuning of the heading MPC over a grid of (H_p, H_u), Sec. V-A.

For every (H_p, H_u) of the grid a seeded PSO (``control/pso.py``) searches the four log10
weights minimising the template cost of ``control/tuning.py``; the swarm is evaluated in
parallel on ``workers`` processes, or on an engine of :mod:`longtake.sweep.engines` (a local
process pool or Ray: ``longtake tune --engine ray``); the swarm is split into the same chunks in
the same order either way, so a seed gives the same result on every engine. The best settings over the grid are written to
``out_path`` (default ``control/tuned_heading.json``, which the runner reads by default), with
the whole table of results.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from longtake.control.mpc import MPCSettings
from longtake.control.pso import ParallelEvaluator, PSOParams, pso_minimise, swarm_chunks
from longtake.control.tuning import (
    DEFAULT_TUNED_PATH,
    ResponseProblem,
    TuningSpec,
    spec_to_dict,
    tuned_settings_json,
)
from longtake.control.virtual_model import HeadingControlError
from longtake.outputs import atomic_write_text, check_writable


@dataclass(frozen=True)
class GridResult:
    """One (H_p, H_u) of the grid: its best settings, cost, terms and wall time [s]."""

    hp: int
    hu: int
    settings: MPCSettings
    cost: float
    terms: dict
    elapsed_s: float

    def to_dict(self) -> dict:
        return {"hp": self.hp, "hu": self.hu, "cost": self.cost, "elapsed_s": self.elapsed_s,
                "terms": self.terms, "settings": self.settings.to_dict()}


@dataclass(frozen=True)
class TuneResult:
    """best: the settings of least cost over the grid; grid: every grid point; out_path."""

    best: MPCSettings
    best_cost: float
    grid: tuple[GridResult, ...]
    out_path: Path | None
    elapsed_s: float


class EngineEvaluator:
    """Evaluate a picklable cost function on an engine: the particles split into the chunks of
    :func:`longtake.control.pso.swarm_chunks` (the same on every engine), mapped in order,
    concatenated."""

    def __init__(self, fn, engine) -> None:
        self.fn, self.engine = fn, engine

    def __enter__(self) -> "EngineEvaluator":
        return self

    def __exit__(self, *exc) -> None:
        pass  # the engine belongs to the caller

    def __call__(self, X: np.ndarray) -> np.ndarray:
        chunks = swarm_chunks(X)
        return np.concatenate([np.asarray(c, dtype=float) for c in self.engine.map(self.fn, chunks)])


def tune_one(hp: int, hu: int, pso: PSOParams, seed: int, spec: TuningSpec = TuningSpec(),
             workers: int | None = None, progress: tqdm | None = None, engine=None) -> GridResult:
    """PSO over the four log10 weights for one (H_p, H_u); deterministic for a seed.

    engine: a :class:`longtake.sweep.engines.Engine` evaluating the swarm (None: a process pool
    of ``workers`` made for this grid point).
    """
    t0 = time.perf_counter()
    problem = ResponseProblem(hp, hu, spec)
    lo, hi = spec.log10_bounds
    rng = np.random.default_rng([int(seed), int(hp), int(hu)])
    evaluator = ParallelEvaluator(problem, workers) if engine is None else EngineEvaluator(problem, engine)
    with evaluator as evaluate:
        res = pso_minimise(evaluate, np.full(4, lo), np.full(4, hi), pso, rng, progress)
    terms = {k: float(v[0]) for k, v in problem.cost_terms(10.0 ** res.x_best[None, :]).items()}
    return GridResult(hp, hu, problem.settings(res.x_best), float(res.f_best), terms,
                      time.perf_counter() - t0)


def run_tune(hp_values=(6, 8, 10, 12, 15), hu_values=(1, 2, 3, 4, 5), particles: int = 32, iterations: int = 60,
             seed: int = 0, out_path: Path | str | None = DEFAULT_TUNED_PATH, workers: int | None = None,
             spec: TuningSpec = TuningSpec(), show_progress: bool = True, engine=None) -> TuneResult:
    """Tune the heading MPC on the grid hp_values x hu_values (pairs with hu > hp are skipped).

    engine: where the swarm is evaluated (a :class:`longtake.sweep.engines.Engine`, owned by
    the caller); None: a process pool of ``workers`` per grid point.
    Writes the best settings to out_path (None: write nothing) and returns a TuneResult.
    """
    pairs = [(int(hp), int(hu)) for hp in hp_values for hu in hu_values if hu <= hp]
    if not pairs:
        raise HeadingControlError("empty tuning grid: give hp_values and hu_values with some hu <= hp")
    for hp, hu in pairs:  # every grid point valid (hp <= HP_MAX) before the first is searched
        MPCSettings(hp=hp, hu=hu, n=spec.n, t_s=spec.t_s, model=spec.model)
    if out_path is not None:
        check_writable(out_path, option="--out")
    pso = PSOParams(particles=particles, iterations=iterations)
    t0 = time.perf_counter()
    results = []
    with tqdm(total=len(pairs) * iterations, desc="PSO tuning", unit="it", disable=not show_progress) as bar:
        for hp, hu in pairs:
            bar.set_postfix(hp=hp, hu=hu)
            results.append(tune_one(hp, hu, pso, seed, spec, workers, bar, engine))
    best = min(results, key=lambda r: (r.cost, r.hp, r.hu))
    elapsed = time.perf_counter() - t0
    path = None
    if out_path is not None:
        path = atomic_write_text(out_path, tuned_settings_json(
            best.settings, cost=best.cost, terms=best.terms, seed=int(seed), particles=int(particles),
            iterations=int(iterations), spec=spec_to_dict(spec), elapsed_s=elapsed,
            grid=[r.to_dict() for r in results]))
    return TuneResult(best.settings, best.cost, tuple(results), path, elapsed)
