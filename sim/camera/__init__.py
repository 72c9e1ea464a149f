"""Camera models of the onboard camera: which orientation the rendered view has (docs/camera.md).

Three models share one shape, ``reset()`` then ``step(R_true, R_est, heading_cmd, elevation_cmd)
-> CameraPose`` once per control step T_S:

- ``ideal`` (:mod:`.ideal`): the paper's virtual gimbal, turned with the vehicle's *true* attitude
  (:func:`longtake.sim.gimbal.camera_orientation`); a perfectly stabilised image.
- ``eis`` (:mod:`.eis`, the default; the Bebop 2): a crop of a body-fixed fisheye turned with the
  *estimated* attitude, delayed by a latency, on the axes of a stabilisation mode; yaw is never
  stabilised.
- ``gimbal`` (:mod:`.gimbal`): a mechanical three-axis gimbal (yaw, roll, pitch), each axis a motor
  with inertia, PID, torque and rate limits, viscous coupling to the body and its own IMU.

The rendering effects of a moving camera (rolling shutter, motion blur) are in :mod:`.effects`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import LongtakeError

__all__ = ["CAMERA_MODELS", "CameraModelError", "CameraPose", "FLU_TO_CAM", "euler_zyx", "make_camera_model", "rot_x", "rot_y",
           "rot_z"]

#: camera models selectable by name (scenario ``camera.model``, ``run --camera``)
CAMERA_MODELS = ("ideal", "eis", "gimbal")

#: columns of a MuJoCo camera frame (right, up, back) in a forward-left-up frame: a camera whose
#: FLU frame is R has ``R_world_cam = R @ FLU_TO_CAM``
FLU_TO_CAM = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


class CameraModelError(LongtakeError, ValueError):
    """Parameters of a camera model out of their range (the message names the field)."""


@dataclass(frozen=True, slots=True)
class CameraPose:
    """The rendered camera of one control step.

    R_world_cam: (3, 3) its frame in the world (MuJoCo convention: columns right, up, back);
    clamped: the command was moved onto a limit (the cone, a joint limit);
    out_of_image: part of the view lies outside what the lens sees (EIS: the fisheye's circle).
    """

    R_world_cam: np.ndarray
    clamped: bool
    out_of_image: bool = False


def rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def euler_zyx(R: np.ndarray) -> tuple[float, float, float]:
    """(yaw, pitch, roll) [rad] of ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (FLU body in ENU world)."""
    import math

    yaw = math.atan2(R[1, 0], R[0, 0])
    pitch = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    roll = math.atan2(R[2, 1], R[2, 2])
    return yaw, pitch, roll


def make_camera_model(model: str, *, eis=None, gimbal=None, dt: float = 0.005, limits=None,
                      fovy: float = 0.8726646259971648, aspect: float = 16 / 9):
    """The camera model ``model`` (one of ``CAMERA_MODELS``) with its parameters (``eis``: an
    :class:`~.params.EISParams`, ``gimbal``: a :class:`~.params.MechanicalGimbalParams`; None: the
    defaults), at the control period ``dt`` [s]; ``limits``: the cone (ideal, eis); ``fovy``
    [rad] and ``aspect``: the rendered view (eis: the crop)."""
    from ..gimbal import GimbalLimits

    limits = GimbalLimits() if limits is None else limits
    if model == "ideal":
        from .ideal import IdealCamera

        return IdealCamera(limits)
    if model == "eis":
        from .eis import EISCamera
        from .params import EISParams

        return EISCamera(eis or EISParams(), dt, limits, fovy, aspect)
    if model == "gimbal":
        from .gimbal import MechanicalGimbal
        from .params import MechanicalGimbalParams

        return MechanicalGimbal(gimbal or MechanicalGimbalParams(), dt)
    raise CameraModelError(f"camera.model must be one of {', '.join(CAMERA_MODELS)}, got {model!r}")
