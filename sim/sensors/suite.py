"""The vehicle's sensors together, each at its own rate on the control grid.

A sensor of rate f samples at the control steps k with k mod (1 / (f T_S)) = 0; its period must
be a whole multiple of T_S (checked, as dm_control's ``compute_n_steps`` checks the physics
step). The IMU samples at every control step (its 1 kHz on the Bebop is decimated onboard to the
rate the estimator runs at: docs/sensors.md); the others at 5-50 Hz.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from longtake.sim.errors import RateError

from .barometer import Barometer, BarometerParams, BaroReading
from .gps import Gps, GpsParams, GpsReading
from .imu import Imu, ImuParams, ImuReading
from .magnetometer import Magnetometer, MagnetometerParams, MagReading
from .optical_flow import FlowReading, OpticalFlow, OpticalFlowParams
from .range_finder import RangeFinder, RangeFinderParams, RangeReading
from .truth import Truth

__all__ = ["SensorsParams", "Readings", "SensorSuite", "SENSOR_NAMES"]

#: scenario names of the sensors (``sim.sensors.<name>``) -> parameter class
SENSOR_NAMES = {"imu": ImuParams, "gps": GpsParams, "barometer": BarometerParams, "magnetometer": MagnetometerParams,
                "range_finder": RangeFinderParams, "optical_flow": OpticalFlowParams}


@dataclass(frozen=True)
class SensorsParams:
    """Each sensor's parameters (None: the vehicle has no such sensor; the IMU is required)."""

    imu: ImuParams = field(default_factory=ImuParams)
    gps: GpsParams | None = field(default_factory=GpsParams)
    barometer: BarometerParams | None = field(default_factory=BarometerParams)
    magnetometer: MagnetometerParams | None = field(default_factory=MagnetometerParams)
    range_finder: RangeFinderParams | None = field(default_factory=RangeFinderParams)
    optical_flow: OpticalFlowParams | None = field(default_factory=OpticalFlowParams)

    def __post_init__(self) -> None:
        if not isinstance(self.imu, ImuParams):
            raise ValueError("SensorsParams.imu is required (the estimator propagates with it)")


@dataclass(slots=True)
class Readings:
    """What the sensors gave at one control step (None / empty: nothing new)."""

    imu: ImuReading
    gps: list[GpsReading]
    baro: BaroReading | None = None
    mag: MagReading | None = None
    range: RangeReading | None = None
    flow: FlowReading | None = None


def _period_steps(rate_hz: float, dt: float, what: str) -> int:
    n = round(1.0 / (rate_hz * dt))
    if n < 1 or abs(n * rate_hz * dt - 1.0) > 1e-6:
        raise RateError(f"sim.sensors.{what}.rate_hz = {rate_hz:g} Hz: its period must be a whole multiple of the "
                        f"control period {dt:g} s")
    return n


class SensorSuite:
    """``reset()``, then ``step(k, truth) -> Readings`` at every control step ``k``."""

    def __init__(self, params: SensorsParams, control_dt: float, seed: int = 0) -> None:
        self.params = p = params
        self.dt = float(control_dt)
        if p.imu.rate_hz is not None and _period_steps(p.imu.rate_hz, self.dt, "imu") != 1:
            raise RateError(f"sim.sensors.imu.rate_hz = {p.imu.rate_hz:g} Hz: the IMU samples at the control rate "
                            f"({1.0 / self.dt:g} Hz)")
        self.imu = Imu(p.imu, self.dt, seed)
        self.gps = Gps(p.gps, seed) if p.gps is not None else None
        self.baro = Barometer(p.barometer, seed) if p.barometer is not None else None
        self.mag = Magnetometer(p.magnetometer, seed) if p.magnetometer is not None else None
        self.range = RangeFinder(p.range_finder, seed) if p.range_finder is not None else None
        self.flow = OpticalFlow(p.optical_flow, seed) if p.optical_flow is not None else None
        self.every = {name: _period_steps(getattr(p, key).rate_hz, self.dt, key)
                      for name, key in (("gps", "gps"), ("baro", "barometer"), ("mag", "magnetometer"),
                                        ("range", "range_finder"), ("flow", "optical_flow"))
                      if getattr(p, key) is not None}
        self.reset()

    def reset(self) -> None:
        for s in (self.imu, self.gps, self.baro, self.mag, self.range, self.flow):
            if s is not None:
                s.reset()

    def step(self, k: int, truth: Truth) -> Readings:
        ev = self.every
        out = Readings(self.imu.sample(truth), [])
        if self.gps is not None:
            if k % ev["gps"] == 0:
                self.gps.sample(truth)
            out.gps = self.gps.deliver(truth.t)
        if self.baro is not None and k % ev["baro"] == 0:
            out.baro = self.baro.sample(truth)
        if self.mag is not None and k % ev["mag"] == 0:
            out.mag = self.mag.sample(truth)
        if self.range is not None and k % ev["range"] == 0:
            out.range = self.range.sample(truth)
        if self.flow is not None and k % ev["flow"] == 0:
            out.flow = self.flow.sample(truth)
        return out
