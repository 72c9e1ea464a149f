"""Rendering effects of a moving camera: rolling shutter and motion blur, as rotation warps of one
render (docs/camera.md).

MuJoCo renders pinhole cameras with a global shutter and no exposure. For a camera that *rotates*
the two effects are warps of that one render: a scene ray seen at pixel (x, y) by the camera at
orientation ``R_row`` appears in the render (orientation ``R_ref``) where ``R_ref^T R_row`` sends
it, so each output pixel samples the render at the projection of ``M ray(x, y)``,
``M = R_ref^T R_row`` (the homography ``K M K^-1`` of a pure rotation).

- Rolling shutter (``render.rolling_shutter_s``, the readout T): row y is exposed at
  ``t0 + (y / H) T`` with ``t0 = t_frame - T`` (the readout ends at the frame's time, the latest
  pose the loop knows), each row warped with its own rotation.
- Motion blur (``render.exposure_s``, E): ``n`` sub-frames at evenly spaced times over the exposure
  ending at each row's time, each a warp, averaged in linear light (sRGB decoded, averaged, encoded:
  light adds, gamma-encoded values do not).

What the warps ignore: the camera's *translation* during the readout or exposure (parallax: near
objects would smear more than far ones; at 10 m/s over 30 ms the camera moves 0.3 m, which matters
only for things within a few metres); the scene's own motion (the subject); pixels the reference
render does not show (the border is extended from its edge pixels); the sensor's own blur and noise.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["pixel_rays", "warp_rows", "srgb_to_linear", "linear_to_srgb", "rolling_shutter", "motion_blur",
           "row_times", "OrientationHistory"]


def pixel_rays(width: int, height: int, focal_px: float) -> np.ndarray:
    """(H, W, 3) rays of the pixel centres in the camera frame (MuJoCo: x right, y up, -z forward;
    row 0 is the top of the image), z = -1 (not normalised)."""
    u = (np.arange(width) + 0.5 - 0.5 * width) / focal_px
    v = -(np.arange(height) + 0.5 - 0.5 * height) / focal_px
    uu, vv = np.meshgrid(u, v)
    return np.stack([uu, vv, -np.ones_like(uu)], axis=-1)


def _bilinear(image: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """image (H, W, C) float sampled at pixel coordinates (x, y) (centres at integers), edges
    extended."""
    h, w = image.shape[:2]
    x = np.clip(x, 0.0, w - 1.0)
    y = np.clip(y, 0.0, h - 1.0)
    x0 = np.minimum(np.floor(x).astype(np.intp), w - 2)
    y0 = np.minimum(np.floor(y).astype(np.intp), h - 2)
    fx = (x - x0)[..., None]
    fy = (y - y0)[..., None]
    a = image[y0, x0]
    b = image[y0, x0 + 1]
    c = image[y0 + 1, x0]
    d = image[y0 + 1, x0 + 1]
    return (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy


def warp_rows(image: np.ndarray, focal_px: float, M_rows: np.ndarray, rays: np.ndarray | None = None) -> np.ndarray:
    """The render ``image`` (H, W, C) float as seen by a camera whose row y is turned by ``M_rows[y]``
    (H, 3, 3) (or one (3, 3) for all rows) relative to the render's camera (see the module
    docstring); ``rays``: :func:`pixel_rays` of the image (computed when None)."""
    h, w = image.shape[:2]
    if rays is None:
        rays = pixel_rays(w, h, focal_px)
    M = np.asarray(M_rows, dtype=float)
    if M.ndim == 2:
        r = rays @ M.T
    else:
        r = np.einsum("yij,yxj->yxi", M, rays)
    with np.errstate(divide="ignore", invalid="ignore"):
        zf = np.where(r[..., 2] < -1e-9, -r[..., 2], np.nan)
        x = 0.5 * w - 0.5 + focal_px * r[..., 0] / zf
        y = 0.5 * h - 0.5 - focal_px * r[..., 1] / zf
    x = np.nan_to_num(x, nan=-1.0)
    y = np.nan_to_num(y, nan=-1.0)
    return _bilinear(image, x, y)


_LUT = None


def srgb_to_linear(image: np.ndarray) -> np.ndarray:
    """uint8 sRGB -> float32 linear light in [0, 1] (IEC 61966-2-1)."""
    global _LUT
    if _LUT is None:
        c = np.arange(256) / 255.0
        _LUT = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4).astype(np.float32)
    return _LUT[image]


def linear_to_srgb(linear: np.ndarray) -> np.ndarray:
    """float linear light in [0, 1] -> uint8 sRGB (rounded)."""
    c = np.clip(linear, 0.0, 1.0)
    s = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)
    return np.clip(np.rint(255.0 * s), 0, 255).astype(np.uint8)


def row_times(t_frame: float, height: int, readout_s: float) -> np.ndarray:
    """(H,) the time row y is exposed: ``t0 + (y / H) T``, ``t0 = t_frame - T``."""
    return t_frame - readout_s + np.arange(height) / height * readout_s


class OrientationHistory:
    """The rendered camera's orientation at the last control steps, interpolated in time
    (spherical linear interpolation between steps; before the first kept step: the first).

    ``push(t, R_world_cam)`` every control step; ``at(times) -> (n, 3, 3)``.
    """

    def __init__(self, span_s: float, dt: float) -> None:
        self.n = max(2, int(math.ceil(span_s / dt)) + 2)
        self.t: list[float] = []
        self.R: list[np.ndarray] = []

    def reset(self) -> None:
        self.t, self.R = [], []

    def push(self, t: float, R: np.ndarray) -> None:
        self.t.append(float(t))
        self.R.append(np.asarray(R, dtype=float))
        if len(self.t) > self.n:
            del self.t[0], self.R[0]

    def at(self, times: np.ndarray) -> np.ndarray:
        from scipy.spatial.transform import Rotation, Slerp

        times = np.clip(np.asarray(times, dtype=float), self.t[0], self.t[-1])
        if len(self.t) == 1:
            return np.repeat(self.R[0][None], times.size, axis=0)
        return Slerp(self.t, Rotation.from_matrix(np.array(self.R)))(times).as_matrix()


def rolling_shutter(image: np.ndarray, focal_px: float, R_ref: np.ndarray, R_rows: np.ndarray,
                    rays: np.ndarray | None = None) -> np.ndarray:
    """uint8 (H, W, 3) render at ``R_ref`` -> the rolling-shutter frame whose row y was exposed at
    orientation ``R_rows[y]`` (H, 3, 3) (world frames of the camera, MuJoCo convention)."""
    M = np.einsum("ji,yjk->yik", np.asarray(R_ref, dtype=float), R_rows)
    return np.clip(np.rint(warp_rows(image.astype(np.float32), focal_px, M, rays)), 0, 255).astype(np.uint8)


def motion_blur(image: np.ndarray, focal_px: float, R_ref: np.ndarray, R_sub: np.ndarray,
                rays: np.ndarray | None = None) -> np.ndarray:
    """uint8 (H, W, 3) render at ``R_ref`` -> the average in linear light of its warps to the
    sub-frame orientations ``R_sub`` (n, 3, 3), or (n, H, 3, 3) per row (rolling shutter and blur
    together)."""
    lin = srgb_to_linear(image)
    R_ref = np.asarray(R_ref, dtype=float)
    acc = np.zeros(image.shape, dtype=np.float64)
    for R in R_sub:
        M = R_ref.T @ R if R.ndim == 2 else np.einsum("ji,yjk->yik", R_ref, R)
        acc += warp_rows(lin, focal_px, M, rays)
    return linear_to_srgb(acc / len(R_sub))
