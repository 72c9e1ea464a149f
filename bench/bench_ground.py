"""The ground under low plans (issue: no altitude floor): how far seeded random low plans go below
their legs' floors, whole and under a receding horizon, and what the ground rows of QP (1) cost.

Run: ``.venv/bin/python bench/bench_ground.py [--seeds 40] [--repeats 3]``.

1. ``low_plan(n_legs, seed)`` for seeds 0..n-1: a 3-D random walk (legs 3-12 m, climbs up to
   35 deg) shifted so that its lowest waypoint is 0.4 m above the ground, W0 and the last
   waypoint stops, the others lock or autonext (radius 0.5-1.5 m) at random, speeds 2-6 m/s.
   Each is planned whole and with N_H = 5; per plan: written or refused (exit 2), and the exact
   minimum of z(t) on every leg against its floor (``planning.ground.plan_floors``).
2. The lock200 plan of bench/bench_planning.py (``random_plan(200, seed=0, mixed=False)``,
   altitude 2-40 m: the ground rows never bite) planned with the ground rows and without
   (every floor nan), alternating, the ratio of the wall times.

Not a timed test; the figures are recorded in bench/results/ground.md.
"""
from __future__ import annotations

import os
import sys

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    if "numpy" not in sys.modules:  # one core, as bench/bench_planning.py (before numpy loads; not the tests')
        os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from longtake.planning import FlightPlan, PlanError, Waypoint, WaypointType  # noqa: E402


def low_plan(n_legs: int, seed: int, *, lowest_m: float = 0.4) -> FlightPlan:
    """A seeded random low plan: its lowest waypoint ``lowest_m`` above the ground (z up, the ground
    z = 0), stops at both ends, lock or autonext (radius 0.5-1.5 m) between, speeds 2-6 m/s."""
    rng = np.random.default_rng(seed)
    p = np.zeros(3)
    heading = rng.uniform(0.0, 2.0 * math.pi)
    pts = [p.copy()]
    for _ in range(n_legs):
        L = rng.uniform(3.0, 12.0)
        heading += rng.uniform(-2.0, 2.0)
        climb = rng.uniform(-math.radians(35.0), math.radians(35.0))
        p = p + L * np.array([math.cos(heading) * math.cos(climb), math.sin(heading) * math.cos(climb),
                              math.sin(climb)])
        pts.append(p.copy())
    P = np.array(pts)
    P[:, 2] += lowest_m - P[:, 2].min()
    wps = [Waypoint("W0", P[0], WaypointType.STOP)]
    for i in range(1, n_legs + 1):
        kind = WaypointType.STOP if i == n_legs else (WaypointType.LOCK if rng.uniform() < 0.5 else WaypointType.AUTONEXT)
        r = float(rng.uniform(0.5, 1.5)) if kind is WaypointType.AUTONEXT else None
        wps.append(Waypoint(f"W{i}", P[i], kind, radius=r, speed=float(rng.uniform(2.0, 6.0))))
    return FlightPlan(tuple(wps), name=f"low_{n_legs}_{seed}")


def leg_minima(traj) -> np.ndarray:
    """(S,) the exact minimum of z(t) on each segment [m]."""
    from longtake.planning.polynomial_maxima import batch_poly_max
    return -batch_poly_max(-traj.coefficients[:, 2], traj.durations, screen=False)[0]


def survey(seeds: int, n_legs: int = 8):
    from longtake.planning import plan_trajectory
    try:
        from longtake.planning.ground import plan_floors
    except ImportError:  # the code before the ground rows: the floor it should have kept
        def plan_floors(plan):
            z = plan.positions[:, 2]
            return np.maximum(np.minimum(0.3, np.minimum(z[:-1], z[1:])), 0.0)
    rows = []
    for horizon in (None, 5):
        for seed in range(seeds):
            plan = low_plan(n_legs, seed)
            t0 = time.perf_counter()
            try:
                res = plan_trajectory(plan, horizon=horizon, camera_min_durations=np.zeros(plan.n_legs))
            except PlanError as e:
                rows.append((horizon, seed, "refused", np.nan, np.nan, time.perf_counter() - t0, str(e), 0))
                continue
            zmin = leg_minima(res.trajectory)
            rows.append((horizon, seed, "written", float(np.min(zmin)), float(np.max(plan_floors(plan) - zmin)),
                         time.perf_counter() - t0, "", res.qp_solves))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--repeats", type=int, default=0, help="lock200 timings, alternating (0: none)")
    a = ap.parse_args()
    rows = survey(a.seeds)
    for horizon in (None, 5):
        sel = [r for r in rows if r[0] == horizon]
        wr = [r for r in sel if r[2] == "written"]
        under = [r for r in wr if r[3] < -1e-6]
        below_floor = [r for r in wr if r[4] > 1e-6]
        print(f"N_H={horizon}: {len(wr)}/{len(sel)} written, {len(under)} below the ground (lowest z "
              f"{min(r[3] for r in wr):.3f} m), {len(below_floor)} below a leg's floor "
              f"(worst {max([r[4] for r in wr] + [0.0]):.2e} m); plan time {sum(r[5] for r in sel):.1f} s, "
              f"{sum(r[7] for r in sel)} QP (1) solves")
        for r in sel:
            if r[2] == "refused":
                print(f"  seed {r[1]}: refused: {r[6]}")
    if a.repeats:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from bench_planning import random_plan

        from longtake.planning import plan_trajectory
        from longtake.planning.min_jerk import problem as min_jerk_problem
        plan = random_plan(200, seed=0, mixed=False)
        real = min_jerk_problem.leg_floors
        for horizon in (None, 5):
            t = {True: [], False: []}
            for _ in range(a.repeats):
                for on in (True, False):  # without: every floor nan, no ground row, no check in QP (1)
                    min_jerk_problem.leg_floors = real if on else (lambda za, zb: np.full(np.shape(za), np.nan))
                    t0 = time.perf_counter()
                    plan_trajectory(plan, horizon=horizon)
                    t[on].append(time.perf_counter() - t0)
            min_jerk_problem.leg_floors = real
            print(f"lock200 N_H={horizon}: with the ground {np.median(t[True]):.2f} s, without "
                  f"{np.median(t[False]):.2f} s, ratio {np.median(t[True]) / np.median(t[False]):.3f} "
                  f"(medians of {a.repeats}, alternating)")


if __name__ == "__main__":
    main()
