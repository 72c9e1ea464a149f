"""H.264 mp4 of the onboard camera, encoded in an ffmpeg process while Python renders.

Frames go through a bounded queue to a background thread that pipes them to ffmpeg (started by
``imageio_ffmpeg.write_frames``), so rendering (this process) and encoding (the ffmpeg process,
the second core) overlap instead of rendering then encoding. The file is written under a hidden
temporary name in the destination folder and moved into place with ``os.replace`` only when ffmpeg
has finished: a reader never sees a partial mp4, and a failure or :meth:`VideoWriter.abort`
removes the temporary file.
"""
from __future__ import annotations

import logging
import os
import queue
import tempfile
import threading
from pathlib import Path

import numpy as np

from ..errors import EXIT_RUN_FAILED, LongtakeError

__all__ = ["VideoError", "VideoWriter", "read_video"]

_STOP = object()


class _QuietAbort(logging.Filter):
    """Drops imageio-ffmpeg's "No frames have been written" warning: a writer closed with no
    frame raises its own VideoError, and an aborted one (Ctrl-C early in a run) is meant to
    leave nothing, not a line on stderr."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "No frames have been written" not in record.getMessage()


logging.getLogger("imageio_ffmpeg").addFilter(_QuietAbort())


class VideoError(LongtakeError, RuntimeError):
    """The video cannot be written: bad size or frame, or ffmpeg failed (its message included)."""

    exit_code = EXIT_RUN_FAILED


class VideoWriter:
    """Writes RGB uint8 frames of one size to an H.264 (libx264, yuv420p) mp4.

    Use as a context manager: the file appears at ``path`` on a clean exit, and nothing appears
    (the temporary file is removed) when the block raises::

        with VideoWriter("renders/x/onboard.mp4", fps=30, width=640, height=360) as video:
            for ...:
                video.write(renderer.render(data))

    Args:
        path: destination file (``.mp4``); its folder is created if missing.
        fps: frame rate [1/s].
        width, height: frame size [px]; both even (yuv420p subsamples chroma by 2).
        queue_size: frames buffered between the caller and the encoder thread (bounds memory:
            a 640 x 360 frame is 0.7 MB).
        crf: x264 constant rate factor (0 lossless .. 51; 23 is x264's default).
        preset: x264 speed preset ('ultrafast' .. 'veryslow').
    """

    def __init__(self, path: str | os.PathLike, fps: float, width: int, height: int, *,
                 queue_size: int = 8, crf: int = 23, preset: str = "veryfast") -> None:
        import imageio_ffmpeg  # imported here so the rest of the package does not need it

        width, height = int(width), int(height)
        if width <= 0 or height <= 0 or width % 2 or height % 2:
            raise VideoError(f"video size must be positive and even for H.264 yuv420p, got "
                             f"{width} x {height} px")
        if not (fps > 0 and np.isfinite(fps)):
            raise VideoError(f"video frame rate must be positive, got {fps!r}")
        if not 0 <= int(crf) <= 51:
            raise VideoError(f"crf must lie in 0 .. 51, got {crf!r}")
        if queue_size < 1:
            raise VideoError(f"queue_size must be at least 1, got {queue_size!r}")
        self.path = Path(path)
        self.fps = float(fps)
        self.width, self.height = width, height
        self.frames_written = 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.stem}.",
                                   suffix=".partial.mp4")
        os.close(fd)
        self._tmp = Path(tmp)
        self._queue: queue.Queue = queue.Queue(maxsize=queue_size)
        self._error: BaseException | None = None
        self._closed = False
        self._abort = threading.Event()
        self._gen = imageio_ffmpeg.write_frames(
            str(self._tmp), (width, height), pix_fmt_in="rgb24", pix_fmt_out="yuv420p",
            fps=self.fps, quality=None, codec="libx264", macro_block_size=2,
            ffmpeg_log_level="error", output_params=["-preset", preset, "-crf", str(int(crf)),
                                                     "-movflags", "+faststart", "-f", "mp4"])
        self._thread = threading.Thread(target=self._encode, name="longtake-video", daemon=True)
        self._thread.start()

    # ---- encoder thread -------------------------------------------------------------------
    def _encode(self) -> None:
        try:
            self._gen.send(None)  # starts ffmpeg
            while True:
                item = self._queue.get()
                if item is _STOP or self._abort.is_set():
                    break
                self._gen.send(item)
        except BaseException as err:  # reported to the caller by write()/close()
            self._error = err
            self._abort.set()
            while True:  # unblock a producer waiting on a full queue
                try:
                    self._queue.get_nowait()
                except queue.Empty:
                    break
        finally:
            try:
                self._gen.close()  # closes ffmpeg's stdin and waits for it to finish
            except BaseException as err:
                if self._error is None:
                    self._error = err

    def _raise_if_failed(self) -> None:
        if self._error is not None:
            err = self._error
            raise VideoError(f"ffmpeg failed while writing {self.path}: {err}") from err

    # ---- public -----------------------------------------------------------------------------
    def write(self, frame: np.ndarray) -> None:
        """Queue one frame, (height, width, 3) uint8 RGB; it is copied, so the caller may reuse it.

        Blocks while the queue is full (the encoder is behind).
        """
        if self._closed:
            raise VideoError(f"write() after close() or abort() on {self.path}")
        self._raise_if_failed()
        frame = np.asarray(frame)
        if frame.shape != (self.height, self.width, 3) or frame.dtype != np.uint8:
            raise VideoError(f"frame must be ({self.height}, {self.width}, 3) uint8, got "
                             f"{frame.shape} {frame.dtype}")
        data = np.ascontiguousarray(frame).tobytes()
        while True:
            try:
                self._queue.put(data, timeout=0.1)
                break
            except queue.Full:
                if not self._thread.is_alive():
                    self._raise_if_failed()
                    raise VideoError(f"the encoder thread for {self.path} stopped")
        self.frames_written += 1

    def close(self) -> Path:
        """Finish encoding and move the file into place; return its path.

        Raises:
            VideoError: ffmpeg failed (the temporary file is removed, nothing is left at ``path``).
        """
        if self._closed:
            if self._error is not None:
                self._raise_if_failed()
            return self.path
        self._closed = True
        self._put_stop()
        self._thread.join()
        if self._error is not None:
            self._remove_tmp()
            self._raise_if_failed()
        if self.frames_written == 0:
            self._remove_tmp()
            raise VideoError(f"no frame was written to {self.path}")
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(self._tmp, 0o666 & ~mask)  # mkstemp makes 0600; give the video the usual mode
        os.replace(self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Stop encoding and remove the temporary file; nothing is left at ``path``."""
        if self._closed and not self._tmp.exists():
            return
        self._closed = True
        self._abort.set()
        self._put_stop()
        self._thread.join()
        self._remove_tmp()

    def _put_stop(self) -> None:
        while self._thread.is_alive():
            try:
                self._queue.put(_STOP, timeout=0.1)
                return
            except queue.Full:
                if self._abort.is_set():
                    try:
                        self._queue.get_nowait()
                    except queue.Empty:
                        pass

    def _remove_tmp(self) -> None:
        try:
            self._tmp.unlink()
        except FileNotFoundError:
            pass

    def __enter__(self) -> "VideoWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()

    def __del__(self) -> None:  # an abandoned writer leaves no partial file
        if not getattr(self, "_closed", True):
            try:
                self.abort()
            except Exception:
                pass


def read_video(path: str | os.PathLike) -> tuple[np.ndarray, float]:
    """Read an mp4 back: frames (N, H, W, 3) uint8 and the frame rate [1/s] (tests, scoring)."""
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = reader.__next__()
    w, h = meta["size"]
    frames = [np.frombuffer(b, dtype=np.uint8).reshape(h, w, 3) for b in reader]
    return (np.stack(frames) if frames else np.zeros((0, h, w, 3), np.uint8)), float(meta["fps"])
