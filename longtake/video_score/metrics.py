"""Scores of a video from its inter-frame motion and its pixels.

Stability score (after Liu et al. 2013, "Bundled camera paths for video stabilization", Sec. 6)
    The camera path is the accumulated inter-frame rotation, its yaw, pitch and roll angles
    [rad] (the sums of the per-pair angles), resampled at ``rate`` = 30 Hz by linear
    interpolation so that a variable frame rate does not change the bins. On every window of
    ``window`` = 64 samples (2.13 s; windows start every ``hop`` = 32 samples, the last ones
    shorter than a window are not scored) each angle's mean is removed, the window tapered by a
    Hann window (Welch's method) and its FFT taken; the window's score is the energy of bins 1..``low_bins`` (= 5: 0.47 to 2.34 Hz) over the
    energy of bins 1..32 (every bin but DC, to the Nyquist rate 15 Hz), energies summed over the
    three angles. The stability score is the mean of the window scores: 1 for a camera path with
    only slow motion, lower as shake adds energy above 2.3 Hz; it does not depend on the
    clip's length (fixed windows). The taper keeps a steady pan from scoring as shake: cut into
    windows, a ramp would otherwise leak the jump of its periodic extension into every bin (0.89
    for a constant pan without it, 0.9999 with it). Liu et al. take the lowest of the ratios of their path's
    components; here the three angles share one unit and are summed, because the ratio of an
    angle that hardly moves (the roll of most shots) is that of its measurement noise alone.
    A clip shorter than one window has no stability score (None).

ITF (inter-frame transformation fidelity, Liu et al. 2013)
    The mean over consecutive frame pairs of their PSNR, ``10 log10(255^2 / MSE)`` [dB] of the
    8-bit grayscale frames, MSE floored at ``255^2 * 1e-10`` (so identical frames give 100 dB).

Image angular acceleration and jerk
    The per-pair angles give the camera's relative orientation ``R_{k+1} = R_k Exp(w_k)`` (the
    rotation vector ``w`` in MuJoCo's camera frame, :mod:`longtake.video_score`), which is
    scored exactly as :func:`longtake.scoring.jolts.jolt_score` scores the simulator's camera: resampled
    by slerp at the video rate ``fps`` and differentiated by finite differences. So
    ``image_angular_jerk_rms_deg_s3`` is comparable with ``flight.jolt_score`` and
    ``image_angular_acc_rms_deg_s2`` with ``flight.angular_acc_rms_deg_s2``; the measurement
    noise of the rates is differentiated too (a jerk is three differences of the orientation),
    so a still camera scores the noise floor, not zero.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["StabilityWindows", "stability_score", "angle_path", "psnr_db", "itf_db", "fill_failed",
           "orientation_chain", "image_angular_motion", "PSNR_MSE_FLOOR"]

PSNR_MSE_FLOOR = 255.0 ** 2 * 1e-10


@dataclass(frozen=True)
class StabilityWindows:
    """The stability score's windows: path sampling ``rate`` [1/s], ``window`` and ``hop``
    [samples], ``low_bins``: the bins 1..low_bins counted as low frequencies."""

    rate: float = 30.0
    window: int = 64
    hop: int = 32
    low_bins: int = 5

    def __post_init__(self) -> None:
        if not (self.rate > 0 and 8 <= self.window and 1 <= self.hop <= self.window
                and 1 <= self.low_bins < self.window // 2):
            raise ValueError(f"stability windows out of range: {self!r}")

    @property
    def low_band_hz(self) -> tuple[float, float]:
        return self.rate / self.window, self.low_bins * self.rate / self.window

    def as_dict(self) -> dict:
        lo, hi = self.low_band_hz
        return {"path_rate_hz": self.rate, "window_samples": self.window, "window_s": self.window / self.rate,
                "hop_samples": self.hop, "low_bins": [1, self.low_bins], "low_band_hz": [lo, hi],
                "full_band_hz": [lo, 0.5 * self.rate]}


def fill_failed(t_mid: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``values`` (N, ...) with NaN rows replaced by linear interpolation over ``t_mid`` (held
    at the ends); all NaN: zeros."""
    v = np.array(values, dtype=float)
    ok = np.all(np.isfinite(v.reshape(v.shape[0], -1)), axis=1)
    if ok.all():
        return v
    if not ok.any():
        return np.zeros_like(v)
    flat = v.reshape(v.shape[0], -1)
    for j in range(flat.shape[1]):
        flat[~ok, j] = np.interp(t_mid[~ok], t_mid[ok], flat[ok, j])
    return flat.reshape(v.shape)


def angle_path(t_frames: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """The camera path (N, 3): cumulative (yaw, pitch, roll) [rad] at the frame times, 0 at the first."""
    a = np.asarray(angles, dtype=float).reshape(-1, 3)
    if a.shape[0] != np.asarray(t_frames).size - 1:
        raise ValueError(f"need one angle row per frame pair: {a.shape[0]} rows for {np.size(t_frames)} frames")
    return np.vstack([np.zeros(3), np.cumsum(a, axis=0)])


def stability_score(t_frames, angles, windows: StabilityWindows = StabilityWindows()) -> tuple[float | None, np.ndarray]:
    """The stability score (module docstring) and the per-window scores.

    Args:
        t_frames: (N,) frame times [s], increasing.
        angles: (N-1, 3) per-pair (yaw, pitch, roll) [rad], failed pairs already filled.
        windows: the windows and bins.

    Returns:
        (score, per_window): score None when the clip is shorter than one window.
    """
    t = np.asarray(t_frames, dtype=float)
    path = angle_path(t, angles)
    n = int(math.floor((t[-1] - t[0]) * windows.rate + 1e-9)) + 1
    if n < windows.window:
        return None, np.empty(0)
    ts = t[0] + np.arange(n) / windows.rate
    p = np.stack([np.interp(ts, t, path[:, j]) for j in range(3)], axis=1)
    taper = np.hanning(windows.window)
    scores = []
    for s0 in range(0, n - windows.window + 1, windows.hop):
        w = p[s0:s0 + windows.window]
        w = (w - w.mean(axis=0)) * taper[:, None]
        e = np.abs(np.fft.rfft(w, axis=0)) ** 2            # (window/2 + 1, 3)
        full = float(e[1:].sum())
        low = float(e[1:windows.low_bins + 1].sum())
        scores.append(low / full if full > 0 else 1.0)
    s = np.asarray(scores)
    return float(s.mean()), s


def psnr_db(a: np.ndarray, b: np.ndarray) -> float:
    """PSNR [dB] of two 8-bit images of one shape (MSE floored, module docstring)."""
    a = np.asarray(a)
    b = np.asarray(b)
    if a.shape != b.shape:
        raise ValueError(f"images of different shapes {a.shape} and {b.shape}")
    d = a.astype(np.int16) - b.astype(np.int16)
    mse = float(np.mean(d.astype(np.int32) ** 2))
    return 10.0 * math.log10(255.0 ** 2 / max(mse, PSNR_MSE_FLOOR))


def itf_db(psnrs) -> float:
    """ITF [dB]: the mean of the consecutive frames' PSNRs."""
    p = np.asarray(psnrs, dtype=float)
    if p.size == 0:
        raise ValueError("ITF needs at least one frame pair")
    return float(p.mean())


def orientation_chain(angles) -> np.ndarray:
    """Camera orientations (N, 3, 3) relative to the first frame, in MuJoCo's camera frame
    convention: ``R_0 = I``, ``R_{k+1} = R_k Exp((pitch, yaw, -roll)_k)``."""
    from scipy.spatial.transform import Rotation

    a = np.asarray(angles, dtype=float).reshape(-1, 3)
    rotvec = np.stack([a[:, 1], a[:, 0], -a[:, 2]], axis=1)
    steps = Rotation.from_rotvec(rotvec).as_matrix()
    out = np.empty((a.shape[0] + 1, 3, 3))
    out[0] = np.eye(3)
    for k in range(a.shape[0]):
        out[k + 1] = out[k] @ steps[k]
    return out


def image_angular_motion(t_frames, angles, fps: float):
    """(jerk RMS [deg/s^3], acceleration RMS [deg/s^2], AngularMotion) of the image's camera
    path at the video rate ``fps`` (module docstring); None when too short (under 4 samples)."""
    from longtake.scoring.jolts import jolt_score

    t = np.asarray(t_frames, dtype=float)
    if (t[-1] - t[0]) * fps < 3.0 - 1e-9:
        return None
    R = orientation_chain(angles)
    jerk_rms, motion = jolt_score(t, R, fps)
    acc = np.degrees(np.linalg.norm(motion.alpha, axis=1))
    return jerk_rms, float(np.sqrt(np.mean(acc ** 2))), motion
