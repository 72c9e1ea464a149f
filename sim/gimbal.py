"""Virtual gimbal of the Bebop 2's fixed, digitally stabilised camera (paper Sec. II and IV-A).

The Bebop 2 has a fixed wide-angle camera whose image is cropped and rotated in software, so it
behaves as a gimbal that "can roll without restrictions but its heading and elevation relatively
to the drone are limited into a cone" (Sec. IV-A). Here:

1. The desired camera axis in the world, ``d_world = axis(heading_des, elevation_des)``
   (heading: yaw of the axis about +z from +x, counter-clockwise; elevation: angle above the
   horizontal), is expressed in the FLU body frame, ``d_body = R_world_body^T d_world``.
2. Its body-relative azimuth (pan) and elevation (tilt),
   ``pan = atan2(d_y, d_x)``, ``tilt = atan2(d_z, hypot(d_x, d_y))``, are clamped to the cone
   ``|pan| <= pan_max``, ``tilt_min <= tilt <= tilt_max`` (bebop_autonomy: +-35 deg, -83..+17 deg).
3. The roll about the resulting axis is chosen so that the image horizon is level: the camera's
   image x axis (right) is horizontal in the world and its image y axis (up) points upwards.

MuJoCo cameras look along their local -z axis with +y up and +x to the right; ``R_world_cam`` has
these three axes as columns. A camera looking along world +x with +z up has
``R_world_cam = [[0, 0, -1], [-1, 0, 0], [0, 1, 0]]``, quaternion (0.5, 0.5, -0.5, -0.5) (w, x, y, z).

Clamping at the cone is not an error: the frame is rendered as clamped (the camera points at the
bound) and ``GimbalResult.clamped`` says so, so that the log and the framing error show it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from longtake.angles import wrap_angle

from ..errors import LongtakeError

__all__ = [
    "GimbalError",
    "GimbalLimits",
    "GimbalResult",
    "VirtualGimbal",
    "camera_orientation",
    "camera_axis",
    "look_rotation",
    "mat_to_quat_wxyz",
]


class GimbalError(LongtakeError, ValueError):
    """A virtual gimbal that cannot be built: unknown camera or body, or a camera not in fixed mode."""


@dataclass(frozen=True)
class GimbalLimits:
    """Cone of the virtual gimbal relative to the body [rad].

    pan_max: largest |camera heading - body heading| in the body frame (default 35 deg).
    tilt_min, tilt_max: camera elevation range in the body frame (default -83 deg .. +17 deg).
    """

    pan_max: float = math.radians(35.0)
    tilt_min: float = math.radians(-83.0)
    tilt_max: float = math.radians(17.0)

    def __post_init__(self) -> None:
        for name in ("pan_max", "tilt_min", "tilt_max"):
            v = getattr(self, name)
            if not math.isfinite(v):
                raise GimbalError(f"GimbalLimits.{name} must be finite, got {v!r}")
        if not 0.0 <= self.pan_max <= math.pi:
            raise GimbalError(f"GimbalLimits.pan_max must lie in [0, pi] rad, got {self.pan_max!r}")
        if not -math.pi / 2 <= self.tilt_min <= self.tilt_max <= math.pi / 2:
            raise GimbalError("GimbalLimits needs -pi/2 <= tilt_min <= tilt_max <= pi/2 rad, got "
                              f"tilt_min={self.tilt_min!r}, tilt_max={self.tilt_max!r}")

    @classmethod
    def from_deg(cls, pan_max_deg: float = 35.0, tilt_min_deg: float = -83.0,
                 tilt_max_deg: float = 17.0) -> "GimbalLimits":
        """Limits given in degrees (at the edges: scenario files, the CLI)."""
        return cls(math.radians(pan_max_deg), math.radians(tilt_min_deg), math.radians(tilt_max_deg))


@dataclass(frozen=True)
class GimbalResult:
    """Where the virtual camera points.

    R_world_cam: (3, 3) camera frame in the world (MuJoCo convention: columns right, up, back).
    cam_quat_body: (4,) w, x, y, z quaternion of the camera relative to its parent body, the value
        for ``model.cam_quat[cam_id]``.
    heading, elevation: the actual camera axis' heading and elevation in the world [rad]; the
        heading is within pi of ``heading_des`` (on the reference's winding).
    clamped: True when the desired direction was outside the cone and was moved onto its bound.
    pan, tilt: the actual body-relative azimuth and elevation of the axis [rad].
    pan_des, tilt_des: the desired ones, before clamping [rad].
    """

    R_world_cam: np.ndarray
    cam_quat_body: np.ndarray
    heading: float
    elevation: float
    clamped: bool
    pan: float
    tilt: float
    pan_des: float
    tilt_des: float

    @property
    def axis_world(self) -> np.ndarray:
        """Unit viewing direction of the camera in the world (-z column of ``R_world_cam``)."""
        return -self.R_world_cam[:, 2]


def _axis(heading: float, elevation: float) -> np.ndarray:
    ce = math.cos(elevation)
    return np.array([ce * math.cos(heading), ce * math.sin(heading), math.sin(elevation)])


def camera_axis(R_world_cam: np.ndarray) -> np.ndarray:
    """Viewing direction(s) of MuJoCo camera frame(s): minus the third column; shape (..., 3)."""
    return -np.asarray(R_world_cam, dtype=float)[..., :, 2]


def look_rotation(axis_world: np.ndarray, right_hint: np.ndarray | None = None) -> np.ndarray:
    """Camera frame (MuJoCo convention) looking along ``axis_world`` with a level horizon.

    The image right axis is ``normalise(axis x e_z)``, horizontal; the image up axis then has a
    non-negative world z component. Looking straight up or down the horizon is undefined: the
    right axis is then ``right_hint`` made horizontal (default world -y, i.e. as for a camera
    looking east).
    """
    a = np.asarray(axis_world, dtype=float)
    a = a / np.linalg.norm(a)
    right = np.array([a[1], -a[0], 0.0])  # a x e_z
    n = math.hypot(right[0], right[1])
    if n < 1e-9:
        hint = np.array([0.0, -1.0, 0.0]) if right_hint is None else np.asarray(right_hint, float)
        right = np.array([hint[0], hint[1], 0.0])
        n = math.hypot(right[0], right[1])
        if n < 1e-9:
            right, n = np.array([0.0, -1.0, 0.0]), 1.0
    right = right / n
    back = -a
    up = np.cross(back, right)
    return np.column_stack([right, up, back])


def mat_to_quat_wxyz(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z), w >= 0, of a rotation matrix (MuJoCo's mju_mat2Quat)."""
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).reshape(9))
    if q[0] < 0.0:
        q = -q
    return q


def camera_orientation(R_world_body: np.ndarray, heading_des: float, elevation_des: float,
                       limits: GimbalLimits = GimbalLimits(),
                       R_world_parent: np.ndarray | None = None) -> GimbalResult:
    """Orientation of the virtual camera for a desired world heading and elevation (Sec. IV-A).

    Args:
        R_world_body: (3, 3) attitude of the drone's FLU body frame (the cone's reference).
        heading_des: desired camera heading in the world [rad] (any winding).
        elevation_des: desired camera elevation in the world [rad].
        limits: the cone, relative to the body.
        R_world_parent: (3, 3) attitude of the camera's parent body, used only for
            ``cam_quat_body``; None when the camera hangs directly from the body.

    Returns:
        The actual orientation (clamped to the cone, horizon level) and the angles.
    """
    R_wb = np.asarray(R_world_body, dtype=float).reshape(3, 3)
    d_body = R_wb.T @ _axis(heading_des, elevation_des)
    pan_des = math.atan2(d_body[1], d_body[0])
    tilt_des = math.atan2(d_body[2], math.hypot(d_body[0], d_body[1]))
    pan = min(max(pan_des, -limits.pan_max), limits.pan_max)
    tilt = min(max(tilt_des, limits.tilt_min), limits.tilt_max)
    clamped = (pan != pan_des) or (tilt != tilt_des)
    if clamped:
        ct = math.cos(tilt)
        axis_world = R_wb @ np.array([ct * math.cos(pan), ct * math.sin(pan), math.sin(tilt)])
    else:
        axis_world = R_wb @ d_body
    # Degenerate (vertical axis): keep the horizon aligned with the body's right (-y) axis.
    R_wc = look_rotation(axis_world, right_hint=-R_wb[:, 1])
    a = -R_wc[:, 2]
    # Heading on the reference's winding (an unwrapped reference stays unwrapped).
    dh = math.atan2(a[1], a[0]) - heading_des
    heading = heading_des + wrap_angle(dh)
    elevation = math.asin(min(1.0, max(-1.0, a[2])))
    R_wp = R_wb if R_world_parent is None else np.asarray(R_world_parent, float).reshape(3, 3)
    quat = mat_to_quat_wxyz(R_wp.T @ R_wc)
    return GimbalResult(R_world_cam=R_wc, cam_quat_body=quat, heading=heading,
                        elevation=elevation, clamped=bool(clamped), pan=pan, tilt=tilt,
                        pan_des=pan_des, tilt_des=tilt_des)


class VirtualGimbal:
    """Applies :func:`camera_orientation` to a camera of an ``MjModel``.

    Each :meth:`apply` reads the body's attitude from ``data.xmat`` (the current kinematics),
    writes ``model.cam_quat[cam_id]`` and calls ``mj_camlight`` so that ``data.cam_xmat`` (what the
    renderer uses) is up to date at once; a later ``mj_step``/``mj_kinematics`` keeps it.

    Args:
        model: the MuJoCo model (its ``cam_quat`` is modified).
        camera: the camera's name.
        body: the body whose frame the cone is relative to; None: the root body of the camera's
            parent (``bebop2`` for ``camera_mount``).
        limits: the cone.
    """

    def __init__(self, model: mujoco.MjModel, camera: str = "onboard", body: str | None = None,
                 limits: GimbalLimits = GimbalLimits()) -> None:
        cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam_id < 0:
            raise GimbalError(f"the model has no camera named {camera!r}")
        if int(model.cam_mode[cam_id]) != int(mujoco.mjtCamLight.mjCAMLIGHT_FIXED):
            raise GimbalError(f"camera {camera!r} must have mode=\"fixed\" for the virtual gimbal "
                              "to set its orientation relative to its body")
        parent_id = int(model.cam_bodyid[cam_id])
        if body is None:
            body_id = int(model.body_rootid[parent_id])
        else:
            body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
            if body_id < 0:
                raise GimbalError(f"the model has no body named {body!r}")
        self.model = model
        self.cam_id = int(cam_id)
        self.parent_id = parent_id
        self.body_id = int(body_id)
        self.limits = limits
        self._quat0 = model.cam_quat[cam_id].copy()
        self.last: GimbalResult | None = None

    def reset(self) -> None:
        """Restore the camera's orientation from the model file and forget the last result."""
        self.model.cam_quat[self.cam_id] = self._quat0
        self.last = None

    def step(self, data: mujoco.MjData, heading_des: float, elevation_des: float) -> GimbalResult:
        """Point the camera (see :meth:`apply`); the controller-style name."""
        return self.apply(data, heading_des, elevation_des)

    def apply(self, data: mujoco.MjData, heading_des: float, elevation_des: float) -> GimbalResult:
        """Point the camera for the desired world heading and elevation [rad]; return the result."""
        R_wb = data.xmat[self.body_id].reshape(3, 3)
        R_wp = data.xmat[self.parent_id].reshape(3, 3)
        res = camera_orientation(R_wb, heading_des, elevation_des, self.limits, R_world_parent=R_wp)
        self.model.cam_quat[self.cam_id] = res.cam_quat_body
        mujoco.mj_camlight(self.model, data)
        self.last = res
        return res
