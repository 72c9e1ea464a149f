"""Online planning in the loop (Sec. III-C, ``longtake run --online``): per scenario and planner
slowdown K, the windows planned in flight, their wall planning time (median, p99), how many were
interrupted by their budget or late, and the loss against the offline plan (the flown
trajectory's duration over the offline plan's, and the framing error and jolt score of both
flights). "cam dev" is the published camera references' RMS distance from Sec. II's rules
applied afterwards to the whole flown trajectory (``plan.online.camera_deviation``, heading).

    .venv/bin/python bench/bench_online.py [--scenarios example2 long_plan] [--slowdowns 1 20 100]
        [--no-offline]

The offline flight (the baseline) is flown in the same process, before the online ones
(``--no-offline``: not).
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    from longtake.online.planner import fly_and_score_online
    from longtake.planned import plan_scenario
    from longtake.run import RunOptions, flight_options, fly_and_score
    from longtake.flight.setup import build_flight
    from longtake.scenario import load_scenario

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenarios", nargs="+", default=["example2", "long_plan"])
    ap.add_argument("--slowdowns", nargs="+", type=float, default=[1.0, 20.0, 100.0])
    ap.add_argument("--no-offline", action="store_true", help="do not fly the offline plan first")
    args = ap.parse_args()
    print(f"{'scenario':<12}{'K':>6}{'windows':>9}{'interr.':>9}{'late':>6}{'median ms':>11}{'p99 ms':>9}"
          f"{'duration s':>12}{'ratio':>8}{'framing RMS/max deg':>21}{'jolt':>7}{'cam dev deg':>13}{'wall s':>8}")

    def framing(m: dict) -> str:
        rms, mx = m.get("framing_rms_deg"), m.get("framing_max_deg")
        return f"{rms if rms is not None else float('nan'):>13.3f} / {mx if mx is not None else float('nan'):<5.2f}"
    for name in args.scenarios:
        scn = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
        planned = plan_scenario(scn)
        opts = RunOptions(video=False, progress=False)
        t0 = time.perf_counter()
        if not args.no_offline:
            _, scored, failure = fly_and_score(build_flight(planned, flight_options(scn, opts)))
            print(f"{name:<12}{'off':>6}{'':>9}{'':>9}{'':>6}{planned.result.compute_s * 1e3:>11.0f}{'':>9}"
                  f"{planned.result.duration_s:>12.2f}{1.0:>8.3f}{framing(scored.metrics)}"
                  f"{scored.metrics.get('jolt_score') or float('nan'):>7.1f}{'':>13}"
                  f"{time.perf_counter() - t0:>8.1f}" + (f"  FAILED {failure}" if failure else ""), flush=True)
        for k in args.slowdowns:
            o = RunOptions(video=False, progress=False, online=True, planner_slowdown=k)
            t0 = time.perf_counter()
            _, scored, failure, rep = fly_and_score_online(build_flight(planned, flight_options(scn, o)), o)
            c = np.array([w["compute_s"] for w in rep["windows"][1:]] or [np.nan]) * 1e3
            print(f"{name:<12}{k:>6g}{len(rep['windows']):>9}{rep['interrupted']:>9}{rep['deadline_misses']:>6}"
                  f"{np.median(c):>11.0f}{np.percentile(c, 99):>9.0f}{rep['duration_s']:>12.2f}"
                  f"{rep['duration_ratio']:>8.3f}{framing(scored.metrics)}"
                  f"{scored.metrics.get('jolt_score') or float('nan'):>7.1f}"
                  f"{rep.get('camera_deviation', {}).get('heading', {}).get('rms_deg', float('nan')):>13.2f}"
                  f"{time.perf_counter() - t0:>8.1f}" + (f"  FAILED {failure}" if failure else ""), flush=True)


if __name__ == "__main__":
    main()
