"""QGroundControl ``.plan`` missions (JSON, ``fileType: Plan``) in and out.

Read: the mission's items in both forms QGroundControl has written, ``params`` (7 numbers,
``null`` for NaN; mission ``version`` 2) and the older ``coordinate`` ``[lat, lon, alt]`` with
``param1`` .. ``param4``, and the older top-level ``items`` of a ``.mission`` file. The ENU origin
is ``plannedHomePosition`` (``--home`` overrides). Altitude frames: 3 / 6 relative to home,
0 / 5 above mean sea level (minus the home's altitude); 10 / 11 (terrain) are refused.

Commands (MAVLink ``MAV_CMD``): NAV_TAKEOFF 22 (the first waypoint, a stop), NAV_WAYPOINT 16
(hold ``param1`` > 0 or ``autoContinue: false``: a stop; else autonext with acceptance radius
``param2``, :data:`~longtake.missions.mission.DEFAULT_RADIUS_M` when 0; yaw ``param4``, NaN
unset), DO_CHANGE_SPEED 178, DO_SET_ROI_LOCATION 195 / DO_SET_ROI 201 (mode 3) and
DO_SET_ROI_NONE 197, CONDITION_YAW 115, DO_MOUNT_CONTROL 205 / DO_GIMBAL_MANAGER_PITCHYAW 1000,
NAV_LOITER_TIME 19 (a stop), NAV_RETURN_TO_LAUNCH 20 (a final stop above home) and NAV_LAND 21
(a final stop on the ground). Anything else is skipped with one warning line per kind.

Write: :func:`write_qgc` (used by ``longtake export``).
"""
from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from ..errors import LongtakeError
from ..planning.flight_plan import Limits, WaypointType
from .geodesy import GeoHome, to_enu
from .mission import (
    DEFAULT_RADIUS_M,
    DEFAULT_SPEED_M_S,
    GROUND_CLEARANCE_M,
    AngleTrack,
    Mission,
    MissionBuilder,
    MissionError,
    MissionWaypoint,
    compass_to_enu,
    distance_m,
)

__all__ = ["read_qgc", "looks_like_qgc", "write_qgc", "MAV_CMD_NAMES"]

NAV_WAYPOINT, NAV_LOITER_TIME, NAV_RTL, NAV_LAND, NAV_TAKEOFF = 16, 19, 20, 21, 22
#: the items that fly to a place, each a waypoint
_NAV_COMMANDS = frozenset((NAV_WAYPOINT, NAV_LOITER_TIME, NAV_RTL, NAV_LAND, NAV_TAKEOFF))
CONDITION_YAW, DO_CHANGE_SPEED, DO_SET_ROI_LOCATION, DO_SET_ROI_NONE = 115, 178, 195, 197
DO_SET_ROI, DO_MOUNT_CONTROL, DO_GIMBAL_PITCHYAW = 201, 205, 1000

#: names of the MAV_CMD values this reader knows, for its messages
MAV_CMD_NAMES = {
    16: "NAV_WAYPOINT", 17: "NAV_LOITER_UNLIM", 18: "NAV_LOITER_TURNS", 19: "NAV_LOITER_TIME",
    20: "NAV_RETURN_TO_LAUNCH", 21: "NAV_LAND", 22: "NAV_TAKEOFF", 31: "NAV_LOITER_TO_ALT",
    84: "NAV_VTOL_TAKEOFF", 85: "NAV_VTOL_LAND", 93: "NAV_DELAY", 112: "CONDITION_DELAY",
    115: "CONDITION_YAW", 177: "DO_JUMP", 178: "DO_CHANGE_SPEED", 183: "DO_SET_SERVO",
    189: "DO_LAND_START", 195: "DO_SET_ROI_LOCATION", 197: "DO_SET_ROI_NONE", 201: "DO_SET_ROI",
    203: "DO_DIGICAM_CONTROL", 205: "DO_MOUNT_CONTROL", 206: "DO_SET_CAM_TRIGG_DIST",
    214: "DO_SET_CAM_TRIGG_INTERVAL", 530: "SET_CAMERA_MODE", 1000: "DO_GIMBAL_MANAGER_PITCHYAW",
    2000: "IMAGE_START_CAPTURE", 2001: "IMAGE_STOP_CAPTURE", 2500: "VIDEO_START_CAPTURE",
    2501: "VIDEO_STOP_CAPTURE",
}
_RELATIVE_FRAMES = (3, 6)   # MAV_FRAME_GLOBAL_RELATIVE_ALT(_INT)
_AMSL_FRAMES = (0, 5)       # MAV_FRAME_GLOBAL(_INT)
_TERRAIN_FRAMES = (10, 11)  # MAV_FRAME_GLOBAL_TERRAIN_ALT(_INT)
_MULTIROTORS = (2, 3, 4, 13, 14, 15)  # MAV_TYPE quadrotor, coaxial, helicopter, hexa, octo, tricopter


def looks_like_qgc(data: bytes) -> bool:
    """True for JSON text naming ``"fileType": "Plan"`` (or a legacy ``Mission``)."""
    head = data[:4096].lstrip()
    return head.startswith(b"{") and b'"fileType"' in data[:1 << 20]


def _cmd_name(cmd: int) -> str:
    return f"{MAV_CMD_NAMES.get(cmd, 'MAV_CMD')} ({cmd})"


class _Items:
    """Typed reads of the JSON document; errors name the JSON path."""

    def __init__(self, b: MissionBuilder) -> None:
        self.b = b

    def number(self, node: Any, path: str, *, nan_ok: bool = False) -> float:
        if node is None and nan_ok:
            return math.nan
        if isinstance(node, bool) or not isinstance(node, (int, float)):
            raise self.b.error(path, f"expected a number{' or null' if nan_ok else ''}, got {node!r}")
        try:
            v = float(node)
        except OverflowError:  # a JSON integer past the float range
            raise self.b.error(path, f"expected a finite number, got an integer of {len(str(abs(node)))} digits") from None
        if not (math.isfinite(v) or nan_ok):
            raise self.b.error(path, f"expected a finite number, got {node!r}")
        return v

    def integer(self, node: Any, path: str) -> int:
        if isinstance(node, bool) or not (isinstance(node, int) or (isinstance(node, float) and node.is_integer())):
            raise self.b.error(path, f"expected an integer, got {node!r}")
        return int(node)

    def params(self, item: dict, path: str) -> list[float]:
        """The 7 params: ``params`` (v2) or ``param1..4`` + ``coordinate`` (the older form)."""
        if "params" in item:
            ps = item["params"]
            if not isinstance(ps, list) or len(ps) != 7:
                raise self.b.error(f"{path}.params", f"expected a list of 7 numbers (null for NaN), got {ps!r}")
            return [self.number(x, f"{path}.params[{k}]", nan_ok=True) for k, x in enumerate(ps)]
        if "coordinate" in item or "param1" in item:
            out = [self.number(item.get(f"param{k}", 0.0), f"{path}.param{k}", nan_ok=True) for k in range(1, 5)]
            c = item.get("coordinate", [0.0, 0.0, 0.0])
            if not isinstance(c, list) or len(c) != 3:
                raise self.b.error(f"{path}.coordinate", f"expected [lat, lon, alt], got {c!r}")
            return out + [self.number(x, f"{path}.coordinate[{k}]", nan_ok=True) for k, x in enumerate(c)]
        raise self.b.error(path, "a mission item needs params (7 numbers) or coordinate with param1..param4")


def _home(node: Any, r: _Items, path: str) -> GeoHome:
    if isinstance(node, dict):  # the older form: a mission item with a coordinate
        node = node.get("coordinate")
        path = f"{path}.coordinate"
    if not isinstance(node, list) or len(node) != 3:
        raise r.b.error(path, f"expected [lat, lon, alt], got {node!r}")
    lat, lon, alt = (r.number(x, f"{path}[{k}]") for k, x in enumerate(node))
    try:
        return GeoHome(lat, lon, alt)
    except LongtakeError as e:  # GeoHome's range check
        raise r.b.error(path, e.message) from None


def read_qgc(data: bytes, file: str, *, home: GeoHome | None = None, limits: Limits = Limits(),
             name: str = "mission") -> Mission:
    """Read a QGroundControl plan.

    Args:
        data: the file's bytes.
        file: its name, for messages.
        home: the ENU origin; None: the plan's ``plannedHomePosition``.
        limits: the scenario limits (speeds above ``speed_max`` are clamped).
        name: the scenario's name.

    Returns:
        The mission, its warnings in ``warnings``.

    Raises:
        MissionError: naming the file and the JSON path.
    """
    try:
        doc = json.loads(data.decode("utf-8-sig"))
    except UnicodeDecodeError as e:
        raise MissionError(f"not UTF-8 text ({e.reason} at byte {e.start})", file=file) from None
    except json.JSONDecodeError as e:
        raise MissionError(f"JSON syntax error at column {e.colno}: {e.msg}", file=file, field=f"line {e.lineno}") from None
    except RecursionError:
        raise MissionError("JSON nested too deeply to be a QGroundControl plan", file=file) from None
    probe = MissionBuilder(file, "qgc", GeoHome(0.0, 0.0))
    r = _Items(probe)
    if not isinstance(doc, dict):
        raise probe.error("(top level)", "expected a JSON object with fileType, mission")
    ftype = doc.get("fileType")
    if ftype == "Plan":
        mission, mpath = doc.get("mission"), "mission"
        if not isinstance(mission, dict):
            raise probe.error("mission", f"expected the mission object, got {mission!r}")
    elif ftype == "Mission":  # the older stand-alone .mission file
        mission, mpath = doc, ""
    else:
        raise probe.error("fileType", f"expected \"Plan\" (a QGroundControl plan), got {ftype!r}")
    pre = f"{mpath}." if mpath else ""
    version = mission.get("version", 2)
    if version not in (1, 2, "1.0", "2.0"):
        raise probe.error(f"{pre}version", f"expected mission version 1 or 2, got {version!r}")
    if home is None:
        if "plannedHomePosition" not in mission:
            raise probe.error(f"{pre}plannedHomePosition", "required, missing (or pass --home LAT,LON,ALT)")
        home = _home(mission["plannedHomePosition"], r, f"{pre}plannedHomePosition")
    b = MissionBuilder(file, "qgc", home, limits)
    r = _Items(b)
    b.header.append(f"plannedHomePosition: lat {home.lat_deg:.8f}, lon {home.lon_deg:.8f}, alt {home.alt_m:g} m AMSL")
    vtype = mission.get("vehicleType")
    speed_keys = ("hoverSpeed", "cruiseSpeed") if vtype in _MULTIROTORS or vtype is None else ("cruiseSpeed", "hoverSpeed")
    speed = DEFAULT_SPEED_M_S
    for k in reversed(speed_keys):
        if mission.get(k) is not None:
            v = r.number(mission[k], f"{pre}{k}")
            if v > 0:
                speed = v
    b.header.append(f"default speed {speed:g} m/s (the plan's {' / '.join(speed_keys)}; DO_CHANGE_SPEED changes it)")
    items = mission.get("items")
    if not isinstance(items, list):
        raise b.error(f"{pre}items", f"expected a list of mission items, got {items!r}")
    b.check_count(sum(1 for it in items if isinstance(it, dict) and it.get("command") in _NAV_COMMANDS),
                  f"{pre}items", "waypoint items (NAV_WAYPOINT, NAV_TAKEOFF, NAV_LOITER_TIME, NAV_RTL, NAV_LAND)")
    _walk(items, f"{pre}items", b, r, speed)
    return b.build(name)


def _walk(items: list, path: str, b: MissionBuilder, r: _Items, speed: float) -> None:
    """The mission items at ``path``, in order, into ``b``'s waypoints."""
    _Walk(b, r, speed).items(items, path)


class _Walk:
    """The state a walk through the items carries: the camera's ROI, yaw command and pitch so
    far, the leg speed, whether the flight has started or ended."""

    def __init__(self, b: MissionBuilder, r: _Items, speed: float) -> None:
        self.b, self.r, self.speed = b, r, speed
        self.heading = AngleTrack(("tangent",))
        self.elevation = AngleTrack(("const", 0.0))
        self.roi: str | None = None
        self.yaw_cmd: float | None = None   # CONDITION_YAW, until changed
        self.pitch = 0.0
        self.started = self.ended = False
        self.last_yaw: float | None = None

    def position(self, p: list[float], frame: int, ipath: str, *, ground: bool = False) -> np.ndarray:
        b = self.b
        if frame in _TERRAIN_FRAMES:
            raise b.error(f"{ipath}.frame", f"frame {frame} (altitude above terrain) is not supported: longtake has "
                          "no terrain model; use frame 3 (relative to home) or 0 (AMSL)")
        if frame not in _RELATIVE_FRAMES + _AMSL_FRAMES:
            raise b.error(f"{ipath}.frame", f"expected a global frame, 3 (relative altitude) or 0 (AMSL), got {frame}")
        lat, lon, alt = p[4], p[5], p[6]
        here = b.waypoints[-1].position if b.waypoints else np.zeros(3)
        if ground:
            z = GROUND_CLEARANCE_M
        elif not math.isfinite(alt):
            z = float(here[2])
        else:
            z = alt if frame in _RELATIVE_FRAMES else alt - b.home.alt_m
        if not (math.isfinite(lat) and math.isfinite(lon)) or (lat == 0.0 and lon == 0.0):
            return np.array([here[0], here[1], z])  # "current position"
        pos = to_enu(b.home, lat, lon, z)
        if ground:
            pos[2] = z
        return pos

    def add(self, name: str, src: str, pos: np.ndarray, wtype: WaypointType, radius: float | None, yaw: float) -> None:
        b = self.b
        if not self.started:
            self.started = True
            if self.yaw_cmd is not None or math.isfinite(yaw):
                b.initial_heading = yaw if math.isfinite(yaw) else self.yaw_cmd
                self.heading.prev = ("const", b.initial_heading)
            b.add(MissionWaypoint(name, pos, WaypointType.STOP, src))
            return
        if self.roi is not None:
            h_int = ("poi", self.roi)
        elif math.isfinite(yaw):
            h_int = ("const", yaw)
        elif self.yaw_cmd is not None:
            h_int = ("const", self.yaw_cmd)
        else:
            h_int = ("tangent",)
        e_int = ("poi", self.roi) if self.roi is not None else ("const", self.pitch)
        if distance_m(b.waypoints[-1].position, pos) >= 1e-3:
            hb, eb = self.heading.leg(h_int, b.pois), self.elevation.leg(e_int, b.pois)
        else:  # merges into the previous waypoint (MissionBuilder.add): no leg, no camera change
            hb = eb = None
        b.add(MissionWaypoint(name, pos, wtype, src, radius=radius if wtype is WaypointType.AUTONEXT else None,
                              speed=self.speed, heading=hb, elevation=eb))
        if math.isfinite(yaw):
            self.last_yaw = yaw

    def items(self, items: list, path: str) -> None:
        b, r = self.b, self.r
        for i, item in enumerate(items):
            ipath = f"{path}[{i}]"
            if not isinstance(item, dict):
                raise b.error(ipath, f"expected a mission item object, got {item!r}")
            itype = item.get("type", "SimpleItem")
            if itype == "ComplexItem":
                b.skip(f"ComplexItem {item.get('complexItemType', '')}".strip(), f"items[{i}]")
                continue
            if itype not in ("SimpleItem", "missionItem"):
                raise b.error(f"{ipath}.type", f"expected SimpleItem or ComplexItem, got {itype!r}")
            if "command" not in item:
                raise b.error(f"{ipath}.command", "required, missing")
            cmd = r.integer(item["command"], f"{ipath}.command")
            jid = r.integer(item["doJumpId"], f"{ipath}.doJumpId") if "doJumpId" in item else i + 1
            frame = r.integer(item.get("frame", 3), f"{ipath}.frame")
            p = r.params(item, ipath)
            auto = item.get("autoContinue", True)
            if not isinstance(auto, bool):
                raise b.error(f"{ipath}.autoContinue", f"expected true or false, got {auto!r}")
            name, src = f"J{jid}", f"items[{i}] {_cmd_name(cmd)}, doJumpId {jid}"
            if self.ended:
                b.skip("after the mission's end (RTL or land)", name)
                continue
            if cmd in (NAV_TAKEOFF, NAV_WAYPOINT, NAV_LOITER_TIME, NAV_RTL, NAV_LAND):
                self.navigate(cmd, p, frame, ipath, name, src, auto)
            else:
                self.command(cmd, p, frame, ipath, name, src, jid)

    def navigate(self, cmd: int, p: list[float], frame: int, ipath: str, name: str, src: str, auto: bool) -> None:
        """A NAV_ item: a waypoint to fly to."""
        b = self.b
        yaw = compass_to_enu(p[3]) if math.isfinite(p[3]) else math.nan
        if cmd == NAV_TAKEOFF:
            pos = self.position(p, frame, ipath)
            if not b.waypoints:
                lat_unset = not (math.isfinite(p[4]) and math.isfinite(p[5])) or (p[4] == 0.0 and p[5] == 0.0)
                if lat_unset:
                    pos[:2] = 0.0  # straight up from home
            self.add(name, src, pos, WaypointType.STOP, None, yaw)
        elif cmd == NAV_WAYPOINT:
            if not self.started:  # no take-off: start on the ground at home
                self.add("home", "synthesised: the plannedHomePosition, on the ground",
                         np.array([0.0, 0.0, GROUND_CLEARANCE_M]), WaypointType.STOP, None, math.nan)
            stop = p[0] > 0 or not auto
            radius = p[1] if p[1] > 0 else DEFAULT_RADIUS_M
            self.add(name, src + (f", radius {radius:g} m" if not stop else f", hold {p[0]:g} s" if p[0] > 0
                                  else ", autoContinue false"),
                     self.position(p, frame, ipath), WaypointType.STOP if stop else WaypointType.AUTONEXT, radius, yaw)
        elif cmd == NAV_LOITER_TIME:
            pos = self.position(p, frame, ipath)
            if b.waypoints and distance_m(b.waypoints[-1].position, pos) < 1e-3:
                b.make_stop()
            else:
                self.add(name, src + f", {p[0]:g} s", pos, WaypointType.STOP, None, math.nan)
        else:  # NAV_RTL, NAV_LAND
            if not b.waypoints:
                raise b.error(ipath, f"{_cmd_name(cmd)} before any waypoint: nothing to fly")
            if cmd == NAV_RTL:
                pos = np.array([0.0, 0.0, max(b.waypoints[-1].position[2], GROUND_CLEARANCE_M)])
                src += ", a stop above home"
            else:
                pos = self.position(p, frame if frame in _RELATIVE_FRAMES + _AMSL_FRAMES else 3, ipath, ground=True)
                src += f", on the ground ({GROUND_CLEARANCE_M:g} m above it)"
            self.add(name, src, pos, WaypointType.STOP, None, math.nan)
            self.ended = True

    def command(self, cmd: int, p: list[float], frame: int, ipath: str, name: str, src: str, jid: int) -> None:
        """A DO_ or CONDITION_ item: speed, ROI, yaw, gimbal pitch for the legs that follow."""
        b = self.b
        if cmd == DO_CHANGE_SPEED:
            if p[0] in (2.0, 3.0):
                b.skip("DO_CHANGE_SPEED (178) climb/descent speed", name)
            elif math.isfinite(p[1]) and p[1] > 0:
                self.speed = p[1]
        elif cmd in (DO_SET_ROI_LOCATION, DO_SET_ROI):
            if cmd == DO_SET_ROI and p[0] == 0.0:
                self.roi = None
            elif cmd == DO_SET_ROI and p[0] != 3.0:
                b.skip(f"DO_SET_ROI (201) mode {p[0]:g} (only 3, a location, is framed)", name)
            else:
                if not (math.isfinite(p[4]) and math.isfinite(p[5])):
                    raise b.error(f"{ipath}.params[4]", "the ROI needs a latitude and longitude")
                alt_frame = frame if frame in _RELATIVE_FRAMES + _AMSL_FRAMES + _TERRAIN_FRAMES else 3
                pos = self.position(p[:6] + [p[6] if math.isfinite(p[6]) else 0.0], alt_frame, ipath)
                self.roi = b.add_poi(f"roi_J{jid}", pos, src)
        elif cmd == DO_SET_ROI_NONE:
            self.roi = None
        elif cmd == CONDITION_YAW:
            if p[3] == 1.0:  # relative to the current heading
                base = self.yaw_cmd if self.yaw_cmd is not None else self.last_yaw
                if base is None:
                    base = _leg_heading(b)
                direction = -1.0 if p[2] == -1.0 else 1.0  # -1 counter-clockwise, 1 clockwise (compass)
                self.yaw_cmd = base - direction * math.radians(p[0])
            else:
                self.yaw_cmd = compass_to_enu(p[0])
        elif cmd in (DO_MOUNT_CONTROL, DO_GIMBAL_PITCHYAW):
            if math.isfinite(p[0]):
                self.pitch = math.radians(max(-90.0, min(90.0, p[0])))
        else:
            b.skip(_cmd_name(cmd), name)


def _leg_heading(b: MissionBuilder) -> float:
    w = b.waypoints
    if len(w) >= 2:
        d = w[-1].position - w[-2].position
        if math.hypot(d[0], d[1]) > 1e-6:
            return math.atan2(d[1], d[0])
    return b.initial_heading if b.initial_heading is not None else math.pi / 2


# --------------------------------------------------------------------------- write
def write_qgc(legs, home: GeoHome, *, cruise_speed: float) -> str:
    """A QGroundControl plan (JSON text) flying ``legs``.

    Args:
        legs: :class:`~longtake.missions.export.ExportWaypoint` sequence; the first is the start.
        home: the plan's ``plannedHomePosition``.
        cruise_speed: the plan's hover and cruise speed [m/s].

    Returns:
        The ``.plan`` text.
    """
    from .geodesy import to_geodetic
    from .mission import enu_to_compass_deg

    items: list[dict] = []

    def item(cmd: int, params: list, frame: int = 2) -> None:
        clean = [None if (isinstance(x, float) and not math.isfinite(x)) else x for x in params]
        items.append({"autoContinue": True, "command": cmd, "doJumpId": len(items) + 1, "frame": frame,
                      "params": clean, "type": "SimpleItem"})

    speed = None
    pitch = None
    roi = None
    for k, w in enumerate(legs):
        lat, lon, h = (float(x) for x in to_geodetic(home, w.position))
        if k > 0:
            if w.poi_position is not None and (roi is None or np.linalg.norm(roi - w.poi_position) > 1e-6):
                plat, plon, ph = (float(x) for x in to_geodetic(home, w.poi_position))
                item(DO_SET_ROI_LOCATION, [0, 0, 0, 0, round(plat, 9), round(plon, 9), round(ph, 3)], frame=3)
                roi = w.poi_position
            elif w.poi_position is None and roi is not None:
                item(DO_SET_ROI_NONE, [0, 0, 0, 0, 0, 0, 0])
                roi = None
            if speed is None or abs(w.speed - speed) > 0.05:
                item(DO_CHANGE_SPEED, [1, round(w.speed, 2), -1, 0, 0, 0, 0])
                speed = w.speed
            if w.poi_position is None and (pitch is None or abs(w.pitch_deg - pitch) > 0.5):
                item(DO_GIMBAL_PITCHYAW, [round(w.pitch_deg, 2), math.nan, math.nan, math.nan, 0, 0, 0])
                pitch = w.pitch_deg
        yaw = math.nan if (w.poi_position is not None or w.along_path) else round(enu_to_compass_deg(w.heading), 2)
        pos = [round(lat, 9), round(lon, 9), round(h, 3)]
        if k == 0:
            item(NAV_TAKEOFF, [0, 0, 0, yaw] + pos, frame=3)
        else:
            hold = 0.1 if w.stop else 0.0
            item(NAV_WAYPOINT, [hold, 0.0 if w.stop else round(w.radius, 3), 0, yaw] + pos, frame=3)
    doc = {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "longtake",
        "mission": {
            "cruiseSpeed": round(cruise_speed, 2), "firmwareType": 12, "globalPlanAltitudeMode": 1,
            "hoverSpeed": round(cruise_speed, 2), "items": items,
            "plannedHomePosition": [home.lat_deg, home.lon_deg, home.alt_m], "vehicleType": 2, "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }
    return json.dumps(doc, indent=4) + "\n"
