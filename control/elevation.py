"""Camera elevation references, Sec. V-A (last paragraph).

The virtual gimbal of the Bebop 2 has no dynamics, so the elevation reference is either
filtered by a *non-causal* low-pass, with no phase distortion (the reference is known ahead
along the planned trajectory: ``zero_phase_lowpass`` runs a Butterworth filter forwards and
backwards with ``scipy.signal.filtfilt``), or given virtual dynamics and tracked by the same
predictive chain as the heading (``elevation_controller``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from longtake.control.heading import HeadingController
from longtake.control.mpc import HeadingConstraints, MPCSettings
from longtake.control.virtual_model import HeadingControlError


@dataclass(frozen=True)
class ElevationFilterParams:
    """cutoff_hz: -3 dB frequency of each pass [Hz]; order: Butterworth order per pass."""

    cutoff_hz: float = 0.5
    order: int = 2

    def __post_init__(self) -> None:
        if not (np.isfinite(self.cutoff_hz) and self.cutoff_hz > 0.0):
            raise HeadingControlError(f"cutoff_hz must be positive, got {self.cutoff_hz}")
        if int(self.order) != self.order or self.order < 1:
            raise HeadingControlError(f"order must be a positive integer, got {self.order}")


def zero_phase_lowpass(t: np.ndarray, theta: np.ndarray,
                       params: ElevationFilterParams = ElevationFilterParams()) -> np.ndarray:
    """Zero-phase low-pass of a uniformly sampled reference theta(t) [rad] (filtfilt).

    Odd extension at the ends keeps the end values and slopes; a constant or affine reference is
    returned unchanged (to rounding).
    """
    t = np.asarray(t, dtype=float)
    theta = np.asarray(theta, dtype=float)
    if t.ndim != 1 or t.shape != theta.shape or len(t) < 2:
        raise HeadingControlError("zero_phase_lowpass needs 1-D t and theta of equal length >= 2")
    dt = np.diff(t)
    if not np.allclose(dt, dt[0], rtol=1e-6, atol=1e-12) or dt[0] <= 0:
        raise HeadingControlError("zero_phase_lowpass needs increasing, uniformly sampled t")
    nyquist = 0.5 / dt[0]
    if params.cutoff_hz >= nyquist:
        raise HeadingControlError(f"cutoff {params.cutoff_hz} Hz must be below Nyquist {nyquist} Hz")
    b, a = scipy.signal.butter(params.order, params.cutoff_hz / nyquist)
    padlen = min(len(t) - 1, 3 * max(len(a), len(b)) * int(np.ceil(nyquist / params.cutoff_hz)))
    return scipy.signal.filtfilt(b, a, theta, padtype="odd", padlen=padlen)


def elevation_controller(settings: MPCSettings, constraints: HeadingConstraints | None = None) -> HeadingController:
    """The option with virtual dynamics: the predictive chain of Fig. 7 on the elevation angle.

    Its outputs (psi, r, r_dot) read as (elevation, elevation rate, elevation acceleration).
    """
    return HeadingController(settings, constraints)
