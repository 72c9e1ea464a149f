"""Electronic image stabilisation of the Bebop 2: a crop of a body-fixed fisheye (docs/camera.md).

The Bebop 2 carries no mechanical gimbal: its image is a window cropped from a body-fixed fisheye
(about 180 deg) and rectified to a pinhole view, moved and rotated against the IMU's attitude
*estimate* (Parrot's patents US2015/0298822, US9876959). Here, at every control step T_S:

1. The estimate used is the one of ``latency_s`` ago, ``R_e = R_est(t - latency)`` (quaternions
   interpolated between control steps; a latency that is a whole number of steps uses the stored
   estimate as it is).
2. Only the axes of ``mode`` are stabilised (ARSDK's ``VideoStabilizationMode``: ``roll_pitch``,
   ``pitch``, ``roll``, ``none``). With ``R_e = Rz(psi) Ry(theta) Rx(phi)`` the stabiliser
   compensates ``R_s = Rz(psi) Ry(theta if pitch) Rx(phi if roll)``. Yaw is never stabilised: the
   heading of the view is the drone's own yaw ``psi`` (which the NMFC stage drives).
3. The crop the stabiliser believes level, ``W = camera_orientation(R_s, psi, elevation_cmd)``
   (the tilt clamped to the cone of :class:`~longtake.sim.gimbal.GimbalLimits`), is set relative
   to the body as ``C = R_s^T W``; the rendered view is ``R_world_cam = R_true C``. Its error
   against the level view is therefore ``R_true R_s^T``: the estimate's error, its latency times
   the body's rate, and the unstabilised axes.
4. The lens is body-fixed, its axis tilted ``lens_tilt`` below the body's x axis, and sees a cone
   of half-angle ``fisheye_fov / 2``. A crop with a corner outside that circle is an
   out-of-image frame; the renderer blacks the pixels whose rays leave the circle
   (:func:`image_circle_mask`), as the Bebop's own video shows black arcs in strong wind.

With no latency and a noise-free estimate, ``R_true C = W`` on the stabilised axes: the elevation
and the horizon equal the ideal camera's (tests/test_camera_models.py).
"""
from __future__ import annotations

import math
from collections import deque
import numpy as np

from ..gimbal import GimbalLimits, camera_orientation, mat_to_quat_wxyz
from . import CameraModelError, CameraPose, euler_zyx, rot_x, rot_y, rot_z
from .params import EIS_MODES, EISParams

__all__ = ["EIS_MODES", "EISParams", "EISCamera", "image_circle_mask", "crop_corners"]

def crop_corners(fovy: float, aspect: float) -> np.ndarray:
    """(4, 3) unit rays of a pinhole view's corners in its camera frame (MuJoCo: -z forward)."""
    ty = math.tan(0.5 * fovy)
    tx = ty * aspect
    c = np.array([[sx * tx, sy * ty, -1.0] for sx in (-1, 1) for sy in (-1, 1)])
    return c / np.linalg.norm(c, axis=1, keepdims=True)


def image_circle_mask(rays_cam: np.ndarray, lens_axis_cam: np.ndarray, fisheye_fov: float) -> np.ndarray:
    """(H, W) True where a pixel's ray (``rays_cam`` (H, W, 3), unit, camera frame) lies outside
    the fisheye's circle, the cone of half-angle ``fisheye_fov / 2`` about ``lens_axis_cam``."""
    return rays_cam @ np.asarray(lens_axis_cam, dtype=rays_cam.dtype) < math.cos(0.5 * fisheye_fov)


def _nlerp(q0: np.ndarray, q1: np.ndarray, f: float) -> np.ndarray:
    if float(q0 @ q1) < 0.0:
        q1 = -q1
    q = (1.0 - f) * q0 + f * q1
    return q / np.linalg.norm(q)


def _quat_to_mat(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


class EISCamera:
    """``reset()``, then once per control step ``step(R_true, R_est, heading_cmd, elevation_cmd)``
    (``heading_cmd`` is not used: yaw is not stabilised). See the module docstring.

    Args:
        params: the stabiliser and lens.
        dt: the control period T_S [s] (the estimate's sampling).
        limits: the cone the crop's tilt is clamped to.
        fovy: the crop's vertical field of view [rad]; aspect: its width / height.

    ``last_crop_body``: the crop's frame relative to the body, ``C``, of the last step.
    """

    name = "eis"

    def __init__(self, params: EISParams = EISParams(), dt: float = 0.005, limits: GimbalLimits = GimbalLimits(),
                 fovy: float = math.radians(50.0), aspect: float = 16 / 9) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise CameraModelError(f"the EIS camera's dt must be > 0 s, got {dt!r}")
        self.params, self.dt, self.limits = params, float(dt), limits
        self.roll_on, self.pitch_on = EIS_MODES[params.mode]
        d = params.latency_s / self.dt
        self._lag = int(math.floor(d + 1e-9))
        self._frac = 0.0 if abs(d - round(d)) < 1e-9 else d - self._lag
        self._corners = crop_corners(fovy, aspect)
        self.lens_axis_body = np.array([math.cos(params.lens_tilt), 0.0, math.sin(params.lens_tilt)])
        self._cos_half = math.cos(0.5 * params.fisheye_fov)
        self.reset()

    def reset(self) -> None:
        self._hist: deque = deque(maxlen=self._lag + 2)
        self.last_crop_body: np.ndarray | None = None

    def _delayed(self, R_est: np.ndarray) -> np.ndarray:
        h = self._hist
        h.append(np.array(R_est, dtype=float))
        if self._frac == 0.0:
            return h[max(0, len(h) - 1 - self._lag)]
        i = len(h) - 1 - self._lag
        if i <= 0:
            return h[0]
        return _quat_to_mat(_nlerp(mat_to_quat_wxyz(h[i]), mat_to_quat_wxyz(h[i - 1]), self._frac))

    def step(self, R_true: np.ndarray, R_est: np.ndarray, heading_cmd: float, elevation_cmd: float) -> CameraPose:
        R_e = self._delayed(R_est)
        psi, theta, phi = euler_zyx(R_e)
        if self.roll_on and self.pitch_on:
            R_s = R_e
        else:
            R_s = rot_z(psi)
            if self.pitch_on:
                R_s = R_s @ rot_y(theta)
            if self.roll_on:
                R_s = R_s @ rot_x(phi)
        w = camera_orientation(R_s, psi, elevation_cmd, self.limits)
        C = R_s.T @ w.R_world_cam
        self.last_crop_body = C
        axis_cam = C.T @ self.lens_axis_body
        out = bool((self._corners @ axis_cam).min() < self._cos_half)
        return CameraPose(np.asarray(R_true, dtype=float) @ C, w.clamped, out)

    def outside_circle(self, rays_cam: np.ndarray) -> np.ndarray:
        """(H, W) True for the pixels of the last crop (rays ``rays_cam`` (H, W, 3)) outside the
        fisheye's image circle (rendered black)."""
        axis_cam = self.last_crop_body.T @ self.lens_axis_body
        return image_circle_mask(rays_cam, axis_cam, self.params.fisheye_fov)
