"""The exact constraint ratios of (2) against a baseline tree, in one process (issue 12, part 4).

Run: ``.venv/bin/python bench/bench_ratios.py [--baseline REF] [--rounds 3] [--quick]``.

The baseline is the ``planning`` package of the git revision ``REF`` (default: 9d0612d, the
tree before this work), extracted from git into a temporary folder and imported beside the
current one as ``longtake.planning_baseline`` (the rest of ``longtake`` is shared); plans and
trajectories are rebuilt in its classes. Nothing of the old code is kept in the package.

1. ``constraint_ratios``: every call the receding-horizon planner makes on bench_planning's
   ``random_plan(200, seed=0, mixed=False)`` (all lock, N_H = 5) is recorded during one run
   of the current planner, then replayed through the baseline's and the current function
   (each with its own per-window caches, in the recorded order), interleaved call by call (the
   order swapped every call, so that both see the same load); per-call median and mean, and
   the largest relative difference of the ratios.
2. The camera-rate constraint (``camera.camera_ratio_function``'s evaluations): every
   evaluation of the planner on the shipped scenarios (``long_plan``: N = 55, N_H = 5) and on
   ``tests/test_camera_rate.random_camera_plan`` seeds 0-5 (12 legs, every camera mode),
   recorded and replayed the same way (per-leg ratios of each evaluation compared).
3. End to end: ``plan_trajectory`` on the lock-200 plan (N_H = 5 and whole) and on
   ``long_plan``, baseline and current alternately: wall time and flight duration.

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
import dataclasses  # noqa: E402
import enum  # noqa: E402
import time  # noqa: E402
import types  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT / "tests"))

from baseline_tree import baseline_packages  # noqa: E402
from bench_planning import random_plan  # noqa: E402
from test_camera_rate import random_camera_plan  # noqa: E402

from longtake.planning import receding_horizon  # noqa: E402
from longtake.planning.camera import rate as camera_rate  # noqa: E402
from longtake.planning import times_of_flight as tof  # noqa: E402
from longtake.planning.planner import plan_trajectory  # noqa: E402
from longtake.scenario import load_scenario  # noqa: E402

BASELINE = "9d0612d"  # main before issue 12 part 4's speed-ups of the ratios


def to_baseline(obj, pkg):
    """``obj`` (plans, trajectories, limits: frozen dataclasses and enums of longtake.planning)
    rebuilt in the baseline package's classes, field by field (a field the baseline's class
    does not have is left out: a baseline from before it, e.g. ``MinJerkProblem.ground_floor_m``)."""
    cls = type(obj)
    if cls.__module__.startswith("longtake.planning."):
        base_cls = _baseline_class(cls, pkg)
        if isinstance(obj, enum.Enum):
            return base_cls(obj.value)
        known = {f.name for f in dataclasses.fields(base_cls)}
        kw = {f.name: to_baseline(getattr(obj, f.name), pkg) for f in dataclasses.fields(obj)
              if f.init and f.name in known}
        return base_cls(**kw)
    if isinstance(obj, tuple):
        return tuple(to_baseline(x, pkg) for x in obj)
    if isinstance(obj, list):
        return [to_baseline(x, pkg) for x in obj]
    if isinstance(obj, dict):
        return {k: to_baseline(v, pkg) for k, v in obj.items()}
    return obj


def _baseline_class(cls, pkg):
    """The baseline's class of ``cls``: in the module of the same path, or, where the baseline
    lays its modules out otherwise (``min_jerk.problem`` was ``min_jerk_problem``), the class of
    that name in the baseline module whose path, flattened, is this one's."""
    tail = cls.__module__[len("longtake.planning"):]
    mod = sys.modules.get(pkg.__name__ + tail)
    if mod is None:
        flat = pkg.__name__ + tail.replace(".", "_").replace("_", ".", 1)
        mod = sys.modules.get(flat) or importlib.import_module(flat)
    return getattr(mod, cls.__name__)


def _stats(times: list[float]) -> tuple[float, float]:
    a = np.asarray(times)
    return float(np.median(a)), float(np.mean(a))


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = np.maximum(np.abs(a), np.abs(b))
    d = np.abs(a - b)
    return float(np.max(np.where(scale > 0, d / np.where(scale > 0, scale, 1.0), 0.0))) if a.size else 0.0


# ------------------------------------------------------------------ 1. constraint_ratios
def record_ratio_calls(fp) -> list:
    """(solution, speed limits, limits, wind, cache key, interior) of every constraint_ratios call
    the planner makes on ``fp`` (N_H = 5)."""
    calls, keys = [], {}
    orig = tof.constraint_ratios

    def wrapped(solution, speed_limits, limits, wind=None, *, cache=None, interior=False):
        key = None if cache is None else keys.setdefault(id(cache), len(keys))
        calls.append((solution, np.array(speed_limits, dtype=float), limits, wind, key, interior))
        return orig(solution, speed_limits, limits, wind, cache=cache, interior=interior)

    tof.constraint_ratios = wrapped
    try:
        plan_trajectory(fp, horizon=5, camera_min_durations=np.zeros(fp.n_legs))
    finally:
        tof.constraint_ratios = orig
    return calls


def replay_ratios(old_fn, new_fn, old_calls: list, new_calls: list, rounds: int):
    """Per-call times of the two functions, interleaved call by call (the order swapped every
    call, each with its own caches), and each one's outputs of the last round."""
    old_t, new_t = [], []
    for rnd in range(rounds):
        caches: dict = {"old": {}, "new": {}}
        old_out, new_out = [], []
        for n, (oc, nc) in enumerate(zip(old_calls, new_calls)):
            pair = [("old", old_fn, oc, old_t, old_out), ("new", new_fn, nc, new_t, new_out)]
            for which, fn, (sol, vlim, limits, wind, key, interior), times, outs in pair[:: 1 if (n + rnd) % 2 else -1]:
                cache = None if key is None else caches[which].setdefault(key, {})
                t0 = time.perf_counter()
                out = fn(sol, vlim, limits, wind, cache=cache, interior=interior)
                times.append(time.perf_counter() - t0)
                outs.append(out)
    return old_t, new_t, old_out, new_out


def bench_constraint_ratios(base, rounds: int) -> None:
    fp = random_plan(200, seed=0, mixed=False, name="lock200")
    calls = record_ratio_calls(fp)
    blim = to_baseline(fp.limits, base)
    bcalls = [(types.SimpleNamespace(trajectory=to_baseline(s.trajectory, base), knot_states=s.knot_states), v,
               blim, w, k, i) for s, v, _, w, k, i in calls]
    old_t, new_t, old_out, new_out = replay_ratios(base.times_of_flight.constraint_ratios, tof.constraint_ratios,
                                                   bcalls, calls, rounds)
    worst = max(max(_rel(a[0], b[0]), _rel(a[1], b[1])) for a, b in zip(old_out, new_out))
    same = sum(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) for a, b in zip(old_out, new_out))
    (om, oa), (nm, na) = _stats(old_t), _stats(new_t)
    S = np.array([c[0].trajectory.n_segments for c in calls])
    print(f"1. constraint_ratios, lock200 N_H=5: {len(calls)} calls (segments per call {S.min()}-{S.max()}, "
          f"median {int(np.median(S))}), {rounds} rounds, interleaved call by call")
    print(f"   baseline median {om * 1e6:.0f} us, mean {oa * 1e6:.0f} us; current median {nm * 1e6:.0f} us, "
          f"mean {na * 1e6:.0f} us; new/old median {nm / om:.3f}, mean {na / oa:.3f}")
    print(f"   largest relative difference of the ratios {worst:.3g}; bit for bit equal in {same} of {len(calls)} calls")


# ------------------------------------------------------------------ 2. the camera-rate constraint
def camera_plans() -> dict:
    plans = {p.stem: load_scenario(p).plan for p in sorted((ROOT / "scenarios").glob("*.yaml"))}
    for s in range(6):
        plans[f"random_camera_plan({s}, 12)"] = random_camera_plan(s, n_legs=12)
    return plans


def record_camera_calls(plans: dict) -> list:
    calls = []
    orig = receding_horizon.camera_ratio_function
    name = None

    def wrapped(plan, first=0, starts=None, prefixes=None):
        f = orig(plan, first, starts, prefixes)

        def g(solution):
            calls.append((name, first, starts, prefixes, solution.trajectory))
            return f(solution)
        return g

    receding_horizon.camera_ratio_function = wrapped
    try:
        for name, plan in plans.items():
            plan_trajectory(plan)
    finally:
        receding_horizon.camera_ratio_function = orig
    return calls


def replay_camera(base, plans: dict, bplans: dict, calls: list, rounds: int):
    """Per-evaluation times of the baseline's and the current camera constraint, interleaved."""
    old_t, new_t = [], []
    btraj = [to_baseline(c[4], base) for c in calls]
    for rnd in range(rounds):
        old_out, new_out = [], []
        for n, ((name, first, starts, prefixes, traj), bt) in enumerate(zip(calls, btraj)):
            pair = [(base.camera_rate, bplans, bt, old_t, old_out), (camera_rate, plans, traj, new_t, new_out)]
            for module, pl, tr, times, outs in pair[:: 1 if (n + rnd) % 2 else -1]:
                sol = types.SimpleNamespace(trajectory=tr)
                t0 = time.perf_counter()
                out = module.camera_ratio_function(pl[name], first, starts, prefixes)(sol)
                times.append(time.perf_counter() - t0)
                outs.append(out)
    return old_t, new_t, old_out, new_out


def bench_camera(base, rounds: int) -> None:
    plans = camera_plans()
    calls = record_camera_calls(plans)
    bplans = {k: to_baseline(p, base) for k, p in plans.items()}
    old_t, new_t, old_out, new_out = replay_camera(base, plans, bplans, calls, rounds)
    worst = max(_rel(a, b) for a, b in zip(old_out, new_out))
    same = sum(np.array_equal(a, b) for a, b in zip(old_out, new_out))
    (om, oa), (nm, na) = _stats(old_t), _stats(new_t)
    per_plan = {}
    for c in calls:
        per_plan[c[0]] = per_plan.get(c[0], 0) + 1
    print(f"2. camera-rate constraint: {len(calls)} evaluations ({', '.join(f'{k} {v}' for k, v in per_plan.items())}), "
          f"{rounds} rounds, interleaved")
    print(f"   baseline median {om * 1e3:.2f} ms, mean {oa * 1e3:.2f} ms; current median {nm * 1e3:.2f} ms, "
          f"mean {na * 1e3:.2f} ms; new/old median {nm / om:.3f}, mean {na / oa:.3f}")
    print(f"   largest relative difference {worst:.3g}; bit for bit equal in {same} of {len(calls)} evaluations")


# ------------------------------------------------------------------ 3. end to end
def bench_end_to_end(base, rounds: int, quick: bool) -> None:
    fp = random_plan(200, seed=0, mixed=False, name="lock200")
    cases = [("lock200 N_H=5", fp, {"horizon": 5, "camera_min_durations": np.zeros(200)}),
             ("lock200 whole", fp, {"horizon": None, "camera_min_durations": np.zeros(200)})]
    if not quick:
        cases.append(("long_plan (N_H=5)", load_scenario(ROOT / "scenarios" / "long_plan.yaml").plan, {}))
    print("3. plan_trajectory end to end, baseline and current alternately:")
    for label, plan, kw in cases:
        bplan = to_baseline(plan, base)
        ts = {"baseline": [], "current": []}
        dur = {}
        for _ in range(rounds):
            for which, fn, p in (("baseline", base.planner.plan_trajectory, bplan), ("current", plan_trajectory, plan)):
                t0 = time.perf_counter()
                r = fn(p, **kw)
                ts[which].append(time.perf_counter() - t0)
                dur[which] = r.duration_s
        ob, nb = min(ts["baseline"]), min(ts["current"])
        print(f"   {label}: baseline {ob:.2f} s, current {nb:.2f} s (best of {rounds}), new/old {nb / ob:.3f}; "
              f"flight {dur['baseline']:.2f} s -> {dur['current']:.2f} s"
              + ("" if dur["baseline"] == dur["current"] else f" (differs by {dur['current'] - dur['baseline']:.3g} s)"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--baseline", default=BASELINE, help="git revision of the baseline planning package")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="one round, no long_plan end to end")
    ap.add_argument("--only", default="ratios,camera,e2e")
    a = ap.parse_args(argv)
    rounds = 1 if a.quick else a.rounds
    base = baseline_packages(a.baseline, ("planning",), ("camera_rate", "planner", "times_of_flight",
                                                            "polynomial", "flight_plan"))
    print(f"baseline {a.baseline}; load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f}")
    only = set(a.only.split(","))
    if "ratios" in only:
        bench_constraint_ratios(base, rounds)
    if "camera" in only:
        bench_camera(base, rounds)
    if "e2e" in only:
        bench_end_to_end(base, rounds, a.quick)
    print(f"load average at the end {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
