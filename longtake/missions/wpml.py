"""DJI WPML missions: a KMZ (zip) holding ``wpmz/waylines.wpml`` (and usually ``wpmz/template.kml``).

Read, waypoint I<index> from each ``Placemark`` of the first ``Folder`` (a wayline):

- position: ``Point/coordinates`` (lon,lat) and ``executeHeight`` (``height`` in a template),
  by the folder's ``executeHeightMode``: ``relativeToStartPoint`` above the take-off point,
  ``WGS84`` ellipsoid height minus the home's; ``realTimeFollowSurface`` is refused (no terrain);
- ENU origin: ``--home``, else ``missionConfig/takeOffRefPoint`` (``lat,lon,height``), else the
  first waypoint on the ground (relative heights only);
- speed: ``waypointSpeed`` (else the folder's ``autoFlightSpeed``), the speed of the leg
  leaving the waypoint;
- heading (``waypointHeadingParam``, else the folder's ``globalWaypointHeadingParam``), of the
  leg leaving the waypoint: ``followWayline`` tangent, ``fixed`` constant at its
  ``waypointHeadingAngle``, ``smoothTransition`` smooth to the next waypoint's angle,
  ``towardPOI`` towards ``waypointPoiPoint``; ``manually`` smooth;
- turn (``waypointTurnParam``, else ``globalWaypointTurnMode``): ``toPointAndStop*`` a stop,
  ``toPointAndPassWithContinuityCurvature`` autonext with ``waypointTurnDampingDist`` as its
  radius (a lock when 0, it passes through the point), ``coordinateTurn`` autonext with it (a
  stated default when 0);
- actions (``actionGroup`` from ``actionGroupStartIndex``): ``gimbalRotate`` sets the camera
  elevation (``gimbalPitchRotateAngle``) of the following legs, ``gimbalEvenlyRotate`` ramps
  it over the next leg, ``hover`` makes a stop; others are skipped with one warning per kind;
- ``finishAction`` ``goHome``: a final stop above home; ``autoLand``: a final stop on the ground.

Safety: the zip's entries are counted and their sizes capped before anything is inflated (a
zip bomb stops at the cap); the XML must be UTF-8 and may not hold a DTD (``<!DOCTYPE`` or
``<!ENTITY``): entity expansion (the "billion laughs") and external entities both need one, and
WPML never has one, so refusing it leaves the standard library's parser nothing dangerous to
do, with no extra dependency (defusedxml would do the same check).
"""
from __future__ import annotations

import io
import math
import xml.etree.ElementTree as ET
import zipfile

import numpy as np

from ..errors import LongtakeError
from ..planning.flight_plan import AngleBehaviour, AngleMode, Limits, WaypointType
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
)

__all__ = ["read_wpml", "looks_like_wpml", "MAX_ENTRIES", "MAX_XML_BYTES"]

#: most entries a KMZ may hold, and most bytes its XML files may inflate to
MAX_ENTRIES = 256
MAX_XML_BYTES = 16 * 1024 * 1024
WAYLINES = "wpmz/waylines.wpml"
TEMPLATE = "wpmz/template.kml"


def looks_like_wpml(data: bytes) -> bool:
    """A zip (``PK``) naming ``wpmz/``, or XML text naming the WPML namespace."""
    if data[:2] == b"PK":
        return b"wpmz/" in data[:1 << 16] or b"wpmz/" in data[-(1 << 16):]
    head = data[:4096].lstrip()
    return head.startswith(b"<") and b"dji.com/wpmz" in head


def _unzip(data: bytes, file: str) -> dict[str, bytes]:
    """The KMZ's waylines (and template) XML, inflated under the caps."""
    try:
        z = zipfile.ZipFile(io.BytesIO(data))
    except zipfile.BadZipFile as e:
        raise MissionError(f"not a KMZ (zip) file: {e}", file=file) from None
    infos = z.infolist()
    if len(infos) > MAX_ENTRIES:
        raise MissionError(f"the KMZ holds {len(infos)} entries, more than the {MAX_ENTRIES} a mission may", file=file)
    names = {i.filename: i for i in infos}
    if WAYLINES not in names:
        raise MissionError(f"the KMZ holds no {WAYLINES} (entries: {', '.join(list(names)[:8]) or 'none'})",
                           file=file, field=WAYLINES)
    out = {}
    for name in (WAYLINES, TEMPLATE):
        info = names.get(name)
        if info is None:
            continue
        if info.file_size > MAX_XML_BYTES:
            raise MissionError(f"inflates to {info.file_size} bytes, more than the {MAX_XML_BYTES} allowed", file=file, field=name)
        try:
            with z.open(info) as fh:
                raw = fh.read(MAX_XML_BYTES + 1)
        except (zipfile.BadZipFile, OSError, RuntimeError, NotImplementedError) as e:
            raise MissionError(f"cannot inflate: {e}", file=file, field=name) from None
        if len(raw) > MAX_XML_BYTES:  # a lying header
            raise MissionError(f"inflates to more than the {MAX_XML_BYTES} bytes allowed", file=file, field=name)
        out[name] = raw
    return out


def _parse_xml(raw: bytes, file: str, part: str) -> ET.Element:
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise MissionError(f"not UTF-8 XML ({e.reason} at byte {e.start})", file=file, field=part) from None
    if "<!DOCTYPE" in text or "<!ENTITY" in text:
        raise MissionError("holds a DTD (<!DOCTYPE or <!ENTITY>), which WPML never has: refused (entity expansion)",
                           file=file, field=part)
    try:
        return ET.fromstring(text)
    except ET.ParseError as e:
        line, col = e.position
        raise MissionError(f"XML syntax error at line {line}, column {col + 1}: {str(e).split(':')[0]}",
                           file=file, field=part) from None


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _child(el: ET.Element | None, name: str) -> ET.Element | None:
    if el is None:
        return None
    for c in el:
        if _local(c.tag) == name:
            return c
    return None


def _children(el: ET.Element, name: str) -> list[ET.Element]:
    return [c for c in el if _local(c.tag) == name]


class _Xml:
    """Typed reads of elements; errors name the element path."""

    def __init__(self, b: MissionBuilder, part: str) -> None:
        self.b, self.part = b, part

    def text(self, el: ET.Element | None, name: str, where: str, default: str | None = None) -> str | None:
        c = _child(el, name)
        if c is None or c.text is None or not c.text.strip():
            return default
        return c.text.strip()

    def number(self, el: ET.Element | None, name: str, where: str, default: float | None = None) -> float | None:
        t = self.text(el, name, where)
        if t is None:
            return default
        try:
            v = float(t)
        except ValueError:
            raise self.b.error(f"{self.part}: {where}/wpml:{name}", f"expected a number, got {t!r}") from None
        if not math.isfinite(v):
            raise self.b.error(f"{self.part}: {where}/wpml:{name}", f"expected a finite number, got {t!r}")
        return v

    def numbers(self, t: str, where: str, n: tuple[int, ...]) -> list[float]:
        try:
            vals = [float(x) for x in t.replace(" ", "").split(",") if x != ""]
        except ValueError:
            vals = []
        if len(vals) not in n or not all(math.isfinite(v) for v in vals):
            raise self.b.error(f"{self.part}: {where}", f"expected {' or '.join(map(str, n))} comma-separated numbers, got {t!r}")
        return vals


def read_wpml(data: bytes, file: str, *, home: GeoHome | None = None, limits: Limits = Limits(),
              name: str = "mission") -> Mission:
    """Read a DJI WPML mission (a KMZ, or the ``waylines.wpml`` XML itself).

    Args:
        data: the file's bytes.
        file: its name, for messages.
        home: the ENU origin; None: the take-off reference point, else the first waypoint on
            the ground.
        limits: the scenario limits (speeds above ``speed_max`` are clamped).
        name: the scenario's name.

    Returns:
        The mission.

    Raises:
        MissionError: naming the file and the XML element.
    """
    parts = _unzip(data, file) if data[:2] == b"PK" else {WAYLINES: data}
    root = _parse_xml(parts[WAYLINES], file, WAYLINES)
    template = _parse_xml(parts[TEMPLATE], file, TEMPLATE) if TEMPLATE in parts else None
    probe = MissionBuilder(file, "wpml", GeoHome(0.0, 0.0))
    x = _Xml(probe, WAYLINES)
    doc = _child(root, "Document")
    if _local(root.tag) != "kml" or doc is None:
        raise probe.error(f"{WAYLINES}: {_local(root.tag)}", "expected <kml><Document> with wpml:missionConfig and a Folder")
    config = _child(doc, "missionConfig")
    folder = _child(doc, "Folder")
    if folder is None:
        raise probe.error(f"{WAYLINES}: Document/Folder", "required, missing: the wayline")
    hmode = _height_mode(x, folder, template)
    placemarks = _children(folder, "Placemark")
    if not placemarks:
        raise probe.error(f"{WAYLINES}: Folder/Placemark", "no waypoints")
    probe.check_count(len(placemarks), f"{WAYLINES}: Folder/Placemark", "placemarks (waypoints)")
    ref = _take_off_point(x, config, template)
    if home is None:
        home = _take_off_home(x, ref, hmode)
    b = MissionBuilder(file, "wpml", GeoHome(0.0, 0.0) if home is None else home, limits)
    x.b = b
    speed_default = x.number(folder, "autoFlightSpeed", "Folder",
                             default=x.number(config, "globalTransitionalSpeed", "missionConfig", default=DEFAULT_SPEED_M_S))
    b.header.append(f"executeHeightMode {hmode}; default speed {speed_default:g} m/s")
    wps = [_placemark(x, j, pm, folder, speed_default) for j, pm in enumerate(placemarks)]
    if home is None:  # the coordinates were range-checked above
        home = GeoHome(wps[0]["lat"], wps[0]["lon"], 0.0)
        b.home = home
    _Legs(x, b, home, hmode, speed_default).add(wps)
    _finish(x, b, config, speed_default)
    return b.build(name)


def _height_mode(x: _Xml, folder: ET.Element, template: ET.Element | None) -> str:
    """The wayline's ``executeHeightMode`` (else the template's), refused where longtake cannot fly it."""
    hmode = x.text(folder, "executeHeightMode", "Folder", default=None)
    if hmode is None and template is not None:
        tf = _child(_child(template, "Document"), "Folder")
        hmode = x.text(_child(tf, "waylineCoordinateSysParam"), "heightMode", "Folder", default=None)
    hmode = hmode or "relativeToStartPoint"
    if hmode in ("realTimeFollowSurface", "relativeToGround", "aboveGroundLevel"):
        raise x.b.error(f"{WAYLINES}: Folder/wpml:executeHeightMode", f"{hmode!r} (heights above terrain) is not "
                        "supported: longtake has no terrain model; use relativeToStartPoint or WGS84")
    if hmode not in ("relativeToStartPoint", "WGS84", "EGM96"):
        raise x.b.error(f"{WAYLINES}: Folder/wpml:executeHeightMode", f"expected relativeToStartPoint or WGS84, got {hmode!r}")
    return hmode


def _take_off_point(x: _Xml, config: ET.Element | None, template: ET.Element | None) -> list[float] | None:
    """The ``takeOffRefPoint`` (lat, lon[, height]) of the wayline's or the template's missionConfig."""
    for cfg in (config, _child(_child(template, "Document"), "missionConfig") if template is not None else None):
        t = x.text(cfg, "takeOffRefPoint", "missionConfig")
        if t is not None:
            return x.numbers(t, "missionConfig/wpml:takeOffRefPoint", (2, 3))
    return None


def _take_off_home(x: _Xml, ref: list[float] | None, hmode: str) -> GeoHome | None:
    """The home at the take-off reference point ``ref`` (None: none, and the heights need none)."""
    if ref is not None:
        try:
            return GeoHome(ref[0], ref[1], ref[2] if len(ref) > 2 else 0.0)
        except LongtakeError as e:
            raise x.b.error("missionConfig/wpml:takeOffRefPoint", f"expected lat,lon,height: {e.message}") from None
    if hmode != "relativeToStartPoint":
        raise x.b.error(f"{WAYLINES}: missionConfig/wpml:takeOffRefPoint", f"executeHeightMode {hmode} needs the "
                        "take-off point's height: pass --home LAT,LON,ALT (or give the KMZ a takeOffRefPoint)")
    return None


def _placemark(x: _Xml, j: int, pm: ET.Element, folder: ET.Element, speed_default: float) -> dict:
    """What one ``Placemark`` (a waypoint) states, its coordinates checked."""
    where = f"Folder/Placemark[{j + 1}]"
    idx_t = x.text(pm, "index", where)
    try:
        idx = int(idx_t) if idx_t is not None else j
    except ValueError:
        raise x.b.error(f"{WAYLINES}: {where}/wpml:index", f"expected an integer, got {idx_t!r}") from None
    coords = x.text(_child(pm, "Point"), "coordinates", where)
    if coords is None:
        raise x.b.error(f"{WAYLINES}: {where}/Point/coordinates", "required, missing (lon,lat)")
    lonlat = x.numbers(coords, f"{where}/Point/coordinates", (2, 3))
    lon, lat = lonlat[0], lonlat[1]
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        raise x.b.error(f"{WAYLINES}: {where}/Point/coordinates", f"expected lon,lat in degrees, got {coords!r}")
    h = x.number(pm, "executeHeight", where, default=x.number(pm, "height", where))
    if h is None:
        raise x.b.error(f"{WAYLINES}: {where}/wpml:executeHeight", "required, missing")
    hp = _child(pm, "waypointHeadingParam")
    hp = _child(folder, "globalWaypointHeadingParam") if hp is None else hp
    g_turn = x.text(folder, "globalWaypointTurnMode", "Folder", default="toPointAndStopWithDiscontinuityCurvature")
    turn = _child(pm, "waypointTurnParam")
    actions = []
    for g in _children(pm, "actionGroup"):
        for a in _children(g, "action"):
            func = x.text(a, "actionActuatorFunc", f"{where}/wpml:actionGroup/wpml:action") or "?"
            actions.append((func, _child(a, "actionActuatorFuncParam")))
    return {"idx": idx, "lat": lat, "lon": lon, "h": h, "where": where,
            "speed": x.number(pm, "waypointSpeed", where, default=speed_default),
            "hmode": x.text(hp, "waypointHeadingMode", where, default="followWayline"),
            "hangle": x.number(hp, "waypointHeadingAngle", where, default=None),
            "poi": x.text(hp, "waypointPoiPoint", where),
            "turn": x.text(turn, "waypointTurnMode", where, default=g_turn) if turn is not None else g_turn,
            "damp": x.number(turn, "waypointTurnDampingDist", where, default=0.0) if turn is not None else 0.0,
            "actions": actions}


def _waypoint_type(x: _Xml, w: dict) -> tuple[WaypointType, float | None]:
    """The waypoint type and autonext radius [m] of a placemark's turn mode."""
    turn = w["turn"]
    if turn.startswith("toPointAndStop"):
        return WaypointType.STOP, None
    if "Pass" in turn:
        return (WaypointType.AUTONEXT, w["damp"]) if w["damp"] > 0 else (WaypointType.LOCK, None)
    if turn == "coordinateTurn":
        return WaypointType.AUTONEXT, w["damp"] if w["damp"] > 0 else DEFAULT_RADIUS_M
    raise x.b.error(f"{WAYLINES}: {w['where']}/wpml:waypointTurnParam/wpml:waypointTurnMode",
                    f"unknown turn mode {turn!r}; expected coordinateTurn, toPointAndStop..., toPointAndPass...")


class _Legs:
    """The placemarks as waypoints, in order: each leg's heading from the previous placemark's
    heading mode, its elevation from the gimbal actions flown so far."""

    def __init__(self, x: _Xml, b: MissionBuilder, home: GeoHome, hmode: str, speed_default: float) -> None:
        self.x, self.b, self.home, self.hmode, self.speed_default = x, b, home, hmode, speed_default
        self.heading = AngleTrack(("tangent",))
        self.elevation = AngleTrack(("const", 0.0))
        self.pitch = 0.0
        self.ramp_next: float | None = None

    def height_rel(self, hv: float) -> float:
        return hv if self.hmode == "relativeToStartPoint" else hv - self.home.alt_m

    def add(self, wps: list[dict]) -> None:
        b = self.b
        for k, w in enumerate(wps):
            name_k, src = f"I{w['idx']}", f"{w['where']} (wpml:index {w['idx']})"
            pos = to_enu(self.home, w["lat"], w["lon"], self.height_rel(w["h"]))
            wtype, radius = _waypoint_type(self.x, w)
            if k > 0:
                prev = wps[k - 1]
                hb = self._heading(prev, w)
                eb = self._elevation()
                spd = prev["speed"] if prev["speed"] and prev["speed"] > 0 else self.speed_default
                b.add(MissionWaypoint(name_k, pos, wtype, src + (f", radius {radius:g} m" if radius else ""),
                                      radius=radius, speed=spd, heading=hb, elevation=eb, heading_rule=prev["hmode"]))
            else:
                if w["hmode"] in ("fixed", "smoothTransition") and w["hangle"] is not None:
                    b.initial_heading = compass_to_enu(w["hangle"])
                    self.heading.prev = ("const", b.initial_heading)
                b.add(MissionWaypoint(name_k, pos, WaypointType.STOP, src))
            self._actions(k, w, name_k)

    def _heading(self, prev: dict, w: dict) -> AngleBehaviour:
        """The heading of the leg from ``prev`` to ``w``: the heading mode of ``prev``."""
        b, x = self.b, self.x
        hm = prev["hmode"]
        if hm == "followWayline":
            h_int = ("tangent",)
        elif hm == "fixed":
            h_int = ("const", compass_to_enu(prev["hangle"] or 0.0))
        elif hm == "smoothTransition" and w["hangle"] is not None:
            h_int = ("const", compass_to_enu(w["hangle"]))
        elif hm == "towardPOI":
            if prev["poi"] is None:
                raise b.error(f"{WAYLINES}: {prev['where']}/wpml:waypointHeadingParam/wpml:waypointPoiPoint",
                              "towardPOI needs a waypointPoiPoint (lat,lon,height)")
            p = x.numbers(prev["poi"], f"{prev['where']}/wpml:waypointHeadingParam/wpml:waypointPoiPoint", (2, 3))
            poi = b.add_poi(f"poi_I{prev['idx']}",
                            to_enu(self.home, p[0], p[1], self.height_rel(p[2] if len(p) > 2 else 0.0)),
                            f"the waypointPoiPoint of I{prev['idx']}")
            h_int = ("poi", poi)
        elif hm in ("manually", "smoothTransition"):
            h_int = ("smooth",)
        else:
            raise b.error(f"{WAYLINES}: {prev['where']}/wpml:waypointHeadingParam/wpml:waypointHeadingMode",
                          f"unknown heading mode {hm!r}; expected followWayline, fixed, smoothTransition, towardPOI")
        if h_int[0] == "smooth":
            self.heading.prev = ("smooth",)
            return AngleBehaviour(AngleMode.SMOOTH)
        return self.heading.leg(h_int, b.pois)

    def _elevation(self) -> AngleBehaviour:
        """The elevation of the next leg: a ramp to a gimbalEvenlyRotate's angle, else the pitch held."""
        if self.ramp_next is not None:
            eb = AngleBehaviour(AngleMode.RAMP, end=self.ramp_next)
            self.elevation.prev = ("const", self.ramp_next)
            self.pitch, self.ramp_next = self.ramp_next, None
            return eb
        return self.elevation.leg(("const", self.pitch), self.b.pois)

    def _actions(self, k: int, w: dict, name_k: str) -> None:
        """A placemark's actions: gimbal pitch (at once or over the next leg), hover (a stop)."""
        b, x = self.b, self.x
        for func, param in w["actions"]:
            awhere = f"{w['where']}/wpml:actionGroup/wpml:action/wpml:actionActuatorFuncParam"
            if func in ("gimbalRotate", "gimbalEvenlyRotate"):
                enabled = x.number(param, "gimbalPitchRotateEnable", awhere, default=1.0)
                angle = x.number(param, "gimbalPitchRotateAngle", awhere, default=None)
                if angle is None or not enabled:
                    continue
                angle = math.radians(max(-90.0, min(90.0, angle)))
                if func == "gimbalRotate":
                    if k == 0:
                        b.initial_elevation = angle
                        self.elevation.prev = ("const", angle)
                    self.pitch = angle
                else:
                    self.ramp_next = angle
            elif func == "hover":
                b.make_stop()
            else:
                b.skip(f"WPML action {func}", name_k)


def _finish(x: _Xml, b: MissionBuilder, config: ET.Element | None, speed_default: float) -> None:
    """The mission's ``finishAction``: a stop above home (goHome), a landing (autoLand), else a warning."""
    finish = x.text(config, "finishAction", "missionConfig", default="noAction")
    last = b.waypoints[-1]
    if finish == "goHome":
        z = max(float(last.position[2]), GROUND_CLEARANCE_M)
        b.add(MissionWaypoint("home", np.array([0.0, 0.0, z]), WaypointType.STOP,
                              "synthesised: missionConfig finishAction goHome, a stop above home",
                              speed=speed_default, heading=AngleBehaviour(AngleMode.SMOOTH),
                              elevation=AngleBehaviour(AngleMode.SMOOTH)))
    elif finish == "autoLand":
        b.add(MissionWaypoint("land", np.array([last.position[0], last.position[1], GROUND_CLEARANCE_M]),
                              WaypointType.STOP, "synthesised: missionConfig finishAction autoLand, on the ground",
                              speed=speed_default, heading=AngleBehaviour(AngleMode.SMOOTH),
                              elevation=AngleBehaviour(AngleMode.SMOOTH)))
    elif finish not in ("noAction", "gotoFirstWaypoint"):
        b.warn(f"missionConfig finishAction {finish!r} not flown")
    elif finish == "gotoFirstWaypoint":
        b.warn("missionConfig finishAction gotoFirstWaypoint not flown")
