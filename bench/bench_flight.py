"""Real-time factor of the full flight loop, headless, on one core.

Measures, in one process and interleaved (so that a shared machine's load hits all alike):
  * bare MuJoCo: ``mj_step`` of the same world in a Python loop (no drag, no control);
  * the full loop: ``FlightLoop.fly`` on the demo trajectory (4 m/s, five waypoints) with
    physics at 1 kHz, drag, a 3 m/s mean wind with gusts, the whole cascaded controller at
    200 Hz, the reference looked up from a pre-sampled table, and the flight log;
  * the same with the reference evaluated exactly at every control step (PiecewisePolynomial);
  * the full loop on the EKF's estimate (``sim.estimator: ekf``): the six sensors at their
    rates and the error-state filter (control/ekf.py) between the truth and the controller.

Prints the real-time factors and the ratio full / bare. Targets: full >= 50x (issue #3), and
with the EKF >= 50x (issue 26), side by side with the truth-fed loop.

Usage: python bench/bench_flight.py [--chunks 10] [--chunk-seconds 2]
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
from longtake.flight.loop import FlightLoop, HeadingSchedule, SampledReference, demo_trajectory  # noqa: E402
from longtake.sim.vehicle import Vehicle, VehicleParams  # noqa: E402
from longtake.sim.wind import Wind, WindParams  # noqa: E402
from longtake.sim.world import build_world  # noqa: E402


def _bare(model: mujoco.MjModel):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    data.qpos[2] = 2.0

    def run(seconds: float) -> float:
        n = int(round(seconds / model.opt.timestep))
        t0 = time.perf_counter()
        for _ in range(n):
            mujoco.mj_step(model, data)
        return time.perf_counter() - t0

    return run


def _full(model: mujoco.MjModel, exact_reference: bool, total_s: float, ekf: bool = False):
    traj = demo_trajectory(4.0)
    wind = WindParams(mean=(3.0, 0.0, 0.0), intensity=1.0, time_constant=2.0, seed=0)
    vehicle = Vehicle(model, mujoco.MjData(model), VehicleParams(drag=0.25), Wind(wind))
    if exact_reference:
        def ref_fn(t):
            return TrajectoryReference.from_trajectory(traj, t)
    else:
        ref_fn = SampledReference(traj, 0.005, total_s + 1.0)
    heading = HeadingCommand(0.0)
    hooks = [HeadingSchedule(lambda t: heading)]
    if ekf:
        from longtake.control.ekf import EkfParams, ErrorStateEkf
        from longtake.flight.estimator import EstimatorHook
        from longtake.sim.sensors.suite import SensorsParams, SensorSuite

        sensors = SensorsParams()
        hooks.insert(0, EstimatorHook(SensorSuite(sensors, 0.005, seed=0),
                                      ErrorStateEkf(EkfParams.from_sensors(sensors), 0.005), 0.0))
    loop = FlightLoop(vehicle, FlightController(FlightControllerParams()), control_dt=0.005,
                      wind_estimate=wind.mean, reference=ref_fn, hooks=hooks)
    loop.reset(traj.evaluate(0.0))
    errors = []

    def run(seconds: float) -> float:
        n0 = loop.recorder.n          # the loop goes on from where the last chunk stopped
        t0 = time.perf_counter()
        log = loop.fly(seconds)
        wall = time.perf_counter() - t0
        errors.append(log.position_error[n0:-1])
        return wall

    def rms() -> float:
        e = np.concatenate(errors)
        return float(np.sqrt(np.mean(e * e)))

    return run, rms


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chunks", type=int, default=10, help="interleaved timing chunks per variant")
    ap.add_argument("--chunk-seconds", type=float, default=2.0, help="simulated seconds per chunk")
    args = ap.parse_args()
    model = build_world()
    total = args.chunks * args.chunk_seconds
    print(f"world: {model.ngeom} geoms, physics step {model.opt.timestep * 1e3:.1f} ms, control 5 ms, "
          f"{args.chunks} interleaved chunks of {args.chunk_seconds:g} s simulated per variant")
    bare = _bare(model)
    full, full_rms = _full(model, False, total)
    exact, exact_rms = _full(model, True, total)
    ekf, ekf_rms = _full(model, False, total, ekf=True)
    walls = {"bare": [], "full": [], "exact": [], "ekf": []}
    for _ in range(args.chunks):
        walls["bare"].append(bare(args.chunk_seconds))
        walls["full"].append(full(args.chunk_seconds))
        walls["exact"].append(exact(args.chunk_seconds))
        walls["ekf"].append(ekf(args.chunk_seconds))
    # A shared machine's load only ever slows a chunk down: the fastest chunk is the cleanest
    # figure (median given too).
    best = {k: args.chunk_seconds / min(v) for k, v in walls.items()}
    med = {k: args.chunk_seconds / float(np.median(v)) for k, v in walls.items()}
    print(f"bare MuJoCo stepping : {best['bare']:7.1f}x real time (median {med['bare']:6.1f}x), "
          f"{best['bare'] * 1e3:8.0f} steps/s")
    print(f"full loop            : {best['full']:7.1f}x real time (median {med['full']:6.1f}x), "
          f"ratio to bare {best['full'] / best['bare']:.2f}, tracking RMS {full_rms() * 100:.2f} cm "
          f"(demo trajectory, 3 m/s wind + 1 m/s gusts)")
    print(f"  + exact reference  : {best['exact']:7.1f}x real time (median {med['exact']:6.1f}x), "
          f"ratio to bare {best['exact'] / best['bare']:.2f} (PiecewisePolynomial.evaluate x4 per control step)")
    print(f"  on the EKF estimate: {best['ekf']:7.1f}x real time (median {med['ekf']:6.1f}x), "
          f"ratio to the truth-fed loop {best['ekf'] / best['full']:.2f}, tracking RMS {ekf_rms() * 100:.2f} cm "
          f"(the estimate's error included)")
    print(f"per control step (5 ms): bare physics {5e3 / best['bare']:.1f} us, "
          f"full loop {5e3 / best['full']:.1f} us, of which Python (controller, wind, log) "
          f"{5e3 / best['full'] - 5e3 / best['bare']:.1f} us")
    print(f"target full loop >= 50x: {'met' if best['full'] >= 50 else 'NOT met'}; "
          f"with the EKF >= 50x: {'met' if best['ekf'] >= 50 else 'NOT met'} "
          f"(EKF and sensors {5e3 / best['ekf'] - 5e3 / best['full']:.1f} us per step)")


if __name__ == "__main__":
    main()
