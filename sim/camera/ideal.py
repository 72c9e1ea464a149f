"""The ideal camera: the paper's virtual gimbal turned with the vehicle's true attitude (Sec. IV-A).

The orientation is :func:`longtake.sim.gimbal.camera_orientation` of the true attitude: the
commanded heading (its pan relative to the body clamped to the cone), the commanded elevation and
a level horizon, whatever the body does. No drone has this camera; it is the paper's
idealisation, kept for reproduction (``camera.model: ideal``, ``run --camera ideal``).
"""
from __future__ import annotations

import numpy as np

from ..gimbal import GimbalLimits, camera_orientation
from . import CameraPose

__all__ = ["IdealCamera"]


class IdealCamera:
    """``reset()``, ``step(R_true, R_est, heading_cmd, elevation_cmd) -> CameraPose``; ``R_est``
    is ignored (the ideal camera knows the true attitude)."""

    name = "ideal"

    def __init__(self, limits: GimbalLimits = GimbalLimits()) -> None:
        self.limits = limits

    def reset(self) -> None:
        """Nothing to forget: the ideal camera has no state."""

    def step(self, R_true: np.ndarray, R_est: np.ndarray, heading_cmd: float, elevation_cmd: float) -> CameraPose:
        g = camera_orientation(R_true, heading_cmd, elevation_cmd, self.limits)
        return CameraPose(g.R_world_cam, g.clamped, False)
