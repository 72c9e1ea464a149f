"""Cost of one QP (1) solve, ``MinJerkSolver.solve(durations)`` (issue 12, part 4).

Run: ``.venv/bin/python bench/bench_min_jerk_solve.py [--quick]``.

The sequence of solves the planner evaluates is recorded on the bench plan of issue 12
(``random_plan(200, seed=0, mixed=False)``, all lock, corridors on about 30 % of the legs), with
a receding horizon N_H = 5 (204 windows of 5 legs) and as one whole-plan problem: each solver
the planner makes (its problem and options) and, in order, the durations it is asked for. Both
are then replayed through the old path (``solver_paths.PATH_BEFORE``: the scipy.sparse assembly, every
QP object sparse) and the new one (the default: dense arrays for problems of at most
``DENSE_MAX_VARS`` free variables), the two alternating solver by solver in one process, and the
script prints the time per solve (median, mean), the ratio new / old, and the largest
difference of the knot states (relative to the largest knot state of the solve). Last, the
end-to-end ``plan_trajectory`` times with the old and the new default, alternating, and the
flight durations of both. Times are CPU times of this process (``time.process_time``): the
machine is shared, and wall times there measure the other jobs as much as this one.

Not a timed test; the figures it prints are recorded in bench/results/min_jerk_solve.md.
"""
from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import one_blas_thread  # noqa: E402,F401  (one BLAS thread, before numpy loads)

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_planning import random_plan  # noqa: E402

from longtake.planning import plan_trajectory
from longtake.planning.min_jerk import MinJerkError, MinJerkSolver  # noqa: E402


from solver_paths import PATH_BEFORE as OLD, solver_path  # noqa: E402  (the path before: issue 12 part 4's start)


def record(fp, horizon):
    """Run ``plan_trajectory`` once, recording every top-level solver and its solves.

    Returns (solvers [(problem, options)], calls [(solver index, durations)], plan result)."""
    solvers, calls, ids, depth = [], [], {}, [0]
    init0, solve0 = MinJerkSolver.__init__, MinJerkSolver.solve

    def init(self, problem, **opts):
        if depth[0] == 0:
            ids[id(self)] = len(solvers)
            solvers.append((problem, dict(opts)))
        depth[0] += 1
        try:
            init0(self, problem, **opts)
        finally:
            depth[0] -= 1

    def solve(self, durations):
        if depth[0] == 0 and id(self) in ids:
            calls.append((ids[id(self)], np.array(durations, dtype=float)))
        depth[0] += 1
        try:
            return solve0(self, durations)
        finally:
            depth[0] -= 1

    MinJerkSolver.__init__, MinJerkSolver.solve = init, solve
    try:
        res = plan_trajectory(fp, horizon=horizon, camera_min_durations=np.zeros(fp.n_legs))
    finally:
        MinJerkSolver.__init__, MinJerkSolver.solve = init0, solve0
    return solvers, calls, res


def replay(solvers, calls, **override):
    """Replay the recorded solves, solver by solver, old (solver_paths.PATH_BEFORE) and new alternating.

    Returns {path: (per-solve times [s], knot states)} in call order."""
    by_solver: dict[int, list[int]] = {}
    for c, (i, _) in enumerate(calls):
        by_solver.setdefault(i, []).append(c)
    out = {name: ([0.0] * len(calls), [None] * len(calls)) for name in ("old", "new")}
    for i, (problem, opts) in enumerate(solvers):
        order = ("old", "new") if i % 2 == 0 else ("new", "old")
        for name in order:
            with solver_path(**(OLD if name == "old" else {})):
                s = MinJerkSolver(problem, **(dict(opts) | override))
            times, knots = out[name]
            for c in by_solver.get(i, []):
                t0 = time.process_time()
                try:
                    knots[c] = s.solve(calls[c][1]).knot_states
                except MinJerkError:  # infeasible durations: the search of (2) is told so
                    knots[c] = None
                times[c] = time.process_time() - t0
    return out


def compare(label: str, solvers, calls) -> None:
    out = replay(solvers, calls)
    to, tn = np.array(out["old"][0]), np.array(out["new"][0])
    both = [(a, b) for a, b in zip(out["old"][1], out["new"][1]) if a is not None and b is not None]
    diff = max(float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(a))))) for a, b in both)
    errors = [(a is None, b is None) for a, b in zip(out["old"][1], out["new"][1])]
    n_err = sum(e[0] for e in errors)
    mismatch = sum(e[0] != e[1] for e in errors)
    print(f"{label}: {len(solvers)} solvers, {len(calls)} solves")
    print(f"  per solve old: median {1e3 * np.median(to):.3f} ms, mean {1e3 * np.mean(to):.3f} ms, "
          f"total {np.sum(to):.3f} s")
    print(f"  per solve new: median {1e3 * np.median(tn):.3f} ms, mean {1e3 * np.mean(tn):.3f} ms, "
          f"total {np.sum(tn):.3f} s")
    print(f"  ratio new / old: median {np.median(tn) / np.median(to):.3f}, total {np.sum(tn) / np.sum(to):.3f}")
    worst = int(np.argmax([0.0 if a is None or b is None else float(np.max(np.abs(a - b)))
                           for a, b in zip(out["old"][1], out["new"][1])]))
    print(f"  (the largest difference at solve {worst}, solver {calls[worst][0]})")
    print(f"  largest knot-state difference (relative to max(1, |knot states|)): {diff:.2e}; "
          f"{n_err} solves infeasible (MinJerkError), {mismatch} where old and new disagree on that")


def end_to_end(fp, horizon, repeats: int) -> None:
    label = "whole" if horizon is None else f"N_H={horizon}"
    times = {"old": [], "new": []}
    flights = {}
    for r in range(repeats):
        for name in (("old", "new") if r % 2 == 0 else ("new", "old")):
            with solver_path(**(OLD if name == "old" else {})):
                t0 = time.process_time()
                res = plan_trajectory(fp, horizon=horizon, camera_min_durations=np.zeros(fp.n_legs))
                times[name].append(time.process_time() - t0)
            flights[name] = float(np.sum(res.trajectory.durations))
    to, tn = min(times["old"]), min(times["new"])
    print(f"plan_trajectory {label} (best of {repeats}): old {to:.2f} s, new {tn:.2f} s, ratio new / old "
          f"{tn / to:.3f}; flight old {flights['old']:.2f} s, new {flights['new']:.2f} s "
          f"(relative difference {abs(flights['new'] - flights['old']) / flights['old']:.1e})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="60 legs instead of 200, one end-to-end run")
    args = ap.parse_args()
    n = 60 if args.quick else 200
    fp = random_plan(n, seed=0, mixed=False)
    print(f"load average {os.getloadavg()[0]:.1f}; plan random_plan({n}, seed=0, mixed=False)")
    for horizon in (5, None):
        solvers, calls, _ = record(fp, horizon)
        compare("lock%d %s" % (n, "whole" if horizon is None else f"N_H={horizon}"), solvers, calls)
    for horizon in (5, None):
        end_to_end(fp, horizon, 1 if args.quick else 2)
    print(f"load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
