"""Scenario files (YAML, DESIGN.md "Scenario file"): load and validate into typed, frozen objects.

A scenario is a flight plan (waypoints, legs, camera behaviours, limits, POIs, mean wind, the
receding horizon) plus what a run needs around it: gusts and their seed, render settings, the
simulation rates, the camera controller, and the ``expect:`` bounds its regression test holds
it to. Degrees appear only in the file (keys ending in ``_deg``); everything loaded is SI and
radians, and the flight plan is a :class:`longtake.planning.FlightPlan`.

Why our own validation rather than a schema library: the point of ``longtake check`` is a
message a user can act on, naming the file, the field path (``waypoints[3].radius``), what was
expected and what was found, with a suggestion for a misspelt key. Generic validators report
their own internal paths and phrasing; this schema is small, so a few typed reader functions
give exact messages at no dependency cost. The planning dataclasses validate again on
construction; a :class:`~longtake.planning.PlanError` they raise is re-raised as a
:class:`~longtake.errors.ScenarioError` with the field path.
"""
from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import yaml

from .errors import ScenarioError
from .sim.sensors import SensorNoise
from .planning.flight_plan import (
    AngleBehaviour,
    AngleMode,
    FlightPlan,
    Limits,
    PlanError,
    Waypoint,
    WaypointType,
)

__all__ = [
    "Scenario",
    "WindSpec",
    "RenderSpec",
    "SimSpec",
    "CameraControlSpec",
    "ExpectSpec",
    "CONTROLLERS",
    "EXPECT_METRICS",
    "load_scenario",
    "parse_scenario",
]

#: camera controllers selectable by name (issue 4): undersampled MPC with first-order hold (the
#: paper's), the same with zero-order hold, full-rate MPC at T_S, a non-predictive PD tracker.
CONTROLLERS = ("foh_mpc", "zoh_mpc", "full_rate_mpc", "pd")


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
    """Wind: a mean plus optional seeded gusts (issue 3), world frame ENU.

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
    """Onboard video settings (issue 5). width, height [px] (even, for H.264); fps [1/s];
    quality: shadows, reflections and multisampling on (slow on a CPU); enabled: render at all."""

    width: int = 640
    height: int = 360
    fps: int = 30
    quality: bool = False
    enabled: bool = True

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if not (isinstance(v, int) and 16 <= v <= 7680 and v % 2 == 0):
                raise ScenarioError(f"must be an even whole number of pixels in [16, 7680], got {v!r}", field=f"render.{name}")
        if not (isinstance(self.fps, int) and 1 <= self.fps <= 240):
            raise ScenarioError(f"must be a whole number of frames per second in [1, 240], got {self.fps!r}", field="render.fps")


def _is_multiple(a: float, b: float) -> bool:
    n = round(a / b)
    return n >= 1 and abs(a - n * b) <= 1e-9 * max(a, b)


@dataclass(frozen=True)
class SimSpec:
    """Simulation rates and model error (issues 3, 4).

    physics_dt: MuJoCo step [s]; control_dt: T_S, the control period [s], a whole multiple of
    physics_dt; mpc_dt: T_MPC = N T_S [s], a whole multiple of control_dt; mass_error: relative
    error of the controller's mass (0.1: the vehicle is 10 % heavier than the controller
    believes); duration_margin_s: flown time after the planned end [s]; sensor_noise: noise on
    the state the controllers see (YAML ``sensor_noise: {position_m, velocity_m_s, attitude_deg,
    rate_deg_s}``).
    """

    physics_dt: float = 0.001
    control_dt: float = 0.005
    mpc_dt: float = 0.1
    mass_error: float = 0.0
    duration_margin_s: float = 2.0
    sensor_noise: SensorNoise = field(default_factory=SensorNoise)

    def __post_init__(self) -> None:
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
class Scenario:
    """A validated scenario file. ``path`` is the file as given; ``plan`` is in SI units and radians."""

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

    @property
    def pois(self) -> dict[str, np.ndarray]:
        return dict(self.plan.pois)


# --------------------------------------------------------------------------- YAML loading
class _Loader(yaml.SafeLoader):
    """Safe loader that rejects duplicate keys and reads ``1e-3`` as a float (YAML 1.2 style)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def _construct_mapping(loader: _Loader, node: yaml.MappingNode, deep: bool = False):
    loader.flatten_mapping(node)
    seen: set = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            dup = key in seen
            seen.add(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, f"a mapping key must be a plain value, got {type(key).__name__}", key_node.start_mark
            )
        if dup:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _yaml_error(file: str, exc: yaml.YAMLError) -> ScenarioError:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
    context = getattr(exc, "context", None)
    what = f"{problem} ({context})" if context else problem
    if mark is not None:
        return ScenarioError(f"YAML syntax error at column {mark.column + 1}: {what}", file=file, field=f"line {mark.line + 1}")
    return ScenarioError(f"YAML syntax error: {what}", file=file)


# --------------------------------------------------------------------------- typed readers
def _type_name(x: Any) -> str:
    if x is None:
        return "nothing (null)"
    return {
        bool: "a boolean",
        int: "an integer",
        float: "a number",
        str: "a string",
        list: "a list",
        dict: "a mapping",
    }.get(type(x), type(x).__name__)


def _show(x: Any) -> str:
    """A found value as the message shows it: numbers plainly, the rest with repr and type."""
    if isinstance(x, bool) or x is None:
        return f"{x!r} ({_type_name(x)})"
    if isinstance(x, (int, float)):
        return repr(x)
    text = repr(x)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} ({_type_name(x)})"


def _join(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def _suggest(key: str, known: Sequence[str]) -> str:
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


class _Reader:
    """Typed reads of YAML nodes; every failure is a ScenarioError naming the file and field path."""

    def __init__(self, file: str) -> None:
        self.file = file

    def error(self, path: str, message: str) -> ScenarioError:
        return ScenarioError(message, file=self.file, field=path)

    def mapping(self, node: Any, path: str, known: Sequence[str], required: Sequence[str] = ()) -> dict:
        if not isinstance(node, dict):
            raise self.error(path or "(top level)", f"expected a mapping of {', '.join(known)}, got {_show(node)}")
        for key in node:
            if not isinstance(key, str):
                raise self.error(path or "(top level)", f"keys must be names, got {_show(key)}")
            if key not in known:
                raise self.error(
                    _join(path, key), f"unknown key{_suggest(key, known)}; expected one of {', '.join(known)}"
                )
        for key in required:
            if key not in node:
                raise self.error(_join(path, key), "required, missing")
        return node

    def number(
        self,
        node: Any,
        path: str,
        *,
        gt: float | None = None,
        ge: float | None = None,
        le: float | None = None,
        unit: str = "",
    ) -> float:
        if isinstance(node, bool) or not isinstance(node, (int, float)):
            raise self.error(path, f"expected a number{unit and ' [' + unit + ']'}, got {_show(node)}")
        v = float(node)
        if not math.isfinite(v):
            raise self.error(path, f"expected a finite number, got {node!r}")
        if gt is not None and not v > gt:
            raise self.error(path, f"must be > {gt:g}, got {_show(node)}")
        if ge is not None and not v >= ge:
            raise self.error(path, f"must be >= {ge:g}, got {_show(node)}")
        if le is not None and not v <= le:
            raise self.error(path, f"must be <= {le:g}, got {_show(node)}")
        return v

    def integer(self, node: Any, path: str, *, ge: int | None = None, what: str = "an integer") -> int:
        if isinstance(node, bool) or not isinstance(node, int):
            if isinstance(node, float) and math.isfinite(node) and node.is_integer():
                node = int(node)
            else:
                raise self.error(path, f"expected {what}, got {_show(node)}")
        if ge is not None and node < ge:
            raise self.error(path, f"must be {what} >= {ge}, got {node}")
        return int(node)

    def boolean(self, node: Any, path: str) -> bool:
        if not isinstance(node, bool):
            raise self.error(path, f"expected true or false, got {_show(node)}")
        return node

    def string(self, node: Any, path: str) -> str:
        if not isinstance(node, str) or not node.strip():
            raise self.error(path, f"expected a non-empty text, got {_show(node)}")
        return node

    def vec3(self, node: Any, path: str, unit: str = "m") -> np.ndarray:
        if not isinstance(node, list) or len(node) != 3:
            raise self.error(path, f"expected a list of 3 numbers [x, y, z] [{unit}], got {_show(node)}")
        return np.array([self.number(x, _join(path, i)) for i, x in enumerate(node)])


# --------------------------------------------------------------------------- the schema
TOP_KEYS = (
    "name", "description", "limits", "wind", "horizon", "pois", "waypoints",
    "seed", "render", "sim", "camera_control", "expect", "smooth_transition",
)
#: smooth camera transitions (Sec. II): the paper's cubic or the acceleration-continuous quintic
SMOOTH_TRANSITIONS = {"cubic": 3, "quintic": 5}
LIMIT_KEYS = ("speed_max", "climb_max", "descent_max", "acc_max", "drag", "jerk_max", "camera_rate_max_deg")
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
    "poi": (("poi",), ("poi",)),
    "smooth": (("to_deg",), ()),
}
WIND_KEYS = ("mean", "gusts")
GUST_KEYS = ("intensity", "time_constant_s", "seed")
RENDER_KEYS = ("width", "height", "fps", "quality", "enabled")
SIM_KEYS = ("physics_dt", "control_dt", "mpc_dt", "mass_error", "duration_margin_s", "sensor_noise")
NOISE_KEYS = ("position_m", "velocity_m_s", "attitude_deg", "rate_deg_s")
CAMERA_KEYS = ("controller", "tuning", "reference_filter_hz")
EXPECT_KEYS = tuple(f.name for f in fields(ExpectSpec))


class _ScenarioParser:
    def __init__(self, file: str, base_dir: Path) -> None:
        self.r = _Reader(file)
        self.file = file
        self.base_dir = base_dir

    # -- helpers ------------------------------------------------------------
    def _wrap(self, path: str, fn, *args, **kwargs):
        """Build a validated dataclass; re-raise its own error with the field path and file."""
        try:
            return fn(*args, **kwargs)
        except PlanError as e:
            raise self.r.error(path, str(e)) from None
        except ScenarioError as e:
            raise ScenarioError(e.message, file=self.file, field=e.field or path) from None

    # -- sections -----------------------------------------------------------
    def limits(self, node: Any) -> Limits:
        if node is None:
            return Limits()
        m = self.r.mapping(node, "limits", LIMIT_KEYS)
        kw: dict[str, float] = {}
        for key, v in m.items():
            path = f"limits.{key}"
            if key == "drag":
                kw["drag"] = self.r.number(v, path, ge=0.0, unit="1/s")
            elif key == "camera_rate_max_deg":
                kw["camera_rate_max"] = math.radians(self.r.number(v, path, gt=0.0, unit="deg/s"))
            else:
                kw[key] = self.r.number(v, path, gt=0.0)
        return self._wrap("limits", Limits, **kw)

    def wind(self, node: Any, seed: int) -> WindSpec:
        if node is None:
            return WindSpec(seed=seed)
        if isinstance(node, list):
            return self._wrap("wind", WindSpec, mean=self.r.vec3(node, "wind", unit="m/s"), seed=seed)
        if not isinstance(node, dict):
            raise self.r.error(
                "wind", f"expected a mean wind [x, y, z] [m/s] or a mapping {{mean: [..], gusts: {{..}}}}, got {_show(node)}"
            )
        m = self.r.mapping(node, "wind", WIND_KEYS)
        mean = self.r.vec3(m["mean"], "wind.mean", unit="m/s") if "mean" in m else np.zeros(3)
        kw: dict[str, Any] = {"mean": mean, "seed": seed}
        if m.get("gusts") is not None:
            g = self.r.mapping(m["gusts"], "wind.gusts", GUST_KEYS, required=("intensity",))
            kw["gust_intensity"] = self.r.number(g["intensity"], "wind.gusts.intensity", ge=0.0, unit="m/s")
            if "time_constant_s" in g:
                kw["gust_time_constant"] = self.r.number(g["time_constant_s"], "wind.gusts.time_constant_s", gt=0.0, unit="s")
            if "seed" in g:
                kw["seed"] = self.r.integer(g["seed"], "wind.gusts.seed", ge=0)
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
            return math.radians(self.r.number(node[key], p, unit="deg"))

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
        return self._wrap(path, AngleBehaviour, AngleMode.POI, poi=name, poi_position=pois[name])

    def waypoints(self, node: Any, pois: dict[str, np.ndarray]) -> tuple[list[Waypoint], float, float]:
        if node is None:
            raise self.r.error("waypoints", "required, missing: a list of at least 2 waypoints")
        if not isinstance(node, list):
            raise self.r.error("waypoints", f"expected a list of waypoints, got {_show(node)}")
        if len(node) < 2:
            raise self.r.error(
                "waypoints", f"a flight plan needs at least 2 waypoints (the start W0 and one to reach), got {len(node)}"
            )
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
            pos = self.r.vec3(m["position"], f"{path}.position")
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
                    heading0 = math.radians(self.r.number(m["heading_deg"], f"{path}.heading_deg", unit="deg"))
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
                radius = float(r)
            elif "radius" in m:
                raise self.r.error(
                    f"{path}.radius", f"only autonext waypoints take a radius (this one is {wtype.value}); set type: autonext or remove it"
                )
            if "speed" not in m:
                raise self.r.error(f"{path}.speed", "required, missing: the reference speed [m/s] on the leg reaching this waypoint")
            speed = self.r.number(m["speed"], f"{path}.speed", gt=0.0, unit="m/s")
            corridor = self.r.number(m["corridor"], f"{path}.corridor", gt=0.0, unit="m") if m.get("corridor") is not None else None
            heading = self.angle(m["heading"], f"{path}.heading", "heading", pois) if "heading" in m else AngleBehaviour(AngleMode.SMOOTH)
            elevation = (
                self.angle(m["elevation"], f"{path}.elevation", "elevation", pois) if "elevation" in m else AngleBehaviour(AngleMode.SMOOTH)
            )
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
                kw[key] = self.r.integer(m[key], f"render.{key}", ge=16, what="a whole number of pixels")
        if "fps" in m:
            kw["fps"] = self.r.integer(m["fps"], "render.fps", ge=1, what="a whole number of frames per second")
        for key in ("quality", "enabled"):
            if key in m:
                kw[key] = self.r.boolean(m[key], f"render.{key}")
        return self._wrap("render", RenderSpec, **kw)

    def sim(self, node: Any) -> SimSpec:
        if node is None:
            return SimSpec()
        m = self.r.mapping(node, "sim", SIM_KEYS)
        kw = {}
        for key, v in m.items():
            if key == "mass_error":
                kw[key] = self.r.number(v, f"sim.{key}")
            elif key == "sensor_noise":
                n = self.r.mapping(v, "sim.sensor_noise", NOISE_KEYS)
                units = {"position_m": ("position", "m", 1.0), "velocity_m_s": ("velocity", "m/s", 1.0),
                         "attitude_deg": ("attitude", "deg", math.pi / 180), "rate_deg_s": ("rate", "deg/s", math.pi / 180)}
                nk = {units[k][0]: self.r.number(x, f"sim.sensor_noise.{k}", ge=0.0, unit=units[k][1]) * units[k][2]
                      for k, x in n.items()}
                kw[key] = SensorNoise(**nk)  # each value checked >= 0 just above
            elif key == "duration_margin_s":
                kw[key] = self.r.number(v, f"sim.{key}", ge=0.0, unit="s")
            else:
                kw[key] = self.r.number(v, f"sim.{key}", gt=0.0, unit="s")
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
            kw["tuning"] = p
        if "reference_filter_hz" in m:
            kw["reference_filter_hz"] = self.r.number(m["reference_filter_hz"], "camera_control.reference_filter_hz",
                                                      ge=0.0, unit="Hz")
        return self._wrap("camera_control", CameraControlSpec, **kw)

    def expect(self, node: Any) -> ExpectSpec:
        if node is None:
            return ExpectSpec()
        m = self.r.mapping(node, "expect", EXPECT_KEYS)
        kw = {k: self.r.number(v, f"expect.{k}", ge=0.0) for k, v in m.items() if v is not None}
        return self._wrap("expect", ExpectSpec, **kw)

    # -- the whole file -----------------------------------------------------
    def scenario(self, doc: Any, path: Path | None, default_name: str) -> Scenario:
        if doc is None:
            raise ScenarioError("the file is empty; expected a mapping with at least waypoints", file=self.file)
        top = self.r.mapping(doc, "", TOP_KEYS, required=())
        name = self.r.string(top["name"], "name") if "name" in top else default_name
        description = "" if top.get("description") is None else str(top["description"])
        if "description" in top and not isinstance(top["description"], str):
            raise self.r.error("description", f"expected a text, got {_show(top['description'])}")
        seed = self.r.integer(top["seed"], "seed", ge=0) if "seed" in top else 0
        limits = self.limits(top.get("limits"))
        wind = self.wind(top.get("wind"), seed)
        horizon = None
        if top.get("horizon") is not None:
            horizon = self.r.integer(top["horizon"], "horizon", ge=1, what="an integer number of waypoints")
        smooth_order = 5
        if "smooth_transition" in top:
            st = top["smooth_transition"]
            if st not in SMOOTH_TRANSITIONS:
                raise self.r.error("smooth_transition", f"expected one of {', '.join(SMOOTH_TRANSITIONS)}, got {_show(st)}")
            smooth_order = SMOOTH_TRANSITIONS[st]
        pois = self.pois(top.get("pois"))
        wps, h0, e0 = self.waypoints(top.get("waypoints"), pois)
        plan = self._wrap(
            "waypoints", FlightPlan, waypoints=tuple(wps), limits=limits, wind=wind.mean, horizon=horizon,
            pois=pois, initial_heading=h0, initial_elevation=e0, name=name, smooth_order=smooth_order,
        )
        return Scenario(
            name=name,
            description=description,
            path=path,
            plan=plan,
            wind=wind,
            seed=seed,
            render=self.render(top.get("render")),
            sim=self.sim(top.get("sim")),
            camera=self.camera(top.get("camera_control")),
            expect=self.expect(top.get("expect")),
        )


def parse_scenario(text: str, file: str = "<scenario>", base_dir: Path | str = ".") -> Scenario:
    """Validate a scenario given as YAML text; ``file`` names it in errors."""
    try:
        doc = yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader is a SafeLoader
    except yaml.YAMLError as e:
        raise _yaml_error(file, e) from None
    stem = Path(file).stem if file and not file.startswith("<") else "scenario"
    return _ScenarioParser(file, Path(base_dir)).scenario(doc, None if file.startswith("<") else Path(file), stem)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; raises :class:`ScenarioError` with file, field and message."""
    file = str(path)
    p = Path(path)
    if not p.exists():
        raise ScenarioError("file not found", file=file)
    if not p.is_file():
        raise ScenarioError("not a file", file=file)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(f"cannot read the file: {e}", file=file) from None
    return parse_scenario(text, file=file, base_dir=p.parent)
