"""The series a run's pages draw, read back from its folder: flight.csv and samples.csv as
columns, curves decimated for the page with their extremes kept, the video's frame rate, and the
camera's angular jerk recomputed from flight.csv exactly as ``jolt_score`` defines it
(:mod:`longtake.scoring.jolts`)."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from longtake.errors import LongtakeError

__all__ = ["MAX_POINTS", "DEFAULT_FPS", "FLIGHT_COLUMNS", "SAMPLES_COLUMNS", "read_csv_columns", "decimate_minmax",
           "video_fps", "camera_jerk_series"]

#: points per curve in the page (min/max kept per bucket, so peaks survive decimation)
MAX_POINTS = 1500
DEFAULT_FPS = 30.0

#: the columns of flight.csv and samples.csv the page draws
FLIGHT_COLUMNS = ("t", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "cam_heading_deg", "cam_elevation_deg",
                  "framing_error_deg")
SAMPLES_COLUMNS = ("t", "vx", "vy", "vz", "jx", "jy", "jz")


def read_csv_columns(path: str | os.PathLike, required: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """A numeric CSV with a header row as ``{column: (N,) float array}``.

    Args:
        required: columns the header must have.

    Raises:
        LongtakeError: the file is missing, empty, not numeric or lacks a required column (names
            the file).
    """
    import warnings

    path = Path(path)
    try:
        with open(path) as f, warnings.catch_warnings():
            warnings.simplefilter("ignore")  # numpy's "input contained no data": a header alone is an empty table
            header = f.readline().strip().split(",")
            missing = [c for c in required if c not in header]
            if missing:
                raise LongtakeError(f"expected the columns {', '.join(required)}; missing {', '.join(missing)}",
                                    file=str(path), field="header")
            data = np.loadtxt(f, delimiter=",", ndmin=2)
    except FileNotFoundError:
        raise LongtakeError(f"{path}: no such file") from None
    except UnicodeDecodeError as e:
        raise LongtakeError(f"{path}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    except ValueError as e:
        raise LongtakeError(f"{path}: expected numeric CSV rows under the header ({e})") from None
    if data.size == 0:
        return {h: np.zeros(0) for h in header}
    if data.shape[1] != len(header):
        raise LongtakeError(f"{path}: {data.shape[1]} columns under a header of {len(header)}")
    return {h: data[:, i] for i, h in enumerate(header)}


def decimate_minmax(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """At most ``max_points`` samples of ``y(t)`` that keep each bucket's minimum and maximum.

    The series is cut into ``max_points // 2`` buckets of consecutive samples; each gives its
    smallest and largest value, in time order, so a peak of one sample is still drawn. NaNs are
    kept where a whole bucket is NaN (a gap in the curve).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.size <= max_points:
        return t, y
    n_b = max(1, max_points // 2)
    edges = np.linspace(0, t.size, n_b + 1).astype(int)
    ts, ys = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        seg = y[a:b]
        if b <= a:
            continue
        if np.all(np.isnan(seg)):
            ts.append(t[a]), ys.append(np.nan)
            continue
        i, j = int(np.nanargmin(seg)), int(np.nanargmax(seg))
        for k in sorted({i, j}):
            ts.append(t[a + k]), ys.append(seg[k])
    return np.array(ts), np.array(ys)


def video_fps(path: str | os.PathLike) -> float | None:
    """The frame rate written in a video file's header (ffmpeg's reading), None if unreadable."""
    try:
        import imageio_ffmpeg

        reader = imageio_ffmpeg.read_frames(str(path))
        meta = next(reader)
        reader.close()
        fps = float(meta.get("fps") or 0)
        return fps if fps > 0 else None
    except Exception:  # noqa: BLE001 - a damaged video still gets a report, without its rate
        return None


def camera_jerk_series(flight: dict[str, np.ndarray], fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame norm of the camera's angular jerk [deg/s^3] at ``fps`` (``jolt_score``'s integrand).

    Args:
        flight: flight.csv columns (``t``, ``cam_heading_deg``, ``cam_elevation_deg``, ``qw..qz``,
            and ``cam_roll_deg``, the rendered horizon's roll, where the file has it).
        fps: the video rate the jolts are measured at [1/s].

    Returns:
        (t_jerk, jerk_deg_s3), empty when the flight is shorter than four frames.
    """
    from longtake.scoring.jolts import angular_motion, resample_rotations
    from longtake.scoring.framing import axis_from_angles
    from longtake.sim.gimbal import look_rotation

    t = flight["t"]
    ok = np.isfinite(t) & np.isfinite(flight["cam_heading_deg"]) & np.isfinite(flight["cam_elevation_deg"])
    t = t[ok]
    if t.size < 2 or (t[-1] - t[0]) * fps < 4:
        return np.zeros(0), np.zeros(0)
    axes = axis_from_angles(np.radians(flight["cam_heading_deg"][ok]), np.radians(flight["cam_elevation_deg"][ok]))
    # the body's left axis, the gimbal's horizon when the camera looks straight up or down
    qw, qx, qy, qz = (flight[k][ok] for k in ("qw", "qx", "qy", "qz"))
    left = np.column_stack([2 * (qx * qy - qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz + qw * qx)])
    R = np.stack([look_rotation(a, right_hint=-l) for a, l in zip(axes, left)])
    if "cam_roll_deg" in flight:   # the image turned about its axis (a camera model's horizon)
        rho = np.radians(flight["cam_roll_deg"][ok])
        c, s_ = np.cos(rho), np.sin(rho)
        Rz = np.zeros((rho.size, 3, 3))
        Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = c, -s_, s_, c, 1.0
        R = R @ Rz
    ts, Rs = resample_rotations(t, R, fps)
    if Rs.shape[0] < 4:
        return np.zeros(0), np.zeros(0)
    m = angular_motion(Rs, 1.0 / fps, t0=float(ts[0]))
    return m.t_jerk, np.degrees(np.linalg.norm(m.jerk, axis=1))
