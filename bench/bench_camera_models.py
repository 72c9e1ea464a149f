"""Cost of the camera models (issue 23): the headless flight loop per control step under ``eis``
and ``gimbal`` against ``ideal`` (the virtual gimbal, no hook), and ``longtake run`` with video
under the default model against ``ideal``, all in this process, the models alternated.

    .venv/bin/python bench/bench_camera_models.py [--seconds 20] [--rounds 3] [--video]

Targets: headless, eis within 1.2x of ideal's cost per step; with the 640 x 360 @ 30 fps video,
the default model at least 1.5x real time.
"""
from __future__ import annotations

import one_blas_thread  # noqa: F401  (first: one BLAS thread before numpy)

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from longtake.flight.setup import build_flight
from longtake.planned import plan_scenario
from longtake.run import RunOptions, flight_options, run_scenario
from longtake.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
MODELS = ("ideal", "eis", "gimbal")


def loop_cost(planned, scn, model: str, seconds: float) -> float:
    """Process CPU seconds per control step of ``loop.fly`` (headless), the flight built beforehand
    (CPU time, not wall time: six other engineers share this machine's two cores)."""
    opts = flight_options(scn, RunOptions(video=False, progress=False, max_duration_s=seconds), camera=model)
    flight = build_flight(planned, opts)
    flight.reset()
    t0 = time.process_time()
    flight.loop.fly(n_steps=flight.n_steps)
    return (time.process_time() - t0) / flight.n_steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "outdoor_flight.yaml"))
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--video", action="store_true", help="also longtake run with video, eis against ideal")
    args = ap.parse_args()
    scn = load_scenario(args.scenario)
    planned = plan_scenario(scn)
    costs = {m: [] for m in MODELS}
    for _ in range(args.rounds):
        for m in MODELS:
            costs[m].append(loop_cost(planned, scn, m, args.seconds))
    base = statistics.median(costs["ideal"])
    print(f"headless flight loop, {scn.name}, {args.seconds:g} s flown, {args.rounds} alternated rounds")
    for m in MODELS:
        ratios = [c / b for c, b in zip(costs[m], costs["ideal"])]
        print(f"  {m:7s} {1e6 * statistics.median(costs[m]):7.1f} us/step   ratio to ideal: median "
              f"{statistics.median(ratios):.3f} (rounds {', '.join(f'{r:.3f}' for r in ratios)})")
    if args.video:
        print(f"longtake run with video 640x360@30, {args.seconds:g} s flown (plan excluded)")
        with tempfile.TemporaryDirectory() as tmp:
            rtf = {m: [] for m in ("ideal", "eis")}
            for _ in range(max(1, args.rounds - 1)):
                for m in ("ideal", "eis"):
                    opts = RunOptions(video=True, plots=False, progress=False, max_duration_s=args.seconds, camera=m)
                    rtf[m].append(run_scenario(scn, Path(tmp) / m, opts).metrics["flight"]["real_time_factor"])
            for m, v in rtf.items():
                print(f"  {m:7s} real-time factor median {statistics.median(v):.2f} ({', '.join(f'{x:.2f}' for x in v)})")
    del base


if __name__ == "__main__":
    main()
