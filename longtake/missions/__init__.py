"""Missions made in other tools, in and out: QGroundControl ``.plan``, Litchi CSV, DJI WPML (KMZ).

:func:`read_mission` reads any of the three into a :class:`Mission` (local ENU metres about a
geodetic home, each waypoint naming the source item it came from); :func:`longtake.scenario.writer.mission_scenario_yaml`
writes it as a scenario a person can edit. The scenario package reads mission files through
them (:mod:`longtake.scenario.mission_files`), so that ``check``, ``plan`` and ``run`` take them
directly; this package never imports the scenario package. ``longtake import`` and ``longtake
export`` (:mod:`longtake.commands.import_mission`, :mod:`longtake.commands.export_mission`) are the
command line.
"""
from __future__ import annotations

from pathlib import Path

from ..errors import printable_path
from ..planning.flight_plan import Limits
from .geodesy import GeoHome, parse_home, to_enu, to_geodetic
from .litchi import looks_like_litchi, read_litchi
from .mission import (
    DEFAULT_SPEED_M_S,
    Mission,
    MissionError,
    MissionWaypoint,
    log_warnings,
    read_limited,
)
from .qgc import looks_like_qgc, read_qgc
from .wpml import looks_like_wpml, read_wpml

__all__ = [
    "FORMATS",
    "GeoHome",
    "Mission",
    "MissionError",
    "MissionWaypoint",
    "detect_format",
    "read_mission",
    "log_warnings",
    "parse_home",
    "to_enu",
    "to_geodetic",
]

#: format name -> (file suffixes, content test)
FORMATS = {
    "qgc": ((".plan", ".mission"), looks_like_qgc),
    "litchi": ((".csv",), looks_like_litchi),
    "wpml": ((".kmz", ".wpml"), looks_like_wpml),
}


def detect_format(path: str | Path, data: bytes) -> str | None:
    """The mission format of a file: by its suffix (``.plan`` / ``.mission``, ``.csv``, ``.kmz`` /
    ``.wpml``), else by its content; None for anything else (a YAML scenario)."""
    suffix = Path(path).suffix.lower()
    for name, (suffixes, _) in FORMATS.items():
        if suffix in suffixes:
            return name
    if suffix in (".yaml", ".yml"):
        return None
    for name, (_, looks) in FORMATS.items():  # an unusual suffix: the content decides
        if looks(data):
            return name
    return None


def read_mission(path: str | Path, fmt: str | None = None, *, home: GeoHome | None = None,
                 limits: Limits = Limits(), heading: str = "interpolate",
                 cruise_speed: float = DEFAULT_SPEED_M_S, data: bytes | None = None) -> Mission:
    """Read a mission file of any supported format.

    Args:
        path: the file.
        fmt: ``qgc``, ``litchi`` or ``wpml``; None: detected by suffix and content.
        home: the ENU origin (None: the file's own, see each format).
        limits: the scenario limits speeds are clamped to.
        heading: Litchi only: ``interpolate`` or ``tangent``.
        cruise_speed: Litchi only: the speed of rows with speed 0 [m/s].
        data: the file's bytes when already read.

    Returns:
        The :class:`Mission`; its ``warnings`` are lines naming the file.

    Raises:
        MissionError: one line naming the file and where in it.
    """
    file = str(path)
    if data is None:
        data = read_limited(path)
    if fmt is None:
        fmt = detect_format(path, data)
        if fmt is None:
            raise MissionError("not a QGroundControl plan, Litchi CSV or DJI WPML/KMZ mission (pass --format)", file=file)
    name = printable_path(Path(file).stem) or "mission"
    if fmt == "qgc":
        return read_qgc(data, file, home=home, limits=limits, name=name)
    if fmt == "litchi":
        return read_litchi(data, file, home=home, limits=limits, name=name, heading=heading, cruise_speed=cruise_speed)
    if fmt == "wpml":
        return read_wpml(data, file, home=home, limits=limits, name=name)
    raise MissionError(f"unknown mission format {fmt!r}; expected qgc, litchi or wpml", file=file)
