"""The validated scenario's typed, frozen parts (docs/design.md "Scenario file").

The flight plan itself is a :class:`longtake.planning.FlightPlan`; this module holds what a run
needs around it: wind and gusts, render settings, simulation rates, the camera controller, the
``expect:`` bounds, and :class:`Scenario`, which bundles them. Each dataclass validates itself on
construction and raises :class:`~longtake.errors.ScenarioError` naming the field.

To add a field: give the dataclass an attribute with its default and check it in
``__post_init__``; then read it from the YAML in ``parser.py`` (add the key to the section's
``*_KEYS`` tuple and a branch in the section's method).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ScenarioError
from ..planning.flight_plan import FlightPlan
from ..sim.camera import CAMERA_MODELS
from ..sim.camera.params import EISParams, MechanicalGimbalParams
from ..control.yaw_limits import YawLimits
from ..sim.sensors import SensorNoise
from ..sim.sensors.suite import SensorsParams

__all__ = [
    "Scenario",
    "WindSpec",
    "RenderSpec",
    "SimSpec",
    "CameraControlSpec",
    "CameraModelSpec",
    "ExpectSpec",
    "BudgetSpec",
    "CONTROLLERS",
    "EXPECT_METRICS",
]

#: camera controllers selectable by name: undersampled MPC with first-order hold (the
#: paper's), the same with zero-order hold, full-rate MPC at T_S, a non-predictive PD tracker.
from ..control.controllers import CONTROLLERS  # noqa: E402  (the one table of the names)


# --------------------------------------------------------------------------- typed objects
def _vec3_or_raise(x, what: str) -> np.ndarray:
    a = np.asarray(x, dtype=float).reshape(-1)
    if a.size != 3 or not np.all(np.isfinite(a)):
        raise ScenarioError(f"expected 3 finite numbers, got {x!r}", field=what)
    a = a.copy()
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class WindSpec:
    """Wind: a mean plus optional seeded gusts, world frame ENU.

    mean: (3,) mean wind [m/s].  gust_intensity: RMS of each gust component [m/s] (0: none).
    gust_time_constant: correlation time of the first-order (Dryden-like) gust filter [s].
    seed: seed of the gusts' ``numpy.random.Generator``.
    """

    mean: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gust_intensity: float = 0.0
    gust_time_constant: float = 2.0
    seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean", _vec3_or_raise(self.mean, "wind.mean"))
        if not (math.isfinite(self.gust_intensity) and self.gust_intensity >= 0):
            raise ScenarioError(f"must be >= 0, got {self.gust_intensity}", field="wind.gusts.intensity")
        if not (math.isfinite(self.gust_time_constant) and self.gust_time_constant > 0):
            raise ScenarioError(f"must be > 0, got {self.gust_time_constant}", field="wind.gusts.time_constant_s")

    @property
    def has_gusts(self) -> bool:
        return self.gust_intensity > 0.0


@dataclass(frozen=True)
class RenderSpec:
    """Onboard video settings. width, height [px] (even, for H.264); fps [1/s];
    quality: shadows, reflections and multisampling on (slow on a CPU); enabled: render at all;
    rolling_shutter_s: the sensor's readout time, top row to bottom (0: a global shutter);
    exposure_s: the exposure time of the motion blur (0: none); both warps of the one render
    (``sim/camera/effects.py``), off by default (their cost: bench/results/camera.md)."""

    width: int = 640
    height: int = 360
    fps: int = 30
    quality: bool = False
    enabled: bool = True
    rolling_shutter_s: float = 0.0
    exposure_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if not (isinstance(v, int) and 16 <= v <= 7680 and v % 2 == 0):
                raise ScenarioError(f"must be an even whole number of pixels in [16, 7680], got {v!r}", field=f"render.{name}")
        if not (isinstance(self.fps, int) and 1 <= self.fps <= 240):
            raise ScenarioError(f"must be a whole number of frames per second in [1, 240], got {self.fps!r}", field="render.fps")
        for name in ("rolling_shutter_s", "exposure_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0.0 <= v <= 1.0 / self.fps):
                raise ScenarioError(f"must lie in [0, 1 / fps] = [0, {1.0 / self.fps:.4g}] s, got {v!r}",
                                    field=f"render.{name}")


def _is_multiple(a: float, b: float) -> bool:
    n = round(a / b)
    return n >= 1 and abs(a - n * b) <= 1e-9 * max(a, b)


#: what the controllers see of the vehicle's state (``sim.estimator``): the EKF's estimate from the
#: sensors, the true state, or the true state with white noise (``sim.sensor_noise``)
ESTIMATORS = ("ekf", "truth", "noisy_state")

#: what the position loop knows of the wind (``sim.wind_estimate``)
WIND_ESTIMATES = ("observer", "true_mean", "none")


@dataclass(frozen=True)
class SimSpec:
    """Simulation rates and model error.

    physics_dt: MuJoCo step [s]; control_dt: T_S, the control period [s], a whole multiple of
    physics_dt; mpc_dt: T_MPC = N T_S [s], a whole multiple of control_dt; mass_error: relative
    error of the controller's mass (0.1: the vehicle is 10 % heavier than the controller
    believes); duration_margin_s: flown time after the planned end [s]; sensor_noise: noise on
    the state the controllers see (YAML ``sensor_noise: {position_m, velocity_m_s, attitude_deg,
    rate_deg_s}``); wind_estimate: the wind the position loop's drag feedforward uses, one of
    ``WIND_ESTIMATES``: ``observer`` (estimated online from the drag model,
    control/wind_observer.py; the default, but with ``limits.drag: 0``, where the wind does not
    act on the model and the default is ``none``), ``true_mean`` (told the scenario's true mean wind:
    the paper's idealisation) or ``none`` (zero; the integral term alone); wind_observer_s: the
    observer's time constant [s]; yaw_limits: the vehicle's yaw rate [rad/s] and acceleration
    [rad/s^2] limits (YAML ``yaw_rate_max_deg_s``, default 100, the Bebop 2's max rotation speed
    setting, 10-200; ``yaw_acc_max_deg_s2``, default 1000; control/yaw_limits.py); sensors:
    the vehicle's sensors (``SensorsParams``; None: ``sensors: none``, no sensors); estimator: one
    of ``ESTIMATORS`` or None (unset: ``noisy_state`` when ``sensor_noise`` is set, else
    ``truth``; :attr:`estimator_used`).
    """

    physics_dt: float = 0.001
    control_dt: float = 0.005
    mpc_dt: float = 0.1
    mass_error: float = 0.0
    duration_margin_s: float = 2.0
    sensor_noise: SensorNoise = field(default_factory=SensorNoise)
    wind_estimate: str = "observer"
    wind_observer_s: float = 0.3
    yaw_limits: YawLimits = field(default_factory=YawLimits)
    sensors: SensorsParams | None = field(default_factory=SensorsParams)
    estimator: str | None = None

    @property
    def estimator_used(self) -> str:
        """The estimator the flight uses (``estimator``, or what its absence means)."""
        if self.estimator is not None:
            return self.estimator
        return "noisy_state" if self.sensor_noise.enabled else "truth"

    def __post_init__(self) -> None:
        if self.estimator is not None and self.estimator not in ESTIMATORS:
            raise ScenarioError(f"expected one of {', '.join(ESTIMATORS)}, got {self.estimator!r}",
                                field="sim.estimator")
        if self.estimator == "ekf" and self.sensors is None:
            raise ScenarioError("ekf needs sensors to fuse, and sim.sensors is none", field="sim.estimator")
        if self.wind_estimate not in WIND_ESTIMATES:
            raise ScenarioError(f"expected one of {', '.join(WIND_ESTIMATES)}, got {self.wind_estimate!r}",
                                field="sim.wind_estimate")
        if not (math.isfinite(self.wind_observer_s) and self.wind_observer_s >= 2 * self.control_dt):
            raise ScenarioError(f"must be at least 2 sim.control_dt ({2 * self.control_dt:g} s), got "
                                f"{self.wind_observer_s}", field="sim.wind_observer_s")
        for name in ("physics_dt", "control_dt", "mpc_dt"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ScenarioError(f"must be > 0 s, got {v}", field=f"sim.{name}")
        if self.physics_dt > 0.01:
            raise ScenarioError(f"must be at most 0.01 s for a stable quadrotor, got {self.physics_dt}", field="sim.physics_dt")
        if not _is_multiple(self.control_dt, self.physics_dt):
            raise ScenarioError(
                f"must be a whole multiple of sim.physics_dt ({self.physics_dt} s), got {self.control_dt} s",
                field="sim.control_dt",
            )
        if not _is_multiple(self.mpc_dt, self.control_dt):
            raise ScenarioError(
                f"must be a whole multiple of sim.control_dt ({self.control_dt} s), got {self.mpc_dt} s",
                field="sim.mpc_dt",
            )
        if not (math.isfinite(self.mass_error) and -0.5 < self.mass_error < 0.5):
            raise ScenarioError(f"must be a relative error in (-0.5, 0.5), got {self.mass_error}", field="sim.mass_error")
        if not (math.isfinite(self.duration_margin_s) and self.duration_margin_s >= 0):
            raise ScenarioError(f"must be >= 0 s, got {self.duration_margin_s}", field="sim.duration_margin_s")
        if self.sensors is not None and self.estimator_used == "ekf":   # the sensors fly: their rates
            for name in ("imu", "gps", "barometer", "magnetometer", "range_finder", "optical_flow"):
                sp = getattr(self.sensors, name)
                rate = None if sp is None else sp.rate_hz
                if rate is None:
                    continue
                if name == "imu" and abs(rate * self.control_dt - 1.0) > 1e-9:
                    raise ScenarioError(f"the IMU samples at the control rate ({1.0 / self.control_dt:g} Hz), got "
                                        f"{rate:g} Hz", field="sim.sensors.imu.rate_hz")
                if not _is_multiple(1.0 / rate, self.control_dt):
                    raise ScenarioError(f"its period must be a whole multiple of sim.control_dt "
                                        f"({self.control_dt:g} s), got {rate:g} Hz", field=f"sim.sensors.{name}.rate_hz")

    @property
    def physics_steps_per_control(self) -> int:
        return int(round(self.control_dt / self.physics_dt))

    @property
    def control_steps_per_mpc(self) -> int:
        """N, the undersampling ratio T_MPC / T_S (Sec. IV-B)."""
        return int(round(self.mpc_dt / self.control_dt))


@dataclass(frozen=True)
class CameraControlSpec:
    """Camera controller by name (one of ``CONTROLLERS``) and its tuning file (None: the default).

    reference_filter_hz: cutoff [Hz] of the zero-phase low-pass applied to the heading reference
    the predictive controllers preview (the reference is known ahead, so it is filtered without
    lag, as the elevation is); 0 feeds them the raw reference. The PD tracker, which previews
    nothing, always gets the raw reference.
    """

    controller: str = "foh_mpc"
    tuning: Path | None = None
    reference_filter_hz: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.reference_filter_hz) and self.reference_filter_hz >= 0):
            raise ScenarioError(f"must be >= 0 Hz (0: no filter), got {self.reference_filter_hz}",
                                field="camera_control.reference_filter_hz")
        if self.controller not in CONTROLLERS:
            raise ScenarioError(
                f"unknown controller {self.controller!r}; expected one of {', '.join(CONTROLLERS)}",
                field="camera_control.controller",
            )
        if self.tuning is not None:
            object.__setattr__(self, "tuning", Path(self.tuning))


@dataclass(frozen=True)
class CameraModelSpec:
    """The onboard camera's model (YAML ``camera:``; docs/camera.md): ``model`` one of
    ``CAMERA_MODELS`` (``eis``, the Bebop 2's digital stabilisation, by default; ``ideal``, the
    paper's virtual gimbal; ``gimbal``, a mechanical three-axis gimbal) and the parameters of the
    ``eis`` and ``gimbal`` models (each used only by its model)."""

    model: str = "eis"
    eis: EISParams = field(default_factory=EISParams)
    gimbal: MechanicalGimbalParams = field(default_factory=MechanicalGimbalParams)

    def __post_init__(self) -> None:
        if self.model not in CAMERA_MODELS:
            raise ScenarioError(f"expected one of {', '.join(CAMERA_MODELS)}, got {self.model!r}", field="camera.model")


#: each ``expect:`` key -> (metrics.json path, "max" or "min"): the metric must stay below
#: (``max``) or above (``min``) the bound.
EXPECT_METRICS: dict[str, tuple[str, str]] = {
    "framing_rms_deg": ("flight.framing_rms_deg", "max"),
    "framing_max_deg": ("flight.framing_max_deg", "max"),
    "framing_rms_px": ("flight.framing_rms_px", "max"),
    "jolt_max": ("flight.jolt_score", "max"),
    "tracking_rms_m": ("flight.tracking_rms_m", "max"),
    "duration_max_s": ("plan.duration_s", "max"),
    "corridor_excursion_max_m": ("plan.corridor_excursion_m", "max"),
    "real_time_factor_min": ("flight.real_time_factor", "min"),
}


@dataclass(frozen=True)
class ExpectSpec:
    """Bounds the scenario's regression test holds it to (None: not checked); see ``EXPECT_METRICS``."""

    framing_rms_deg: float | None = None
    framing_max_deg: float | None = None
    framing_rms_px: float | None = None
    jolt_max: float | None = None
    tracking_rms_m: float | None = None
    duration_max_s: float | None = None
    corridor_excursion_max_m: float | None = None
    real_time_factor_min: float | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if v is not None and not (math.isfinite(v) and v >= 0):
                raise ScenarioError(f"must be a finite number >= 0, got {v}", field=f"expect.{f.name}")

    def bounds(self) -> dict[str, float]:
        """The bounds that are set, by ``expect:`` key."""
        return {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None}

    def violations(self, metrics: dict) -> list[str]:
        """One message per bound that ``metrics`` (the nested metrics.json object) breaks or lacks."""
        out = []
        for key, bound in self.bounds().items():
            path, kind = EXPECT_METRICS[key]
            node: Any = metrics
            for part in path.split("."):
                node = node.get(part) if isinstance(node, dict) else None
            if node is None:
                out.append(f"{path}: missing from the metrics (expect.{key} = {bound})")
                continue
            value = float(node)
            ok = value <= bound if kind == "max" else value >= bound
            if not (ok and math.isfinite(value)):
                rel = "<=" if kind == "max" else ">="
                out.append(f"{path} = {value:.6g}, expected {rel} {bound} (expect.{key})")
        return out


@dataclass(frozen=True)
class BudgetSpec:
    """What one plan or run may cost (YAML ``budget:``; ``--budget KEY=N`` on the command line).

    Checked before anything is sampled, simulated or written (``longtake.budget``); the defaults
    are what a laptop survives: about an hour of flight, a few hundred MB of files.

    samples_max: rows of any one CSV (samples.csv at 50 Hz, flight.csv at 1 / T_S).
    frames_max: frames of the onboard video.
    physics_steps_max: MuJoCo steps of the flight.
    bytes_max: bytes the outputs take on disk, and the flight log in memory, together (estimated).
    """

    samples_max: int = 1_000_000
    frames_max: int = 120_000
    physics_steps_max: int = 5_000_000
    bytes_max: int = 2 * 1024**3

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ScenarioError(f"must be a whole number >= 1, got {v!r}", field=f"budget.{f.name}")


@dataclass(frozen=True)
class Scenario:
    """A validated scenario file. ``path`` is the file as given; ``plan`` is in SI units and radians.

    geo_home: the WGS-84 origin of the ENU frame, (lat_deg, lon_deg, alt_m), from ``geo: {home:
    [..]}`` (written by ``longtake import``; ``longtake export`` needs it); None: not given.
    camera: the camera *controller* (YAML ``camera_control:``); camera_model: the camera itself
    (YAML ``camera:``).
    """

    name: str
    description: str
    path: Path | None
    plan: FlightPlan
    wind: WindSpec
    seed: int
    render: RenderSpec
    sim: SimSpec
    camera: CameraControlSpec
    expect: ExpectSpec
    budget: BudgetSpec = field(default_factory=BudgetSpec)
    geo_home: tuple[float, float, float] | None = None
    camera_model: CameraModelSpec = field(default_factory=CameraModelSpec)

    @property
    def pois(self) -> dict[str, np.ndarray]:
        return dict(self.plan.pois)

    def check_flight(self) -> None:
        """Refuse the settings only a flight reads that cannot be flown (``run`` and ``check``
        call it; ``plan`` flies nothing and does not).

        Raises:
            ScenarioError: ``sim.wind_estimate: observer`` asked for with ``limits.drag: 0``.
        """
        if self.sim.wind_estimate == "observer" and not self.plan.limits.drag > 0:
            raise ScenarioError("the wind observer needs limits.drag > 0 (with no drag the wind does not act on the "
                                "model, so there is nothing to observe); leave sim.wind_estimate out or set it to none "
                                "or true_mean", file=None if self.path is None else str(self.path),
                                field="sim.wind_estimate")
