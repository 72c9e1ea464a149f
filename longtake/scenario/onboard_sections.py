"""The scenario's sections of the vehicle's onboard devices, read by
:class:`~longtake.scenario.parser.ScenarioParser`: ``sim.sensors`` (the sensor suite the estimator
fuses, docs/sensors.md) and ``camera`` (the camera model: ideal, eis or gimbal, docs/camera.md)."""
from __future__ import annotations

import math
from dataclasses import fields
from typing import Any

from ..sim.sensors.suite import SENSOR_NAMES, SensorsParams
from .reader import show as _show
from .reader import suggest as _suggest
from .specs import CameraModelSpec

__all__ = ["OnboardSections", "CAMERA_MODEL_KEYS", "GIMBAL_KEYS"]

CAMERA_MODEL_KEYS = ("model", "latency_s", "mode", "fisheye_fov_deg", "lens_tilt_deg", "gimbal")
GIMBAL_KEYS = ("rate_max_deg_s", "acc_max_deg_s2", "torque_max_n_m", "imu_rate_hz", "imu_delay_samples",
               "imu_angle_noise_deg", "imu_rate_noise_deg_s")


class OnboardSections:
    """The two sections' readers; the parser provides ``self.r`` (the typed reader) and
    ``self._wrap`` (a dataclass built with its errors named by the section)."""

    def sensors(self, node: Any) -> SensorsParams | None:
        """``sim.sensors``: ``none`` (no sensors) or a mapping of sensor name -> its parameters
        (each a mapping of its dataclass's fields, or ``none`` for a sensor the vehicle lacks;
        an unnamed sensor keeps its defaults)."""
        if node is None or node == "none":
            return None
        m = self.r.mapping(node, "sim.sensors", tuple(SENSOR_NAMES))
        out = {}
        for name, cls in SENSOR_NAMES.items():
            if name not in m:
                continue
            path = f"sim.sensors.{name}"
            v = m[name]
            if v is None or v == "none":
                if name == "imu":
                    raise self.r.error(path, "the IMU is required (the estimator propagates with it)")
                out[name] = None
                continue
            names = tuple(f.name for f in fields(cls))
            sub = self.r.mapping(v, path, names)
            kw: dict[str, Any] = {}
            for f, x in sub.items():
                if f == "field_world":
                    kw[f] = tuple(self.r.vec3(x, f"{path}.{f}").tolist())
                else:
                    kw[f] = self.r.number(x, f"{path}.{f}")
            try:
                out[name] = cls(**kw)
            except ValueError as e:
                raise self.r.error(path, str(e)) from None
        return SensorsParams(**out)

    def camera_model(self, node: Any) -> CameraModelSpec:
        """``camera: {model: ideal | eis | gimbal, latency_s, mode, fisheye_fov_deg, lens_tilt_deg,
        gimbal: {..}}`` (the eis keys, then the gimbal's, each read only for its model's use)."""
        import dataclasses

        from ..sim.camera import CAMERA_MODELS
        from ..sim.camera.params import EIS_MODES, EISParams, MechanicalGimbalParams

        if node is None:
            return CameraModelSpec()
        m = self.r.mapping(node, "camera", CAMERA_MODEL_KEYS)
        kw: dict[str, Any] = {}
        if "model" in m:
            v = m["model"]
            if not isinstance(v, str) or v not in CAMERA_MODELS:
                sug = _suggest(v, CAMERA_MODELS) if isinstance(v, str) else ""
                raise self.r.error("camera.model", f"expected one of {', '.join(CAMERA_MODELS)}{sug}, got {_show(v)}")
            kw["model"] = v
        eis: dict[str, Any] = {}
        if "latency_s" in m:
            eis["latency_s"] = self.r.number(m["latency_s"], "camera.latency_s", ge=0.0, le=0.5, unit="s")
        if "mode" in m:
            v = m["mode"]
            if not isinstance(v, str) or v not in EIS_MODES:
                sug = _suggest(v, tuple(EIS_MODES)) if isinstance(v, str) else ""
                raise self.r.error("camera.mode", f"expected one of {', '.join(EIS_MODES)}{sug}, got {_show(v)}")
            eis["mode"] = v
        if "fisheye_fov_deg" in m:
            eis["fisheye_fov"] = math.radians(self.r.number(m["fisheye_fov_deg"], "camera.fisheye_fov_deg", gt=0.0,
                                                            le=360.0, unit="deg"))
        if "lens_tilt_deg" in m:
            eis["lens_tilt"] = math.radians(self.r.number(m["lens_tilt_deg"], "camera.lens_tilt_deg", ge=-90.0,
                                                          le=90.0, unit="deg"))
        kw["eis"] = self._wrap("camera", EISParams, **eis)
        gim: dict[str, Any] = {}
        if m.get("gimbal") is not None:
            g = self.r.mapping(m["gimbal"], "camera.gimbal", GIMBAL_KEYS)
            deg = math.pi / 180
            for key, name, lo, hi, unit in (("rate_max_deg_s", "rate_max", 0.0, 3600.0, "deg/s"),
                                            ("acc_max_deg_s2", "acc_max", 0.0, 1e6, "deg/s^2"),
                                            ("imu_angle_noise_deg", "imu_angle_noise", None, 10.0, "deg"),
                                            ("imu_rate_noise_deg_s", "imu_rate_noise", None, 100.0, "deg/s")):
                if key in g:
                    bounds = {"ge": 0.0} if lo is None else {"gt": lo}
                    gim[name] = self.r.number(g[key], f"camera.gimbal.{key}", le=hi, unit=unit, **bounds) * deg
            if "imu_rate_hz" in g:
                gim["imu_rate_hz"] = self.r.number(g["imu_rate_hz"], "camera.gimbal.imu_rate_hz", gt=0.0, le=10_000.0,
                                                   unit="Hz")
            if "imu_delay_samples" in g:
                gim["imu_delay_samples"] = self.r.integer(g["imu_delay_samples"], "camera.gimbal.imu_delay_samples",
                                                          ge=0, le=100)
            base = MechanicalGimbalParams()
            if "torque_max_n_m" in g:
                t = self.r.number(g["torque_max_n_m"], "camera.gimbal.torque_max_n_m", gt=0.0, le=100.0, unit="N m")
                gim.update({ax: dataclasses.replace(getattr(base, ax), torque_max=t) for ax in ("yaw", "roll", "pitch")})
        kw["gimbal"] = self._wrap("camera.gimbal", MechanicalGimbalParams, **gim)
        return self._wrap("camera", CameraModelSpec, **kw)
