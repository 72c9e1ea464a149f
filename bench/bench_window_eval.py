"""Cost of one evaluation of a receding window against a baseline tree, in one process (issue 12, part 4).

Run: ``.venv/bin/python bench/bench_window_eval.py [--baseline REF] [--rounds 3] [--legs 200]``.

An evaluation of the search of (2) is ``MinJerkSolver.solve(durations)`` (QP (1) with its
corridor rounds) followed by ``constraint_ratios`` and ``all_ratios`` (the exact maxima). The
baseline is the ``planning`` and ``qp`` packages of the git revision ``REF`` (default: 8510577,
main before this work), extracted from git into a temporary folder and imported beside the
current ones as ``longtake.planning_baseline`` and ``longtake.qp_baseline`` (the baseline's
``longtake.qp`` imports point at its own copy). ``plan_trajectory`` on bench_planning's
``random_plan(LEGS, seed=0, mixed=False)`` (all lock, corridors on about 30 % of the legs) under
N_H = 5 runs through the baseline and the current tree alternately, ``rounds`` times each; the
three parts of every evaluation are timed (``time.perf_counter``) by wrappers in both trees.
Printed: per evaluation (the mean of each part over the evaluations of a run, the best run),
the ratio new / old, the plan's wall time (best of the rounds), and the largest relative
difference of the durations and of the flight time; per replayed round, each tree's dense KKT
factorisations (``_DenseKKT.solve``) and row structures built (``Layout.rows``).

BLAS threads are set to 1 before numpy loads. On a shared machine report the load average
(printed) with the figures: absolute times are inflated, the ratios are within one process.
"""
from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import one_blas_thread  # noqa: E402,F401  (one BLAS thread, before numpy loads)

import argparse  # noqa: E402
import importlib  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from baseline_tree import baseline_packages  # noqa: E402
from bench_planning import random_plan  # noqa: E402
from bench_ratios import to_baseline  # noqa: E402

from longtake.planning import min_jerk  # noqa: E402
from longtake.planning import times_of_flight as tof  # noqa: E402
from longtake.planning.planner import plan_trajectory  # noqa: E402

BASELINE = "8510577"  # main before this work (session 6)
PARTS = ("solve", "constraint_ratios", "all_ratios")


class Timers:
    """Wrappers that time the parts of an evaluation in one tree (installed while a plan runs)."""

    def __init__(self, mj, tf) -> None:
        self.mj, self.tf = mj, tf
        self.times: dict[str, list[float]] = {p: [] for p in PARTS}

    def _wrap(self, owner, name):
        f = getattr(owner, name)
        times = self.times[name]

        def g(*a, **k):
            t0 = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                times.append(time.perf_counter() - t0)
        setattr(owner, name, g)
        return owner, name, f

    def __enter__(self):
        for t in self.times.values():
            t.clear()
        self._orig = [self._wrap(self.mj.MinJerkSolver, "solve"), self._wrap(self.tf, "constraint_ratios"),
                      self._wrap(self.tf, "all_ratios")]
        return self

    def __exit__(self, *exc):
        for owner, name, f in self._orig:
            setattr(owner, name, f)


def record(fp, horizon) -> list:
    """The events of one plan by the current tree, in order: ("solver", problem), ("inherit",
    solver, previous solver), ["solve", solver, durations, ratio arguments] (the solvers by their
    index in the first kind's order; the ratio arguments (speed limits, limits, wind, interior)
    where constraint_ratios followed the solve, else None; its cache is the window's, one per
    solver)."""
    events, ids = [], {}
    S = min_jerk.MinJerkSolver
    init0, inherit0, solve0, cr0 = S.__init__, S.inherit_from, S.solve, tof.constraint_ratios
    last = {}

    keep, depth = [], [0]

    def init(self, problem, **opts):
        depth[0] += 1
        try:
            init0(self, problem, **opts)
        finally:
            depth[0] -= 1
        if depth[0] == 0:  # a top-level solver (a block's own solver is the parent's business)
            keep.append(self)  # alive until the end: no other solver takes its id
            ids[id(self)] = len(ids)
            events.append(("solver", problem, opts))

    def inherit(self, prev):
        events.append(("inherit", ids[id(self)], ids[id(prev)]))
        return inherit0(self, prev)

    def solve(self, durations):
        if depth[0] or id(self) not in ids:
            return solve0(self, durations)
        events.append(["solve", ids[id(self)], np.array(durations, dtype=float), None])
        depth[0] += 1
        try:
            so = solve0(self, durations)
        finally:
            depth[0] -= 1
        last["so"] = (events[-1], so)
        return so

    def cr(solution, speed_limits, limits, wind=None, *, cache=None, interior=False):
        ev, so = last["so"]
        assert so is solution
        ev[3] = (np.array(speed_limits, dtype=float), limits, wind, interior)
        return cr0(solution, speed_limits, limits, wind, cache=cache, interior=interior)

    S.__init__, S.inherit_from, S.solve, tof.constraint_ratios = init, inherit, solve, cr
    try:
        plan_trajectory(fp, horizon=horizon, camera_min_durations=np.zeros(fp.n_legs))
    finally:
        S.__init__, S.inherit_from, S.solve, tof.constraint_ratios = init0, inherit0, solve0, cr0
    return events


def replay(events, base, rounds: int):
    """Every evaluation of ``events`` through both trees, interleaved event by event (the order
    swapped every evaluation and round; each tree with its own solvers and caches): per
    evaluation times {tree: [s]} of every round, and the largest relative difference
    of the (S, 8) ratios of the two trees."""
    trees = {"old": (base.min_jerk.MinJerkSolver, base.times_of_flight, lambda x: to_baseline(x, base)),
             "new": (min_jerk.MinJerkSolver, tof, lambda x: x)}
    times = {"old": [], "new": []}
    diffs: list[float] = []
    for rnd in range(rounds):
        solvers = {"old": [], "new": []}
        caches = {"old": [], "new": []}
        n_eval = 0
        for ev in events:
            if ev[0] == "solver":
                for w, (S, _, conv) in trees.items():
                    solvers[w].append(S(conv(ev[1]), **ev[2]))
                    caches[w].append({})
                continue
            if ev[0] == "inherit":
                for w in trees:
                    solvers[w][ev[1]].inherit_from(solvers[w][ev[2]])
                continue
            _, i, d, args = ev
            out = {}
            order = ("old", "new") if (n_eval + rnd) % 2 == 0 else ("new", "old")
            n_eval += args is not None
            for w in order:
                _, tf, conv = trees[w]
                sv = solvers[w][i]
                lim = None if args is None else conv(args[1])
                t0 = time.perf_counter()
                try:
                    so = sv.solve(d)
                except Exception as err:  # an infeasible QP (1): the search is told so
                    out[w] = type(err).__name__
                    continue
                if args is None:
                    continue
                vlim, _, wind, interior = args
                rr, inner = tf.constraint_ratios(so, vlim, lim, wind, cache=caches[w][i], interior=interior)
                r = tf.all_ratios(rr, None, so, sv.problem.corridor_radii)
                times[w].append(time.perf_counter() - t0)
                out[w] = r
            if args is None or isinstance(out.get("old"), str) or isinstance(out.get("new"), str):
                if isinstance(out.get("old"), str) != isinstance(out.get("new"), str):
                    print(f"  the trees disagree on solve {ev[:2]}: {out}")
                continue
            a, b = out["old"], out["new"]
            m = min(a.shape[1], b.shape[1])
            diffs.append(float(np.max(np.abs(a[:, :m] - b[:, :m]) / np.maximum(np.maximum(np.abs(a[:, :m]),
                                                                                       np.abs(b[:, :m])), 1e-12))))
    return times, np.array(diffs)


class _count_work:
    """Counts, per tree, the dense KKT factorisations (``_DenseKKT.solve``) and the row
    structures built (``Layout.rows`` calls that did not return the kept one) while active."""

    def __init__(self, base) -> None:
        from longtake.planning.min_jerk import assembly as mja
        from longtake.qp import kkt
        self.mods = {"old": (importlib.import_module("longtake.qp_baseline.kkt"),
                             importlib.import_module("longtake.planning_baseline.min_jerk_assembly")),
                     "new": (kkt, mja)}
        self.n = {w: {"kkt": 0, "rows": 0} for w in self.mods}

    def __enter__(self):
        self._orig = []
        for w, (k, m) in self.mods.items():
            n = self.n[w]
            s0, r0 = k._DenseKKT.solve, m.Layout.rows

            def solve(self_, *a, _s0=s0, _n=n, **kw):
                _n["kkt"] += 1
                return _s0(self_, *a, **kw)

            def rows(self_, *a, _r0=r0, _n=n, **kw):
                kept = self_._rows
                out = _r0(self_, *a, **kw)
                _n["rows"] += out is not kept
                return out
            k._DenseKKT.solve, m.Layout.rows = solve, rows
            self._orig.append((k, m, s0, r0))
        return self

    def __exit__(self, *exc):
        for k, m, s0, r0 in self._orig:
            k._DenseKKT.solve, m.Layout.rows = s0, r0


def run(label, plan_fn, fp, timers: Timers, horizon):
    with timers:
        t0 = time.perf_counter()
        res = plan_fn(fp, horizon=horizon, camera_min_durations=np.zeros(fp.n_legs))
        wall = time.perf_counter() - t0
    n = len(timers.times["constraint_ratios"])
    per = {p: float(np.sum(timers.times[p])) / n for p in PARTS}
    med = {p: float(np.median(timers.times[p])) for p in PARTS}
    return dict(label=label, wall=wall, n=n, solves=len(timers.times["solve"]), per=per, med=med,
                durations=np.asarray(res.trajectory.durations, dtype=float))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--baseline", default=BASELINE, help="git revision of the baseline planning and qp packages")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--legs", type=int, default=200)
    ap.add_argument("--horizon", type=int, default=5)
    ap.add_argument("--replay-only", action="store_true", help="no end-to-end plans")
    a = ap.parse_args(argv)
    base = baseline_packages(a.baseline, ("planning", "qp"), ("planner", "times_of_flight", "min_jerk",
                                                               "flight_plan", "polynomial"))
    fp = random_plan(a.legs, seed=0, mixed=False)
    bfp = to_baseline(fp, base)
    print(f"baseline {a.baseline}; random_plan({a.legs}, seed=0, mixed=False), N_H = {a.horizon}; "
          f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f}")
    events = record(fp, a.horizon)
    n_ev = sum(e[0] == "solve" and e[3] is not None for e in events)
    print(f"recorded {n_ev} evaluations in {sum(e[0] == 'solver' for e in events)} windows; replayed through "
          f"both trees, interleaved evaluation by evaluation, {a.rounds} rounds")
    counts = _count_work(base)
    with counts:
        times, worst = replay(events, base, a.rounds)
    to, tn = np.array(times["old"]), np.array(times["new"])
    print(f"  per evaluation old: median {1e6 * np.median(to):.1f} us, mean {1e6 * np.mean(to):.1f} us; "
          f"new: median {1e6 * np.median(tn):.1f} us, mean {1e6 * np.mean(tn):.1f} us")
    print(f"  new/old: median {np.median(tn) / np.median(to):.3f}, mean {np.mean(tn) / np.mean(to):.3f} "
          f"(old/new {np.mean(to) / np.mean(tn):.2f}x); per-evaluation ratio new/old median "
          f"{np.median(tn / to):.3f}")
    print("  work per replayed round: " + "; ".join(
        f"{w}: {counts.n[w]['kkt'] // a.rounds} dense KKT factorisations, {counts.n[w]['rows'] // a.rounds} row "
        f"structures built" for w in ("old", "new")))
    print(f"  relative difference of the ratios (value / limit, every column) per evaluation: largest "
          f"{worst.max():.2e}, 99th percentile {np.quantile(worst, 0.99):.2e}, median {np.median(worst):.2e}; "
          f"bit for bit in {int(np.sum(worst == 0))} of {worst.size}")
    if a.replay_only:
        return 0
    trees = {"old": (base.planner.plan_trajectory, bfp, Timers(base.min_jerk, base.times_of_flight)),
             "new": (plan_trajectory, fp, Timers(min_jerk, tof))}
    results: dict[str, list[dict]] = {"old": [], "new": []}
    for r in range(a.rounds):
        for which in (("old", "new") if r % 2 == 0 else ("new", "old")):
            plan_fn, plan_in, timers = trees[which]
            results[which].append(run(which, plan_fn, plan_in, timers, a.horizon))
            x = results[which][-1]
            print(f"  round {r} {which}: plan {x['wall']:.3f} s, {x['n']} evaluations, per evaluation "
                  + ", ".join(f"{p} {1e6 * x['per'][p]:.0f} us" for p in PARTS))
    best = {w: min(results[w], key=lambda x: sum(x["per"].values())) for w in results}
    wall = {w: min(x["wall"] for x in results[w]) for w in results}
    o, n = best["old"], best["new"]
    print(f"evaluations: old {o['n']} ({o['solves']} solves), new {n['n']} ({n['solves']} solves)")
    print("per evaluation, mean (median) [us], best run of each:")
    for p in PARTS:
        print(f"  {p:18s} old {1e6 * o['per'][p]:7.1f} ({1e6 * o['med'][p]:6.1f})   new {1e6 * n['per'][p]:7.1f} "
              f"({1e6 * n['med'][p]:6.1f})   new/old {n['per'][p] / o['per'][p]:.3f}")
    to, tn = sum(o["per"].values()), sum(n["per"].values())
    print(f"  {'evaluation':18s} old {1e6 * to:7.1f}            new {1e6 * tn:7.1f}            new/old {tn / to:.3f}"
          f"  (old/new {to / tn:.2f}x)")
    print(f"plan wall time (best of {a.rounds}): old {wall['old']:.3f} s, new {wall['new']:.3f} s, "
          f"new/old {wall['new'] / wall['old']:.3f}")
    do, dn = o["durations"], n["durations"]
    if do.shape == dn.shape:
        rel = float(np.max(np.abs(dn - do) / do))
        print(f"durations: largest relative difference {rel:.2e}; flight old {do.sum():.9f} s, new {dn.sum():.9f} s "
              f"(relative {abs(dn.sum() - do.sum()) / do.sum():.2e})")
    else:
        print(f"durations differ in shape: {do.shape} vs {dn.shape}")
    print(f"load average at the end {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
