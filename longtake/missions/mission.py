"""The intermediate mission every reader produces: waypoints in local ENU metres, each naming the
source item it came from, the camera behaviour of each leg, POIs, the geodetic home, warnings.

Readers (``qgc``, ``litchi``, ``wpml``) feed a :class:`MissionBuilder`, which applies the rules
common to every format: consecutive waypoints at the same place merge (a stop wins), the last
waypoint is a stop, waypoints below the ground clearance are raised to it, leg speeds above the
scenario's ``limits.speed_max`` are clamped (one warning line each). :func:`longtake.scenario.writer.mission_scenario_yaml` then
writes a scenario a person can read and edit, one line per waypoint with a comment naming its
source item.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..budget import WAYPOINTS_MAX
from ..errors import ScenarioError
from ..planning.flight_plan import AngleBehaviour, AngleMode, Limits, WaypointType
from .geodesy import GeoHome

__all__ = [
    "distance_m",
    "MissionError",
    "MissionWaypoint",
    "Mission",
    "MissionBuilder",
    "GROUND_CLEARANCE_M",
    "DEFAULT_RADIUS_M",
    "log_warnings",
    "AngleTrack",
    "read_limited",
    "compass_to_enu",
    "enu_to_compass_deg",
]

#: lowest height above home a waypoint may have [m]: the simulator counts any ground contact
#: as a crash, so "on the ground" (a landing, a take-off point) means this far above it. Above
#: the planner's ``planning.flight_plan.TRAJECTORY_CLEARANCE_M`` (0.3 m, the lowest a leg between
#: such waypoints may come down to): an imported leg never starts at its floor.
GROUND_CLEARANCE_M = 0.5
#: acceptance radius of an autonext waypoint whose source gives none (QGC param2 = 0) [m]
DEFAULT_RADIUS_M = 2.0
#: default reference speed when a mission file states none [m/s]
DEFAULT_SPEED_M_S = 5.0

_log = logging.getLogger("longtake.missions")


class MissionError(ScenarioError):
    """A mission file that cannot be read: names the file and the JSON path, CSV line and
    column, or XML element."""


@dataclass(frozen=True)
class MissionWaypoint:
    """One waypoint of an imported mission and the leg reaching it (none for the first).

    position: ENU [m] about the home.  source: the source item it came from (a comment in the
    scenario).  radius: autonext radius [m].  speed: reference speed of the leg [m/s].
    heading / elevation: camera behaviours of the leg (None: smooth).
    heading_rule: the source's own name for how the heading goes over the leg, where the
    behaviour alone does not tell (WPML ``fixed`` or ``smoothTransition``), else None.
    """

    name: str
    position: np.ndarray
    type: WaypointType
    source: str
    radius: float | None = None
    speed: float | None = None
    heading: AngleBehaviour | None = None
    elevation: AngleBehaviour | None = None
    heading_rule: str | None = None


@dataclass(frozen=True)
class Mission:
    """A mission read from a file, in the scenario's frame and units (SI, radians).

    format: ``qgc``, ``litchi`` or ``wpml``.  home: the geodetic origin of the ENU frame.
    pois: name -> ENU position [m]; poi_sources: name -> the source item.
    initial_heading / initial_elevation: camera angles at W0 [rad].
    warnings: one line each, already naming the file.
    """

    name: str
    file: str
    format: str
    home: GeoHome
    waypoints: tuple[MissionWaypoint, ...]
    pois: dict = field(default_factory=dict)
    poi_sources: dict = field(default_factory=dict)
    initial_heading: float = 0.0
    initial_elevation: float = 0.0
    limits: Limits = field(default_factory=Limits)
    warnings: tuple[str, ...] = ()
    header: tuple[str, ...] = ()


def log_warnings(mission: Mission) -> None:
    """Each warning of ``mission`` as one line on the ``longtake.missions`` logger (stderr
    when no logging is configured)."""
    for w in mission.warnings:
        _log.warning(w)


def distance_m(a, b) -> float:
    """|a - b| [m] in Python floats: a coordinate near the float range gives inf, not numpy's
    overflow warning on stderr (the scenario parser then refuses it, naming the field)."""
    return math.hypot(*(float(x) - float(y) for x, y in zip(a, b)))


class MissionBuilder:
    """Collects waypoints and warnings while a reader walks its file; :meth:`build` checks them.

    Args:
        file: the mission file, as the user named it (for messages).
        fmt: the format's name.
        home: the ENU origin.
        limits: the scenario limits speeds are clamped to.
    """

    def __init__(self, file: str, fmt: str, home: GeoHome, limits: Limits = Limits()) -> None:
        self.file = file
        self.format = fmt
        self.home = home
        self.limits = limits
        self.waypoints: list[MissionWaypoint] = []
        self.pois: dict[str, np.ndarray] = {}
        self.poi_sources: dict[str, str] = {}
        self.warnings: list[str] = []
        self._skipped: dict[str, list[str]] = {}
        self.initial_heading: float | None = None
        self.initial_elevation: float | None = None
        self.header: list[str] = []

    # -- collection ---------------------------------------------------------
    def warn(self, message: str) -> None:
        self.warnings.append(f"{self.file}: warning: {message}")

    def skip(self, kind: str, item: str) -> None:
        """Record an item of an unsupported kind; one warning line per kind at the end."""
        self._skipped.setdefault(kind, []).append(item)

    def error(self, where: str, message: str) -> MissionError:
        return MissionError(message, file=self.file, field=where)

    def add_poi(self, name: str, position, source: str) -> str:
        """Add a POI (reusing one at the same place); returns its name."""
        p = np.asarray(position, float)
        for k, v in self.pois.items():
            if distance_m(v, p) < 1e-3:
                return k
        self.pois[name] = p
        self.poi_sources[name] = source
        return name

    def check_count(self, n: int, where: str, what: str) -> None:
        """Refuse a mission of ``n`` waypoint ``what`` (items, rows, placemarks) over the waypoint
        budget before any of them is read."""
        if n > WAYPOINTS_MAX:
            raise self.error(where, f"{n:,} {what}, over the budget of {WAYPOINTS_MAX:,} waypoints in one plan; "
                                    f"split the mission into several")

    def add(self, wp: MissionWaypoint) -> None:
        """Append a waypoint; one at the place of the previous merges into it (a stop wins)."""
        p = np.asarray(wp.position, float).copy()
        if p[2] < GROUND_CLEARANCE_M - 1e-9:
            self.warn(f"{wp.name} ({wp.source}) is {p[2]:.2f} m above home, below the {GROUND_CLEARANCE_M:g} m "
                      "ground clearance the simulator needs: raised to it")
            p[2] = GROUND_CLEARANCE_M
        wp = replace(wp, position=p)
        if self.waypoints and distance_m(self.waypoints[-1].position, p) < 1e-3:
            prev = self.waypoints[-1]
            stop = WaypointType.STOP in (prev.type, wp.type)
            merged = replace(prev, source=f"{prev.source}; also {wp.name} ({wp.source})")
            self.waypoints[-1] = replace(merged, type=WaypointType.STOP, radius=None) if stop else merged
            return
        self.waypoints.append(wp)

    def make_stop(self) -> bool:
        """Turn the last waypoint into a stop (a hold or loiter at its place); False if none."""
        if not self.waypoints:
            return False
        prev = self.waypoints[-1]
        self.waypoints[-1] = replace(prev, type=WaypointType.STOP, radius=None)
        return True

    # -- the result ---------------------------------------------------------
    def build(self, name: str) -> Mission:
        for kind, items in self._skipped.items():
            shown = ", ".join(items[:6]) + (f" and {len(items) - 6} more" if len(items) > 6 else "")
            self.warn(f"skipped {len(items)} {kind} item{'s' if len(items) > 1 else ''} ({shown}): not a flight path "
                      "or camera command longtake flies")
        wps = self.waypoints
        if len(wps) < 2:
            raise MissionError(f"the mission has {len(wps)} distinct position{'s' if len(wps) != 1 else ''}; "
                               "a flight needs at least 2", file=self.file)
        if wps[-1].type is not WaypointType.STOP:
            wps[-1] = replace(wps[-1], type=WaypointType.STOP, radius=None)
        first = wps[0]
        wps[0] = MissionWaypoint(first.name, first.position, WaypointType.STOP, first.source)
        vmax = self.limits.speed_max
        clamped = []
        for i, w in enumerate(wps[1:], start=1):
            if w.speed is None or not (math.isfinite(w.speed) and w.speed > 0):
                raise self.error(w.name, f"the leg reaching {w.name} ({w.source}) has no speed > 0")
            if w.speed > vmax:
                clamped.append(f"{w.name} {w.speed:g}")
                wps[i] = replace(w, speed=vmax)
        if clamped:
            shown = ", ".join(clamped[:6]) + (f" and {len(clamped) - 6} more" if len(clamped) > 6 else "")
            self.warn(f"{len(clamped)} leg speed{'s' if len(clamped) > 1 else ''} above limits.speed_max {vmax:g} m/s "
                      f"clamped to it ({shown} m/s)")
        h0, e0 = self.initial_heading, self.initial_elevation
        hb, eb = wps[1].heading, wps[1].elevation
        if h0 is None:  # face the first leg's POI, else along the first leg
            d = (hb.poi_position if hb is not None and hb.mode is AngleMode.POI else wps[1].position) - wps[0].position
            h0 = math.atan2(d[1], d[0]) if np.hypot(d[0], d[1]) > 1e-6 else math.pi / 2
        if e0 is None:
            e0 = 0.0
            if eb is not None and eb.mode is AngleMode.POI:
                d = eb.poi_position - wps[0].position
                e0 = math.atan2(d[2], math.hypot(d[0], d[1]))
        return Mission(
            name=name, file=self.file, format=self.format, home=self.home, waypoints=tuple(wps),
            pois=dict(self.pois), poi_sources=dict(self.poi_sources), initial_heading=float(h0),
            initial_elevation=float(e0), limits=self.limits,
            warnings=tuple(self.warnings), header=tuple(self.header),
        )


def compass_to_enu(compass_deg: float) -> float:
    """A compass heading [deg] (0 north, clockwise) as the scenario's heading [rad] (from +x
    east, counter-clockwise)."""
    return math.radians(90.0 - float(compass_deg))


def enu_to_compass_deg(heading: float) -> float:
    """The scenario's heading [rad] as a compass heading in [0, 360) [deg]."""
    return (90.0 - math.degrees(heading)) % 360.0


#: largest mission file read [bytes]; a mission of thousands of waypoints is well under it
MAX_FILE_BYTES = 32 * 1024 * 1024


def read_limited(path, limit: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of a mission file, refusing one larger than ``limit``."""
    from pathlib import Path

    p = Path(path)
    if not p.exists():
        raise MissionError("file not found", file=str(path))
    if not p.is_file():
        raise MissionError("not a file", file=str(path))
    size = p.stat().st_size
    if size > limit:
        raise MissionError(f"{size} bytes, larger than the {limit} a mission file may have", file=str(path))
    try:
        return p.read_bytes()
    except OSError as e:
        raise MissionError(f"cannot read the file: {e}", file=str(path)) from None


class AngleTrack:
    """Turns what a mission asks of one camera axis on each leg into a camera behaviour.

    An intent is ``("poi", name)``, ``("const", angle_rad)`` or ``("tangent",)``. A POI leg
    frames its POI from the leg's start (the autopilot turns to an ROI at once); the first leg
    of a new constant eases to it (``smooth`` with ``to_deg``), later legs hold it; the first
    tangent leg after a POI or constant is ``smooth``, which joins the previous leg's end to the
    tangent's start without a jump.
    """

    def __init__(self, start) -> None:
        self.prev = start

    def leg(self, intent, pois: dict) -> AngleBehaviour:
        prev, self.prev = self.prev, intent
        if intent[0] == "poi":
            return AngleBehaviour(AngleMode.POI, poi=intent[1], poi_position=pois[intent[1]])
        if intent[0] == "const":
            if prev[0] == "const" and abs(prev[1] - intent[1]) < 1e-9:
                return AngleBehaviour(AngleMode.CONSTANT, value=intent[1])
            return AngleBehaviour(AngleMode.SMOOTH, end=intent[1])
        if prev[0] == "tangent":
            return AngleBehaviour(AngleMode.TANGENT)
        return AngleBehaviour(AngleMode.SMOOTH)
