"""A whole video scored from its pixels: the per-pair motion (``motion.csv``) and the scores
(``score.json``).

The frames are read one at a time (:mod:`.video_file`), each pair's motion measured
(:mod:`.interframe`) and its PSNR taken; failed pairs (too few inliers) are counted, and for the
path-based scores their angles are filled by linear interpolation of their neighbours' rates
(:func:`.metrics.fill_failed`). Each ``motion.csv`` row is a frame pair: ``frame`` is the
index of its second frame and ``t`` the pair's midpoint [s].
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable

import numpy as np

from longtake.video_score.interframe import InterFrameTracker, PairMotion, TrackerSettings
from longtake.video_score.intrinsics import Intrinsics
from longtake.video_score.metrics import (StabilityWindows, fill_failed, image_angular_motion, itf_db, psnr_db,
                                          stability_score)

__all__ = ["ScoreSettings", "VideoScore", "score_frames", "score_video", "MOTION_HEADER", "DEFAULT_HFOV_DEG"]

MOTION_HEADER = ["frame", "t", "yaw_rate_deg_s", "pitch_rate_deg_s", "roll_rate_deg_s", "tx_px", "ty_px", "inliers"]

#: the horizontal field of view assumed when neither --hfov-deg nor --intrinsics is given [deg]
DEFAULT_HFOV_DEG = 70.0


@dataclass(frozen=True)
class ScoreSettings:
    """tracker: the inter-frame tracker's settings; windows: the stability score's windows;
    jolt_fps: the rate the image's acceleration and jerk are measured at [1/s] (None: the
    video's median frame rate); parallax: take the translation's parallax out of the rotations
    where the ground below the camera shows it (:mod:`.parallax`; False: the pure-rotation fit
    of every pair); downscale: measure on frames shrunk by this factor (area averaging; the
    intrinsics scaled alike): ``longtake run`` scores its 640 x 360 video at 320 x 180, four
    times fewer pixels, within the same 5 % on the rendered orbit (bench/results/image_rates.md)."""

    tracker: TrackerSettings = TrackerSettings()
    windows: StabilityWindows = StabilityWindows()
    jolt_fps: float | None = None
    parallax: bool = True
    downscale: int = 1

    def __post_init__(self) -> None:
        if not (isinstance(self.downscale, int) and self.downscale >= 1):
            raise ValueError(f"downscale must be a whole number >= 1, got {self.downscale!r}")
        if self.jolt_fps is not None and not (math.isfinite(self.jolt_fps) and self.jolt_fps > 0):
            raise ValueError(f"jolt_fps must be a positive rate, got {self.jolt_fps!r}")


@dataclass
class VideoScore:
    """t_frames (N,) [s]; pairs: the N-1 :class:`PairMotion`; angles (N-1, 3): each pair's
    (yaw, pitch, roll) [rad] as scored (parallax removed where measured), NaN rows failed; psnr (N-1,) [dB]; the scores
    (module docstring of :mod:`.metrics`); settings: what they were measured with."""

    t_frames: np.ndarray
    pairs: list[PairMotion] = field(repr=False)
    angles: np.ndarray = field(repr=False)
    psnr: np.ndarray = field(repr=False)
    intrinsics: Intrinsics
    summary: dict

    @property
    def t_mid(self) -> np.ndarray:
        return 0.5 * (self.t_frames[1:] + self.t_frames[:-1])

    @property
    def rates(self) -> np.ndarray:
        """(N-1, 3) (yaw, pitch, roll) rates [rad/s], NaN rows for failed pairs."""
        return self.angles / np.diff(self.t_frames)[:, None]

    @property
    def ok(self) -> np.ndarray:
        return np.array([p.ok for p in self.pairs], dtype=bool)

    def motion_columns(self) -> list[np.ndarray]:
        """The columns of motion.csv (degrees at this edge), :data:`MOTION_HEADER`."""
        r = np.degrees(self.rates)
        return [np.arange(1, len(self.pairs) + 1), self.t_mid, r[:, 0], r[:, 1], r[:, 2],
                np.array([p.tx_px for p in self.pairs]), np.array([p.ty_px for p in self.pairs]),
                np.array([p.inliers for p in self.pairs])]


def score_frames(frames: Iterable[tuple[float, np.ndarray]], intrinsics: Intrinsics,
                 settings: ScoreSettings = ScoreSettings(), mask=None, progress=None) -> VideoScore:
    """Score a sequence of ``(t [s], gray uint8 (H, W))`` frames.

    Args:
        frames: the frames in order, times strictly increasing.
        intrinsics: the camera.
        settings: tracker, windows and jolt rate.
        mask: (H, W), nonzero where corners may be taken, or None.
        progress: a callable given each frame's index after it is measured (a progress bar), or None.
    """
    d = settings.downscale
    if d > 1:
        import cv2

        w, h = intrinsics.width // d, intrinsics.height // d
        intrinsics = intrinsics.scaled(w, h)
        if mask is not None:
            mask = cv2.resize(np.asarray(mask, np.uint8), (w, h), interpolation=cv2.INTER_NEAREST)
        frames = ((t, cv2.resize(g, (w, h), interpolation=cv2.INTER_AREA)) for t, g in frames)
    tracker = InterFrameTracker(intrinsics, settings.tracker, mask)
    times: list[float] = []
    pairs: list[PairMotion] = []
    psnrs: list[float] = []
    prev = None
    for i, (t, gray) in enumerate(frames):
        pm = tracker.step(t, gray)
        if pm is not None:
            pairs.append(pm)
            psnrs.append(psnr_db(prev, gray))
        times.append(float(t))
        prev = gray
        if progress is not None:
            progress(i)
    if len(times) < 2:
        raise ValueError(f"a video needs at least 2 frames to be scored, got {len(times)}")
    t = np.asarray(times)
    if settings.parallax:
        from longtake.video_score.parallax import resolve_parallax

        angles, decomposed = resolve_parallax(pairs, intrinsics.K)
    else:
        angles, decomposed = np.array([p.angles for p in pairs]).reshape(-1, 3), np.zeros(len(pairs), bool)
    ok = np.array([p.ok for p in pairs], dtype=bool)
    dt = np.diff(t)
    t_mid = 0.5 * (t[1:] + t[:-1])
    filled = fill_failed(t_mid, angles / dt[:, None]) * dt[:, None]
    stab, per_window = stability_score(t, filled, settings.windows)
    fps_jolt = settings.jolt_fps or 1.0 / float(np.median(dt))
    jm = image_angular_motion(t, filled, fps_jolt)
    rates_deg = np.degrees(angles[ok] / dt[ok, None]) if ok.any() else np.zeros((0, 3))
    summary = {
        "stability_score": stab,
        "stability_windows": int(per_window.size),
        "itf_db": itf_db(psnrs),
        "image_angular_jerk_rms_deg_s3": None if jm is None else jm[0],
        "image_angular_acc_rms_deg_s2": None if jm is None else jm[1],
        "image_rate_rms_deg_s": (dict(zip(("yaw", "pitch", "roll"), np.sqrt(np.mean(rates_deg ** 2, axis=0)).tolist()))
                                 if ok.any() else None),
        "frames": int(t.size),
        "frames_failed": int(np.count_nonzero(~ok)),
        "duration_s": float(t[-1] - t[0]),
        "fps_median": 1.0 / float(np.median(dt)),
        "pairs_decomposed": int(np.count_nonzero(decomposed)),
        "inliers_median": float(np.median([p.inliers for p in pairs])),
        "settings": {
            "intrinsics": {"fx": intrinsics.fx, "fy": intrinsics.fy, "cx": intrinsics.cx, "cy": intrinsics.cy,
                           "width": intrinsics.width, "height": intrinsics.height,
                           "hfov_deg": math.degrees(intrinsics.hfov)},
            "tracker": settings.tracker.as_dict(),
            "stability": settings.windows.as_dict(),
            "jolt_fps": fps_jolt,
            "downscale": d,
            "mask": mask is not None,
            "model": ("pinhole without distortion; inter-frame rotation "
                      + ("from the dominant plane's homography, decomposed where the translation is measurable"
                         if settings.parallax else "fitted to the tracked corners' directions (pure rotation, "
                         "2-point RANSAC and Wahba's SVD)")),
        },
    }
    return VideoScore(t, pairs, angles, np.asarray(psnrs), intrinsics, summary)


def score_video(path, *, hfov: float | None = None, intrinsics_file=None, mask_file=None, fps: float | None = None,
                max_frames: int | None = None, settings: ScoreSettings = ScoreSettings(),
                progress: bool = False) -> VideoScore:
    """Score a video file (see :func:`score_frames`).

    Args:
        path: the video.
        hfov: horizontal field of view [rad] of a centred pinhole with square pixels; None with
            no ``intrinsics_file``: :data:`DEFAULT_HFOV_DEG` is assumed (and said in the settings).
        intrinsics_file: a JSON/YAML file of fx, fy, cx, cy [px] (:func:`.intrinsics.intrinsics_from_file`).
        mask_file: an image of the video's size, nonzero where corners may be taken.
        fps: time the frames at this rate [1/s] instead of the file's timestamps.
        max_frames: the frame budget (None: :data:`.video_file.DEFAULT_MAX_FRAMES`).
        settings: tracker, windows and jolt rate.
        progress: a tqdm bar over the frames (on a terminal only).

    Raises:
        VideoError: not a video, under 2 frames, over the frame budget, bad timestamps.
        LongtakeError: an unreadable intrinsics or mask file, or one of another size.
    """
    from longtake.errors import LongtakeError
    from longtake.video_score.intrinsics import intrinsics_from_file
    from longtake.video_score.video_file import DEFAULT_MAX_FRAMES, open_video

    if hfov is not None and intrinsics_file is not None:
        raise LongtakeError("give either --hfov-deg or --intrinsics, not both")
    with open_video(path, fps=fps, max_frames=max_frames or DEFAULT_MAX_FRAMES) as video:
        w, h = video.info.width, video.info.height
        assumed = hfov is None and intrinsics_file is None
        if intrinsics_file is not None:
            K = intrinsics_from_file(intrinsics_file, w, h)
        else:
            K = Intrinsics.from_hfov(math.radians(DEFAULT_HFOV_DEG) if hfov is None else hfov, w, h)
        mask = None if mask_file is None else read_mask(mask_file, w, h)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=video.info.frames_declared or None, unit="frame", desc="score", leave=False,
                       disable=None)
        try:
            sc = score_frames(video.frames(), K, settings, mask, None if bar is None else (lambda i: bar.update(1)))
        finally:
            if bar is not None:
                bar.close()
    sc.summary["settings"]["intrinsics"]["assumed"] = assumed
    sc.summary["settings"]["timestamps"] = "file" if fps is None else f"{fps:g} fps given"
    sc.summary["video"] = str(path)
    return sc


def read_mask(path, width: int, height: int) -> np.ndarray:
    """The mask image at ``path`` as bool (H, W): nonzero (any channel) where corners may be taken.

    Raises:
        LongtakeError: unreadable, or not ``width`` x ``height``.
    """
    import cv2

    from longtake.errors import LongtakeError

    m = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if m is None:
        raise LongtakeError("not an image OpenCV can read (expected a PNG mask)", file=str(path))
    if m.shape[:2] != (height, width):
        raise LongtakeError(f"the mask is {m.shape[1]} x {m.shape[0]} px, expected the video's {width} x {height} px",
                            file=str(path))
    m = m if m.ndim == 2 else m.max(axis=2)
    if not np.any(m):
        raise LongtakeError("the mask is black everywhere: no pixel left to track", file=str(path))
    return m != 0
