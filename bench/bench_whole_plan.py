"""The whole-plan planning time against a baseline tree, in one process (issue 12, part 4).

Run: ``.venv/bin/python bench/bench_whole_plan.py [--baseline REF] [--rounds 3] [--plans lock200,...]
[--horizon] [--cpu]``.

The baseline is the ``planning`` and ``qp`` packages of the git revision ``REF`` (default:
8704769, main before this work), extracted from git and imported beside the current ones
(:mod:`baseline_tree`). Each plan of bench/README.md 4b/4d (bench_planning's ``random_plan``:
lock200 = 200 legs seed 0 all lock, mixed200 = seed 0 mixed, mixed100 = seed 5 mixed, lock100 =
seed 7 all lock; on request mixed1000 = 1000 legs seed 0 mixed, bench_planning's N = 1000) is planned whole (``plan_trajectory(horizon=None)``) through the baseline and
the current tree alternately, ``rounds`` times each (the order swapped every round). Printed per
plan: the best wall time of each tree, the ratio new / old of the bests and the median of each
round's ratio (the two runs of a round are one after the other), the evaluations of (2), the flight
time of each tree and the largest relative difference of the durations, then each tree's durations'
sha256 and flight time to full precision (``--cpu``: the times are
this process's CPU time, which a loaded machine inflates less than the wall). ``--horizon`` adds the
same for a receding horizon N_H = 5. ``--qp`` first records the QP (1) solves of lock200's
whole plan (the current tree's warm starts) and replays each through the dual active-set
method in its Schur-complement form (``dual_active_set`` with the banded Cholesky factor of P,
the baseline's method) and in its banded KKT form (``dual_active_set_banded``), alternated:
the time of each, their steps and working sets, and the largest difference of their x.

BLAS threads are set to 1 before numpy loads. On a shared machine report the load average
(printed) with the figures: absolute times are inflated, the ratios are within one process.
"""
from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import one_blas_thread  # noqa: E402,F401  (one BLAS thread, before numpy loads)

import argparse  # noqa: E402
import hashlib  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from baseline_tree import baseline_packages  # noqa: E402
from bench_planning import random_plan  # noqa: E402
from bench_ratios import to_baseline  # noqa: E402

from longtake.planning.planner import plan_trajectory  # noqa: E402
from longtake.qp import BandedKKT, InterleavedKKT, QPWorkspace, dual_active_set, dual_active_set_banded  # noqa: E402

BASELINE = "8704769"  # main before this work (session 7)
PLANS = {"lock200": (200, 0, False), "mixed200": (200, 0, True), "mixed100": (100, 5, True),
         "lock100": (100, 7, False), "mixed1000": (1000, 0, True)}
DEFAULT = ("lock200", "mixed200", "mixed100", "lock100")  # mixed1000 (bench_planning's N = 1000) on request


CLOCK = time.perf_counter  # --cpu: time.process_time (this process's CPU time: less of the other load's share)


def _plan(fn, fp, horizon):
    t0 = CLOCK()
    res = fn(fp, horizon=horizon, camera_min_durations=np.zeros(fp.n_legs))
    return CLOCK() - t0, res


def compare(name: str, base, horizon: int | None, rounds: int) -> dict:
    """Best wall time of each tree over ``rounds`` alternated plans, evaluations, durations."""
    n, seed, mixed = PLANS[name]
    fp = random_plan(n, seed=seed, mixed=mixed)
    trees = {"old": (base.planner.plan_trajectory, to_baseline(fp, base)), "new": (plan_trajectory, fp)}
    wall: dict[str, list[float]] = {"old": [], "new": []}
    out: dict[str, object] = {}
    for r in range(rounds):
        for which in (("old", "new") if r % 2 == 0 else ("new", "old")):
            fn, plan_in = trees[which]
            t, res = _plan(fn, plan_in, horizon)
            wall[which].append(t)
            out[which] = res
    do = np.asarray(out["old"].trajectory.durations, dtype=float)
    dn = np.asarray(out["new"].trajectory.durations, dtype=float)
    rel = float(np.max(np.abs(dn - do) / do)) if do.shape == dn.shape else float("nan")
    paired = np.array(wall["new"]) / np.array(wall["old"])  # each round's pair, run one after the other
    return dict(name=name, horizon=horizon, old=min(wall["old"]), new=min(wall["new"]), med=float(np.median(paired)),
                ev_old=int(np.sum(out["old"].evaluations)), ev_new=int(np.sum(out["new"].evaluations)),
                flight_old=float(do.sum()), flight_new=float(dn.sum()), rel=rel,
                digest_old=hashlib.sha256(do.tobytes()).hexdigest()[:16],
                digest_new=hashlib.sha256(dn.tobytes()).hexdigest()[:16],
                bits=bool(do.shape == dn.shape and np.array_equal(do, dn)))


def record_qps(name: str = "lock200") -> list[tuple]:
    """(qp, warm start) of every banded QP (1) solve of the plan's whole planning, in order."""
    n, seed, mixed = PLANS[name]
    out = []
    solve0 = QPWorkspace._banded_solve

    def solve(self, qp, factor, W0):
        out.append((qp, np.zeros(qp.h.size, dtype=bool) if W0 is None else W0.copy()))
        return solve0(self, qp, factor, W0)

    QPWorkspace._banded_solve = solve
    try:
        plan_trajectory(random_plan(n, seed=seed, mixed=mixed), horizon=None,
                        camera_min_durations=np.zeros(n))
    finally:
        QPWorkspace._banded_solve = solve0
    return out


def replay_qps(qps: list[tuple], rounds: int) -> None:
    """Each recorded QP through both forms of the method, alternated; printed."""
    t = {"schur": [], "banded": []}
    steps = {"schur": 0, "banded": 0}
    same_w, dx = 0, 0.0
    for r in range(rounds):
        for i, (qp, W0) in enumerate(qps):
            f = BandedKKT.from_band(qp.P_band, qp.P_full)
            res = {}
            for which in (("schur", "banded") if (i + r) % 2 == 0 else ("banded", "schur")):
                t0 = time.perf_counter()
                if which == "schur":
                    res[which] = dual_active_set(qp.P_full, qp.q, qp.G, qp.h, W0, psolve=f.psolve,
                                                 max_iter=20 * qp.h.size + 100)
                else:
                    res[which] = dual_active_set_banded(InterleavedKKT(qp.P_band, qp.P_full, qp.G), qp.q, qp.h, W0,
                                                        quad=f.quad, max_iter=20 * qp.h.size + 100)
                t[which].append(time.perf_counter() - t0)
            if r == 0:
                (xa, Wa, _, sa), (xb, Wb, _, sb) = res["schur"], res["banded"]
                steps["schur"] += sa
                steps["banded"] += sb
                same_w += bool(np.array_equal(Wa, Wb))
                dx = max(dx, float(np.max(np.abs(xa - xb)) / max(1.0, float(np.max(np.abs(xa))))))
    n = len(qps)
    ts, tb = (np.array(t[w]).reshape(rounds, n).sum(axis=1) for w in ("schur", "banded"))
    print(f"{n} QP (1) solves of lock200 whole, {rounds} rounds alternated: Schur form {ts.min():.3f} s "
          f"(best round), banded {tb.min():.3f} s, banded / Schur {tb.min() / ts.min():.3f} "
          f"(per round {', '.join(f'{b / a:.3f}' for a, b in zip(ts, tb))}); steps {steps['schur']} / "
          f"{steps['banded']}; the same working set in {same_w} of {n}; largest x difference {dx:.1e} "
          f"(relative to max(1, |x|))")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--baseline", default=BASELINE, help="git revision of the baseline planning and qp packages")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--plans", default=",".join(DEFAULT), help="comma-separated: " + ", ".join(PLANS))
    ap.add_argument("--horizon", action="store_true", help="also a receding horizon N_H = 5")
    ap.add_argument("--qp", action="store_true", help="also replay lock200's QP (1) solves through both forms")
    ap.add_argument("--cpu", action="store_true", help="time the plans by this process's CPU time, not the wall")
    a = ap.parse_args(argv)
    global CLOCK
    CLOCK = time.process_time if a.cpu else time.perf_counter
    names = [p for p in a.plans.split(",") if p]
    unknown = set(names) - set(PLANS)
    if unknown:
        ap.error(f"unknown plan(s) {sorted(unknown)}: expected {', '.join(PLANS)}")
    base = baseline_packages(a.baseline, ("planning", "qp"), ("planner", "times_of_flight", "min_jerk",
                                                               "flight_plan", "polynomial"))
    if a.qp:
        replay_qps(record_qps(), a.rounds)
    print(f"baseline {a.baseline}; {a.rounds} rounds per plan, the trees alternated; {'CPU' if a.cpu else 'wall'} times; "
          f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f}")
    print(f"{'plan':>9s} {'N_H':>5s} {'old [s]':>8s} {'new [s]':>8s} {'new/old':>7s} {'median':>6s} {'evaluations':>11s} "
          f"{'flight old [s]':>15s} {'flight new [s]':>15s} {'durations':>10s}")
    for name in names:
        for horizon in ((None, 5) if a.horizon else (None,)):
            x = compare(name, base, horizon, a.rounds)
            same = "bit for bit" if x["bits"] else f"{x['rel']:.1e}"
            print(f"{name:>9s} {'whole' if horizon is None else horizon:>5} {x['old']:8.3f} {x['new']:8.3f} "
                  f"{x['new'] / x['old']:7.3f} {x['med']:6.3f} {x['ev_old']:>5d}/{x['ev_new']:<5d} {x['flight_old']:15.9f} "
                  f"{x['flight_new']:15.9f} {same:>10s}", flush=True)
            print(f"{'':>15s} durations' sha256 old {x['digest_old']} new {x['digest_new']}; flight old "
                  f"{x['flight_old']!r} s, new {x['flight_new']!r} s", flush=True)
    print(f"load average at the end {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
