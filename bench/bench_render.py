"""Render and encode rates of the onboard video at 640 x 360 on this machine.

Prints: the off-screen render rate with the fast defaults and with ``quality=True``; the H.264
encode rate (x264 'veryfast', the VideoWriter default, and 'medium', imageio's); render then encode
(sequential) against render while encoding (overlapped, the VideoWriter's thread + ffmpeg
process); and the per-frame cost of the virtual gimbal and of the image-motion measurement
(phase correlation) used by the image-based jolt score.

    .venv/bin/python bench/bench_render.py [--frames 90] [--width 640 --height 360]
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from longtake.sim.renderer import OnboardRenderer  # noqa: E402  (chooses MUJOCO_GL first)
import mujoco  # noqa: E402

from longtake.scoring.jolts import ImageMotionMeter  # noqa: E402
from longtake.sim.gimbal import VirtualGimbal  # noqa: E402
from longtake.sim.video import VideoWriter  # noqa: E402


def _model():
    try:
        from longtake.sim.world import build_world
        return build_world({"statue": np.array([25.0, 12.0, 3.0])}), "project world (sim/world.py)"
    except ImportError:
        from scene_fixture import scene_xml
        return mujoco.MjModel.from_xml_string(scene_xml()), "test fixture scene"


class _Pan:
    """A flight-like camera motion: the drone moves and the camera pans 90 deg."""

    def __init__(self, model, n):
        self.m, self.d, self.n = model, mujoco.MjData(model), n
        self.gimbal = VirtualGimbal(model, "onboard")

    def pose(self, k):
        s = k / max(self.n - 1, 1)
        h = math.radians(-45.0 + 90.0 * s)
        self.d.qpos[:3] = [5.0 * s, 2.0 * s, 3.0]
        self.d.qpos[3:7] = [math.cos(h / 2), 0.0, 0.0, math.sin(h / 2)]
        mujoco.mj_kinematics(self.m, self.d)
        self.gimbal.apply(self.d, h, math.radians(-10.0))
        return self.d


REPEATS = 3  # each figure is the best of REPEATS runs: the machine is shared


def _render_rate(model, w, h, n, quality):
    pan = _Pan(model, n)
    best = math.inf
    with OnboardRenderer(model, "onboard", w, h, quality=quality) as r:
        r.render(pan.pose(0))  # warm-up (shader compilation, textures)
        for _ in range(REPEATS):
            t0 = time.perf_counter()
            frames = [r.render(pan.pose(k)) for k in range(n)]
            best = min(best, time.perf_counter() - t0)
    return n / best, frames


def _encode(frames, fps, w, h, folder, preset):
    best = math.inf
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        with VideoWriter(Path(folder) / f"enc_{preset}.mp4", fps, w, h, preset=preset) as v:
            for f in frames:
                v.write(f)
        best = min(best, time.perf_counter() - t0)
    return best / len(frames)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=90)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=360)
    ap.add_argument("--fps", type=float, default=30.0)
    args = ap.parse_args(argv)
    w, h, n, fps = args.width, args.height, args.frames, args.fps
    model, what = _model()
    print(f"scene: {what}; {w} x {h}; {n} frames; best of {REPEATS}; backend MUJOCO_GL="
          f"{os.environ.get('MUJOCO_GL')}; load average {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores")

    fast, frames = _render_rate(model, w, h, n, quality=False)
    nq = max(8, n // 8)
    nice, _ = _render_rate(model, w, h, nq, quality=True)
    print(f"render, fast defaults : {fast:7.1f} fps  ({1e3 / fast:6.1f} ms/frame)")
    print(f"render, quality=True  : {nice:7.1f} fps  ({1e3 / nice:6.1f} ms/frame)  "
          f"fast/quality = {fast / nice:.1f}x")

    with tempfile.TemporaryDirectory() as tmp:
        enc_vf = _encode(frames, fps, w, h, tmp, "veryfast")
        enc_md = _encode(frames, fps, w, h, tmp, "medium")
        print(f"encode, x264 veryfast : {1 / enc_vf:7.1f} fps  ({1e3 * enc_vf:6.1f} ms/frame)")
        print(f"encode, x264 medium   : {1 / enc_md:7.1f} fps  ({1e3 * enc_md:6.1f} ms/frame)")

        pan = _Pan(model, n)
        seq = ovl = math.inf
        with OnboardRenderer(model, "onboard", w, h) as r:
            r.render(pan.pose(0))
            for _ in range(REPEATS):
                # sequential: render everything, then encode
                t0 = time.perf_counter()
                rendered = [r.render(pan.pose(k)) for k in range(n)]
                with VideoWriter(Path(tmp) / "seq.mp4", fps, w, h) as v:
                    for f in rendered:
                        v.write(f)
                seq = min(seq, time.perf_counter() - t0)
                # overlapped: each frame goes to the encoder thread as soon as it is rendered
                t0 = time.perf_counter()
                with VideoWriter(Path(tmp) / "ovl.mp4", fps, w, h) as v:
                    for k in range(n):
                        v.write(r.render(pan.pose(k)))
                ovl = min(ovl, time.perf_counter() - t0)
    print(f"render then encode    : {n / seq:7.1f} fps  ({1e3 * seq / n:6.1f} ms/frame)")
    print(f"render while encoding : {n / ovl:7.1f} fps  ({1e3 * ovl / n:6.1f} ms/frame)  "
          f"overlap speed-up = {seq / ovl:.2f}x; real-time factor at {fps:g} fps = "
          f"{n / ovl / fps:.2f}")

    pan = _Pan(model, n)
    t0 = time.perf_counter()
    for k in range(n):
        pan.pose(k)
    g_ms = 1e3 * (time.perf_counter() - t0) / n
    meter = ImageMotionMeter(factor=max(1, w // 160))
    t0 = time.perf_counter()
    for f in frames:
        meter.step(f)
    pc_ms = 1e3 * (time.perf_counter() - t0) / n
    print(f"virtual gimbal + kinematics : {g_ms:6.3f} ms/frame")
    print(f"image motion (phase corr.)  : {pc_ms:6.2f} ms/frame at 1/{meter.factor} scale")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
