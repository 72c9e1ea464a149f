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

Targets: 2 local workers at least 1.7x the flown seconds per wall second of 1 worker (on 2
cores); Ray within 15 % of the local pool with the same number of workers.
"""
from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def sweep_text(repeats: int) -> str:
    return (f"name: bench_sweep\nscenarios: [{ROOT / 'scenarios' / 'orbit_short.yaml'}]\n"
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--no-ray", action="store_true", help="local engines only")
    args = ap.parse_args()

    from longtake.sweep import LocalEngine, parse_sweep, run_sweep
    from longtake.sweep.runner import RUN_MODULES

    spec = parse_sweep(sweep_text(args.repeats), file="bench_sweep.yaml")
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
