"""The default world (the park) against the plain test-pattern world, side by side: ``run`` with
video on the outdoor flight (issue 24, Part 7).

Prints per world and image size (and headless) the real-time factor of ``longtake run`` with video (flown
seconds / wall seconds of the flight loop: physics, control, render, encode, image checks) and
the render+encode cost per frame; the runs alternate world by world (plain, park, plain, park,
...) so that the machine's drift hits both alike, and the best of ``--repeats`` is kept.

    .venv/bin/python bench/bench_world.py [--seconds 15] [--repeats 2] [--sizes 640x360,1280x720]

Targets (classic renderer, this CPU): park at least 1.5x real time at 640 x 360, 1x at 1280 x 720.
"""
from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import longtake.scenario_world as scenario_world
from longtake.run import RunOptions, run_scenario
from longtake.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
TARGETS = {(640, 360): 1.5, (1280, 720): 1.0}


def _fly(scn, folder: Path, w: int, h: int, seconds: float | None, park: bool, video: bool = True) -> dict:
    scenario_world.DRESSING = park
    opts = RunOptions(video=video, width=w, height=h, plots=False, progress=False, max_duration_s=seconds)
    try:
        return run_scenario(scn, folder, opts).metrics["flight"]
    finally:
        scenario_world.DRESSING = True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "outdoor_flight.yaml"))
    ap.add_argument("--seconds", type=float, default=15.0, help="fly only this long (0: the whole plan)")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--sizes", default="640x360,1280x720")
    args = ap.parse_args()
    scn = load_scenario(args.scenario)
    sizes = [tuple(int(v) for v in s.split("x")) for s in args.sizes.split(",")]
    seconds = args.seconds or None
    print(f"scenario {scn.name}, {seconds or 'whole plan'} s flown per run, best of {args.repeats}; "
          f"MUJOCO_GL={os.environ.get('MUJOCO_GL')}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    best: dict = {}
    headless: dict = {False: 0.0, True: 0.0}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(args.repeats):       # the physics among the park's solid geoms, no video
            for park in (False, True):
                f = _fly(scn, Path(tmp) / f"headless_{park}_{rep}", 640, 360, seconds, park, video=False)
                headless[park] = max(headless[park], f["real_time_factor"])
        for w, h in sizes:
            for rep in range(args.repeats):
                for park in (False, True):
                    f = _fly(scn, Path(tmp) / f"{w}_{park}_{rep}", w, h, seconds, park)
                    c = f["compute"]
                    row = (f["real_time_factor"], 1e3 * c["render_encode_s"] / max(c["frames"], 1))
                    key = (w, h, park)
                    if key not in best or row[0] > best[key][0]:
                        best[key] = row
    print(f"{'size':>10} {'plain RTF':>10} {'park RTF':>9} {'park/plain':>10} {'plain ms/fr':>11} "
          f"{'park ms/fr':>10} {'target':>7}")
    for w, h in sizes:
        (rp, mp), (rk, mk) = best[(w, h, False)], best[(w, h, True)]
        target = TARGETS.get((w, h))
        print(f"{w:>5}x{h:<4} {rp:>10.2f} {rk:>9.2f} {rk / rp:>10.2f} {mp:>11.1f} {mk:>10.1f} "
              f"{'' if target is None else f'{target:.1f}':>7}")
    print(f"{'headless':>10} {headless[False]:>10.2f} {headless[True]:>9.2f} {headless[True] / headless[False]:>10.2f}")


if __name__ == "__main__":
    main()
