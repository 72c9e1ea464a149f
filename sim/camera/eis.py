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

    ``last_crop_body``: the crop's frame relative to the body, ``C``, of the last step (3 x 3 nested
    lists).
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
        self._lens = self.lens_axis_body.tolist()
        self._corner_list = self._corners.tolist()
        self._cos_half = math.cos(0.5 * params.fisheye_fov)
        self.reset()

    def reset(self) -> None:
        self._hist: deque = deque(maxlen=self._lag + 2)
        self.last_crop_body: np.ndarray | None = None

    def _delayed(self, R_est: np.ndarray) -> list:
        """The estimate of ``latency_s`` ago as a row-major list of 9 (the oldest kept at the start)."""
        h = self._hist
        h.append(R_est.ravel().tolist())
        i = len(h) - 1 - self._lag
        if self._frac == 0.0 or i <= 0:
            return h[max(0, i)]
        q = _nlerp(mat_to_quat_wxyz(np.reshape(h[i], (3, 3))), mat_to_quat_wxyz(np.reshape(h[i - 1], (3, 3))),
                   self._frac)
        return _quat_to_mat(q).ravel().tolist()

    def step(self, R_true: np.ndarray, R_est: np.ndarray, heading_cmd: float, elevation_cmd: float) -> CameraPose:
        # Scalar arithmetic (this runs at every control step; 3 x 3 numpy products cost more).
        e00, e01, e02, e10, e11, e12, e20, e21, e22 = self._delayed(np.asarray(R_est, dtype=float))
        psi = math.atan2(e10, e00)
        if self.roll_on and self.pitch_on:
            s = (e00, e01, e02, e10, e11, e12, e20, e21, e22)
        else:
            cz, sz = math.cos(psi), math.sin(psi)
            th = math.asin(max(-1.0, min(1.0, -e20))) if self.pitch_on else 0.0
            ph = math.atan2(e21, e22) if self.roll_on else 0.0
            cy, sy, cx, sx = math.cos(th), math.sin(th), math.cos(ph), math.sin(ph)
            # Rz(psi) Ry(th) Rx(ph)
            s = (cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx,
                 sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx,
                 -sy, cy * sx, cy * cx)
        s00, s01, s02, s10, s11, s12, s20, s21, s22 = s
        # the level crop W the stabiliser believes in: camera_orientation(R_s, psi, elevation) written out
        lim = self.limits
        ce = math.cos(elevation_cmd)
        d0, d1, d2 = ce * math.cos(psi), ce * math.sin(psi), math.sin(elevation_cmd)
        b0 = s00 * d0 + s10 * d1 + s20 * d2          # R_s^T d
        b1 = s01 * d0 + s11 * d1 + s21 * d2
        b2 = s02 * d0 + s12 * d1 + s22 * d2
        pan_des, tilt_des = math.atan2(b1, b0), math.atan2(b2, math.hypot(b0, b1))
        pan = min(max(pan_des, -lim.pan_max), lim.pan_max)
        tilt = min(max(tilt_des, lim.tilt_min), lim.tilt_max)
        clamped = pan != pan_des or tilt != tilt_des
        if clamped:
            ct = math.cos(tilt)
            b0, b1, b2 = ct * math.cos(pan), ct * math.sin(pan), math.sin(tilt)
        n = math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
        b0, b1, b2 = b0 / n, b1 / n, b2 / n
        a0 = s00 * b0 + s01 * b1 + s02 * b2          # the axis in the world, R_s b
        a1 = s10 * b0 + s11 * b1 + s12 * b2
        a2 = s20 * b0 + s21 * b1 + s22 * b2
        r0, r1 = a1, -a0                             # right = a x e_z, horizontal
        rn = math.hypot(r0, r1)
        if rn < 1e-9:                                # looking straight up or down: the body's right
            r0, r1 = s01 * -1.0, s11 * -1.0
            rn = math.hypot(r0, r1) or 1.0
        r0, r1 = r0 / rn, r1 / rn
        k0, k1, k2 = -a0, -a1, -a2                   # back
        u0, u1, u2 = k1 * 0.0 - k2 * r1, k2 * r0 - k0 * 0.0, k0 * r1 - k1 * r0   # up = back x right
        # C = R_s^T W, W = [right, up, back] (columns)
        W = ((r0, u0, k0), (r1, u1, k1), (0.0, u2, k2))
        C = [[s00 * W[0][j] + s10 * W[1][j] + s20 * W[2][j] for j in range(3)],
             [s01 * W[0][j] + s11 * W[1][j] + s21 * W[2][j] for j in range(3)],
             [s02 * W[0][j] + s12 * W[1][j] + s22 * W[2][j] for j in range(3)]]
        L = self._lens
        ax = [C[0][j] * L[0] + C[1][j] * L[1] + C[2][j] * L[2] for j in range(3)]   # C^T lens axis
        out = min(c[0] * ax[0] + c[1] * ax[1] + c[2] * ax[2] for c in self._corner_list) < self._cos_half
        T = R_true.tolist() if isinstance(R_true, np.ndarray) else R_true
        Rwc = np.array([[T[i][0] * C[0][j] + T[i][1] * C[1][j] + T[i][2] * C[2][j] for j in range(3)]
                        for i in range(3)])
        self.last_crop_body = C
        return CameraPose(Rwc, bool(clamped), bool(out))

    def outside_circle(self, rays_cam: np.ndarray) -> np.ndarray:
        """(H, W) True for the pixels of the last crop (rays ``rays_cam`` (H, W, 3)) outside the
        fisheye's image circle (rendered black)."""
        axis_cam = np.asarray(self.last_crop_body).T @ self.lens_axis_body
        return image_circle_mask(rays_cam, axis_cam, self.params.fisheye_fov)
