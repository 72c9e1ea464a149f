"""Real-time factor of ``longtake run`` on the outdoor flight, headless and with video (issue 5).

Prints, measured in this process: the real-time factor (flown seconds / wall seconds of the
flight loop) without video and with the 640 x 360 @ 30 fps onboard video (render, encode, the
image-measured framing and image jolts), the per-frame cost of the video path, and for scale
MuJoCo's bare stepping rate of the same world (the ceiling of the headless loop).

    .venv/bin/python bench/bench_run.py [--scenario scenarios/outdoor_flight.yaml] [--seconds 20]

Targets: with video at least 1 (the video made as fast as it plays); headless at least 50.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path


from longtake.run import RunOptions, run_scenario
from longtake.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def bare_mujoco_rate(scn) -> float:
    """Physics steps per second of the scenario's world, hovering, no controller."""
    import mujoco

    from longtake.sim.world import build_world

    m = build_world(scn.plan.pois, seed=scn.seed)
    m.opt.timestep = scn.sim.physics_dt
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("hover").id)
    n = 20000
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(m, d)
    return n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "outdoor_flight.yaml"))
    ap.add_argument("--seconds", type=float, default=None, help="fly only this long (default: the whole plan)")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=360)
    ap.add_argument("--fps", type=int, default=30)
    args = ap.parse_args()
    scn = load_scenario(args.scenario)
    base = dict(plots=False, progress=False, max_duration_s=args.seconds)
    rate = bare_mujoco_rate(scn)
    print(f"scenario {scn.name}; MuJoCo alone: {rate:,.0f} physics steps/s "
          f"= {rate * scn.sim.physics_dt:.0f}x real time at {1 / scn.sim.physics_dt:.0f} Hz physics")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, video in (("headless", False), (f"video {args.width}x{args.height}@{args.fps}", True)):
            opts = RunOptions(video=video, width=args.width, height=args.height, fps=args.fps, **base)
            f = run_scenario(scn, Path(tmp) / label.split()[0], opts).metrics["flight"]
            rows.append((label, f))
    print(f"{'run':<24} {'flown [s]':>9} {'wall [s]':>9} {'RTF':>7} {'target':>7}  notes")
    for label, f in rows:
        target = 1.0 if f["video"] else 50.0
        c = f["compute"]
        note = (f"{c['frames']} frames, {1e3 * c['render_encode_s'] / max(c['frames'], 1):.1f} ms/frame "
                f"(gimbal, render, encode queue, marker, image motion)" if f["video"] else
                f"heading chain {1e3 * c['heading_chain_s_per_flight_s']:.1f} ms per flight second")
        print(f"{label:<24} {f['flown_s']:>9.1f} {f['wall_s']:>9.2f} {f['real_time_factor']:>7.2f} "
              f"{target:>7.0f}  {note}")
    head = rows[0][1]["real_time_factor"]
    print(f"the headless loop runs at {head / (rate * scn.sim.physics_dt):.2f} of bare MuJoCo's real-time factor")


if __name__ == "__main__":
    main()
