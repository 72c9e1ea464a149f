"""What the sensors sample: the vehicle's true state at a control step, with the mean
acceleration over the step that ended there."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class Truth:
    """t [s]; position, velocity world ENU [m], [m/s]; R_world_body (3, 3); omega_body [rad/s];
    accel_world: mean acceleration over the last control period [m/s^2]; ground_z: height of
    the ground below [m]."""

    t: float
    position: np.ndarray
    velocity: np.ndarray
    R_world_body: np.ndarray
    omega_body: np.ndarray
    accel_world: np.ndarray
    ground_z: float = 0.0
