"""Throughput of ``longtake sweep``: flown seconds per wall second on 1 and 2 local workers, and
Ray against the local pool on the same sweep and machine (issue 13).

The sweep: orbit_short (15.3 s flown each) x the four camera controllers x ``--repeats`` gust
seeds, with 0.8 m/s gusts, headless. Each configuration runs into a fresh folder (nothing is
skipped) on an engine started beforehand (the engine's start is printed apart); the
configurations are interleaved over ``--rounds`` rounds and the median of each is kept, so a
change in the machine's load hits them alike. The load average is printed before and after, and
so is what the machine gives two processes at that moment: a pure-Python loop run once in one
process and twice in two (the ratio is 2 on two idle cores; on a shared machine it shows how much
of the sweep's scaling the machine allowed).

    .venv/bin/python bench/bench_sweep.py [--rounds 2] [--repeats 2] [--no-ray]
    .venv/bin/python bench/bench_sweep.py --blas [--scenario long_plan]

Targets: 2 local workers at least 1.7x the flown seconds per wall second of 1 worker (on 2
cores); Ray within 15 % of the local pool with the same number of workers.

``--blas`` compares instead the 2-worker pool as the engines start it (each worker with one BLAS
thread, ``WORKER_THREADS_ENV``) against the same pool whose workers inherit this process's
environment, where none of the thread variables is set (OpenBLAS then starts a thread per core
in every worker): wall time and the workers' CPU time over the sweep (user + system, read from
``/proc/PID/stat`` of each worker before and after it, so the engine's start is not counted).
"""
from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def sweep_text(repeats: int, scenario: str = "orbit_short") -> str:
    return (f"name: bench_sweep\nscenarios: [{ROOT / 'scenarios' / (scenario + '.yaml')}]\n"
            "axes:\n  camera_control.controller: [foh_mpc, zoh_mpc, full_rate_mpc, pd]\n"
            "  wind.gusts.intensity: [0.8]\n"
            f"repeats: {repeats}\n")


def _burn(n: int) -> int:
    s = 0
    for i in range(n):
        s += i * i
    return s


def machine_parallelism(n: int = 4_000_000) -> float:
    """Throughput of two processes against one on a CPU-bound pure-Python loop (2.0: two free cores)."""
    import multiprocessing

    t0 = time.perf_counter()
    _burn(n)
    one = time.perf_counter() - t0
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        pool.map(_burn, [1000, 1000])          # started and warm
        t0 = time.perf_counter()
        pool.map(_burn, [n, n])
        two = time.perf_counter() - t0
    return 2 * one / two


def _workers_cpu_s(engine) -> float:
    """User + system CPU seconds the engine's worker processes have used so far."""
    tick = os.sysconf("SC_CLK_TCK")
    total = 0
    for pid in engine._pool._processes:          # noqa: SLF001 - a benchmark's look inside the pool
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        total += int(fields[11]) + int(fields[12])   # utime, stime (fields 14 and 15 of proc(5))
    return total / tick


def blas_main(args) -> None:
    """The 2-worker pool with its workers' BLAS threads pinned to one, against unpinned."""
    from longtake.sweep import LocalEngine, engines, parse_sweep, run_sweep
    from longtake.sweep.runner import RUN_MODULES

    set_here = [k for k in THREAD_VARS if k in os.environ]
    if set_here:
        raise SystemExit(f"unset {', '.join(set_here)} first: the unpinned workers inherit this environment")
    spec = parse_sweep(sweep_text(args.repeats, args.scenario), file="bench_sweep.yaml")
    pinned = dict(engines.WORKER_THREADS_ENV)
    configs = [("pinned (1 BLAS thread)", pinned), ("unpinned (inherited)", {})]
    print(f"{os.cpu_count()} cores; load average before: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    wall: dict[str, list[float]] = {name: [] for name, _ in configs}
    cpu: dict[str, list[float]] = {name: [] for name, _ in configs}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            for name, env in (configs if k % 2 == 0 else configs[::-1]):
                engines.WORKER_THREADS_ENV = env        # read as each worker is spawned
                try:
                    engine = LocalEngine(2, RUN_MODULES).start()
                finally:
                    engines.WORKER_THREADS_ENV = pinned
                try:
                    c0 = _workers_cpu_s(engine)
                    res = run_sweep(spec, Path(tmp) / f"{k}-{len(env)}", engine, progress=False, write=False)
                    c1 = _workers_cpu_s(engine)
                finally:
                    engine.close()
                assert res.failed == 0 and res.ran == len(res.rows)
                wall[name].append(res.wall_s)
                cpu[name].append(c1 - c0)
                print(f"  round {k + 1} {name:<23} {res.ran} runs, {res.flown_s:6.1f} s flown: {res.wall_s:6.1f} s wall, "
                      f"{c1 - c0:6.1f} s worker CPU")
    print(f"load average after: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    med = {name: (statistics.median(wall[name]), statistics.median(cpu[name])) for name, _ in configs}
    (pw, pc), (uw, uc) = med[configs[0][0]], med[configs[1][0]]
    print(f"\nmedian of {args.rounds} rounds: pinned {pw:.1f} s wall / {pc:.1f} s CPU, unpinned {uw:.1f} s wall / "
          f"{uc:.1f} s CPU; unpinned / pinned: wall {uw / pw:.2f}x, CPU {uc / pc:.2f}x")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--no-ray", action="store_true", help="local engines only")
    ap.add_argument("--blas", action="store_true", help="the pool's BLAS threads pinned against unpinned")
    ap.add_argument("--scenario", default="orbit_short", help="the swept scenario of scenarios/ (default orbit_short)")
    args = ap.parse_args()
    if args.blas:
        return blas_main(args)

    from longtake.sweep import LocalEngine, parse_sweep, run_sweep
    from longtake.sweep.runner import RUN_MODULES

    spec = parse_sweep(sweep_text(args.repeats, args.scenario), file="bench_sweep.yaml")
    # every engine is started (workers spawned, the run pipeline imported) before the clock runs
    configs = [("local, 1 worker", lambda: LocalEngine(1, RUN_MODULES).start()),
               ("local, 2 workers", lambda: LocalEngine(2, RUN_MODULES).start())]
    if not args.no_ray:
        from longtake.sweep import RayEngine

        configs.append(("ray, 2 CPUs", lambda: RayEngine(workers=2)))
    print(f"{os.cpu_count()} cores; load average before: {', '.join(f'{x:.2f}' for x in os.getloadavg())}; "
          f"two processes get {machine_parallelism():.2f}x the throughput of one (a pure-Python loop)")
    rates: dict[str, list[float]] = {name: [] for name, _ in configs}
    starts: dict[str, list[float]] = {name: [] for name, _ in configs}
    n_runs = 0
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            for name, make in configs:
                t0 = time.perf_counter()
                engine = make()
                starts[name].append(time.perf_counter() - t0)
                try:
                    res = run_sweep(spec, Path(tmp) / f"{k}-{name.replace(' ', '_').replace(',', '')}", engine,
                                    progress=False, write=False)
                finally:
                    engine.close()
                assert res.failed == 0 and res.ran == len(res.rows)
                n_runs = res.ran
                rates[name].append(res.flown_s / res.wall_s)
                print(f"  round {k + 1} {name:<17} {res.flown_s:6.1f} s flown in {res.wall_s:6.1f} s wall: "
                      f"{res.flown_s / res.wall_s:5.1f} flown s per wall s (engine start {starts[name][-1]:.1f} s)")
    print(f"load average after: {', '.join(f'{x:.2f}' for x in os.getloadavg())}; "
          f"two processes get {machine_parallelism():.2f}x the throughput of one")
    med = {name: statistics.median(v) for name, v in rates.items()}
    one, two = med["local, 1 worker"], med["local, 2 workers"]
    print(f"\n{n_runs} runs per sweep, median of {args.rounds} rounds:")
    print(f"  1 local worker : {one:5.1f} flown s per wall s")
    print(f"  2 local workers: {two:5.1f} flown s per wall s = {two / one:.2f}x of 1 worker (target >= 1.7x)")
    if "ray, 2 CPUs" in med:
        ray = med["ray, 2 CPUs"]
        print(f"  ray, 2 CPUs    : {ray:5.1f} flown s per wall s = overhead {100 * (two / ray - 1):+.1f} % against "
              f"the 2-worker pool (target <= 15 %); engine start {statistics.median(starts['ray, 2 CPUs']):.1f} s "
              f"against {statistics.median(starts['local, 2 workers']):.2f} s, not counted")


if __name__ == "__main__":
    main()
