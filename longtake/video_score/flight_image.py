"""The image scores of a rendered flight, for metrics.json's ``flight.image`` and motion.csv.

After a flight with video, the onboard video is scored from its pixels (:mod:`.video_scorer`,
the intrinsics the renderer used: ``f = (H/2) / tan(fovy/2)``, centred, square pixels; frames
wider than 320 px shrunk to about 320 px first, for speed) and
held to the camera's true orientation at every frame (:mod:`.truth`). So every run with video
says how far the pixel scores are from the simulator's, on that very shot.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["MOTION_RUN_HEADER", "score_flight_video"]

#: motion.csv of a run folder: the image's rates and the simulator's, per frame pair
MOTION_RUN_HEADER = ["frame", "t", "yaw_rate_deg_s", "pitch_rate_deg_s", "roll_rate_deg_s", "tx_px", "ty_px", "inliers",
                     "true_yaw_rate_deg_s", "true_pitch_rate_deg_s", "true_roll_rate_deg_s"]


def score_flight_video(video, R_world_cam: np.ndarray, fovy: float, fps: float) -> tuple[dict, list[np.ndarray]]:
    """Score ``video`` and compare it with the camera frames ``R_world_cam`` (N, 3, 3), one per
    video frame (:func:`.truth.true_pair_angles`).

    Returns:
        (``flight.image`` entries, motion.csv's columns for :data:`MOTION_RUN_HEADER`).
        The entries: ``stability_score``, ``itf_db``, ``angular_jerk_rms_deg_s3`` and
        ``angular_acc_rms_deg_s2`` (the image's, comparable with ``flight.jolt_score`` and
        ``flight.angular_acc_rms_deg_s2``), ``frames``, ``frames_failed``, ``vfov_deg`` (the
        camera's vertical field of view, for ``longtake score`` on the folder), and against the
        truth ``rate_rms_error_deg_s`` (yaw, pitch, roll) and ``rate_error_fraction_of_range``
        (the largest axis's, over the largest axis range of the true rates).
    """
    from longtake.video_score.intrinsics import Intrinsics
    from longtake.video_score.truth import compare_rates, true_pair_angles
    from longtake.video_score.video_file import open_video
    from longtake.video_score.video_scorer import ScoreSettings, score_video

    with open_video(video) as v:
        w, h = v.info.width, v.info.height
    K = Intrinsics.from_vfov(fovy, w, h)
    sc = score_video(Path(video), hfov=K.hfov, settings=ScoreSettings(downscale=max(1, w // 320)))
    s = sc.summary
    truth = true_pair_angles(R_world_cam)
    cmp = compare_rates(sc.angles, truth, fps)
    out = {
        "stability_score": s["stability_score"],
        "itf_db": s["itf_db"],
        "angular_jerk_rms_deg_s3": s["image_angular_jerk_rms_deg_s3"],
        "angular_acc_rms_deg_s2": s["image_angular_acc_rms_deg_s2"],
        "frames": s["frames"],
        "frames_failed": s["frames_failed"],
        "vfov_deg": math.degrees(fovy),
        "rate_rms_error_deg_s": cmp["rms_error_deg_s"],
        "rate_error_fraction_of_range": max(cmp["rms_error_fraction_of_range"].values())
        if cmp["range_deg_s"] > 0 else None,
    }
    cols = sc.motion_columns()
    n = len(cols[0])
    tr = np.full((n, 3), math.nan)
    m = min(n, len(truth))
    tr[:m] = np.degrees(truth[:m]) * fps
    return out, cols + [tr[:, 0], tr[:, 1], tr[:, 2]]
