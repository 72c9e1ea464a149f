"""The simulator's truth for a rendered video: the camera's inter-frame rotation from its
orientation at every frame, and how far the image-measured rates are from it.

The camera frames ``R_world_cam`` (MuJoCo convention: columns image right, image up, backwards)
of consecutive frames give the camera's own rotation ``Q_k = R_k^T R_{k+1}``; its rotation
vector ``w`` in the camera's axes is, in this package's convention, ``(yaw, pitch, roll) =
(w_y, w_x, -w_z)``. Rates are compared as each pair's angle times the video's nominal frame
rate: the video's timestamps are ``i / fps`` while the renderer takes frame ``i`` on the control
step nearest to it (``FrameClock``: up to ``T_S / 2`` off), so the image, which sees the angle
turned between two frames and their nominal times, is held to that angle over the nominal
interval.
"""
from __future__ import annotations

import numpy as np

__all__ = ["true_pair_angles", "compare_rates"]


def true_pair_angles(R_world_cam: np.ndarray) -> np.ndarray:
    """(N-1, 3) (yaw, pitch, roll) [rad] turned between consecutive camera frames (N, 3, 3)."""
    from scipy.spatial.transform import Rotation

    R = np.asarray(R_world_cam, dtype=float)
    if R.ndim != 3 or R.shape[1:] != (3, 3) or R.shape[0] < 2:
        raise ValueError(f"need at least 2 camera frames (N, 3, 3), got {R.shape}")
    Q = np.einsum("kji,kjl->kil", R[:-1], R[1:])               # R_k^T R_{k+1}
    w = Rotation.from_matrix(Q).as_rotvec()
    return np.stack([w[:, 1], w[:, 0], -w[:, 2]], axis=1)


def compare_rates(image_angles: np.ndarray, true_angles: np.ndarray, fps: float) -> dict:
    """How far the image's per-pair angles are from the truth, as rates at ``fps`` [deg/s].

    Args:
        image_angles: (M, 3) measured (yaw, pitch, roll) per pair [rad], NaN rows failed.
        true_angles: (M', 3) the truth per pair [rad]; the first ``min(M, M')`` pairs are compared.
        fps: the video's nominal frame rate [1/s].

    Returns:
        ``rms_error_deg_s`` (per axis), ``true_range_deg_s`` (max - min per axis), ``range_deg_s``
        (the largest of those), ``rms_error_fraction_of_range`` (per axis, over ``range_deg_s``),
        ``max_error_deg_s``, ``pairs``, ``pairs_failed`` and ``failed_fraction``.
    """
    a = np.asarray(image_angles, dtype=float).reshape(-1, 3)
    b = np.asarray(true_angles, dtype=float).reshape(-1, 3)
    n = min(len(a), len(b))
    est, tru = np.degrees(a[:n]) * fps, np.degrees(b[:n]) * fps
    ok = np.all(np.isfinite(est), axis=1)
    err = est[ok] - tru[ok]
    rms = np.sqrt(np.mean(err ** 2, axis=0)) if ok.any() else np.full(3, np.nan)
    rng = tru.max(axis=0) - tru.min(axis=0)
    span = float(rng.max())
    axes = ("yaw", "pitch", "roll")
    return {
        "rms_error_deg_s": dict(zip(axes, rms.tolist())),
        "max_error_deg_s": dict(zip(axes, (np.abs(err).max(axis=0) if ok.any() else np.full(3, np.nan)).tolist())),
        "true_range_deg_s": dict(zip(axes, rng.tolist())),
        "range_deg_s": span,
        "rms_error_fraction_of_range": dict(zip(axes, (rms / span if span > 0 else np.full(3, np.nan)).tolist())),
        "pairs": int(n),
        "pairs_failed": int(np.count_nonzero(~ok)),
        "failed_fraction": float(np.mean(~ok)) if n else 0.0,
    }
