"""longtake.video_score on videos longtake did not render: a synthetic camera turning at known
rates over a textured panorama (pure rotation: every frame is the source warped by K R K^-1),
written as H.264 with a variable frame rate by FFmpeg, read back and measured.

Tolerances: the frames are 8-bit, H.264 (crf 12) and bilinearly resampled; sub-pixel tracking
of ~500 corners gives each pair's rotation to about 1e-4 rad (0.006 deg), i.e. rates to within
about 0.3 deg/s at 30 fps: the checks allow 0.6 deg/s RMS on rates of 10-25 deg/s.
"""
from __future__ import annotations

import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")

from longtake.video_score import Intrinsics, InterFrameTracker, open_video, score_video  # noqa: E402
from longtake.video_score.interframe import (angles_from_cv_rotation, cv_rotation_from_angles,  # noqa: E402
                                             homography_from_rotation, rotation_from_homography)
from longtake.video_score.metrics import (StabilityWindows, itf_db, orientation_chain, psnr_db,  # noqa: E402
                                          stability_score)
from longtake.video_score.video_file import VideoError  # noqa: E402

W, H = 320, 180
N_PAN = 72  # frames of the pan: 2.4 s at 30 fps on average, over one stability window (64 samples at 30 Hz)
HFOV = math.radians(60.0)


def texture(rng: np.random.Generator, width: int, height: int) -> np.ndarray:
    """A panorama with detail at every scale: blurred noise at four scales, and dots."""
    img = np.zeros((height, width), np.float32)
    for sigma, amp in ((24, 90), (8, 60), (3, 40), (1.2, 25)):
        n = cv2.GaussianBlur(rng.standard_normal((height, width)).astype(np.float32), (0, 0), sigma)
        img += amp * n / n.std()
    for _ in range(width * height // 400):
        cv2.circle(img, (int(rng.integers(width)), int(rng.integers(height))), int(rng.integers(2, 5)),
                   float(rng.uniform(-120, 120)), -1)
    return np.clip(img + 128, 0, 255).astype(np.uint8)


def yaw_pitch_roll_rates(t):
    """The camera's true rates [rad/s] at time t: yaw 20 deg/s easing, pitch and roll oscillating."""
    return np.radians(np.array([20.0 * (1 - 0.5 * np.cos(1.3 * t)), 10.0 * np.sin(2.0 * t), 6.0 * np.cos(1.7 * t)]))


def synthetic_frames(times, seed=0):
    """Frames (gray, H x W) of a camera turning at :func:`yaw_pitch_roll_rates`, and the true
    per-pair angles (N-1, 3) (the rates integrated over each interval by the midpoint rule on 20
    substeps)."""
    rng = np.random.default_rng(seed)
    K = Intrinsics.from_hfov(HFOV, W, H).K
    Ws, Hs = 4 * W, 4 * H
    src = texture(rng, Ws, Hs)
    Ks = K.copy()
    Ks[0, 2], Ks[1, 2] = (Ws - 1) / 2, (Hs - 1) / 2
    C = np.eye(3)  # world (source camera) -> frame directions: x_frame = C x_world
    frames, angles = [], []
    for k, t in enumerate(times):
        if k:
            sub = np.linspace(times[k - 1], t, 21)
            mids = 0.5 * (sub[1:] + sub[:-1])
            R_step = np.eye(3)
            for tm, dt in zip(mids, np.diff(sub)):
                R_step = cv_rotation_from_angles(yaw_pitch_roll_rates(tm) * dt) @ R_step
            C = R_step @ C
            angles.append(angles_from_cv_rotation(R_step))
        M = K @ C @ np.linalg.inv(Ks)
        frames.append(cv2.warpPerspective(src, M, (W, H), flags=cv2.INTER_LINEAR))
    return frames, np.array(angles)


def write_vfr_video(path: Path, frames, times) -> None:
    """H.264 MP4 whose frames carry the given times: each frame a PNG whose modification time is
    its timestamp, read by FFmpeg's image2 demuxer with ``-ts_from_file 2`` (nanoseconds) and
    muxed with the timestamps passed through (``-fps_mode passthrough``)."""
    import os

    import imageio_ffmpeg

    d = path.parent / (path.stem + "_frames")
    d.mkdir()
    base_ns = 1_700_000_000 * 10**9
    for k, (f, t) in enumerate(zip(frames, times)):
        png = d / f"{k:04d}.png"
        cv2.imwrite(str(png), f)
        ns = base_ns + int(round(t * 1e9))
        os.utime(png, ns=(ns, ns))
    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-loglevel", "error", "-f", "image2", "-ts_from_file", "2",
           "-i", str(d / "%04d.png"), "-fps_mode", "passthrough", "-c:v", "libx264", "-crf", "12",
           "-pix_fmt", "yuv420p", "-video_track_timescale", "90000", str(path)]
    subprocess.run(cmd, check=True, capture_output=True)


def vfr_times(n, seed=1):
    """Frame times of a phone's variable rate: intervals of 1/24 to 1/40 s."""
    rng = np.random.default_rng(seed)
    return np.concatenate([[0.0], np.cumsum(rng.choice([1 / 24, 1 / 30, 1 / 40], size=n - 1))])


def test_rotation_and_homography_are_inverse_and_the_signs_are_the_viewers():
    K = Intrinsics.from_hfov(HFOV, W, H).K
    rng = np.random.default_rng(3)
    for _ in range(20):
        ang = rng.uniform(-0.1, 0.1, 3)
        R = cv_rotation_from_angles(ang)
        Hm = homography_from_rotation(R, K) * rng.uniform(0.5, 2.0)  # any scale
        np.testing.assert_allclose(angles_from_cv_rotation(rotation_from_homography(Hm, K)), ang, atol=1e-12)
    c = np.array([(W - 1) / 2, (H - 1) / 2, 1.0])

    def centre_moves(ang):
        h = homography_from_rotation(cv_rotation_from_angles(ang), K) @ c
        return h[:2] / h[2] - c[:2]

    # yaw left: the scene slides right; pitch up: the scene slides down
    assert centre_moves([0.05, 0, 0])[0] > 5 and abs(centre_moves([0.05, 0, 0])[1]) < 1e-9
    assert centre_moves([0, 0.05, 0])[1] > 5 and abs(centre_moves([0, 0.05, 0])[0]) < 1e-9
    # roll clockwise (as the viewer sees the camera turn): a point right of centre goes up on screen
    p = np.array([c[0] + 50, c[1], 1.0])
    q = homography_from_rotation(cv_rotation_from_angles([0, 0, 0.05]), K) @ p
    assert q[1] / q[2] < c[1] - 1


def test_the_tracker_recovers_a_known_rotation_per_pair():
    times = np.arange(12) / 30.0
    frames, truth = synthetic_frames(times)
    tracker = InterFrameTracker(Intrinsics.from_hfov(HFOV, W, H))
    got = [tracker.step(t, f) for t, f in zip(times, frames)]
    assert got[0] is None
    pairs = got[1:]
    assert all(p.ok and p.inliers > 100 for p in pairs)
    est = np.array([p.angles for p in pairs])
    err = np.degrees(est - truth)
    assert np.sqrt(np.mean(err ** 2)) < 0.01, err  # 0.01 deg per pair: 0.3 deg/s at 30 fps


def test_shake_lowers_the_stability_score_and_raises_the_jerk():
    t = np.arange(200) / 30.0
    pan = np.radians(np.stack([np.full(199, 15.0), np.zeros(199), np.zeros(199)], axis=1)) / 30.0
    rng = np.random.default_rng(0)
    shake = np.radians(rng.normal(0, 1.0, (200, 3)))  # white jitter of the camera's path, 1 deg
    shaky_pan = pan + np.diff(shake, axis=0)
    shaky_hover = np.diff(0.3 * shake, axis=0)
    s_pan, per = stability_score(t, pan)
    s_shaky_pan, _ = stability_score(t, shaky_pan)
    s_shaky_hover, _ = stability_score(t, shaky_hover)
    assert per.size == (200 - 64) // 32 + 1
    assert s_pan > 0.999 > 0.97 > s_shaky_pan > 0.5 > s_shaky_hover
    from longtake.video_score.metrics import image_angular_motion

    j_pan = image_angular_motion(t, pan, 30.0)[0]
    j_shaky = image_angular_motion(t, shaky_pan, 30.0)[0]
    assert j_pan < 1e-6 < 1000 < j_shaky


def test_a_constant_rate_pan_has_a_known_stability_score():
    """A linear path on windows of N = 64 samples: mean removed, Hann-tapered, its DFT by the
    sum written out; the score is the energy of bins 1..5 over that of bins 1..32, the same on
    every window."""
    t = np.arange(129) / 30.0
    ang = np.tile([0.01, 0.0, 0.0], (128, 1))
    s, per = stability_score(t, ang, StabilityWindows())
    n = np.arange(64)
    x = 0.01 * (n - n.mean()) * (0.5 - 0.5 * np.cos(2 * np.pi * n / 63))
    e = np.array([abs(np.sum(x * np.exp(-2j * np.pi * m * n / 64))) ** 2 for m in range(1, 33)])
    assert per.size == 3
    np.testing.assert_allclose(per, e[:5].sum() / e.sum(), rtol=1e-9)
    assert s == pytest.approx(e[:5].sum() / e.sum(), rel=1e-9)


def test_psnr_and_itf_known_answers():
    a = np.zeros((4, 4), np.uint8)
    b = a.copy()
    b[0, 0] = 16  # MSE = 256 / 16 = 16
    assert psnr_db(a, b) == pytest.approx(10 * math.log10(255 ** 2 / 16))
    assert psnr_db(a, a) == pytest.approx(100.0)
    assert itf_db([20.0, 30.0]) == 25.0


def test_orientation_chain_is_the_camera_turning_in_mujoco_axes():
    # yaw left 0.1 rad: in MuJoCo's camera frame (y up) a rotation of +0.1 about y
    R = orientation_chain([[0.1, 0.0, 0.0]])
    from scipy.spatial.transform import Rotation

    np.testing.assert_allclose(Rotation.from_matrix(R[1]).as_rotvec(), [0, 0.1, 0], atol=1e-12)
    fwd = R[1] @ np.array([0, 0, -1.0])  # the viewing axis after the turn points left (-x)
    assert fwd[0] < -0.09


def test_not_a_video_one_frame_and_over_budget_are_refused_in_one_line(tmp_path):
    txt = tmp_path / "notes.mp4"
    txt.write_text("not a video\n")
    with pytest.raises(VideoError, match="not a video"):
        score_video(txt, hfov=HFOV)
    import imageio.v2 as imageio

    frames, _ = synthetic_frames(np.arange(1) / 30.0)
    one = tmp_path / "one.mp4"
    with imageio.get_writer(one, fps=30, macro_block_size=1) as w:
        w.append_data(np.repeat(frames[0][..., None], 3, axis=2))
    with pytest.raises(VideoError, match="at least 2 frames"):
        score_video(one, hfov=HFOV)
    times = np.arange(10) / 30.0
    frames, _ = synthetic_frames(times)
    ten = tmp_path / "ten.mp4"
    write_vfr_video(ten, frames, times)
    with pytest.raises(VideoError, match="frame budget of 5") as e:
        score_video(ten, hfov=HFOV, max_frames=5)
    assert "\n" not in str(e.value) and str(ten) in str(e.value)


def _cli(capsys, *args):
    """``longtake ARGS`` in this process: (exit code, stdout, stderr)."""
    from longtake.commands.main import main

    capsys.readouterr()
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture(scope="module")
def pan_video(tmp_path_factory):
    """A VFR pan of N_PAN frames (the synthetic camera above), its frame times and true per-pair angles."""
    d = tmp_path_factory.mktemp("pan")
    times = vfr_times(N_PAN)
    frames, truth = synthetic_frames(times)
    video = d / "pan.mp4"
    write_vfr_video(video, frames, times)
    return video, times, truth


def test_a_variable_frame_rate_pan_written_by_ffmpeg_scores_its_known_rates(pan_video):
    video, times, truth = pan_video
    with open_video(video) as v:
        t_read = np.array([t for t, _ in v.frames()])
    np.testing.assert_allclose(t_read - t_read[0], times, atol=1.5e-3)  # the VFR timestamps, to the ms
    sc = score_video(video, hfov=HFOV)
    s = sc.summary
    assert s["frames"] == N_PAN and s["frames_failed"] == 0
    rates = sc.rates
    true_rates = truth / np.diff(times)[:, None]
    err = np.degrees(rates - true_rates)
    rms = np.sqrt(np.mean(err ** 2, axis=0))
    assert np.all(rms < 0.6), rms
    span = np.degrees(true_rates.max(axis=0) - true_rates.min(axis=0))
    assert np.all(rms < 0.05 * span)
    # smooth motion: almost all of the path's energy below 2.3 Hz; ITF finite and positive
    assert s["stability_score"] is not None and s["stability_score"] > 0.85
    assert 10 < s["itf_db"] < 60
    # the path's acceleration: the true rates' derivative is at most ~25 deg/s^2 RMS
    assert s["image_angular_acc_rms_deg_s2"] < 60


def test_score_command_writes_the_motion_the_scores_the_plot_and_the_page(pan_video, tmp_path, capsys):
    import csv
    import json

    video, times, truth = pan_video
    out = tmp_path / "scored"
    rc, stdout, stderr = _cli(capsys, "score", video, "--out", out, "--hfov-deg", 60, "--no-progress")
    assert rc == 0, stderr
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == \
        ["motion.csv", "rates.png", "report.html", "score.json"]
    doc = json.loads((out / "score.json").read_text())
    assert doc["frames"] == N_PAN and doc["frames_failed"] == 0
    assert doc["settings"]["intrinsics"]["hfov_deg"] == pytest.approx(60.0)
    assert doc["settings"]["intrinsics"]["assumed"] is False
    assert doc["settings"]["stability"]["window_samples"] == 64
    rows = list(csv.DictReader((out / "motion.csv").open()))
    assert list(rows[0]) == ["frame", "t", "yaw_rate_deg_s", "pitch_rate_deg_s", "roll_rate_deg_s", "tx_px", "ty_px",
                             "inliers"]
    assert len(rows) == N_PAN - 1
    yaw = np.array([float(x["yaw_rate_deg_s"]) for x in rows])
    true_yaw = np.degrees(truth[:, 0] / np.diff(times))
    assert np.sqrt(np.mean((yaw - true_yaw) ** 2)) < 0.6
    t = np.array([float(x["t"]) for x in rows])
    np.testing.assert_allclose(t, 0.5 * (times[1:] + times[:-1]) + (t[0] - 0.5 * (times[0] + times[1])), atol=2e-3)
    # yaw left: the content moves right (tx > 0) at the image centre
    assert np.median([float(x["tx_px"]) for x in rows]) > 1
    html = (out / "report.html").read_text()
    assert "stability_score" in html and 'src="rates.png"' in html and "pan.mp4" in html
    assert "wrote" in stdout and "stability" in stdout


def test_score_command_refuses_bad_input_in_one_line(pan_video, tmp_path, capsys):
    video, _, _ = pan_video
    notes = tmp_path / "notes.txt"
    notes.write_text("hello\n")
    for args, expect in (((notes, "--out", tmp_path / "a"), "not a video"),
                         ((video, "--out", tmp_path / "b", "--max-frames", 10), "frame budget of 10"),
                         ((tmp_path / "missing.mp4", "--out", tmp_path / "c"), "no such file")):
        rc, _, stderr = _cli(capsys, "score", *args, "--no-progress")
        assert rc == 2, (args, stderr)
        lines = stderr.strip().splitlines()
        assert len(lines) == 1 and expect in lines[0], stderr
        assert not (tmp_path / str(args[2]).rsplit("/", 1)[-1]).exists()  # nothing half-written
    bad = tmp_path / "k.json"
    bad.write_text('{"fx": 300, "fy": -1, "cx": 160, "cy": 90}')
    rc, _, stderr = _cli(capsys, "score", video, "--out", tmp_path / "d", "--intrinsics", bad, "--no-progress")
    assert rc == 2 and "fy" in stderr and str(bad) in stderr and len(stderr.strip().splitlines()) == 1


def test_intrinsics_file_gives_the_same_camera_as_the_field_of_view(tmp_path):
    import json

    from longtake.video_score import intrinsics_from_file

    K = Intrinsics.from_hfov(HFOV, W, H)
    f = tmp_path / "k.yaml"
    f.write_text(json.dumps({"fx": K.fx, "fy": K.fy, "cx": K.cx, "cy": K.cy, "width": W, "height": H}))
    assert intrinsics_from_file(f, W, H) == K
    assert K.hfov == pytest.approx(HFOV, rel=1e-12)
    from longtake.errors import LongtakeError

    with pytest.raises(LongtakeError, match="height"):
        intrinsics_from_file(f, W, H + 2)


def test_downscaled_scoring_keeps_the_rates(pan_video):
    """Frames shrunk 2x (area averaging, intrinsics scaled alike): the rates within 1 deg/s RMS of
    the truth still (half the pixels per degree, twice the noise of the full-size frames)."""
    from longtake.video_score import ScoreSettings

    video, times, truth = pan_video
    sc = score_video(video, hfov=HFOV, settings=ScoreSettings(downscale=2))
    assert sc.summary["settings"]["intrinsics"]["width"] == W // 2
    assert sc.summary["settings"]["downscale"] == 2
    err = np.degrees(sc.rates - truth / np.diff(times)[:, None])
    assert np.all(np.sqrt(np.mean(err ** 2, axis=0)) < 1.0)
