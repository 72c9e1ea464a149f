"""Parameters of the camera models (:mod:`longtake.sim.camera`), frozen and validated; no MuJoCo
here, so that the scenario loader (``longtake check``) reads them cheaply. Sources and
assumptions: the models' modules and docs/camera.md."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from . import CameraModelError

__all__ = ["EIS_MODES", "EISParams", "GimbalAxisParams", "MechanicalGimbalParams"]

#: ARSDK ardrone3 VideoStabilizationMode values: the axes stabilised
EIS_MODES = {"roll_pitch": (True, True), "pitch": (False, True), "roll": (True, False), "none": (False, False)}


@dataclass(frozen=True)
class EISParams:
    """The Bebop 2's digital stabilisation.

    latency_s: age of the attitude estimate the crop is turned with [s] (default 5 ms: an
        assumption; no measured value for the Bebop was found, gyro-based stabilisation is
        sensitive to a few ms, Karpenko et al. 2011).
    mode: the axes stabilised, one of ``EIS_MODES`` (ARSDK; default ``roll_pitch``).
    fisheye_fov: full angle the fisheye sees [rad] (default 180 deg; reviews give 180-186).
    lens_tilt: the lens axis' angle above the body's x axis [rad] (default -20 deg: the lens looks
        about 20 deg down, Paparazzi's Gazebo model pitches it 0.33 rad).
    """

    latency_s: float = 0.005
    mode: str = "roll_pitch"
    fisheye_fov: float = math.pi
    lens_tilt: float = math.radians(-20.0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.latency_s) and 0.0 <= self.latency_s <= 0.5):
            raise CameraModelError(f"camera.latency_s must lie in [0, 0.5] s, got {self.latency_s!r}")
        if self.mode not in EIS_MODES:
            raise CameraModelError(f"camera.mode must be one of {', '.join(EIS_MODES)}, got {self.mode!r}")
        if not (math.isfinite(self.fisheye_fov) and 0.0 < self.fisheye_fov <= 2 * math.pi):
            raise CameraModelError(f"camera.fisheye_fov_deg must lie in (0, 360] deg, got "
                                   f"{math.degrees(self.fisheye_fov)!r}")
        if not (math.isfinite(self.lens_tilt) and abs(self.lens_tilt) <= math.pi / 2):
            raise CameraModelError(f"camera.lens_tilt_deg must lie in [-90, 90] deg, got "
                                   f"{math.degrees(self.lens_tilt)!r}")


@dataclass(frozen=True)
class GimbalAxisParams:
    """One motor: gains kp [N m/rad], ki [N m/(rad s)], kd [N m s/rad]; inertia [kg m^2];
    torque_max [N m]; coupling [N m s/rad] to the body's rate; joint limits lower, upper [rad]."""

    kp: float
    ki: float
    kd: float
    inertia: float = 2e-4
    torque_max: float = 0.3
    coupling: float = 0.002
    lower: float = -math.inf
    upper: float = math.inf

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd", "coupling"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise CameraModelError(f"gimbal axis {name} must be a finite number >= 0, got {v!r}")
        for name in ("inertia", "torque_max"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise CameraModelError(f"gimbal axis {name} must be > 0, got {v!r}")
        if not (self.lower < self.upper) or math.isnan(self.lower) or math.isnan(self.upper):
            raise CameraModelError(f"gimbal axis limits need lower < upper, got {self.lower!r}, {self.upper!r}")


def _default_yaw() -> GimbalAxisParams:
    return GimbalAxisParams(0.3, 0.01245, 0.015)


def _default_roll() -> GimbalAxisParams:
    return GimbalAxisParams(0.8, 0.035, 0.02, lower=math.radians(-45.0), upper=math.radians(45.0))


def _default_pitch() -> GimbalAxisParams:
    return GimbalAxisParams(0.8, 0.01245, 0.015, lower=math.radians(-45.0), upper=math.radians(135.0))


@dataclass(frozen=True)
class MechanicalGimbalParams:
    """The gimbal (see the module docstring for the sources and assumptions).

    yaw, roll, pitch: the axes (pitch about the FLU y axis: positive tilts the view down, so its
    limits -45..+135 deg are PX4's -135..+45 deg of elevation); rate_max [rad/s],
    acc_max [rad/s^2]: the reference's limits; imu_rate_hz: the gimbal IMU's rate; imu_delay_samples:
    its age in samples; imu_angle_noise [rad], imu_rate_noise [rad/s]: its white noise (standard
    deviations); substep_s: the integration step [s]; seed: the IMU noise's seed.
    """

    yaw: GimbalAxisParams = field(default_factory=_default_yaw)
    roll: GimbalAxisParams = field(default_factory=_default_roll)
    pitch: GimbalAxisParams = field(default_factory=_default_pitch)
    rate_max: float = math.radians(120.0)
    acc_max: float = math.radians(700.0)
    imu_rate_hz: float = 250.0
    imu_delay_samples: int = 1
    imu_angle_noise: float = math.radians(0.01)
    imu_rate_noise: float = math.radians(0.08)
    substep_s: float = 0.001
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("rate_max", "acc_max", "imu_rate_hz", "substep_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise CameraModelError(f"camera.gimbal.{name} must be > 0, got {v!r}")
        for name in ("imu_angle_noise", "imu_rate_noise"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise CameraModelError(f"camera.gimbal.{name} must be >= 0, got {v!r}")
        if isinstance(self.imu_delay_samples, bool) or not isinstance(self.imu_delay_samples, int) \
                or not 0 <= self.imu_delay_samples <= 100:
            raise CameraModelError(f"camera.gimbal.imu_delay_samples must be a whole number in [0, 100], "
                                   f"got {self.imu_delay_samples!r}")
