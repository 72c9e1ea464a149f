"""A short rendered flight and its truth, for validating the pixel scores (tests and bench); above
:mod:`longtake.run` (it flies), beside :mod:`longtake.video_score` (which `run` uses to score its video).

:func:`render_with_truth` plans and flies a scenario with video (the flight loop of ``longtake
run``, cut at ``duration_s``), and returns the video's path with the camera orientation at every
frame (the gimbal's, rebuilt as the flight score rebuilds it, on the control step each frame was
taken on) and the state-based scores of the same flight.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["RenderedFlight", "render_with_truth", "jitter_video"]


@dataclass(frozen=True)
class RenderedFlight:
    """video: the onboard video; R_world_cam (N, 3, 3): the camera at each frame; steps (N,):
    the control step of each frame; t (N,): its time [s]; fps: the video's frame rate [1/s]; fovy: the camera's
    vertical field of view [rad]; width, height [px]; flight: metrics.json's ``flight``."""

    video: Path
    R_world_cam: np.ndarray
    steps: np.ndarray
    t: np.ndarray
    fps: float
    fovy: float
    width: int
    height: int
    flight: dict


def render_with_truth(scenario, video_path, *, duration_s: float, width: int, height: int,
                      controller: str | None = None) -> RenderedFlight:
    """Fly ``scenario`` (a path or a loaded Scenario) for ``duration_s`` with video into
    ``video_path``; see :class:`RenderedFlight`."""
    from longtake.flight.setup import build_flight
    from longtake.planned import plan_scenario
    from longtake.run import RunOptions, flight_options, fly_and_score
    from longtake.scenario import load_scenario

    scn = load_scenario(scenario) if isinstance(scenario, (str, Path)) else scenario
    planned = plan_scenario(scn, None, progress=False)
    opts = RunOptions(video=True, width=width, height=height, max_duration_s=duration_s, progress=False,
                      plots=False, controller=controller)
    flight = build_flight(planned, flight_options(scn, opts, Path(video_path)))
    _, scored, failure = fly_and_score(flight)
    if failure is not None:
        raise RuntimeError(f"the flight failed: {failure}")
    steps = np.array([f.step for f in flight.camera.frames])
    r = flight.camera.renderer
    return RenderedFlight(Path(video_path), scored.track.R_world_cam[steps], steps, steps * scn.sim.control_dt,
                          float(flight.targets.fps),
                          float(r.fovy), int(r.width), int(r.height), scored.metrics)


def jitter_video(src, dst, fovy: float, sigma_rad: float, seed: int = 0) -> np.ndarray:
    """``dst``: the video ``src`` seen by a camera shaken by a white random rotation of
    ``sigma_rad`` per axis at every frame (each frame warped by ``K J K^-1``, J the shake's
    direction map; edges replicated). Returns the shakes' (yaw, pitch, roll) (N, 3) [rad]."""
    import cv2
    import imageio.v2 as imageio

    from longtake.video_score.interframe import cv_rotation_from_angles
    from longtake.video_score.intrinsics import Intrinsics
    from longtake.video_score.video_file import open_video

    rng = np.random.default_rng(seed)
    with open_video(src) as v:
        K = Intrinsics.from_vfov(fovy, v.info.width, v.info.height).K
        fps = v.info.nominal_fps
        shakes = []
        with imageio.get_writer(str(dst), fps=fps, codec="libx264", quality=None, macro_block_size=1,
                                ffmpeg_params=["-crf", "18"]) as w:
            for _, gray in v.frames():
                a = rng.normal(0.0, sigma_rad, 3)
                shakes.append(a)
                H = K @ cv_rotation_from_angles(a) @ np.linalg.inv(K)
                f = cv2.warpPerspective(gray, H, (gray.shape[1], gray.shape[0]), flags=cv2.INTER_LINEAR,
                                        borderMode=cv2.BORDER_REPLICATE)
                w.append_data(np.repeat(f[..., None], 3, axis=2))
    return np.array(shakes)
