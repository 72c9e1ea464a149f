"""The pixel scores of `longtake score` held to the simulator's truth on rendered flights.

Prints, for the outdoor flight, the orbit and the panorama rendered at 640 x 360 (the first
seconds of each): the RMS error of the image-measured yaw, pitch and roll rates against the
camera's true inter-frame rotation, as deg/s and as a fraction of the rates' range, the failed
pairs, with the parallax removal (the default) and without it (the pure-rotation fit); the
scoring speed (frame pairs per second, the two alternated, ratio against the pure-rotation fit);
then the ranking of steady against shaken cameras (the same video through a camera shaken by
0.2 deg RMS per axis per frame) and of the heading controllers (FOH-MPC, ZOH-MPC, PD on the
orbit), by the image scores beside the state-based jolt_score.

    MUJOCO_GL=egl .venv/bin/python bench/bench_image_rates.py [--quick]
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from longtake.scoring.jolts import jolt_score  # noqa: E402
from longtake.video_score import Intrinsics, ScoreSettings, score_video  # noqa: E402
from longtake.video_score.interframe import cv_rotation_from_angles  # noqa: E402
from longtake.video_truth import jitter_video, render_with_truth  # noqa: E402
from longtake.video_score.truth import compare_rates, true_pair_angles  # noqa: E402

SCN = ROOT / "scenarios"


def fmt3(d: dict, digits: int = 2) -> str:
    return "/".join(f"{d[k]:.{digits}f}" for k in ("yaw", "pitch", "roll"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="320 x 180 and shorter flights")
    a = ap.parse_args()
    w, h = (320, 180) if a.quick else (640, 360)
    flights = [("outdoor_flight", 8.0), ("orbit_short", 6.0), ("panorama", 6.0)]
    tmp = Path(tempfile.mkdtemp(prefix="bench_image_rates_"))
    print(f"rendered at {w} x {h}; RMS rate error yaw/pitch/roll [deg/s] and as a fraction of the range "
          f"(the largest axis's max - min)")
    print(f"{'scenario':15s} {'s':>4s} {'range':>6s} {'parallax removed':>26s} {'pure rotation':>26s} "
          f"{'failed':>7s} {'decomposed':>10s}")
    rendered = {}
    for name, dur in flights:
        fl = render_with_truth(SCN / f"{name}.yaml", tmp / f"{name}.mp4", duration_s=dur, width=w, height=h)
        rendered[name] = fl
        K = Intrinsics.from_vfov(fl.fovy, fl.width, fl.height)
        truth = true_pair_angles(fl.R_world_cam)
        row = []
        for par in (True, False):
            sc = score_video(fl.video, hfov=K.hfov, settings=ScoreSettings(parallax=par))
            c = compare_rates(sc.angles, truth, fl.fps)
            row.append((sc, c))
        (s1, c1), (s0, c0) = row
        print(f"{name:15s} {dur:4.0f} {c1['range_deg_s']:6.2f} "
              f"{fmt3(c1['rms_error_deg_s'])} ({max(c1['rms_error_fraction_of_range'].values()):.3f}) "
              f"{fmt3(c0['rms_error_deg_s'])} ({max(c0['rms_error_fraction_of_range'].values()):.3f}) "
              f"{c1['failed_fraction']:7.3f} {s1.summary['pairs_decomposed']:10d}")

    # scoring speed, the two settings alternated on the outdoor video
    fl = rendered["outdoor_flight"]
    K = Intrinsics.from_vfov(fl.fovy, fl.width, fl.height)
    times = {True: [], False: []}
    for _ in range(2):
        for par in (False, True):
            t0 = time.perf_counter()
            sc = score_video(fl.video, hfov=K.hfov, settings=ScoreSettings(parallax=par))
            times[par].append(time.perf_counter() - t0)
    n = len(sc.pairs)
    r = [b / a for a, b in zip(times[False], times[True])]
    print(f"\nscoring {n} pairs at {w} x {h}: pure rotation {n / min(times[False]):.1f} pairs/s, parallax removed "
          f"{n / min(times[True]):.1f} pairs/s (x{min(r):.2f}-{max(r):.2f} the time, alternated)")

    # steady against shaken: the same video through a shaken camera
    print(f"\nsteady against shaken (0.2 deg RMS per axis per frame):")
    print(f"{'scenario':15s} {'camera':7s} {'stability':>9s} {'ITF dB':>7s} {'img jerk':>9s} {'img acc':>8s} "
          f"{'jolt_score':>10s}")
    S = np.diag([1.0, -1.0, -1.0])
    for name, fl in rendered.items():
        K = Intrinsics.from_vfov(fl.fovy, fl.width, fl.height)
        shaken = tmp / f"{name}_shaken.mp4"
        shakes = jitter_video(fl.video, shaken, fl.fovy, math.radians(0.2), seed=1)
        R_sh = np.array([R @ S @ cv_rotation_from_angles(s).T @ S for R, s in zip(fl.R_world_cam, shakes)])
        for label, video, R in (("steady", fl.video, fl.R_world_cam), ("shaken", shaken, R_sh)):
            s = score_video(video, hfov=K.hfov).summary
            print(f"{name:15s} {label:7s} {s['stability_score']:9.4f} {s['itf_db']:7.2f} "
                  f"{s['image_angular_jerk_rms_deg_s3']:9.0f} {s['image_angular_acc_rms_deg_s2']:8.1f} "
                  f"{jolt_score(fl.t, R, fl.fps)[0]:10.1f}")

    print(f"\nheading controllers on orbit_short (6 s):")
    print(f"{'controller':12s} {'stability':>9s} {'ITF dB':>7s} {'img jerk':>9s} {'img acc':>8s} {'jolt_score':>10s} "
          f"{'true acc':>8s}")
    for ctl in ("foh_mpc", "zoh_mpc", "pd"):
        fl = render_with_truth(SCN / "orbit_short.yaml", tmp / f"orbit_{ctl}.mp4", duration_s=6.0, width=w, height=h,
                               controller=ctl)
        K = Intrinsics.from_vfov(fl.fovy, fl.width, fl.height)
        s = score_video(fl.video, hfov=K.hfov).summary
        print(f"{ctl:12s} {s['stability_score']:9.4f} {s['itf_db']:7.2f} {s['image_angular_jerk_rms_deg_s3']:9.0f} "
              f"{s['image_angular_acc_rms_deg_s2']:8.1f} {fl.flight['jolt_score']:10.1f} "
              f"{fl.flight['angular_acc_rms_deg_s2']:8.1f}")


if __name__ == "__main__":
    main()
