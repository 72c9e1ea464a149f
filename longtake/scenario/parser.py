"""The scenario schema: which keys each section takes, and the parser that turns the YAML
document into a validated :class:`~longtake.scenario.Scenario`.

To add a field: add its key to the section's ``*_KEYS`` tuple below, read it in the section's
method of :class:`ScenarioParser` with the typed reader (``self.r.number(v, "sim.key", ...)``
names the field path in every error), and pass it to the section's dataclass (``specs.py``).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from ..budget import WAYPOINTS_MAX
from ..errors import LongtakeError, ScenarioError, printable_path
from ..planning.composition import frame_offset
from ..planning.flight_plan import (GROUND_Z_M, AngleBehaviour, AngleMode, FlightPlan, Limits, PlanError, Waypoint,
                                    WaypointType)
from ..control.yaw_limits import YawLimits
from ..sim.sensors import SensorNoise
from .reader import Reader
from .schema import LIMIT_KEYS, LIMITS, SPEED_RANGE
from .reader import join as _join
from .reader import show as _show
from .reader import suggest as _suggest
from .specs import (CONTROLLERS, ESTIMATORS, WIND_ESTIMATES, BudgetSpec, CameraControlSpec, ExpectSpec, RenderSpec, Scenario,
                    SimSpec, WindSpec)
from .onboard_sections import OnboardSections
from .world_section import parse_world
from .yaml_loader import load_yaml

__all__ = ["ScenarioParser", "parse_scenario"]


TOP_KEYS = (
    "name", "description", "limits", "wind", "horizon", "pois", "waypoints",
    "seed", "render", "sim", "camera_control", "expect", "smooth_transition", "budget", "geo", "world", "camera",
)
#: smooth camera transitions (Sec. II): the paper's cubic or the acceleration-continuous quintic
SMOOTH_TRANSITIONS = {"cubic": 3, "quintic": 5}
WAYPOINT_KEYS = (
    "name", "position", "type", "radius", "speed", "corridor", "heading", "elevation",
    "heading_deg", "elevation_deg",
)
LEG_KEYS = ("speed", "corridor", "heading", "elevation")
#: keys each camera mode takes (besides ``mode``), and which of them it requires
MODE_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "constant": (("deg",), ("deg",)),
    "ramp": (("from_deg", "to_deg"), ("to_deg",)),
    "tangent": ((), ()),
    "poi": (("poi", "frame_at"), ("poi",)),
    "smooth": (("to_deg",), ()),
}
WIND_KEYS = ("mean", "gusts")
GUST_KEYS = ("intensity", "time_constant_s", "seed")
RENDER_KEYS = ("width", "height", "fps", "quality", "enabled", "markers", "rolling_shutter_s", "exposure_s")
SIM_KEYS = ("physics_dt", "control_dt", "mpc_dt", "mass_error", "duration_margin_s", "sensor_noise", "wind_estimate",
            "wind_observer_s", "yaw_rate_max_deg_s", "yaw_acc_max_deg_s2", "sensors", "estimator")
NOISE_KEYS = ("position_m", "velocity_m_s", "attitude_deg", "rate_deg_s")
CAMERA_KEYS = ("controller", "tuning", "reference_filter_hz")
EXPECT_KEYS = tuple(f.name for f in fields(ExpectSpec))
GEO_KEYS = ("home",)
BUDGET_KEYS = tuple(f.name for f in fields(BudgetSpec))

# Physical ranges of the numeric fields, in the file's units: what a quadcopter and its camera
# can do, wide enough for any real plan, narrow enough that the planner's arithmetic stays finite
# and a plan's size stays bounded (the budget, ``budget:``, bounds the rest after planning).
#: every waypoint and POI lies within this distance of the first waypoint, and the first within
#: it of the origin [m]
WORLD_RADIUS_M = 100_000.0
#: camera angles (heading, ramps' ends, the start's heading) [deg]: ten turns either way
ANGLE_MAX_DEG = 3600.0
#: autonext radius and corridor radius [m]
RADIUS_RANGE_M = (0.01, WORLD_RADIUS_M)
#: mean wind and gust intensity [m/s]
WIND_MAX = 50.0
#: seeds: what a numpy Generator takes without a second thought
SEED_MAX = 2**63 - 1


class ScenarioParser(OnboardSections):
    def __init__(self, file: str, base_dir: Path) -> None:
        self.r = Reader(file)
        self.file = file
        self.base_dir = base_dir
        self._render_spec = RenderSpec()

    # -- helpers ------------------------------------------------------------
    def _wrap(self, path: str, fn, *args, **kwargs):
        """Build a validated dataclass; re-raise its own error with the field path and file."""
        try:
            return fn(*args, **kwargs)
        except PlanError as e:
            raise self.r.error(path, str(e)) from None
        except ScenarioError as e:
            raise ScenarioError(e.message, file=self.file, field=e.field or path) from None

    def _position(self, node: Any, path: str, origin: np.ndarray | None) -> np.ndarray:
        """A position [m] within ``WORLD_RADIUS_M`` of ``origin`` (the first waypoint; None: of (0, 0, 0))."""
        p = self.r.vec3(node, path)
        ref = np.zeros(3) if origin is None else origin
        d = math.hypot(*(float(a) - float(b) for a, b in zip(p, ref)))  # Python floats: no overflow warning
        if not d <= WORLD_RADIUS_M:
            whom = "the origin (0, 0, 0)" if origin is None else "the first waypoint"
            raise self.r.error(path, f"lies {d:.4g} m from {whom}; the world is {WORLD_RADIUS_M / 1000:g} km in "
                                     f"radius around the first waypoint (a typo in a coordinate?)")
        return p

    # -- sections -----------------------------------------------------------
    def budget(self, node: Any) -> BudgetSpec:
        if node is None:
            return BudgetSpec()
        m = self.r.mapping(node, "budget", BUDGET_KEYS)
        kw = {k: self.r.integer(v, f"budget.{k}", ge=1, le=2**53, what="a whole number") for k, v in m.items()}
        return self._wrap("budget", BudgetSpec, **kw)

    def limits(self, node: Any) -> Limits:
        if node is None:
            return Limits()
        m = self.r.mapping(node, "limits", (*LIMIT_KEYS, "clearance_m"))
        kw: dict[str, float] = {}
        for f in LIMITS:
            if f.key in m:
                kw[f.attr] = f.from_file(self.r.number(m[f.key], f"limits.{f.key}", ge=f.low, le=f.high, unit=f.unit))
        if "clearance_m" in m:       # None by default: the vehicle's radius plus a margin (not in the table)
            kw["clearance_m"] = self.r.number(m["clearance_m"], "limits.clearance_m", ge=0.0, le=100.0, unit="m")
        return self._wrap("limits", Limits, **kw)

    def wind(self, node: Any, seed: int) -> WindSpec:
        if node is None:
            return WindSpec(seed=seed)
        if isinstance(node, list):
            return self._wrap("wind", WindSpec, mean=self.r.vec3(node, "wind", unit="m/s", bound=WIND_MAX), seed=seed)
        if not isinstance(node, dict):
            raise self.r.error(
                "wind", f"expected a mean wind [x, y, z] [m/s] or a mapping {{mean: [..], gusts: {{..}}}}, got {_show(node)}"
            )
        m = self.r.mapping(node, "wind", WIND_KEYS)
        mean = self.r.vec3(m["mean"], "wind.mean", unit="m/s", bound=WIND_MAX) if "mean" in m else np.zeros(3)
        kw: dict[str, Any] = {"mean": mean, "seed": seed}
        if m.get("gusts") is not None:
            g = self.r.mapping(m["gusts"], "wind.gusts", GUST_KEYS, required=("intensity",))
            kw["gust_intensity"] = self.r.number(g["intensity"], "wind.gusts.intensity", ge=0.0, le=WIND_MAX, unit="m/s")
            if "time_constant_s" in g:
                kw["gust_time_constant"] = self.r.number(g["time_constant_s"], "wind.gusts.time_constant_s", ge=0.01, le=3600.0, unit="s")
            if "seed" in g:
                kw["seed"] = self.r.integer(g["seed"], "wind.gusts.seed", ge=0, le=SEED_MAX)
        return self._wrap("wind", WindSpec, **kw)

    def pois(self, node: Any) -> dict[str, np.ndarray]:
        if node is None:
            return {}
        if not isinstance(node, dict):
            raise self.r.error("pois", f"expected a mapping of names to positions [x, y, z] [m], got {_show(node)}")
        out = {}
        for name, pos in node.items():
            if not isinstance(name, str) or not name.strip():
                raise self.r.error("pois", f"a POI name must be a text, got {_show(name)}")
            if len(name) > 200 or "\n" in name:
                raise self.r.error("pois", f"a POI name must be one line of at most 200 characters, got {_show(name)}")
            v = self.r.vec3(pos, f"pois.{name}")
            v.setflags(write=False)
            out[name] = v
        return out

    def angle(self, node: Any, path: str, axis: str, pois: dict[str, np.ndarray]) -> AngleBehaviour:
        modes = tuple(MODE_KEYS)
        if isinstance(node, str):
            if node in ("tangent", "smooth"):
                return AngleBehaviour(AngleMode(node))
            if node in MODE_KEYS:
                keys = ", ".join(f"{k}: ..." for k in MODE_KEYS[node][1])
                raise self.r.error(path, f"mode {node!r} needs parameters: write {{mode: {node}, {keys}}}")
            raise self.r.error(path, f"unknown camera mode {node!r}{_suggest(node, modes)}; expected one of {', '.join(modes)}")
        if not isinstance(node, dict):
            raise self.r.error(path, f"expected a camera behaviour {{mode: ...}} (modes: {', '.join(modes)}), got {_show(node)}")
        if "mode" not in node:
            raise self.r.error(_join(path, "mode"), f"required, missing; expected one of {', '.join(modes)}")
        mode = node["mode"]
        if not isinstance(mode, str) or mode not in MODE_KEYS:
            sug = _suggest(mode, modes) if isinstance(mode, str) else ""
            raise self.r.error(_join(path, "mode"), f"unknown camera mode {_show(mode)}{sug}; expected one of {', '.join(modes)}")
        allowed, required = MODE_KEYS[mode]
        for key in node:
            if key == "mode":
                continue
            if key not in allowed:
                owners = [m for m, (ks, _) in MODE_KEYS.items() if key in ks]
                hint = f" ({key!r} belongs to mode {' / '.join(owners)})" if owners else _suggest(str(key), allowed)
                takes = ", ".join(("mode",) + allowed)
                raise self.r.error(_join(path, str(key)), f"mode {mode!r} takes no key {key!r}{hint}; it takes: {takes}")
        for key in required:
            if key not in node:
                raise self.r.error(_join(path, key), f"mode {mode!r} needs {key!r}, missing")

        def deg(key: str) -> float:
            p = _join(path, key)
            if axis == "elevation":
                return math.radians(self.r.number(node[key], p, ge=-90.0, le=90.0, unit="deg"))
            return math.radians(self.r.number(node[key], p, ge=-ANGLE_MAX_DEG, le=ANGLE_MAX_DEG, unit="deg"))

        if mode == "constant":
            return AngleBehaviour(AngleMode.CONSTANT, value=deg("deg"))
        if mode == "ramp":
            start = deg("from_deg") if "from_deg" in node else None
            return AngleBehaviour(AngleMode.RAMP, start=start, end=deg("to_deg"))
        if mode == "tangent":
            return AngleBehaviour(AngleMode.TANGENT)
        if mode == "smooth":
            return AngleBehaviour(AngleMode.SMOOTH, end=deg("to_deg") if "to_deg" in node else None)
        # poi
        name = node["poi"]
        p = _join(path, "poi")
        if not isinstance(name, str):
            raise self.r.error(p, f"expected the name of a POI, got {_show(name)}")
        if name not in pois:
            if pois:
                defined = f"defined: {', '.join(pois)}"
            else:
                defined = f"no POI is defined (add a top-level pois: {{{name}: [x, y, z]}})"
            raise self.r.error(p, f"no POI named {name!r}{_suggest(name, list(pois))}; {defined}")
        frame_at = frame = None
        if node.get("frame_at") is not None:
            fa = node["frame_at"]
            fp = _join(path, "frame_at")
            if not isinstance(fa, list) or len(fa) != 2:
                raise self.r.error(fp, f"expected the image point [x, y] (0..1 from the top left), got {_show(fa)}")
            u, v = (self.r.number(x, f"{fp}[{k}]", ge=0.05, le=0.95) for k, x in enumerate(fa))
            frame_at = (u, v)
            rs = self._render_spec
            frame = frame_offset(u, v, rs.width, rs.height)
        return self._wrap(path, AngleBehaviour, AngleMode.POI, poi=name, poi_position=pois[name], frame_at=frame_at,
                          frame=frame)

    def _composed(self, heading: AngleBehaviour, elevation: AngleBehaviour, path: str):
        """A leg's frame_at (given on either axis) framing both: heading and elevation must aim
        at the same POI, and the point is the leg's (both axes get it)."""
        given = [(ax, b) for ax, b in (("heading", heading), ("elevation", elevation)) if b.frame_at is not None]
        if not given:
            return heading, elevation
        ax, b = given[0]
        if not (heading.mode is AngleMode.POI and elevation.mode is AngleMode.POI and heading.poi == elevation.poi):
            raise self.r.error(f"{path}.{ax}.frame_at", "frame_at places the POI in the image: heading and elevation "
                                                        "must both be {mode: poi} on the same POI")
        if len(given) == 2 and heading.frame_at != elevation.frame_at:
            raise self.r.error(f"{path}.elevation.frame_at", f"differs from heading's {list(heading.frame_at)}: the "
                                                            "leg has one image point (give it on one axis)")
        return (dataclasses.replace(heading, frame_at=b.frame_at, frame=b.frame),
                dataclasses.replace(elevation, frame_at=b.frame_at, frame=b.frame))

    def waypoints(self, node: Any, pois: dict[str, np.ndarray]) -> tuple[list[Waypoint], float, float]:
        if node is None:
            raise self.r.error("waypoints", "required, missing: a list of at least 2 waypoints")
        if not isinstance(node, list):
            raise self.r.error("waypoints", f"expected a list of waypoints, got {_show(node)}")
        if len(node) < 2:
            raise self.r.error(
                "waypoints", f"a flight plan needs at least 2 waypoints (the start W0 and one to reach), got {len(node)}"
            )
        if len(node) > WAYPOINTS_MAX:
            raise self.r.error("waypoints", f"at most {WAYPOINTS_MAX:,} waypoints in one plan, got {len(node):,}; "
                                            f"split the flight into several scenarios")
        out: list[Waypoint] = []
        names: dict[str, int] = {}
        heading0 = elevation0 = 0.0
        for i, wnode in enumerate(node):
            path = f"waypoints[{i}]"
            m = self.r.mapping(wnode, path, WAYPOINT_KEYS, required=("position",))
            name = self.r.string(m["name"], f"{path}.name") if "name" in m else f"W{i}"
            if name in names:
                raise self.r.error(f"{path}.name", f"{name!r} is already the name of waypoints[{names[name]}]")
            names[name] = i
            pos = self._position(m["position"], f"{path}.position", out[0].position if out else None)
            if pos[2] < GROUND_Z_M:
                raise self.r.error(f"{path}.position", f"{name} lies {GROUND_Z_M - pos[2]:.4g} m below the ground "
                                                       f"(z = {pos[2]:g} m); expected z >= {GROUND_Z_M:g} m (z is up, the "
                                                       f"ground is z = {GROUND_Z_M:g}: a take-off or landing point is on it "
                                                       f"or above)")
            tnode = m.get("type", "stop")
            types = [t.value for t in WaypointType]
            if not isinstance(tnode, str) or tnode not in types:
                sug = _suggest(tnode, types) if isinstance(tnode, str) else ""
                raise self.r.error(f"{path}.type", f"unknown waypoint type {_show(tnode)}{sug}; expected one of {', '.join(types)}")
            wtype = WaypointType(tnode)
            if i == 0:
                if wtype is not WaypointType.STOP:
                    raise self.r.error(f"{path}.type", f"the start W0 must be a stop waypoint, got {tnode!r}")
                for key in LEG_KEYS + ("radius",):
                    if key in m:
                        raise self.r.error(
                            f"{path}.{key}",
                            "W0 is the start: no leg reaches it; speed, corridor, heading and elevation belong to the "
                            "waypoint at the end of each leg (W0 takes heading_deg and elevation_deg)",
                        )
                if "heading_deg" in m:
                    heading0 = math.radians(self.r.number(m["heading_deg"], f"{path}.heading_deg",
                                                          ge=-ANGLE_MAX_DEG, le=ANGLE_MAX_DEG, unit="deg"))
                if "elevation_deg" in m:
                    elevation0 = math.radians(
                        self.r.number(m["elevation_deg"], f"{path}.elevation_deg", ge=-90.0, le=90.0, unit="deg")
                    )
                out.append(self._wrap(path, Waypoint, name=name, position=pos, type=wtype))
                continue
            for key in ("heading_deg", "elevation_deg"):
                if key in m:
                    axis = key[: -len("_deg")]
                    raise self.r.error(
                        f"{path}.{key}",
                        f"only the start W0 takes {key} (the initial camera angle); later waypoints take "
                        f"{axis}: {{mode: ...}} for the leg that reaches them",
                    )
            prev = out[-1]
            if np.linalg.norm(pos - prev.position) < 1e-6:
                raise self.r.error(
                    f"{path}.position",
                    f"coincides with waypoints[{i - 1}] ({prev.name}) at {pos.tolist()}; consecutive waypoints must differ",
                )
            radius = None
            if wtype is WaypointType.AUTONEXT:
                if "radius" not in m:
                    raise self.r.error(f"{path}.radius", "an autonext waypoint needs a radius > 0 [m], missing")
                r = m["radius"]
                self.r.number(r, f"{path}.radius", unit="m")
                if not r > 0:
                    raise self.r.error(f"{path}.radius", f"an autonext waypoint needs a radius > 0, got {_show(r)}")
                radius = self.r.number(r, f"{path}.radius", ge=RADIUS_RANGE_M[0], le=RADIUS_RANGE_M[1], unit="m")
            elif "radius" in m:
                raise self.r.error(
                    f"{path}.radius", f"only autonext waypoints take a radius (this one is {wtype.value}); set type: autonext or remove it"
                )
            if "speed" not in m:
                raise self.r.error(f"{path}.speed", "required, missing: the reference speed [m/s] on the leg reaching this waypoint")
            speed = self.r.number(m["speed"], f"{path}.speed", ge=SPEED_RANGE[0], le=SPEED_RANGE[1], unit="m/s")
            corridor = None
            if m.get("corridor") is not None:
                corridor = self.r.number(m["corridor"], f"{path}.corridor", ge=RADIUS_RANGE_M[0], le=RADIUS_RANGE_M[1],
                                         unit="m")
            heading = self.angle(m["heading"], f"{path}.heading", "heading", pois) if "heading" in m else AngleBehaviour(AngleMode.SMOOTH)
            elevation = (
                self.angle(m["elevation"], f"{path}.elevation", "elevation", pois) if "elevation" in m else AngleBehaviour(AngleMode.SMOOTH)
            )
            heading, elevation = self._composed(heading, elevation, path)
            out.append(
                self._wrap(
                    path, Waypoint, name=name, position=pos, type=wtype, radius=radius, speed=speed,
                    corridor=corridor, heading=heading, elevation=elevation,
                )
            )
        return out, heading0, elevation0

    def render(self, node: Any) -> RenderSpec:
        if node is None:
            return RenderSpec()
        m = self.r.mapping(node, "render", RENDER_KEYS)
        kw: dict[str, Any] = {}
        for key in ("width", "height"):
            if key in m:
                kw[key] = self.r.integer(m[key], f"render.{key}", ge=16, le=7680, what="a whole number of pixels")
        if "fps" in m:
            kw["fps"] = self.r.integer(m["fps"], "render.fps", ge=1, le=240, what="a whole number of frames per second")
        for key in ("quality", "enabled", "markers"):
            if key in m:
                kw[key] = self.r.boolean(m[key], f"render.{key}")
        for key in ("rolling_shutter_s", "exposure_s"):
            if key in m:
                kw[key] = self.r.number(m[key], f"render.{key}", ge=0.0, le=1.0, unit="s")
        return self._wrap("render", RenderSpec, **kw)

    def sim(self, node: Any) -> SimSpec:
        if node is None:
            return SimSpec()
        m = self.r.mapping(node, "sim", SIM_KEYS)
        kw = {}
        yaw = YawLimits()
        if "yaw_rate_max_deg_s" in m:
            yaw = dataclasses.replace(yaw, rate_max=math.radians(
                self.r.number(m["yaw_rate_max_deg_s"], "sim.yaw_rate_max_deg_s", ge=1.0, le=3600.0, unit="deg/s")))
        if "yaw_acc_max_deg_s2" in m:
            yaw = dataclasses.replace(yaw, acc_max=math.radians(
                self.r.number(m["yaw_acc_max_deg_s2"], "sim.yaw_acc_max_deg_s2", ge=1.0, le=100_000.0,
                              unit="deg/s^2")))
        kw["yaw_limits"] = yaw
        for key, v in m.items():
            if key in ("yaw_rate_max_deg_s", "yaw_acc_max_deg_s2"):
                continue
            if key == "mass_error":
                kw[key] = self.r.number(v, f"sim.{key}", gt=-0.5, le=0.49)
            elif key == "sensor_noise":
                n = self.r.mapping(v, "sim.sensor_noise", NOISE_KEYS)
                units = {"position_m": ("position", "m", 1.0), "velocity_m_s": ("velocity", "m/s", 1.0),
                         "attitude_deg": ("attitude", "deg", math.pi / 180), "rate_deg_s": ("rate", "deg/s", math.pi / 180)}
                caps = {"position_m": 100.0, "velocity_m_s": 100.0, "attitude_deg": 90.0, "rate_deg_s": 3600.0}
                nk = {units[k][0]: self.r.number(x, f"sim.sensor_noise.{k}", ge=0.0, le=caps[k], unit=units[k][1])
                      * units[k][2] for k, x in n.items()}
                kw[key] = SensorNoise(**nk)  # each value checked >= 0 just above
            elif key == "duration_margin_s":
                kw[key] = self.r.number(v, f"sim.{key}", ge=0.0, le=3600.0, unit="s")
            elif key == "sensors":
                kw[key] = self.sensors(v)
            elif key == "estimator":
                if not isinstance(v, str) or v not in ESTIMATORS:
                    sug = _suggest(v, ESTIMATORS) if isinstance(v, str) else ""
                    raise self.r.error("sim.estimator", f"expected one of {', '.join(ESTIMATORS)}{sug}, got {_show(v)}")
                kw[key] = v
            elif key == "wind_estimate":
                if not isinstance(v, str) or v not in WIND_ESTIMATES:
                    sug = _suggest(v, WIND_ESTIMATES) if isinstance(v, str) else ""
                    raise self.r.error("sim.wind_estimate", f"expected one of {', '.join(WIND_ESTIMATES)}{sug}, "
                                                            f"got {_show(v)}")
                kw[key] = v
            else:
                lo = 1e-5 if key == "physics_dt" else 1e-4
                kw[key] = self.r.number(v, f"sim.{key}", ge=lo, le=10.0, unit="s")
        return self._wrap("sim", SimSpec, **kw)

    def camera(self, node: Any) -> CameraControlSpec:
        if node is None:
            return CameraControlSpec()
        m = self.r.mapping(node, "camera_control", CAMERA_KEYS)
        kw: dict[str, Any] = {}
        if "controller" in m:
            c = m["controller"]
            if not isinstance(c, str) or c not in CONTROLLERS:
                sug = _suggest(c, CONTROLLERS) if isinstance(c, str) else ""
                raise self.r.error(
                    "camera_control.controller", f"unknown controller {_show(c)}{sug}; expected one of {', '.join(CONTROLLERS)}"
                )
            kw["controller"] = c
        if m.get("tuning") is not None:
            p = Path(self.r.string(m["tuning"], "camera_control.tuning"))
            p = p if p.is_absolute() else self.base_dir / p
            if not p.is_file():
                raise self.r.error("camera_control.tuning", f"tuning file not found: {p}")
            from ..control.tuning import load_tuned_settings

            try:  # read now, so that a bad file is refused by check, not in the middle of a run
                load_tuned_settings(p)
            except LongtakeError as e:
                raise self.r.error("camera_control.tuning", e.message) from None
            kw["tuning"] = p
        if "reference_filter_hz" in m:
            kw["reference_filter_hz"] = self.r.number(m["reference_filter_hz"], "camera_control.reference_filter_hz",
                                                      ge=0.0, le=1000.0, unit="Hz")
        return self._wrap("camera_control", CameraControlSpec, **kw)

    def expect(self, node: Any) -> ExpectSpec:
        if node is None:
            return ExpectSpec()
        m = self.r.mapping(node, "expect", EXPECT_KEYS)
        kw = {k: self.r.number(v, f"expect.{k}", ge=0.0) for k, v in m.items() if v is not None}
        return self._wrap("expect", ExpectSpec, **kw)

    def geo(self, node: Any) -> tuple[float, float, float] | None:
        """``geo: {home: [lat_deg, lon_deg, alt_m]}``, the WGS-84 origin of the ENU frame."""
        if node is None:
            return None
        m = self.r.mapping(node, "geo", GEO_KEYS, required=GEO_KEYS)
        h = m["home"]
        if not isinstance(h, list) or len(h) != 3:
            raise self.r.error("geo.home", f"expected [lat_deg, lon_deg, alt_m], got {_show(h)}")
        lat = self.r.number(h[0], "geo.home[0]", ge=-90.0, le=90.0, unit="deg")
        lon = self.r.number(h[1], "geo.home[1]", ge=-180.0, le=180.0, unit="deg")
        return (lat, lon, self.r.number(h[2], "geo.home[2]", unit="m"))

    # -- the whole file -----------------------------------------------------
    def scenario(self, doc: Any, path: Path | None, default_name: str) -> Scenario:
        if doc is None:
            raise ScenarioError("the file is empty; expected a mapping with at least waypoints", file=self.file,
                                field="line 1")
        if isinstance(doc, dict) and "scenarios" in doc and "waypoints" not in doc:
            raise ScenarioError("a sweep file (a study of scenarios: x axes:), not a scenario: fly it with "
                                "longtake sweep FILE --out DIR", file=self.file)
        top = self.r.mapping(doc, "", TOP_KEYS, required=())
        name = self.r.string(top["name"], "name") if "name" in top else default_name
        description = "" if top.get("description") is None else str(top["description"])
        if "description" in top and not isinstance(top["description"], str):
            raise self.r.error("description", f"expected a text, got {_show(top['description'])}")
        if len(description) > 10_000:
            raise self.r.error("description", f"expected a text of at most 10,000 characters, got {len(description):,}")
        seed = self.r.integer(top["seed"], "seed", ge=0, le=SEED_MAX) if "seed" in top else 0
        limits = self.limits(top.get("limits"))
        wind = self.wind(top.get("wind"), seed)
        w = math.hypot(*(float(x) for x in wind.mean))
        if limits.drag * w >= limits.acc_max:
            raise self.r.error("wind", f"a mean wind of {w:.4g} m/s with drag {limits.drag:g} 1/s takes "
                                       f"{limits.drag * w:.4g} m/s^2 to hold against, all of acc_max "
                                       f"{limits.acc_max:g} m/s^2; weaken the wind or raise limits.acc_max")
        horizon = None
        if top.get("horizon") is not None:
            horizon = self.r.integer(top["horizon"], "horizon", ge=1, le=WAYPOINTS_MAX, what="an integer number of waypoints")
        smooth_order = 5
        if "smooth_transition" in top:
            st = top["smooth_transition"]
            if st not in SMOOTH_TRANSITIONS:
                raise self.r.error("smooth_transition", f"expected one of {', '.join(SMOOTH_TRANSITIONS)}, got {_show(st)}")
            smooth_order = SMOOTH_TRANSITIONS[st]
        pois = self.pois(top.get("pois"))
        self._render_spec = render = self.render(top.get("render"))   # frame_at needs the image's shape
        wps, h0, e0 = self.waypoints(top.get("waypoints"), pois)
        for pname, ppos in pois.items():
            self._position(ppos.tolist(), f"pois.{pname}", wps[0].position)
        plan = self._wrap(
            "waypoints", FlightPlan, waypoints=tuple(wps), limits=limits, wind=wind.mean, horizon=horizon,
            pois=pois, initial_heading=h0, initial_elevation=e0, name=name, smooth_order=smooth_order,
        )
        sim = self.sim(top.get("sim"))
        if not limits.drag > 0 and "wind_estimate" not in (top.get("sim") or {}):
            # with no drag the wind does not act on the model: there is nothing to observe, and the
            # feedforward of any estimate is zero; the default observer becomes none
            sim = dataclasses.replace(sim, wind_estimate="none")
        return Scenario(
            name=name,
            description=description,
            path=path,
            plan=plan,
            wind=wind,
            seed=seed,
            render=render,
            sim=sim,
            camera=self.camera(top.get("camera_control")),
            expect=self.expect(top.get("expect")),
            budget=self.budget(top.get("budget")),
            geo_home=self.geo(top.get("geo")),
            world=parse_world(self.r, top.get("world"), self.base_dir, pois),
            camera_model=self.camera_model(top.get("camera")),
        )


def parse_scenario(text: str, file: str = "<scenario>", base_dir: Path | str = ".") -> Scenario:
    """Validate a scenario given as YAML text; ``file`` names it in errors."""
    doc = load_yaml(text, file)
    stem = printable_path(Path(file).stem) if file and not file.startswith("<") else "scenario"
    return ScenarioParser(file, Path(base_dir)).scenario(doc, None if file.startswith("<") else Path(file), stem)

