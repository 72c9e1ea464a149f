"""Planning benchmark (issue 2): wall time against N, duration against peers, Fig. 5.

Run: ``.venv/bin/python bench/bench_planning.py [--quick] [--only time,peers,fig5]``.

1. Planning wall time for N = 5, 50, 200, 1000 seeded random legs (a 3-D random walk: legs
   5-30 m, altitude 2-40 m, mixed stop / lock / autonext waypoints with radius 1-3 m, speeds
   2-8 m/s, corridors on about a third of the legs), for the whole plan and a receding horizon
   N_H = 5, on one core (BLAS threads set to 1 before numpy loads). Baseline measured in the same
   process: the closed-form minimum-jerk solve of minsnap-trajectories with fixed times and no
   limits.
2. Flight duration against peers on the same waypoints and bounds (all-lock plans, stop ends):
   each peer's trajectory slowed (or sped up) uniformly, t -> k t, to the smallest k at which
   it respects the same speed, drag-aware acceleration and jerk bounds, checked exactly on its
   polynomials (bench/peers.py).
3. Fig. 5 of the paper: the optimality loss T(N_H) / T(whole) - 1 against N_H, saved as
   renders/bench/fig5_optimality_loss.png.

Not a timed test; the figures it prints are recorded in bench/results/planning.md and horizon.md.
"""
from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import one_blas_thread  # noqa: E402,F401  (one BLAS thread, before numpy loads)

import argparse  # noqa: E402
import math  # noqa: E402
import signal  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from longtake.planning import FlightPlan, Limits, Waypoint, WaypointType  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import peers  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
RENDERS = ROOT / "renders" / "bench"
TIME_LIMIT_S = 60.0


# ------------------------------------------------------------------ random flight plans
def random_walk(n_legs: int, rng: np.random.Generator, *, leg_m=(5.0, 30.0), alt_m=(2.0, 40.0),
                max_turn=2.0 * math.pi / 3.0, max_climb=math.radians(20.0)) -> np.ndarray:
    """(n_legs + 1, 3) positions [m]: a random walk in 3-D whose altitude stays in ``alt_m``.

    Each leg turns by up to ``max_turn`` from the previous heading and climbs or descends at up
    to ``max_climb``; the altitude is reflected at the bounds.
    """
    p = np.array([0.0, 0.0, rng.uniform(alt_m[0], min(alt_m[0] + 8.0, alt_m[1]))])
    heading = rng.uniform(0.0, 2.0 * math.pi)
    out = [p.copy()]
    for _ in range(n_legs):
        L = rng.uniform(*leg_m)
        heading += rng.uniform(-max_turn, max_turn)
        climb = rng.uniform(-max_climb, max_climb)
        q = p + L * np.array([math.cos(heading) * math.cos(climb), math.sin(heading) * math.cos(climb),
                              math.sin(climb)])
        if q[2] < alt_m[0]:
            q[2] = 2.0 * alt_m[0] - q[2]
        if q[2] > alt_m[1]:
            q[2] = 2.0 * alt_m[1] - q[2]
        out.append(q)
        p = q
    return np.asarray(out)


def random_plan(n_legs: int, seed: int, *, limits: Limits = Limits(), mixed: bool = True,
                corridor_fraction: float = 0.3, speed: float | None = None, name: str = "") -> FlightPlan:
    """A seeded random flight plan with ``n_legs`` legs (``n_legs + 1`` waypoints, W0 a stop).

    mixed: interior waypoints stop (15 %), lock (35 %) or autonext (50 %, radius 1-3 m); else all
    lock. The last waypoint is a stop. speed: every leg's reference speed (None: 2-8 m/s at
    random). Corridors (radius: the larger autonext radius at its ends plus 1-3 m) on about
    ``corridor_fraction`` of the legs.
    """
    rng = np.random.default_rng(seed)
    P = random_walk(n_legs, rng)
    kinds = []
    radii = []
    for i in range(n_legs + 1):
        if i == 0 or i == n_legs:
            kinds.append(WaypointType.STOP)
            radii.append(None)
            continue
        if mixed:
            u = rng.uniform()
            kind = WaypointType.STOP if u < 0.15 else WaypointType.LOCK if u < 0.5 else WaypointType.AUTONEXT
        else:
            kind = WaypointType.LOCK
        kinds.append(kind)
        radii.append(float(rng.uniform(1.0, 3.0)) if kind is WaypointType.AUTONEXT else None)
    wps = [Waypoint("W0", P[0], WaypointType.STOP)]
    for i in range(1, n_legs + 1):
        v = float(rng.uniform(2.0, 8.0)) if speed is None else float(speed)
        corridor = None
        if rng.uniform() < corridor_fraction:
            corridor = max(radii[i - 1] or 0.0, radii[i] or 0.0) + float(rng.uniform(1.0, 3.0))
        wps.append(Waypoint(f"W{i}", P[i], kinds[i], radius=radii[i], speed=v, corridor=corridor))
    return FlightPlan(tuple(wps), limits=limits, name=name or f"random_{n_legs}_{seed}")


def example1_plan() -> FlightPlan:
    """A plan like the paper's Example 1 (Fig. 3): stop, autonext, lock, autonext, autonext, stop.

    Invented coordinates (the paper gives none): a 90 m loop around a courtyard at 2-8 m height.
    """
    A, L, S = WaypointType.AUTONEXT, WaypointType.LOCK, WaypointType.STOP
    wps = (
        Waypoint("W0", [0.0, 0.0, 2.0], S),
        Waypoint("W1", [14.0, 3.0, 5.0], A, radius=2.0, speed=6.0),
        Waypoint("W2", [24.0, 14.0, 8.0], L, speed=5.0),
        Waypoint("W3", [18.0, 27.0, 7.0], A, radius=2.0, speed=6.0),
        Waypoint("W4", [4.0, 30.0, 4.0], A, radius=1.5, speed=5.0),
        Waypoint("W5", [-4.0, 20.0, 2.0], S, speed=4.0),
    )
    return FlightPlan(wps, name="example1_like")


# ------------------------------------------------------------------------ helpers
class _Timeout(Exception):
    pass


def _alarm(signum, frame):  # pragma: no cover - signal handler
    raise _Timeout()


def plan(fp: FlightPlan, horizon: int | None):
    from longtake.planning import plan_trajectory

    return plan_trajectory(fp, horizon=horizon, camera_min_durations=np.zeros(fp.n_legs))


def timed_plan(fp: FlightPlan, horizon: int | None, repeats: int, limit_s: float = TIME_LIMIT_S):
    """(best wall time [s], CPU time of that run [s], result) or None past ``limit_s``."""
    best = None
    signal.signal(signal.SIGALRM, _alarm)
    for _ in range(repeats):
        signal.setitimer(signal.ITIMER_REAL, limit_s)
        try:
            c0, t0 = time.process_time(), time.perf_counter()
            res = plan(fp, horizon)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        except _Timeout:
            return None
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
        if best is None or wall < best[0]:
            best = (wall, cpu, res)
    return best


def minsnap_baseline_s(fp: FlightPlan, repeats: int) -> float:
    """Closed-form minimum-jerk solve of minsnap-trajectories, fixed times d_i / v_i, no limits."""
    import minsnap_trajectories as ms

    P = fp.positions
    dt = peers.leg_times(P, [w.speed for w in fp.waypoints[1:]], acc=fp.limits.acc_max, allocation="distance")
    t = np.concatenate([[0.0], np.cumsum(dt)])
    refs = [ms.Waypoint(time=float(ti), position=p) for ti, p in zip(t, P)]
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        ms.generate_trajectory(refs, degree=5, idx_minimized_orders=3, num_continuous_orders=3)
        best = min(best, time.perf_counter() - t0)
    return best


def _table(header: list[str], rows: list[list[str]]) -> str:
    w = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]
    line = "  ".join(h.rjust(w[i]) for i, h in enumerate(header))
    out = [line, "  ".join("-" * x for x in w)]
    out += ["  ".join(c.rjust(w[i]) for i, c in enumerate(r)) for r in rows]
    return "\n".join(out)


# ----------------------------------------------------------------- 1. wall time
def bench_wall_time(quick: bool) -> None:
    Ns = (5, 50, 200) if quick else (5, 50, 200, 1000)
    print("\n== 1. Planning wall time (one core; full pipeline: QP (1), times of flight (2), corridors) ==")
    print("N = legs (N + 1 waypoints), seed 0; best of several runs for small N")
    rows = []
    baseline = {}
    for N in Ns:
        fp = random_plan(N, seed=0)
        reps = 5 if N <= 5 else 3 if N <= 200 else 1
        # baseline: dense closed form, O(N^3); predict before running it at large N
        pred = None if N <= 200 else baseline.get(200, 0.0) * (N / 200.0) ** 3
        if pred is None or pred <= TIME_LIMIT_S:
            try:
                baseline[N] = minsnap_baseline_s(fp, reps)
            except ImportError:
                baseline[N] = math.nan
        for horizon in (None, 5):
            if N <= 5 and horizon == 5:
                horizon_label = "5 (= whole)"
            else:
                horizon_label = "whole" if horizon is None else str(horizon)
            try:
                r = timed_plan(fp, horizon, reps)
            except Exception as e:  # reported in the table
                rows.append([str(N), horizon_label, f"failed: {type(e).__name__}", "", "", "", "", "", "", ""])
                continue
            base = baseline.get(N)
            base_s = "skipped" if base is None else f"{base:.3f}"
            if base is None and pred is not None:
                base_s = f"skipped (~{pred:.0f} s predicted, dense O(N^3))"
            if r is None:
                rows.append([str(N), horizon_label, f"> {TIME_LIMIT_S:.0f} (skipped)", "", "", "", "", "", base_s, ""])
                continue
            wall, cpu, res = r
            ratio = "" if base is None or not math.isfinite(base) else f"{wall / base:.2f}"
            rows.append([str(N), horizon_label, f"{wall:.3f}", f"{cpu:.3f}", f"{1e3 * cpu / N:.2f}", f"{cpu / wall:.2f}",
                         str(res.qp_solves), f"{res.trajectory.duration:.1f}", base_s, ratio])
    print(_table(["N", "N_H", "wall [s]", "cpu [s]", "cpu ms/leg", "cpu/wall", "QP solves", "flight [s]",
                  "minsnap closed form [s]", "longtake/minsnap"], rows))
    print("cpu/wall < 1 means the process waited for a core (a shared machine); the CPU time is the figure to")
    print("compare. cpu ms/leg flat under N_H = 5 means time linear in N. The ratio is wall over wall.")


# ------------------------------------------------------------ 1b. linear growth
def bench_linearity(quick: bool) -> None:
    """CPU time under N_H = 5 against N on several seeds: the log-log slope (1 = linear)."""
    Ns = (25, 50, 100, 200) if quick else (25, 50, 100, 200, 400)
    seeds = (0, 1) if quick else (0, 1, 2)
    print("\n== 1b. Growth with N under a receding horizon N_H = 5 (CPU time, seeds " + ", ".join(map(str, seeds)) + ") ==")
    rows, xs, ys, per_leg = [], [], [], []
    for N in Ns:
        cpus = []
        for seed in seeds:
            r = timed_plan(random_plan(N, seed=seed), 5, 1)
            if r is None:
                cpus.append(math.nan)
                continue
            cpus.append(r[1])
        c = np.array(cpus)
        ok = np.isfinite(c)
        rows.append([str(N), " ".join(f"{x:.2f}" for x in c), f"{1e3 * np.mean(c[ok]) / N:.1f}",
                     f"{1e3 * np.min(c[ok] / N):.1f}-{1e3 * np.max(c[ok] / N):.1f}"])
        xs.append(N)
        ys.append(float(np.sum(c[ok])))
        per_leg.append(1e3 * c[ok] / N)
    print(_table(["N", "cpu per seed [s]", "mean cpu ms/leg", "range ms/leg"], rows))
    slope = float(np.polyfit(np.log(xs), np.log(ys), 1)[0])
    big = np.array(xs) >= 50
    slope50 = float(np.polyfit(np.log(np.array(xs)[big]), np.log(np.array(ys)[big]), 1)[0])
    print(f"log-log slope of the total CPU time against N: {slope:.2f} over all N, {slope50:.2f} for N >= 50 "
          "(1: linear). A plan's cost per leg depends on its content, hence several seeds; short plans are "
          "cheaper per leg because their last window (kept whole, planned once) is a larger share of them.")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:  # pragma: no cover - matplotlib is a dependency
        return
    RENDERS.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 3.6), dpi=120)
    for N, v in zip(xs, per_leg):
        ax.plot([N] * len(v), v, "o", color="0.6", ms=4)
    ax.plot(xs, [float(np.mean(v)) for v in per_leg], "-o", color="C0", label="mean over the seeds")
    ax.set_xscale("log")
    ax.set_xticks(xs, [str(n) for n in xs])
    ax.minorticks_off()
    ax.set_xlabel("legs N")
    ax.set_ylabel("CPU per leg [ms]")
    ax.set_ylim(bottom=0)
    ax.set_title(f"receding horizon N_H = 5: cost per leg (log-log slope {slope50:.2f} for N >= 50)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    out = RENDERS / "planning_growth.png"
    fig.savefig(out)
    plt.close(fig)
    print(f"saved {out.relative_to(ROOT)}")


# ------------------------------------------------------- 1c. lockstep against one by one
def bench_lockstep(quick: bool) -> None:
    """Whole plans: the stop-to-stop parts in lockstep (one QP (1) of the whole plan per round)
    against the same parts solved one after another (the path before it), same process, interleaved."""
    from longtake.planning.preprocess import clamp_leg_speeds
    from longtake.planning.receding_horizon import plan_receding_horizon

    cases = [(50, (0, 1)), (200, (0, 1))] if quick else [(50, (0, 1, 2)), (200, (0, 1, 2)), (1000, (0,))]
    print("\n== 1c. Whole plans: parts in lockstep against parts one by one (CPU time, best of 3, interleaved) ==")
    rows = []
    for N, seeds in cases:
        for seed in seeds:
            fp = random_plan(N, seed=seed)
            vl, cam = clamp_leg_speeds(fp), np.zeros(N)
            reps = 3 if N <= 200 else 1
            modes = {"lockstep": dict(lockstep=True), "one by one": dict(lockstep=False),
                     "restarts": dict(lockstep=True, restarts=True)}
            best = {k: math.inf for k in modes}
            res = {}
            for _ in range(reps):
                for k, kw in modes.items():
                    c0 = time.process_time()
                    res[k] = plan_receding_horizon(fp, None, vl, cam, **kw)
                    best[k] = min(best[k], time.process_time() - c0)
            a, b, c = res["lockstep"], res["one by one"], res["restarts"]
            rows.append([str(N), str(seed), str(a.windows), f"{best['lockstep']:.3f}", f"{best['one by one']:.3f}",
                         f"{best['one by one'] / best['lockstep']:.2f}", f"{a.durations.sum():.1f}",
                         f"{b.durations.sum():.1f}", f"{best['restarts']:.3f}", f"{c.durations.sum():.1f}"])
    print(_table(["N", "seed", "parts", "lockstep cpu [s]", "one by one cpu [s]", "speed-up", "flight lockstep [s]",
                  "flight one by one [s]", "restarts cpu [s]", "flight restarts [s]"], rows))
    print("Both give each part the result it gets planned alone (tested), so the flights agree up to the last "
          "digits (the two QP paths round differently); the speed-up is the lockstep's alone. restarts: lockstep "
          "with plan_trajectory(restarts=True), a second search where a leg ends over twice its first guess.")


# ------------------------------------------------------------------- 2. peers
def _peer_runs(P: np.ndarray, speeds: np.ndarray, b: peers.Bounds, acc: float):
    """Each peer in a few reasonable set-ups; the shortest admissible flight per peer is kept."""
    runs = {}

    def keep(key, fn):
        try:
            r = fn()
        except ImportError as e:
            runs.setdefault(key, f"not installed ({e.name})")
            return
        except Exception as e:  # a peer failing on a plan is reported, not fatal
            runs.setdefault(key, f"failed: {type(e).__name__}: {e}")
            return
        prev = runs.get(key)
        if not isinstance(prev, peers.ScaledPeer) or r.duration < prev.duration:
            runs[key] = r

    for alloc in ("distance", "trapezoid"):
        dt = peers.leg_times(P, speeds, acc=acc, allocation=alloc)
        keep("minsnap-trajectories min-snap",
             lambda: peers.minsnap_trajectories_peer(P, dt, b, minimise="snap", note=f"{alloc} times"))
        keep("minsnap-trajectories min-jerk",
             lambda: peers.minsnap_trajectories_peer(P, dt, b, minimise="jerk", note=f"{alloc} times"))
    for v_avg in (2.0, 4.0, 8.0):
        keep("rotorpy MinSnap", lambda: peers.rotorpy_peer(P, b, v_avg=v_avg, note=f"v_avg {v_avg:g}"))
    for n_grid in (10, 20, 40, 80):
        for factor in (1.0, 0.6, 0.3):
            keep("toppra", lambda: peers.toppra_peer(P, b, gridpoints=n_grid, box_factor=factor,
                                                     note=f"{n_grid} gridpoints, boxes x{factor:g}"))
    keep("ruckig (stops at each waypoint)", lambda: peers.ruckig_peer(P, b))
    return runs


def bench_peers(quick: bool) -> None:
    print("\n== 2. Flight duration against peers (all-lock plans, stop ends, every leg at speed_max) ==")
    lim = Limits()
    b = peers.Bounds.from_limits(lim)
    print(f"bounds: horizontal speed {b.speed_max} m/s, climb {b.climb_max} / descent {b.descent_max} m/s, "
          f"||a + {b.drag} v|| <= {b.acc_max} m/s^2, ||j|| <= {b.jerk_max} m/s^3 (exact checks)")
    print("each peer: the best of a few set-ups (time allocations, gridpoints), slowed uniformly to the bounds")
    cases = [(5, 0), (7, 1), (10, 2)] if quick else [(5, 0), (6, 1), (7, 2), (8, 3), (9, 4), (10, 5)]
    ratios: dict[str, list[float]] = {}
    for n_legs, seed in cases:
        fp = random_plan(n_legs, seed=100 + seed, mixed=False, corridor_fraction=0.0, speed=lim.speed_max)
        P = fp.positions
        t0 = time.perf_counter()
        lt_T = math.nan
        try:
            lt = plan(fp, None)
            lt_s = time.perf_counter() - t0
            worst, what = peers.worst_ratio(lt.trajectory, b)
            lt_T = lt.trajectory.duration
            lt_note = f"as planned, worst ratio {worst:.4f} ({what})"
            if worst > 1.0 + 1e-3:  # the same procedure as the peers' if longtake broke a common bound
                k, sc = peers.scale_to_bounds(lt.trajectory, b)
                lt_T = sc.duration
                lt_note = f"scaled by {k:.4f}: as planned it broke {what} by {100 * (worst - 1):.2f} %"
            miss = peers.waypoint_miss(lt.trajectory, P)
            rows = [["longtake", f"{lt_T:.2f}", "1.000", "-", f"{miss:.1e}", f"{lt_s:.3f}", lt_note]]
        except Exception as e:  # reported, so the peers' figures still come out
            lt_T = math.nan
            rows = [["longtake", "-", "-", "-", "-", "-", f"failed: {type(e).__name__}: {e}"]]
        runs = _peer_runs(P, np.full(n_legs, lim.speed_max), b, lim.acc_max)
        print(f"\nplan {fp.name}: {n_legs} legs, {np.sum(np.linalg.norm(np.diff(P, axis=0), axis=1)):.0f} m")
        for name, r in runs.items():
            if not isinstance(r, peers.ScaledPeer):
                rows.append([name, "-", "-", "-", "-", "-", r])
                continue
            ratio = r.duration / lt_T
            if math.isfinite(ratio):
                ratios.setdefault(name, []).append(ratio)
            _, binding = peers.worst_ratio(r.scaled, b)
            miss = (f"{peers.waypoint_miss(r.scaled, P):.1e}" if isinstance(r.scaled, peers.PiecewisePolynomial)
                    else "0 (stops)")
            rows.append([name, f"{r.duration:.2f}", f"{ratio:.3f}", f"{r.scale:.3f}", miss, f"{r.compute_s:.3f}",
                         f"{r.note}; binding: {binding}".lstrip("; ")])
        print(_table(["planner", "flight [s]", "peer/longtake", "k", "wp miss [m]", "solve [s]", "set-up"], rows))
    print("\nsummary: peer/longtake flight duration over the plans (> 1: longtake shorter)")
    rows = [[n, f"{min(v):.3f}", f"{math.exp(np.mean(np.log(v))):.3f}", f"{max(v):.3f}", str(len(v))]
            for n, v in ratios.items()]
    print(_table(["peer", "min", "geo. mean", "max", "plans"], rows))


# -------------------------------------------------------------------- 3. Fig. 5
def bench_fig5(quick: bool) -> None:
    print("\n== 3. Fig. 5: optimality loss of the receding horizon, T(N_H) / T(whole) - 1 ==")
    plans = [example1_plan()] if quick else [example1_plan(), random_plan(11, seed=7, corridor_fraction=0.0)]
    curves = {}
    for fp in plans:
        whole = plan(fp, None).trajectory.duration
        rows = []
        hs = list(range(1, fp.n_legs + 1))
        losses = []
        for h in hs:
            try:
                T = plan(fp, h).trajectory.duration
            except Exception as e:  # reported in the table, the curve gets a gap
                losses.append(math.nan)
                rows.append([str(h), "-", f"failed: {type(e).__name__}: {str(e)[:80]}"])
                continue
            losses.append(T / whole - 1.0)
            rows.append([str(h), f"{T:.3f}", f"{100 * losses[-1]:.3f}"])
        kinds = "".join(w.type.value[0].upper() for w in fp.waypoints)
        print(f"\nplan {fp.name} ({fp.n_legs + 1} waypoints {kinds}), whole plan {whole:.3f} s "
              f"(N_H = {fp.n_legs} covers it)")
        print(_table(["N_H", "flight [s]", "loss [%]"], rows))
        curves[f"{fp.name} ({fp.n_legs + 1} waypoints)"] = (hs, losses)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib missing: no figure")
        return
    RENDERS.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 3.6), dpi=120)
    for label, (hs, losses) in curves.items():
        ax.plot(hs, 100 * np.asarray(losses), "o-", label=label)
    ax.set_xlabel("receding horizon $N_H$ [waypoints]")
    ax.set_ylabel("optimality loss [%]")
    ax.set_title("Fig. 5: total duration with $N_H$ over whole-plan duration, minus 1")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    out = RENDERS / "fig5_optimality_loss.png"
    fig.savefig(out)
    plt.close(fig)
    print(f"\nsaved {out.relative_to(ROOT)}")


# ------------------------------------------------- 4. issue 12: horizon and CLI
def _write_scenario(fp: FlightPlan, path: Path, horizon: int | None) -> None:
    """``fp`` as a scenario file (the CLI's input), positions and speeds to the millimetre."""
    lines = [f"name: {fp.name}", "description: bench_planning random plan",
             f"horizon: {horizon}" if horizon else "", "waypoints:"]
    for k, w in enumerate(fp.waypoints):
        pos = ", ".join(f"{x:.3f}" for x in w.position)
        extra = "" if k == 0 else f", speed: {w.speed:.3f}"
        if w.radius is not None:
            extra += f", radius: {w.radius:.3f}"
        if w.corridor is not None:
            extra += f", corridor: {w.corridor:.3f}"
        lines.append(f"  - {{name: {w.name}, position: [{pos}], type: {w.type.value}{extra}}}")
    path.write_text("\n".join(ln for ln in lines if ln) + "\n")


def bench_horizon(quick: bool) -> None:
    """Issue 12's targets, one run side by side in this process: 200 all-lock waypoints (stop
    ends) under N_H = 5 against the closed-form minsnap solve, the whole plan, N = 1000 whole,
    per-window latency, and ``longtake plan`` wall time against its planning time."""
    import subprocess

    print("\n== 4. Receding horizon as fast as the whole plan; the CLI as fast as the planner (issue 12) ==")
    fp = random_plan(200, seed=0, mixed=False, name="lock200")
    reps = 1 if quick else 3
    try:
        base = minsnap_baseline_s(fp, reps)
    except ImportError:
        base = math.nan
    rows, got = [], {}
    for label, horizon in (("200 all-lock, N_H = 5", 5), ("200 all-lock, whole", None)):
        wall, cpu, res = timed_plan(fp, horizon, reps)
        got[label] = (wall, res)
        w = np.asarray(res.window_compute_s) * 1e3
        lat = f"{np.median(w):.1f} / {np.percentile(w, 99):.1f} ({w.size})" if w.size > 1 else "-"
        rows.append([label, f"{wall:.3f}", f"{cpu:.3f}", f"{wall / base:.2f}" if math.isfinite(base) else "-",
                     lat, f"{res.evaluations} ({res.evaluations / max(res.windows, 1):.1f})",
                     f"{res.trajectory.duration:.1f}"])
    if not quick:
        big = random_plan(1000, seed=0)
        wall, cpu, res = timed_plan(big, None, 1, limit_s=120.0) or (math.nan, math.nan, None)
        got["1000 mixed, whole"] = (wall, res)
        rows.append(["1000 mixed, whole", f"{wall:.3f}", f"{cpu:.3f}", "-", "-",
                     "-" if res is None else f"{res.evaluations} ({res.evaluations / max(res.windows, 1):.1f})",
                     "-" if res is None else f"{res.trajectory.duration:.1f}"])
    print(f"minsnap-trajectories closed form (fixed times, no limits), same process: {base:.3f} s")
    print(_table(["plan", "wall [s]", "cpu [s]", "/ minsnap", "window ms median / p99 (windows)",
                  "evaluations (per window or part)", "flight [s]"],
                 rows))
    # the CLI on the N_H = 5 plan: wall time of the process against the planning time it prints
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        scn = Path(tmp) / "lock200.yaml"
        _write_scenario(fp, scn, 5)
        exe = [sys.executable, "-m", "longtake.commands.main", "plan", str(scn), "--out", str(Path(tmp) / "out")]
        t0 = time.perf_counter()
        r = subprocess.run(exe, capture_output=True, text=True)
        cli_wall = time.perf_counter() - t0
        import re

        m = re.search(r"planned in (\d+) ms", r.stdout)
        planned = float(m.group(1)) / 1e3 if m else math.nan
        width = max((len(ln) for ln in r.stdout.splitlines()), default=0)
    print(f"longtake plan (200 all-lock, N_H = 5, plan.png included): {cli_wall:.2f} s wall for {planned:.2f} s of "
          f"planning: {cli_wall / planned:.2f}x; widest line of its leg table {width} characters")
    h5 = got["200 all-lock, N_H = 5"][0]
    whole = got["200 all-lock, whole"][0]
    checks = [("N_H = 5 < 1.3 s", h5 < 1.3), ("N_H = 5 <= 1.3x minsnap", h5 <= 1.3 * base),
              ("whole < 1 s", whole < 1.0), ("longtake plan <= 1.5x its planning time", cli_wall <= 1.5 * planned)]
    if "1000 mixed, whole" in got:
        checks.append(("N = 1000 whole < 5 s", got["1000 mixed, whole"][0] < 5.0))
    print("targets: " + "; ".join(f"{n}: {'met' if ok else 'NOT met'}" for n, ok in checks))
    print("(a loaded 2-core machine: the ratios, taken in this process, are the figures to compare)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller N and fewer plans (about a minute)")
    ap.add_argument("--only", default="time,lin,lockstep,peers,fig5,horizon",
                    help="comma-separated parts: time, lin, lockstep, peers, fig5, horizon")
    args = ap.parse_args(argv)
    parts = set(args.only.split(","))
    unknown = parts - {"time", "lin", "lockstep", "peers", "fig5", "horizon"}
    if unknown:
        ap.error(f"unknown part(s) {sorted(unknown)}: expected time, lin, lockstep, peers, fig5, horizon")
    import platform

    print(f"longtake planning benchmark; python {platform.python_version()}, numpy {np.__version__}, "
          f"{os.cpu_count()} CPUs visible, BLAS threads 1")
    if "time" in parts:
        bench_wall_time(args.quick)
    if "lin" in parts:
        bench_linearity(args.quick)
    if "lockstep" in parts:
        bench_lockstep(args.quick)
    if "peers" in parts:
        bench_peers(args.quick)
    if "fig5" in parts:
        bench_fig5(args.quick)
    if "horizon" in parts:
        bench_horizon(args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
