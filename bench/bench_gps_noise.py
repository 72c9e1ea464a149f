"""Framing and tracking against the GPS's noise, with the EKF (issue 26, part 5).

Flies shipped scenarios headless with ``sim.estimator: ekf`` and the GPS position error's
standard deviation (horizontal; the vertical twice it) set to each of 0.5, 1 and 2 m, beside
the truth-fed flight (``estimator: truth``, the paper's idealisation), and prints the framing
RMS / max [deg], the tracking RMS [m] (true position against the plan) and the estimate's
position and attitude RMS errors.

Usage: python bench/bench_gps_noise.py [scenario ...]   (default: orbit_short outdoor_flight)
"""
from __future__ import annotations

import dataclasses
import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from longtake.run import RunOptions, run_scenario  # noqa: E402
from longtake.scenario import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SIGMAS_M = (0.5, 1.0, 2.0)


def _fly(scn, estimator: str, sigma_h: float | None):
    sim = dataclasses.replace(scn.sim, estimator=estimator)
    if sigma_h is not None:
        gps = dataclasses.replace(sim.sensors.gps, sigma_h_m=sigma_h, sigma_v_m=2.0 * sigma_h)
        sim = dataclasses.replace(sim, sensors=dataclasses.replace(sim.sensors, gps=gps))
    with tempfile.TemporaryDirectory() as tmp:
        return run_scenario(dataclasses.replace(scn, sim=sim), tmp,
                            RunOptions(video=False, plots=False, progress=False)).metrics["flight"]


def main() -> None:
    names = sys.argv[1:] or ["orbit_short", "outdoor_flight"]
    print("scenario        estimator  GPS sigma_h  framing RMS  max [deg]  tracking RMS [m]  est. pos RMS [m]  "
          "est. att RMS [deg]")
    for name in names:
        scn = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
        runs = [("truth", None)] + [("ekf", s) for s in SIGMAS_M]
        for est, sigma in runs:
            f = _fly(scn, est, sigma)
            e = f.get("estimation", {})
            print(f"{name:15s} {est:9s}  {'-' if sigma is None else f'{sigma:.1f} m':>11s}  "
                  f"{f['framing_rms_deg']:11.3f}  {f['framing_max_deg']:9.3f}  {f['tracking_rms_m']:16.3f}  "
                  f"{e.get('position_rms_m', float('nan')):16.3f}  {e.get('attitude_rms_deg', float('nan')):18.3f}",
                  flush=True)


if __name__ == "__main__":
    main()
