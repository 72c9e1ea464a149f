"""Framing error and jolts of a flight, geometric and measured in the rendered image.

Conventions: world ENU; heading = yaw of the camera axis about +z from +x, counter-clockwise;
elevation = angle of the axis above the horizontal. Camera frames follow MuJoCo: ``R_world_cam``
has as columns the image right (x), image up (y) and backwards (z) axes; the camera looks along
its -z axis. Image coordinates ``(u, v)`` are continuous pixel coordinates from the top-left
corner of the image, u to the right and v down, so that pixel (row i, column j) covers
``[j, j+1) x [i, i+1)`` and the image centre is ``(W/2, H/2)``. The pinhole focal length is
``f = (H/2) / tan(fovy/2)`` with square pixels, as MuJoCo's renderer uses.

Framing error (per frame)
    ``framing_error`` is the angle between the camera's actual axis and the desired one: on POI
    legs the direction from where the camera actually is to the POI, elsewhere the reference
    heading and elevation (:func:`desired_axes`). ``framing_rms_px`` is the RMS distance of the
    POI's projection from the image centre, over the frames where a POI is framed.

Jolts: see :mod:`longtake.scoring.jolts` for ``jolt_score`` [deg/s^3] and ``image_jolt_score`` [deg/s^2].
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from longtake.scoring.jolts import AngularMotion, jolt_score

__all__ = [
    "axis_from_angles",
    "angles_from_axis",
    "camera_axis",
    "framing_error",
    "desired_axes",
    "focal_length_px",
    "project_point",
    "MarkerDetection",
    "marker_mask",
    "detect_markers",
    "find_marker",
    "MarkerCheck",
    "check_marker",
    "FlightScore",
    "score_flight",
]


def axis_from_angles(heading, elevation) -> np.ndarray:
    """Unit axis (..., 3) for heading and elevation [rad] (broadcast)."""
    h = np.asarray(heading, dtype=float)
    e = np.asarray(elevation, dtype=float)
    ce = np.cos(e)
    return np.stack(np.broadcast_arrays(ce * np.cos(h), ce * np.sin(h), np.sin(e)), axis=-1)


def angles_from_axis(axis) -> tuple[np.ndarray, np.ndarray]:
    """Heading in (-pi, pi] and elevation in [-pi/2, pi/2] [rad] of axes (..., 3)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    return np.arctan2(a[..., 1], a[..., 0]), np.arcsin(np.clip(a[..., 2], -1.0, 1.0))


def camera_axis(R_world_cam) -> np.ndarray:
    """Viewing direction(s) (..., 3) of MuJoCo camera frame(s) (..., 3, 3): minus the z column."""
    return -np.asarray(R_world_cam, dtype=float)[..., :, 2]


def framing_error(actual_axis, desired_axis) -> np.ndarray:
    """Angle [rad] between axes (..., 3), neither needing unit length; accurate near 0 and pi."""
    a = np.asarray(actual_axis, dtype=float)
    d = np.asarray(desired_axis, dtype=float)
    cross = np.linalg.norm(np.cross(a, d), axis=-1)
    dot = np.sum(a * d, axis=-1)
    return np.arctan2(cross, dot)


def desired_axes(heading_ref, elevation_ref, cam_pos=None, poi_world=None) -> np.ndarray:
    """Desired camera axes (T, 3): towards the POI where one is given, else the reference angles.

    Args:
        heading_ref, elevation_ref: (T,) reference angles [rad].
        cam_pos: (T, 3) actual camera positions [m] (needed with ``poi_world``).
        poi_world: (T, 3) POI positions [m], rows of NaN where no POI is framed; or None.
    """
    d = axis_from_angles(heading_ref, elevation_ref)
    if poi_world is None:
        return d
    if cam_pos is None:
        raise ValueError("desired_axes needs cam_pos when poi_world is given")
    poi = np.asarray(poi_world, dtype=float)
    rel = poi - np.asarray(cam_pos, dtype=float)
    has = np.all(np.isfinite(poi), axis=-1)
    n = np.linalg.norm(rel, axis=-1)
    has &= n > 1e-9
    d = d.copy()
    d[has] = rel[has] / n[has, None]
    return d


def focal_length_px(fovy: float, height: int) -> float:
    """Pinhole focal length [px] of a camera with vertical field of view ``fovy`` [rad]."""
    return 0.5 * height / math.tan(0.5 * fovy)


def project_point(p_world, cam_pos, R_world_cam, fovy: float, width: int, height: int) -> np.ndarray:
    """Pixel coordinates (..., 2) ``(u, v)`` of world points; NaN for points not in front.

    Args:
        p_world: (..., 3) points [m].
        cam_pos: (..., 3) camera position(s) [m] (``data.cam_xpos``).
        R_world_cam: (..., 3, 3) camera frame(s) (``data.cam_xmat``), MuJoCo convention.
        fovy: vertical field of view [rad]; width, height: image size [px].
    """
    R = np.asarray(R_world_cam, dtype=float)
    rel = np.asarray(p_world, dtype=float) - np.asarray(cam_pos, dtype=float)
    pc = np.einsum("...ji,...j->...i", R, rel)  # R^T rel: camera-frame coordinates
    depth = -pc[..., 2]
    f = focal_length_px(fovy, height)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = 0.5 * width + f * pc[..., 0] / depth
        v = 0.5 * height - f * pc[..., 1] / depth
    out = np.stack([u, v], axis=-1)
    out[depth <= 1e-9] = np.nan
    return out


# ---- the marker in the image ------------------------------------------------------------------

@dataclass(frozen=True)
class MarkerDetection:
    """One magenta blob in a frame.

    u, v: centroid in continuous pixel coordinates (module docstring) [px].
    n_pixels: its area [px].
    bbox: (row0, col0, row1, col1), rows/columns row0 <= i < row1.
    touches_border: True when the blob reaches the image edge (partly out of view: its centroid
        is then biased towards the inside and should not be compared with the projection).
    """

    u: float
    v: float
    n_pixels: int
    bbox: tuple[int, int, int, int]
    touches_border: bool


def marker_mask(frame: np.ndarray, min_value: int = 20) -> np.ndarray:
    """Pixels of magenta hue (R ~ B >> G), whatever their shading: bool (H, W).

    A lit magenta sphere goes from (255, 0, 255) to dark (40, 0, 40) on its shaded side and
    towards white in a specular highlight; thresholds on chroma rather than on brightness keep the
    shaded side, so the centroid is that of the whole disc.
    """
    f = np.asarray(frame)
    r = f[..., 0].astype(np.int16)
    g = f[..., 1].astype(np.int16)
    b = f[..., 2].astype(np.int16)
    mx = np.maximum(r, b)
    return ((2 * (r - g) > mx) & (2 * (b - g) > mx) & (mx > min_value)
            & (10 * np.abs(r - b) < 3 * mx + 100))


def detect_markers(frame: np.ndarray, min_pixels: int = 6) -> list[MarkerDetection]:
    """All magenta blobs of at least ``min_pixels`` pixels, largest first."""
    mask = marker_mask(frame)
    labels, n = ndimage.label(mask)
    if n == 0:
        return []
    h, w = mask.shape
    idx = np.arange(1, n + 1)
    counts = ndimage.sum_labels(np.ones_like(labels), labels, idx)
    centres = ndimage.center_of_mass(mask, labels, idx)
    slices = ndimage.find_objects(labels)
    out = []
    for k in range(n):
        if counts[k] < min_pixels:
            continue
        sl = slices[k]
        r0, r1, c0, c1 = sl[0].start, sl[0].stop, sl[1].start, sl[1].stop
        cy, cx = centres[k]
        out.append(MarkerDetection(u=float(cx) + 0.5, v=float(cy) + 0.5, n_pixels=int(counts[k]),
                                   bbox=(r0, c0, r1, c1),
                                   touches_border=(r0 == 0 or c0 == 0 or r1 == h or c1 == w)))
    out.sort(key=lambda m: -m.n_pixels)
    return out


def find_marker(frame: np.ndarray, near=None, max_distance_px: float | None = None,
                min_pixels: int = 6) -> MarkerDetection | None:
    """The marker: the blob nearest to ``near`` (u, v) if given, else the largest; None if none.

    With ``max_distance_px``, a blob farther than that from ``near`` does not count.
    """
    found = detect_markers(frame, min_pixels=min_pixels)
    if not found:
        return None
    if near is None or not np.all(np.isfinite(near)):
        return found[0]
    nu, nv = float(near[0]), float(near[1])
    best = min(found, key=lambda m: (m.u - nu) ** 2 + (m.v - nv) ** 2)
    if max_distance_px is not None and math.hypot(best.u - nu, best.v - nv) > max_distance_px:
        return None
    return best


@dataclass(frozen=True)
class MarkerCheck:
    """A POI's marker found in a frame against its geometric projection.

    projected: (u, v) pinhole projection of the POI centre [px], NaN when behind the camera.
    detected: the blob nearest to it, or None when none is visible near it.
    error_px: distance between the two [px]; NaN when not comparable (not detected, behind the
        camera, or the blob touches the image border and its centroid is biased).
    offset_px: the detected centroid's offset from the image centre (du, dv) [px], NaN if none.
    """

    projected: np.ndarray
    detected: MarkerDetection | None
    error_px: float
    offset_px: np.ndarray


def check_marker(frame: np.ndarray, p_world, cam_pos, R_world_cam, fovy: float,
                 max_distance_px: float = 40.0) -> MarkerCheck:
    """Find the POI's marker in ``frame`` and compare it with the projection (checks renders).

    Args:
        frame: (H, W, 3) uint8 rendered image.
        p_world: (3,) POI (marker centre) [m]; cam_pos (3,), R_world_cam (3, 3): the camera pose
            the frame was rendered with (``data.cam_xpos``/``cam_xmat``); fovy [rad].
        max_distance_px: a blob farther than this from the projection is not this marker.
    """
    h, w = frame.shape[:2]
    uv = project_point(p_world, cam_pos, R_world_cam, fovy, w, h)
    det = find_marker(frame, near=uv if np.all(np.isfinite(uv)) else None,
                      max_distance_px=max_distance_px if np.all(np.isfinite(uv)) else None)
    if det is None:
        return MarkerCheck(uv, None, math.nan, np.full(2, np.nan))
    offset = np.array([det.u - 0.5 * w, det.v - 0.5 * h])
    if det.touches_border or not np.all(np.isfinite(uv)):
        return MarkerCheck(uv, det, math.nan, offset)
    return MarkerCheck(uv, det, math.hypot(det.u - uv[0], det.v - uv[1]), offset)


# ---- a flight's score -------------------------------------------------------------------------

@dataclass(frozen=True)
class FlightScore:
    """Scores of a flight; scalars for ``metrics.json`` and per-frame arrays for plots.

    framing_rms_deg, framing_max_deg: RMS and max of the framing error [deg].
    framing_rms_px: RMS distance of the POI's projection from the image centre [px] over the
        samples with a POI in front of the camera; None when no POI is framed.
    jolt_score: RMS angular jerk of the camera at the video rate [deg/s^3] (longtake.scoring.jolts).
    jolt_peak: its largest sample [deg/s^3].
    angular_acc_rms_deg_s2: RMS angular acceleration at the video rate [deg/s^2].
    clamped_fraction: fraction of samples where the virtual gimbal clamped (None if unknown).
    t, framing_error_deg, poi_offset_px: per-sample arrays (T,), (T,), (T, 2) (NaN without POI).
    motion: the angular motion at the video rate (t_jerk, jerk, ...).
    """

    framing_rms_deg: float
    framing_max_deg: float
    framing_rms_px: float | None
    jolt_score: float
    jolt_peak: float
    angular_acc_rms_deg_s2: float
    clamped_fraction: float | None
    t: np.ndarray = field(repr=False)
    framing_error_deg: np.ndarray = field(repr=False)
    poi_offset_px: np.ndarray = field(repr=False)
    motion: AngularMotion = field(repr=False)

    def summary(self) -> dict[str, float | None]:
        """The scalar scores, for ``metrics.json``'s ``flight`` object."""
        return {
            "framing_rms_deg": self.framing_rms_deg,
            "framing_max_deg": self.framing_max_deg,
            "framing_rms_px": self.framing_rms_px,
            "jolt_score": self.jolt_score,
            "jolt_peak": self.jolt_peak,
            "angular_acc_rms_deg_s2": self.angular_acc_rms_deg_s2,
            "clamped_fraction": self.clamped_fraction,
        }


def score_flight(t, R_world_cam, desired_axis, *, cam_pos=None, poi_world=None,
                 fovy: float | None = None, width: int = 640, height: int = 360,
                 fps: float = 30.0, clamped=None) -> FlightScore:
    """Score a flight from its camera orientations.

    Args:
        t: (T,) sample times [s], strictly increasing (control rate or frame rate).
        R_world_cam: (T, 3, 3) actual camera frames (MuJoCo convention).
        desired_axis: (T, 3) desired axes (:func:`desired_axes`).
        cam_pos: (T, 3) camera positions [m]; needed with ``poi_world``.
        poi_world: (T, 3) POI positions [m], NaN rows where no POI is framed; None: no POI.
        fovy: vertical field of view [rad]; needed with ``poi_world``.
        width, height: image size [px] for the pixel offset.
        fps: the rate at which jolts are measured [1/s] (the video's).
        clamped: (T,) bools from the virtual gimbal, or None.
    """
    t = np.asarray(t, dtype=float)
    R = np.asarray(R_world_cam, dtype=float)
    d = np.asarray(desired_axis, dtype=float)
    if t.ndim != 1 or R.shape != (t.size, 3, 3) or d.shape != (t.size, 3):
        raise ValueError(f"score_flight needs t (T,), R_world_cam (T, 3, 3), desired_axis (T, 3); "
                         f"got {t.shape}, {R.shape}, {d.shape}")
    err_deg = np.degrees(framing_error(camera_axis(R), d))
    offset = np.full((t.size, 2), np.nan)
    rms_px = None
    if poi_world is not None:
        if cam_pos is None or fovy is None:
            raise ValueError("score_flight needs cam_pos and fovy when poi_world is given")
        uv = project_point(poi_world, cam_pos, R, fovy, width, height)
        offset = uv - np.array([0.5 * width, 0.5 * height])
        ok = np.all(np.isfinite(offset), axis=1)
        if np.any(ok):
            rms_px = float(np.sqrt(np.mean(np.sum(offset[ok] ** 2, axis=1))))
    jolt, motion = jolt_score(t, R, fps)
    jn = np.degrees(np.linalg.norm(motion.jerk, axis=1))
    an = np.degrees(np.linalg.norm(motion.alpha, axis=1))
    cf = None if clamped is None else float(np.mean(np.asarray(clamped, dtype=bool)))
    return FlightScore(
        framing_rms_deg=float(np.sqrt(np.mean(err_deg ** 2))),
        framing_max_deg=float(np.max(err_deg)),
        framing_rms_px=rms_px,
        jolt_score=jolt,
        jolt_peak=float(np.max(jn)),
        angular_acc_rms_deg_s2=float(np.sqrt(np.mean(an ** 2))),
        clamped_fraction=cf,
        t=t, framing_error_deg=err_deg, poi_offset_px=offset, motion=motion,
    )
