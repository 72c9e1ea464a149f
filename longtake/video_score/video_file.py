"""A video's frames with their timestamps, read through OpenCV's FFmpeg backend.

Any container and codec FFmpeg reads (H.264/MP4 from a phone or a drone included). Each frame's
time is its presentation timestamp (``CAP_PROP_POS_MSEC`` after the frame is decoded), so a
variable-frame-rate video keeps its true spacing; ``fps`` given by the user instead sets
``t_i = i / fps`` (for a file whose timestamps are wrong). Frames are handed out one at a time as
8-bit grayscale (what the tracker and the metrics use), so a long video is never held whole.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np

from longtake.errors import LongtakeError

__all__ = ["import_cv2", "VideoError", "VideoInfo", "open_video", "DEFAULT_MAX_FRAMES"]

#: the frame budget of a scored video (20 min at 30 fps), unless the caller gives another
DEFAULT_MAX_FRAMES = 36_000


def import_cv2():
    """OpenCV, with its own and FFmpeg's log lines silenced (a file it cannot read is said once,
    in the error raised here, not in warnings on stderr)."""
    import os

    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")  # AV_LOG_QUIET, read when cv2 loads
    os.environ.setdefault("OPENCV_LOG_LEVEL", "ERROR")
    import cv2

    try:
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)
    except AttributeError:  # a build without the logging utilities
        pass
    return cv2


class VideoError(LongtakeError):
    """A file that is not a readable video, too short to score, or over the frame budget."""


@dataclass(frozen=True)
class VideoInfo:
    """What the container says: width, height [px], frame count (as declared; 0 when unknown),
    nominal frame rate [1/s] (0 when unknown)."""

    path: str
    width: int
    height: int
    frames_declared: int
    nominal_fps: float


class _Video:
    def __init__(self, path: str, fps: float | None, max_frames: int) -> None:
        cv2 = import_cv2()
        self._cv2 = cv2
        self.path = path
        p = Path(path)
        if not p.is_file():
            raise VideoError("no such file", file=path)
        cap = cv2.VideoCapture(str(p), cv2.CAP_FFMPEG)
        if not cap.isOpened():
            raise VideoError("not a video FFmpeg can read (expected e.g. an H.264 MP4)", file=path)
        self.cap = cap
        w = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH))
        h = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        n = int(max(0.0, cap.get(cv2.CAP_PROP_FRAME_COUNT)))
        nominal = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        self.info = VideoInfo(path, w, h, n, nominal if math.isfinite(nominal) else 0.0)
        self.fps = fps
        self.max_frames = int(max_frames)
        if w <= 0 or h <= 0:
            self.close()
            raise VideoError("not a video FFmpeg can read (no picture size)", file=path)
        if n > self.max_frames:
            self.close()
            raise VideoError(f"{n} frames exceed the frame budget of {self.max_frames} (--max-frames)", file=path)

    def frames(self) -> Iterator[tuple[float, np.ndarray]]:
        """``(t [s], gray (H, W) uint8)`` per frame, in order; times strictly increasing."""
        cv2 = self._cv2
        i = 0
        t_prev = -math.inf
        while True:
            ok, frame = self.cap.read()
            if not ok or frame is None:
                break
            if i >= self.max_frames:
                raise VideoError(f"more frames than the frame budget of {self.max_frames} (--max-frames)",
                                 file=self.path)
            if self.fps is not None:
                t = i / self.fps
            else:
                t = float(self.cap.get(cv2.CAP_PROP_POS_MSEC)) / 1000.0
                if not math.isfinite(t) or t <= t_prev:
                    raise VideoError(f"frame {i}: its timestamp {t!r} s does not follow the previous one "
                                     f"({t_prev!r} s); give the frame rate with --fps", file=self.path)
            t_prev = t
            gray = frame if frame.ndim == 2 else cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
            yield t, gray
            i += 1
        if i == 0:
            raise VideoError("not a video FFmpeg can read (no frame decoded)", file=self.path)
        if i < 2:
            raise VideoError(f"{i} frame: a video needs at least 2 frames to be scored", file=self.path)

    def close(self) -> None:
        self.cap.release()

    def __enter__(self) -> "_Video":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_video(path: str | Path, *, fps: float | None = None, max_frames: int = DEFAULT_MAX_FRAMES) -> _Video:
    """Open a video for reading; use as ``with open_video(p) as v: for t, gray in v.frames(): ...``.

    Args:
        path: the video file.
        fps: frame rate [1/s] to time the frames by (None: the file's timestamps).
        max_frames: the frame budget: a longer video is refused.

    Raises:
        VideoError: no such file, not a video, a declared frame count over the budget (the
            count is checked again while reading, with fewer than 2 frames and bad timestamps).
    """
    if fps is not None and not (math.isfinite(fps) and fps > 0):
        raise VideoError(f"--fps must be a positive frame rate, got {fps!r}", file=str(path))
    if max_frames < 2:
        raise VideoError(f"the frame budget must be at least 2 frames, got {max_frames!r}", file=str(path))
    return _Video(str(path), fps, max_frames)
