"""Litchi waypoint missions (CSV, the Mission Hub's export) in and out.

The header names the columns (``latitude,longitude,altitude(m),heading(deg),curvesize(m),
rotationdir,gimbalmode,gimbalpitchangle,actiontype1,actionparam1,...,actiontype15,actionparam15,
altitudemode,speed(m/s),poi_latitude,poi_longitude,poi_altitude(m),poi_altitudemode,
photo_timeinterval,photo_distinterval``, 46 columns); the imperial variant has ``(ft)`` lengths
(and ``(mph)`` or ``(km/h)`` speeds are read too). Columns are found by name.

Read, row R<k> (k from 1) being waypoint k:

- the ENU origin is the first waypoint on the ground (``--home`` overrides); altitudes are
  above the take-off point (``altitudemode`` 1, above ground, is read the same, with a warning:
  longtake has no terrain);
- ``curvesize`` 0 is a stop, > 0 an autonext waypoint with that radius; a ``stay for`` action
  (type 0) makes a stop; the last row is a stop;
- the speed of a row is that of the leg leaving it (Litchi's reading); 0 is the cruise speed;
- heading: each row's compass heading, interpolated along the leg that reaches it in the row's
  ``rotationdir`` (0 clockwise, 1 counter-clockwise) as a ramp, or ``tangent`` on every leg
  (``heading="tangent"``, Litchi's auto heading);
- ``gimbalmode`` 1 (focus POI) with the row's POI: heading and elevation towards the POI (the
  Bebop's camera turns with the drone, so framing a POI takes both); 2 (interpolate): the pitch
  ramps to the row's ``gimbalpitchangle``; 0: the pitch is held;
- compass headings (0 north, clockwise) become the scenario's (from +x east, counter-clockwise).

Write: :func:`write_litchi` (used by ``longtake export``).
"""
from __future__ import annotations

import csv
import io
import math


from ..planning.flight_plan import AngleBehaviour, AngleMode, Limits, WaypointType
from .geodesy import GeoHome, to_enu
from .mission import (
    DEFAULT_SPEED_M_S,
    Mission,
    MissionBuilder,
    MissionError,
    MissionWaypoint,
    compass_to_enu,
)

__all__ = ["read_litchi", "looks_like_litchi", "write_litchi", "LITCHI_HEADER"]

_FT = 0.3048
_LENGTH_UNITS = {"m": 1.0, "ft": _FT}
_SPEED_UNITS = {"m/s": 1.0, "mph": 0.44704, "km/h": 1.0 / 3.6}
#: the 46 columns of the metric header, in Litchi's order
LITCHI_HEADER = (
    ["latitude", "longitude", "altitude(m)", "heading(deg)", "curvesize(m)", "rotationdir", "gimbalmode",
     "gimbalpitchangle"]
    + [c for k in range(1, 16) for c in (f"actiontype{k}", f"actionparam{k}")]
    + ["altitudemode", "speed(m/s)", "poi_latitude", "poi_longitude", "poi_altitude(m)", "poi_altitudemode",
       "photo_timeinterval", "photo_distinterval"]
)
_ACTIONS = {1: "take photo", 2: "start recording", 3: "stop recording", 4: "rotate aircraft", 5: "tilt camera"}


def looks_like_litchi(data: bytes) -> bool:
    """True when the first line is a Litchi header (``latitude,longitude,altitude(``)."""
    first = data[:512].lstrip(b"\xef\xbb\xbf").split(b"\n", 1)[0].strip().lower()
    return first.startswith(b"latitude,longitude,altitude(")


class _Columns:
    """Column lookup by name, with the unit each length or speed column states."""

    def __init__(self, header: list[str], b: MissionBuilder) -> None:
        self.b = b
        self.index: dict[str, int] = {}
        self.scale: dict[str, float] = {}
        for j, raw in enumerate(header):
            name = raw.strip().lower()
            base, unit = name, None
            if "(" in name and name.endswith(")"):
                base, unit = name[:-1].split("(", 1)
            self.index[base] = j
            if unit is not None:
                table = _SPEED_UNITS if base == "speed" else _LENGTH_UNITS if base != "heading" else {"deg": 1.0}
                if unit not in table:
                    raise b.error(f"line 1, column {j + 1}", f"unknown unit {unit!r} in {raw!r}; expected one of "
                                  f"{', '.join(table)}")
                self.scale[base] = table[unit]
        required = ("latitude", "longitude", "altitude", "heading", "curvesize", "rotationdir", "gimbalmode",
                    "gimbalpitchangle", "altitudemode", "speed", "poi_latitude", "poi_longitude", "poi_altitude")
        missing = [c for c in required if c not in self.index]
        if missing:
            raise b.error("line 1", f"not a Litchi header: column{'s' if len(missing) > 1 else ''} "
                          f"{', '.join(missing)} missing (expected {','.join(LITCHI_HEADER[:8])},...)")

    def get(self, row: list[str], name: str, line: int, *, default: float | None = None) -> float:
        j = self.index.get(name)
        if j is None:
            return default if default is not None else math.nan
        where = f"line {line}, column {j + 1} ({name})"
        if j >= len(row):
            if default is not None:
                return default
            raise self.b.error(where, f"missing: the row has {len(row)} columns")
        text = row[j].strip()
        if text == "" and default is not None:
            return default
        try:
            v = float(text)
        except ValueError:
            raise self.b.error(where, f"expected a number, got {text!r}") from None
        if not math.isfinite(v):
            raise self.b.error(where, f"expected a finite number, got {text!r}")
        return v * self.scale.get(name, 1.0)


def _read_rows(data: bytes, file: str) -> tuple[list[tuple[int, list[str]]], list[dict]]:
    """The non-empty rows of a Litchi CSV (with their line numbers) and each row's values, every
    value checked against its range."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise MissionError(f"not UTF-8 text ({e.reason} at byte {e.start})", file=file) from None
    reader = csv.reader(io.StringIO(text))
    probe = MissionBuilder(file, "litchi", GeoHome(0.0, 0.0))
    try:
        header = next(reader)
    except StopIteration:
        raise MissionError("the file is empty; expected a Litchi CSV header", file=file) from None
    except csv.Error as e:
        raise probe.error("line 1", f"CSV error: {e}") from None
    cols = _Columns(header, probe)
    rows: list[tuple[int, list[str]]] = []
    try:
        for row in reader:
            if any(c.strip() for c in row):
                rows.append((reader.line_num, row))
    except csv.Error as e:
        raise probe.error(f"line {reader.line_num}", f"CSV error: {e}") from None
    if not rows:
        raise MissionError("no waypoint rows after the header", file=file)
    probe.check_count(len(rows), f"line {rows[-1][0]}", "waypoint rows")
    vals = []
    for line, row in rows:
        v = {k: cols.get(row, k, line) for k in ("latitude", "longitude", "altitude", "heading", "curvesize",
                                                  "rotationdir", "gimbalmode", "gimbalpitchangle", "altitudemode",
                                                  "speed", "poi_latitude", "poi_longitude", "poi_altitude")}
        for k, lo, hi in (("latitude", -90, 90), ("longitude", -180, 180), ("gimbalpitchangle", -90, 90)):
            if not lo <= v[k] <= hi:
                raise probe.error(f"line {line}, column {cols.index[k] + 1} ({k})", f"must be in [{lo}, {hi}], got {v[k]:g}")
        for k, allowed in (("gimbalmode", (0, 1, 2)), ("rotationdir", (0, 1)), ("altitudemode", (0, 1))):
            if v[k] not in allowed:
                raise probe.error(f"line {line}, column {cols.index[k] + 1} ({k})",
                                  f"expected one of {', '.join(map(str, allowed))}, got {v[k]:g}")
        if v["curvesize"] < 0 or v["speed"] < 0:
            k = "curvesize" if v["curvesize"] < 0 else "speed"
            raise probe.error(f"line {line}, column {cols.index[k] + 1} ({k})", f"must be >= 0, got {v[k]:g}")
        v["actions"] = [(int(cols.get(row, f"actiontype{k}", line, default=-1)), cols.get(row, f"actionparam{k}", line, default=0))
                        for k in range(1, 16)]
        vals.append(v)
    return rows, vals


def read_litchi(data: bytes, file: str, *, home: GeoHome | None = None, limits: Limits = Limits(),
                name: str = "mission", heading: str = "interpolate", cruise_speed: float = DEFAULT_SPEED_M_S) -> Mission:
    """Read a Litchi CSV mission.

    Args:
        data: the file's bytes.
        file: its name, for messages.
        home: the ENU origin; None: the first waypoint on the ground.
        limits: the scenario limits (speeds above ``speed_max`` are clamped).
        name: the scenario's name.
        heading: ``interpolate`` (each row's heading, ramped along the leg) or ``tangent``.
        cruise_speed: the speed of rows whose speed is 0 [m/s].

    Returns:
        The mission.

    Raises:
        MissionError: naming the file, the CSV line and column.
    """
    if heading not in ("interpolate", "tangent"):
        raise MissionError(f"--heading: expected interpolate or tangent, got {heading!r}", file=file)
    if not (math.isfinite(cruise_speed) and cruise_speed > 0):
        raise MissionError(f"--cruise-speed: expected a speed > 0 m/s, got {cruise_speed!r}", file=file)
    rows, vals = _read_rows(data, file)
    if home is None:
        home = GeoHome(vals[0]["latitude"], vals[0]["longitude"], 0.0)
    b = MissionBuilder(file, "litchi", home, limits)
    b.header.append(f"rows with speed 0 fly the cruise speed {cruise_speed:g} m/s; heading {heading}")
    above_ground = []
    pitch_held = vals[0]["gimbalpitchangle"] if vals[0]["gimbalmode"] == 2 else 0.0
    prev_poi = False
    for k, v in enumerate(vals, start=1):
        wname, src = f"R{k}", f"row {k} (line {rows[k - 1][0]})"
        if v["altitudemode"] == 1:
            above_ground.append(wname)
        pos = to_enu(home, v["latitude"], v["longitude"], v["altitude"])
        poi = None
        if v["gimbalmode"] == 1 and not (v["poi_latitude"] == 0 and v["poi_longitude"] == 0):
            poi = b.add_poi(f"poi_R{k}", to_enu(home, v["poi_latitude"], v["poi_longitude"], v["poi_altitude"]),
                            f"the POI of row {k}")
        elif v["gimbalmode"] == 1:
            b.warn(f"{wname}: gimbalmode 1 (focus POI) without a POI; the pitch is held")
        stop = v["curvesize"] == 0 or any(t == 0 and p > 0 for t, p in v["actions"])
        for t, _ in v["actions"]:
            if t in _ACTIONS:
                b.skip(f"Litchi action {t} ({_ACTIONS[t]})", wname)
        if k == 1:
            if poi is not None:
                d = b.pois[poi] - pos
                b.initial_heading = math.atan2(d[1], d[0])
                b.initial_elevation = math.atan2(d[2], math.hypot(d[0], d[1]))
            else:
                b.initial_heading = None if heading == "tangent" else compass_to_enu(v["heading"])
                b.initial_elevation = math.radians(pitch_held)
            b.add(MissionWaypoint(wname, pos, WaypointType.STOP, src))
            prev_poi = poi is not None
            continue
        prev = vals[k - 2]
        speed = prev["speed"] if prev["speed"] > 0 else cruise_speed
        if poi is not None:
            hb = AngleBehaviour(AngleMode.POI, poi=poi, poi_position=b.pois[poi])
            eb = hb
        else:
            if heading == "tangent":
                hb = AngleBehaviour(AngleMode.TANGENT)
            else:
                dc = (v["heading"] - prev["heading"]) % 360.0  # clockwise compass excursion
                if v["rotationdir"] == 1 and dc > 0:
                    dc -= 360.0
                start = compass_to_enu(prev["heading"])
                hb = AngleBehaviour(AngleMode.RAMP, start=None if prev_poi else start,
                                    end=(start - math.radians(dc)) if not prev_poi else compass_to_enu(v["heading"]))
            if v["gimbalmode"] == 2:
                pitch_held = v["gimbalpitchangle"]
                eb = AngleBehaviour(AngleMode.RAMP, end=math.radians(pitch_held))
            else:
                eb = AngleBehaviour(AngleMode.CONSTANT, value=math.radians(pitch_held)) if not prev_poi \
                    else AngleBehaviour(AngleMode.SMOOTH, end=math.radians(pitch_held))
        prev_poi = poi is not None
        wtype = WaypointType.STOP if stop else WaypointType.AUTONEXT
        b.add(MissionWaypoint(wname, pos, wtype, src + (f", curvesize {v['curvesize']:g} m" if not stop else ""),
                              radius=v["curvesize"] if not stop else None, speed=speed, heading=hb, elevation=eb))
    if above_ground:
        b.warn(f"altitudemode 1 (above ground) on {', '.join(above_ground[:6])}{' ...' if len(above_ground) > 6 else ''}: "
               "read as above the take-off point (longtake has no terrain)")
    return b.build(name)


# --------------------------------------------------------------------------- write
def write_litchi(legs, home: GeoHome) -> str:
    """A Litchi CSV (the 46-column metric header) flying ``legs``.

    Args:
        legs: :class:`~longtake.missions.export.ExportWaypoint` sequence; the first is the start.
        home: the ENU origin (the take-off point).

    Returns:
        The CSV text. Each row's speed is that of the leg leaving it; a stop has curvesize 0.
    """
    from .geodesy import to_geodetic
    from .mission import enu_to_compass_deg

    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(LITCHI_HEADER)
    legs = list(legs)
    compass = [enu_to_compass_deg(leg.heading) for leg in legs]
    for k, leg in enumerate(legs):
        lat, lon, h = (float(x) for x in to_geodetic(home, leg.position))
        nxt = legs[k + 1] if k + 1 < len(legs) else None
        speed = nxt.speed if nxt is not None else leg.speed or 1.0
        stop = leg.stop or k == 0 or nxt is None
        rot = 0
        if k > 0:
            dc = (compass[k] - compass[k - 1]) % 360.0
            rot = 1 if dc > 180.0 else 0
        poi = leg.poi_position
        if poi is not None:
            plat, plon, ph = (float(x) for x in to_geodetic(home, poi))
            gimbal, pois = 1, [round(plat, 9), round(plon, 9), round(ph, 3), 0]
        else:
            gimbal, pois = 2, [0, 0, 0, 0]
        row = [round(lat, 9), round(lon, 9), round(h, 3), round(compass[k], 2), 0 if stop else round(leg.radius, 3),
               rot, gimbal, round(leg.pitch_deg, 2)]
        row += [-1, 0] * 15
        row += [0, round(max(speed, 0.1), 2)] + pois + [-1, -1]
        w.writerow(row)
    return out.getvalue()
