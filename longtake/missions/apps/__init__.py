"""Fly a mission the way the app it was made for would: Litchi, PX4 (from QGroundControl) or DJI.

Each model (:mod:`.litchi`, :mod:`.px4`, :mod:`.dji`) reads an imported
:class:`~longtake.missions.mission.Mission` and, from its app's documented rules
(docs/app_flight_models.md), gives the :class:`~longtake.missions.apps.reference.AppReference`
the app would command: position, velocity, acceleration and jerk, and the heading and gimbal
elevation. The drone, its controllers, the camera, the wind and the scoring stay longtake's; the
app's commanded yaw, not longtake's heading MPC, drives the NMFC yaw stage
(:class:`~longtake.missions.apps.heading.AppHeadingHook`).

:func:`app_reference` is the entry: the app by name (``APPS``) with its parameter dataclass.
"""
from __future__ import annotations

from longtake.errors import LongtakeError

from .dji import DJIParams, fly_dji
from .litchi import LitchiParams, fly_litchi
from .px4 import PX4Params, corner_speed, fly_px4
from .reference import AppReference

__all__ = ["APPS", "APP_FORMATS", "AppReference", "app_reference", "LitchiParams", "PX4Params", "DJIParams",
           "corner_speed"]

#: app name -> (parameter dataclass, model)
APPS = {"litchi": (LitchiParams, fly_litchi), "px4": (PX4Params, fly_px4), "dji": (DJIParams, fly_dji)}
#: the app a mission format is made for (``--as`` defaults to it)
APP_FORMATS = {"litchi": "litchi", "qgc": "px4", "wpml": "dji"}


def app_reference(mission, app: str | None = None, params=None, dt: float = 0.005) -> AppReference:
    """The reference ``app`` (default: the one the mission's format is made for) commands for
    ``mission`` on the grid ``k dt``; ``params``: its parameter dataclass (default its defaults)."""
    app = app or APP_FORMATS.get(mission.format)
    if app not in APPS:
        raise LongtakeError(f"unknown app {app!r}: choose one of {', '.join(APPS)}", field="--as")
    cls, fly = APPS[app]
    if params is None:
        params = cls()
    elif not isinstance(params, cls):
        raise LongtakeError(f"the {app} model takes {cls.__name__}, got {type(params).__name__}")
    return fly(mission, params, dt)
