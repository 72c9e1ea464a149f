"""Run a sweep: every run of :func:`~longtake.sweep.spec.expand_runs` on an engine, each writing
its outputs under ``DIR/runs/<id>/``, then the results, summary and plots (``results.py``).

A run is finished when ``DIR/runs/<id>/result.json`` exists (written by the driver when the run
ended, failed runs included); a re-run of the sweep skips finished runs, so an interrupted
sweep loses only the runs in flight. A run that fails (a plan that cannot be flown, a flight
that diverges, anything else it raises) is a row with status ``failed`` and its error.
"""
from __future__ import annotations

import contextlib
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from longtake.outputs import atomic_write_text

from .engines import Engine, LocalEngine
from .spec import RunSpec, SweepSpec, expand_runs

__all__ = ["SweepResult", "run_sweep", "execute_run", "flatten_metrics", "RESULT_FILE"]

RESULT_FILE = "result.json"


@dataclass(frozen=True)
class SweepResult:
    """rows: one per run, in the sweep's order (see :func:`execute_run`); counts of the runs."""

    rows: tuple[dict, ...]
    out_dir: Path
    ran: int
    failed: int
    skipped: int
    wall_s: float
    flown_s: float

    @property
    def summary_line(self) -> str:
        """``16 runs, 1 failed, 0 skipped``."""
        return f"{len(self.rows)} runs, {self.failed} failed, {self.skipped} skipped"


def flatten_metrics(metrics: dict) -> dict[str, Any]:
    """The scalar metrics of a metrics.json object as ``{"plan.duration_s": ..., "flight.x.y": ...}``
    (lists, such as the per-leg report, are left out)."""
    out: dict[str, Any] = {}

    def walk(prefix: str, node: Any) -> None:
        if isinstance(node, dict):
            for k, v in node.items():
                walk(f"{prefix}.{k}" if prefix else str(k), v)
        elif node is None or isinstance(node, (bool, int, float, str)):
            if isinstance(node, float) and not math.isfinite(node):
                node = None
            out[prefix] = node
    for part in ("plan", "flight"):
        if isinstance(metrics.get(part), dict):
            walk(part, metrics[part])
    return out


#: what a worker imports before its first run (LocalEngine's ``preload``)
RUN_MODULES = ("longtake.run", "longtake.scenario")


def execute_run(task: tuple[RunSpec, str]) -> dict:
    """Fly one run (in a worker): parse its resolved scenario, ``run_scenario`` into
    ``out/<id>/``, and return its row: ``run_id``, ``status`` (``ok`` or ``failed``), ``error``,
    ``wall_s`` and ``metrics`` (flattened; after a failed flight, what was flown)."""
    from longtake.run import RunOptions, run_scenario
    from longtake.scenario import parse_scenario

    run, out = task
    run_dir = Path(out) / run.run_id
    t0 = time.perf_counter()
    status, error = "ok", ""
    metrics: dict = {}
    try:
        scn = parse_scenario(run.text, file=str(run.scenario_file), base_dir=run.scenario_file.parent)
        res = run_scenario(scn, run_dir, RunOptions(video=run.video, plots=run.plots, progress=False))
        metrics = res.metrics
    except Exception as e:  # noqa: BLE001 - every failure of a run is its row, never an abort
        status = "failed"
        error = f"{type(e).__name__}: {' '.join(str(e).split())}"
        mfile = run_dir / "metrics.json"
        if mfile.is_file():
            try:
                metrics = json.loads(mfile.read_text())
            except ValueError:
                metrics = {}
    return {"run_id": run.run_id, "status": status, "error": error, "wall_s": time.perf_counter() - t0,
            "metrics": flatten_metrics(metrics)}


def _row(run: RunSpec, result: dict) -> dict:
    row: dict[str, Any] = {"run_id": run.run_id, "scenario": run.scenario_name}
    for path, value in run.axis_values:
        row[path] = value
    for path, value in run.random_values:
        row[path] = value
    row["repeat"] = run.repeat
    row["status"] = result["status"]
    row["error"] = result["error"]
    row["wall_s"] = result["wall_s"]
    row.update(result["metrics"])
    return row


def _is_result(doc) -> bool:
    """Whether ``doc`` (a result.json read back) has the shape :func:`execute_run` writes."""
    return (isinstance(doc, dict) and doc.get("status") in ("ok", "failed") and isinstance(doc.get("metrics"), dict)
            and "error" in doc and "wall_s" in doc)


def _failed(run: RunSpec, error: str) -> dict:
    return {"run_id": run.run_id, "status": "failed", "error": error, "wall_s": float("nan"), "metrics": {}}


def run_sweep(spec: SweepSpec, out_dir: str | Path, engine: Engine | None = None, *, progress: bool = True,
              write: bool = True) -> SweepResult:
    """Run every unfinished run of ``spec`` on ``engine`` (default: a local pool on every core)
    and write ``results.csv``, ``summary.csv``, ``summary.md`` and ``plots/`` under ``out_dir``.

    Args:
        spec: the validated sweep.
        out_dir: the sweep's folder (created); runs go to ``out_dir/runs/<id>/``.
        engine: where the runs fly; left open (the caller owns it). None: a LocalEngine, closed here.
        progress: a progress bar with the ETA on stderr (on a terminal only).
        write: write the results files (False: only the runs and their result.json).

    Returns:
        The rows of every run of the sweep (finished before or now) and the counts.
    """
    from .results import write_results

    from longtake.outputs import check_writable, remove_stale_temporaries

    out = check_writable(out_dir, folder=True, option="--out")  # before any run flies
    created = not out.exists()
    runs_dir = out / "runs"
    runs = expand_runs(spec)
    results: dict[str, dict] = {}
    for run in runs:
        f = runs_dir / run.run_id / RESULT_FILE
        if f.is_file():
            try:
                res = json.loads(f.read_text())
            except (ValueError, RecursionError):
                continue  # half-written by an older version, or not ours: run it again
            if _is_result(res):
                results[run.run_id] = res
    skipped = len(results)
    todo = [r for r in runs if r.run_id not in results]
    own = engine is None
    engine = engine if engine is not None else LocalEngine(preload=RUN_MODULES)
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), unit="run", desc=f"{spec.name} ({engine.name}, {engine.workers} workers)",
                   disable=None, smoothing=0.1)
    failed_now = 0
    t0 = time.perf_counter()
    results_iter = engine.unordered(execute_run, [(r, str(runs_dir)) for r in todo])
    try:
        for i, ok, value in results_iter:
            run = todo[i]
            res = value if ok else _failed(run, value)
            failed_now += res["status"] != "ok"
            results[run.run_id] = res
            atomic_write_text(runs_dir / run.run_id / RESULT_FILE, json.dumps(res, indent=1, allow_nan=True))
            if bar is not None:
                bar.set_postfix(failed=failed_now, refresh=False)
                bar.update(1)
    finally:
        results_iter.close()  # on Ctrl-C: the runs in flight stop now (their workers ignore it)
        if bar is not None:
            bar.close()
        if own:
            engine.close()
        remove_stale_temporaries(runs_dir)  # the output sets of runs stopped in flight
        rows = tuple(_row(r, results[r.run_id]) for r in runs if r.run_id in results)
        if write and rows:
            write_results(out, spec, rows)
        if created and not rows:  # stopped before any run ended: no empty folders left either
            for d in (runs_dir, out):
                with contextlib.suppress(OSError):
                    d.rmdir()
    wall = time.perf_counter() - t0
    failed = sum(1 for r in rows if r["status"] != "ok")
    now = {t.run_id for t in todo}
    flown = sum(float(r.get("flight.flown_s") or 0.0) for r in rows if r["run_id"] in now)
    return SweepResult(rows=rows, out_dir=out, ran=len(todo), failed=failed, skipped=skipped, wall_s=wall,
                       flown_s=flown)
