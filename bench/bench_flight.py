"""Real-time factor of the full flight loop, headless, on one core.

Measures, in one process and interleaved (so that a shared machine's load hits all alike):
  * bare MuJoCo: ``mj_step`` of the same world in a Python loop (no drag, no control);
  * the full loop: ``FlightLoop.fly`` on the demo trajectory (4 m/s, five waypoints) with
    physics at 1 kHz, drag, a 3 m/s mean wind with gusts, the whole cascaded controller at
    200 Hz, the reference looked up from a pre-sampled table, and the flight log;
  * the same with the reference evaluated exactly at every control step (PiecewisePolynomial).

Prints the real-time factors and the ratio full / bare. Target (issue #3): full >= 50x.

Usage: python bench/bench_flight.py [--repeats 3] [--seconds 20]
"""
from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from longtake.control.flight_controller import (FlightController, FlightControllerParams,  # noqa: E402
                                                HeadingCommand, TrajectoryReference)
from longtake.flight import FlightLoop, demo_trajectory, sampled_reference  # noqa: E402
from longtake.sim.vehicle import Vehicle, VehicleParams  # noqa: E402
from longtake.sim.wind import Wind, WindParams  # noqa: E402
from longtake.sim.world import build_world  # noqa: E402


def bare_rtf(model: mujoco.MjModel, seconds: float) -> float:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    data.qpos[2] = 2.0
    n = int(round(seconds / model.opt.timestep))
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(model, data)
    return seconds / (time.perf_counter() - t0)


def loop_rtf(model: mujoco.MjModel, seconds: float, exact_reference: bool) -> tuple[float, float]:
    traj = demo_trajectory(4.0)
    wind = WindParams(mean=(3.0, 0.0, 0.0), intensity=1.0, time_constant=2.0, seed=0)
    vehicle = Vehicle(model, mujoco.MjData(model), VehicleParams(drag=0.25), Wind(wind))
    loop = FlightLoop(vehicle, FlightController(FlightControllerParams()), control_dt=0.005,
                      wind_estimate=wind.mean)
    loop.reset(traj.evaluate(0.0))
    if exact_reference:
        def ref_fn(t):
            return TrajectoryReference.from_trajectory(traj, t)
    else:
        ref_fn = sampled_reference(traj, 0.005, seconds)
    heading = HeadingCommand(0.0)
    t0 = time.perf_counter()
    log = loop.fly(ref_fn, lambda t: heading, seconds)
    wall = time.perf_counter() - t0
    return log.t[-1] / wall, log.tracking_rms()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run")
    args = ap.parse_args()
    model = build_world()
    print(f"world: {model.ngeom} geoms, physics step {model.opt.timestep * 1e3:.1f} ms, control 5 ms")
    bare, full, exact = [], [], []
    for r in range(args.repeats):
        bare.append(bare_rtf(model, args.seconds))
        rtf, rms = loop_rtf(model, args.seconds, exact_reference=False)
        full.append(rtf)
        rtf_e, _ = loop_rtf(model, args.seconds, exact_reference=True)
        exact.append(rtf_e)
        print(f"run {r}: bare MuJoCo {bare[-1]:7.1f}x ({bare[-1] * 1e3:9.0f} steps/s) | full loop "
              f"{full[-1]:6.1f}x (tracking RMS {rms * 100:.2f} cm) | with exact reference "
              f"evaluation {exact[-1]:6.1f}x")
    b, f, e = max(bare), max(full), max(exact)
    print(f"best of {args.repeats}: bare {b:.1f}x real time, full loop {f:.1f}x "
          f"(ratio full/bare {f / b:.2f}), exact-reference loop {e:.1f}x (ratio {e / b:.2f}); "
          f"target full >= 50x: {'met' if f >= 50 else 'NOT met'}")


if __name__ == "__main__":
    main()
