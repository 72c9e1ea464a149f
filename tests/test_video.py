"""H.264 writer: atomic file, frame count and size, clean failure."""
from __future__ import annotations

import numpy as np
import pytest

from longtake.sim.video import VideoError, VideoWriter, read_video

W, H = 160, 96


def _frames(n: int, seed: int = 0) -> np.ndarray:
    # smooth moving gradients with a little noise: survives lossy coding recognisably
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:H, 0:W]
    out = np.empty((n, H, W, 3), np.uint8)
    for k in range(n):
        out[k, ..., 0] = (x * 255 // W + 4 * k) % 256
        out[k, ..., 1] = y * 255 // H
        out[k, ..., 2] = 128 + 100 * np.sin((x + 3 * k) / 15.0)
    return np.clip(out.astype(int) + rng.integers(-3, 4, out.shape), 0, 255).astype(np.uint8)


def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir())


def test_file_appears_only_after_close_with_all_frames(tmp_path):
    path = tmp_path / "out" / "onboard.mp4"
    frames = _frames(25)
    with VideoWriter(path, fps=25, width=W, height=H) as video:
        for f in frames:
            video.write(f)
        assert not path.exists()            # nothing at the destination while encoding
    assert path.exists() and path.stat().st_size > 0
    assert _leftovers(path.parent) == ["onboard.mp4"]   # temporary file moved, not copied
    # H.264 in yuv420p, as players expect (ffmpeg's own description of the stream)
    import subprocess
    import imageio_ffmpeg
    info = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(path)],
                          capture_output=True, text=True).stderr
    assert "Video: h264" in info and "yuv420p" in info, info
    back, fps = read_video(path)
    assert back.shape == (25, H, W, 3)
    assert fps == pytest.approx(25.0)
    # lossy but faithful (crf 23): mean absolute error of a few grey levels
    assert np.abs(back.astype(int) - frames.astype(int)).mean() < 6.0


def test_failure_inside_the_block_leaves_no_file(tmp_path):
    path = tmp_path / "onboard.mp4"
    with pytest.raises(RuntimeError, match="boom"):
        with VideoWriter(path, fps=30, width=W, height=H) as video:
            for f in _frames(5):
                video.write(f)
            raise RuntimeError("boom")
    assert _leftovers(tmp_path) == []


def test_abort_and_bad_frames(tmp_path):
    path = tmp_path / "v.mp4"
    video = VideoWriter(path, fps=30, width=W, height=H)
    with pytest.raises(VideoError, match=r"\(96, 160, 3\) uint8"):
        video.write(np.zeros((H, W + 2, 3), np.uint8))
    with pytest.raises(VideoError, match="uint8"):
        video.write(np.zeros((H, W, 3), np.float32))
    video.write(_frames(1)[0])
    video.abort()
    assert _leftovers(tmp_path) == []
    with pytest.raises(VideoError, match="after close"):
        video.write(_frames(1)[0])


def test_size_must_be_even(tmp_path):
    with pytest.raises(VideoError, match="even"):
        VideoWriter(tmp_path / "v.mp4", fps=30, width=161, height=96)
    assert _leftovers(tmp_path) == []


def test_encoder_failure_is_reported_and_cleaned(tmp_path):
    path = tmp_path / "v.mp4"
    video = VideoWriter(path, fps=30, width=W, height=H, preset="no-such-preset")
    with pytest.raises(VideoError, match="ffmpeg"):
        for f in _frames(30):
            video.write(f)
        video.close()
    video.abort()
    assert _leftovers(tmp_path) == []


def test_close_without_frames_is_an_error(tmp_path):
    video = VideoWriter(tmp_path / "v.mp4", fps=30, width=W, height=H)
    with pytest.raises(VideoError, match="no frame"):
        video.close()
    assert _leftovers(tmp_path) == []
