"""Jolts of the onboard video: from the camera's angular motion, and from the image itself.

Definitions (used by :mod:`longtake.scoring.framing` and ``metrics.json``):

``jolt_score`` [deg/s^3]
    The RMS over the flight of the norm of the camera's angular jerk (third time derivative of
    its orientation). The camera orientation ``R_world_cam`` is first resampled (slerp) at the
    video frame rate ``fps`` (default 30 Hz: what a viewer sees, and independent of the control
    rate), then differentiated by finite differences with ``dt = 1/fps``:
    ``omega_k = Log(R_{k+1} R_k^T) / dt`` (world-frame angular velocity, rad/s),
    ``alpha_k = (omega_{k+1} - omega_k) / dt``, ``jerk_k = (alpha_{k+1} - alpha_k) / dt``.
    A perfectly smooth pan (constant rate) scores 0; a pan that starts and stops smoothly scores
    little; a sudden rotation of a few frames scores high. Higher = more jolts. It needs no
    render, so headless runs have it too.

``image_jolt_score`` [deg/s^2]
    The RMS of the image-motion acceleration: the global frame-to-frame image motion ``s_k`` (px,
    by phase correlation of downscaled grayscale frames, sub-pixel) is differenced twice,
    ``(s_{k+1} - s_k) * fps^2`` (px/s^2), and converted to an angle with the pinhole focal length
    ``f = (H/2) / tan(fovy/2)`` (rad = px / f). For a camera that only rotates, it approximates the
    RMS angular acceleration about the image axes (``angular_acc_rms_deg_s2``), a check that the
    video shows the motion the simulator says; translation (parallax) and scene motion add to it.
    Differencing a measured signal three times would be too noisy, so the image score stops at
    the acceleration.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

__all__ = [
    "AngularMotion",
    "angular_motion",
    "resample_rotations",
    "jolt_score",
    "to_gray",
    "phase_correlation",
    "image_motion",
    "ImageMotionMeter",
    "image_jolt_score",
]


@dataclass(frozen=True)
class AngularMotion:
    """Finite-difference angular motion of a rotation sequence sampled every ``dt``.

    t_omega (N-1,), omega (N-1, 3): angular velocity [rad/s] at interval midpoints.
    t_alpha (N-2,), alpha (N-2, 3): angular acceleration [rad/s^2].
    t_jerk (N-3,), jerk (N-3, 3): angular jerk [rad/s^3].
    """

    dt: float
    t_omega: np.ndarray
    omega: np.ndarray
    t_alpha: np.ndarray
    alpha: np.ndarray
    t_jerk: np.ndarray
    jerk: np.ndarray


def resample_rotations(t: np.ndarray, R: np.ndarray, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Resample rotations (T, 3, 3) at times ``t`` (s, increasing) every ``1/rate`` s by slerp.

    Returns (t_new, R_new) from ``t[0]`` to the last whole sample not after ``t[-1]``.
    """
    t = np.asarray(t, dtype=float)
    R = np.asarray(R, dtype=float)
    if t.ndim != 1 or R.shape != (t.size, 3, 3):
        raise ValueError(f"need t (T,) and R (T, 3, 3), got {t.shape} and {R.shape}")
    if t.size < 2 or not np.all(np.diff(t) > 0):
        raise ValueError("t must hold at least two strictly increasing times")
    if not rate > 0:
        raise ValueError(f"rate must be positive, got {rate!r}")
    n = int(math.floor((t[-1] - t[0]) * rate + 1e-9)) + 1
    t_new = t[0] + np.arange(n) / rate
    t_new[-1] = min(t_new[-1], t[-1])
    rot = Slerp(t, Rotation.from_matrix(R))(t_new)
    return t_new, rot.as_matrix()


def angular_motion(R: np.ndarray, dt: float, t0: float = 0.0) -> AngularMotion:
    """Angular velocity, acceleration and jerk of rotations (N, 3, 3) sampled every ``dt`` [s]."""
    R = np.asarray(R, dtype=float)
    if R.ndim != 3 or R.shape[1:] != (3, 3) or R.shape[0] < 4:
        raise ValueError(f"need at least 4 rotations (N, 3, 3), got shape {R.shape}")
    if not dt > 0:
        raise ValueError(f"dt must be positive, got {dt!r}")
    rel = np.einsum("kij,klj->kil", R[1:], R[:-1])  # R_{k+1} R_k^T
    omega = Rotation.from_matrix(rel).as_rotvec() / dt
    alpha = np.diff(omega, axis=0) / dt
    jerk = np.diff(alpha, axis=0) / dt
    n = R.shape[0]
    tk = t0 + dt * np.arange(n)
    return AngularMotion(dt=float(dt), t_omega=tk[:-1] + 0.5 * dt, omega=omega,
                         t_alpha=tk[1:-1], alpha=alpha, t_jerk=tk[1:-2] + 0.5 * dt, jerk=jerk)


def jolt_score(t: np.ndarray, R_world_cam: np.ndarray, fps: float = 30.0) -> tuple[float, AngularMotion]:
    """``jolt_score`` [deg/s^3] (module docstring) and the angular motion it came from."""
    t_s, R_s = resample_rotations(t, R_world_cam, fps)
    motion = angular_motion(R_s, 1.0 / fps, t0=float(t_s[0]))
    jn = np.linalg.norm(motion.jerk, axis=1)
    return math.degrees(float(np.sqrt(np.mean(jn ** 2)))), motion


# ---- image-based -----------------------------------------------------------------------------

def to_gray(frame: np.ndarray, factor: int = 4) -> np.ndarray:
    """Grayscale float32 image (mean of R, G, B) downscaled by averaging ``factor`` x ``factor``
    blocks (integer sums, cheaper than float means; timings in bench/README.md)."""
    f = np.asarray(frame)
    if f.ndim == 3:
        g = f[..., 0].astype(np.uint32) + f[..., 1] + f[..., 2]
        scale = 3.0
    else:
        g, scale = f.astype(np.float64), 1.0
    if factor > 1:
        h, w = (g.shape[0] // factor) * factor, (g.shape[1] // factor) * factor
        g = g[:h, :w].reshape(h, w // factor, factor).sum(axis=2)
        g = g.reshape(h // factor, factor, w // factor).sum(axis=1)
        scale *= factor * factor
    return (g / scale).astype(np.float32)


_WINDOWS: dict[tuple[int, int], np.ndarray] = {}


def _window(shape: tuple[int, int]) -> np.ndarray:
    w = _WINDOWS.get(shape)
    if w is None:
        w = np.outer(np.hanning(shape[0]), np.hanning(shape[1]))
        _WINDOWS[shape] = w
    return w


def _refine_peak(cross: np.ndarray, y0: float, x0: float) -> tuple[float, float]:
    """Sub-pixel peak of the band-limited correlation surface near the integer peak (y0, x0).

    The surface ``c(y, x) = Re sum_k R(k) exp(2 pi i (k_y y + k_x x))`` is evaluated exactly from
    the normalised cross-power spectrum ``R`` (a matrix DFT, after Guizar-Sicairos et al. 2008,
    "Efficient subpixel image registration algorithms"), so no interpolation model biases it.
    For a translation ``R`` is separable, so the peak is searched along x at the current y and
    along y at the current x, alternately, on grids of 0.05 px then 0.005 px.
    """
    h, w = cross.shape
    ky = np.fft.fftfreq(h)
    kx = np.fft.fftfreq(w)
    y, x = float(y0), float(x0)
    for half, n in ((1.0, 41), (0.05, 21)):
        for _ in range(2):
            rx = (cross * np.exp(2j * np.pi * ky * y)[:, None]).sum(axis=0)      # (w,)
            xs = x + np.linspace(-half, half, n)
            x = float(xs[np.argmax((np.exp(2j * np.pi * np.outer(xs, kx)) * rx).sum(axis=1).real)])
            ry = (cross * np.exp(2j * np.pi * kx * x)[None, :]).sum(axis=1)      # (h,)
            ys = y + np.linspace(-half, half, n)
            y = float(ys[np.argmax((np.exp(2j * np.pi * np.outer(ys, ky)) * ry).sum(axis=1).real)])
    return y, x


def _spectrum(img: np.ndarray, window: bool) -> np.ndarray:
    g = np.asarray(img, dtype=np.float64)
    if window:
        g = (g - g.mean()) * _window(g.shape)
    return np.fft.fft2(g)


def _shift_from_spectra(fa: np.ndarray, fb: np.ndarray) -> tuple[float, float, float]:
    cross = np.conj(fa) * fb
    cross /= np.maximum(np.abs(cross), 1e-12)
    c = np.fft.ifft2(cross).real
    iy, ix = np.unravel_index(int(np.argmax(c)), c.shape)
    h, w = c.shape
    sy = float(iy - h if iy > h // 2 else iy)
    sx = float(ix - w if ix > w // 2 else ix)
    sy, sx = _refine_peak(cross, sy, sx)
    return sx, sy, float(c[iy, ix])


def phase_correlation(a: np.ndarray, b: np.ndarray, window: bool = True) -> tuple[float, float, float]:
    """Global translation from image ``a`` to image ``b`` by phase correlation (numpy FFT).

    The integer peak of the inverse FFT of the normalised cross-power spectrum is refined to
    0.005 px by evaluating the correlation surface exactly near it (matrix DFT). A Hann window
    (default) suppresses the image borders, which do not move with the content.

    Returns ``(dx, dy, peak)``: ``b(x, y) ~ a(x - dx, y - dy)`` (content moved dx px right and
    dy px down) and the normalised peak height (1 = perfect match, ~0 = no match).
    """
    a = np.asarray(a)
    b = np.asarray(b)
    if a.shape != b.shape or a.ndim != 2:
        raise ValueError(f"need two 2-D images of one shape, got {a.shape} and {b.shape}")
    return _shift_from_spectra(_spectrum(a, window), _spectrum(b, window))


class ImageMotionMeter:
    """Frame-to-frame global image motion of a video, fed one frame at a time.

    Keeps only the previous frame's spectrum (one FFT per frame). ``step(frame)`` returns the
    motion (dx, dy) [px of the full-size frame] from the previous frame, or None for the first.

    Args:
        factor: downscaling before the FFT (4: a 640 x 360 frame becomes 160 x 90).
    """

    def __init__(self, factor: int = 4) -> None:
        if factor < 1:
            raise ValueError(f"factor must be a positive integer, got {factor!r}")
        self.factor = int(factor)
        self.reset()

    def reset(self) -> None:
        self._prev: np.ndarray | None = None
        self.shifts: list[tuple[float, float]] = []
        self.peaks: list[float] = []

    def step(self, frame: np.ndarray) -> tuple[float, float] | None:
        spec = _spectrum(to_gray(frame, self.factor), True)
        prev, self._prev = self._prev, spec
        if prev is None or prev.shape != spec.shape:
            return None
        dx, dy, peak = _shift_from_spectra(prev, spec)
        s = (dx * self.factor, dy * self.factor)
        self.shifts.append(s)
        self.peaks.append(peak)
        return s

    def motion(self) -> np.ndarray:
        """All motions so far, (N-1, 2) px."""
        return np.asarray(self.shifts, dtype=float).reshape(-1, 2)


def image_motion(frames, factor: int = 4) -> np.ndarray:
    """Frame-to-frame global image motion (N-1, 2) [px] of a sequence of frames."""
    meter = ImageMotionMeter(factor)
    for f in frames:
        meter.step(f)
    return meter.motion()


def image_jolt_score(shifts_px: np.ndarray, fps: float, focal_px: float) -> tuple[float, np.ndarray]:
    """``image_jolt_score`` [deg/s^2] (module docstring) and the per-frame image acceleration.

    Args:
        shifts_px: (N-1, 2) frame-to-frame image motion [px].
        fps: frame rate [1/s].
        focal_px: pinhole focal length [px], ``(H/2) / tan(fovy/2)``.

    Returns:
        The score and the (N-2,) image-motion acceleration norms [deg/s^2].
    """
    s = np.asarray(shifts_px, dtype=float).reshape(-1, 2)
    if s.shape[0] < 2:
        raise ValueError("need at least 3 frames (2 motions) for an image-motion acceleration")
    acc = np.linalg.norm(np.diff(s, axis=0), axis=1) * fps ** 2 / focal_px  # rad/s^2
    acc_deg = np.degrees(acc)
    return float(np.sqrt(np.mean(acc_deg ** 2))), acc_deg
