"""Cost of the dm_env environment over the flight loop it wraps (issue 11).

Measured in this process, interleaved (a shared machine's load hits both alike): the headless
flight of ``longtake run`` (``fly_and_score`` on the built flight: the loop with the heading
chain, NMFC, recorder, then scoring) against an episode of ``longtake.env`` with
``controller_policy`` (the same chain as a policy; dm_env time steps, observations with the MPC
preview, the per-step reward). Prints both real-time factors, their ratio and the environment's
extra cost per control step, and checks that the two flew the same flight.

    .venv/bin/python bench/bench_env.py [--scenario scenarios/orbit_short.yaml] [--repeats 3]
"""
from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from longtake.env import controller_policy, load, run_episode  # noqa: E402
from longtake.flight.setup import build_flight  # noqa: E402
from longtake.run import RunOptions, flight_options, fly_and_score  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "orbit_short.yaml"))
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    env = load(args.scenario)
    planned = env.planned
    policy = controller_policy(env)
    opts = flight_options(planned.scenario, RunOptions(video=False, progress=False, plots=False))
    flight = build_flight(planned, opts)
    walls = {"loop": [], "env": []}
    same = True
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        record, scored, _ = fly_and_score(flight)
        walls["loop"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        run_episode(env, policy)
        m = env.metrics()
        walls["env"].append(time.perf_counter() - t0)
        same &= m["framing_rms_deg"] == scored.metrics["framing_rms_deg"] and \
            m["tracking_rms_m"] == scored.metrics["tracking_rms_m"]
    flown = record.flown_s
    n = len(record)
    best = {k: min(v) for k, v in walls.items()}
    print(f"scenario {planned.scenario.name}: {flown:.1f} s flown, {n} control steps; best of {args.repeats}")
    for k, label in (("loop", "longtake run loop (headless)"), ("env", "dm_env episode, controller_policy")):
        print(f"{label:<36} {best[k]:7.3f} s wall  {flown / best[k]:7.1f}x real time")
    print(f"env / loop wall ratio {best['env'] / best['loop']:.2f}; "
          f"extra {1e6 * (best['env'] - best['loop']) / n:.0f} us per control step; same flight: {same}")


if __name__ == "__main__":
    main()
