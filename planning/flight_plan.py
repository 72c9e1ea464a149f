"""Flight plan types (Sec. II): waypoints, legs, camera behaviours and the vehicle's limits.

These are validated, frozen dataclasses in SI units and radians. The scenario loader
(``longtake.scenario``) turns a YAML file into them, converting degrees at the edge; Python users
may build them directly.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from ..errors import LongtakeError

__all__ = [
    "WaypointType",
    "AngleMode",
    "AngleBehaviour",
    "Waypoint",
    "Limits",
    "FlightPlan",
    "PlanError",
]


class PlanError(LongtakeError, ValueError):
    """A flight plan that cannot be planned as given (the message says which field and why)."""


class WaypointType(str, Enum):
    STOP = "stop"          # reached with zero velocity and acceleration
    LOCK = "lock"          # passed exactly
    AUTONEXT = "autonext"  # passed within a ball of ``radius``


class AngleMode(str, Enum):
    CONSTANT = "constant"
    RAMP = "ramp"
    TANGENT = "tangent"
    POI = "poi"
    SMOOTH = "smooth"


def _vec3(x, what: str) -> np.ndarray:
    a = np.asarray(x, dtype=float).reshape(-1)
    if a.size != 3 or not np.all(np.isfinite(a)):
        raise PlanError(f"{what}: expected 3 finite numbers, got {x!r}")
    a = a.copy()
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class AngleBehaviour:
    """A camera angle behaviour on one leg (heading or elevation), Sec. II. Angles in radians.

    constant: ``value``.  ramp: from ``start`` (None: continue from the previous leg's end) to
    ``end``; ``end - start`` is the signed excursion.  tangent: along the velocity (heading: its
    azimuth; elevation: its climb angle).  poi: towards ``poi_position`` (named ``poi``), the POI
    at the image point ``frame_at`` (u, v in 0..1; None: the centre), whose offsets from the
    centre in focal lengths are ``frame`` (a, b) (``planning/composition.py``).
    smooth: cubic with angle and rate continuity from the previous leg's end to the next leg's
    start, or to ``end`` when given.
    """

    mode: AngleMode
    value: float | None = None
    start: float | None = None
    end: float | None = None
    poi: str | None = None
    poi_position: np.ndarray | None = None
    frame_at: tuple[float, float] | None = None
    frame: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", AngleMode(self.mode))
        if (self.frame_at is not None or self.frame is not None) and self.mode is not AngleMode.POI:
            raise PlanError("frame_at is for mode poi only")
        if self.frame is not None and not all(math.isfinite(x) for x in self.frame):
            raise PlanError(f"poi angle: frame must be finite, got {self.frame}")
        for name in ("value", "start", "end"):
            v = getattr(self, name)
            if v is not None and not math.isfinite(v):
                raise PlanError(f"{self.mode.value} angle: {name} must be finite, got {v}")
        if self.mode is AngleMode.CONSTANT and self.value is None:
            raise PlanError("constant angle needs a value")
        if self.mode is AngleMode.RAMP and self.end is None:
            raise PlanError("ramp angle needs an end value")
        if self.mode is AngleMode.POI:
            if self.poi_position is None:
                raise PlanError("poi angle needs a point of interest")
            object.__setattr__(self, "poi_position", _vec3(self.poi_position, f"poi {self.poi}"))


#: the ground plane [m] (z up: the simulated world's floor is z = 0); no trajectory may go below it
GROUND_Z_M = 0.0
#: the lowest a trajectory may come to the ground [m] (above ``GROUND_Z_M``) on a leg whose two
#: waypoints are higher; a leg with a waypoint below this height may come down to that waypoint's
#: height, no lower (a take-off or landing point near the ground: :func:`.ground.leg_floors`).
#: The Bebop 2's collision hull (models/bebop2.xml) reaches 0.045 m below its centre, and a
#: corner of its 0.4 m width 0.1 m lower at 30 deg of tilt; the rest is the controller's
#: tracking error. Mission imports raise waypoints to ``missions.mission.GROUND_CLEARANCE_M``
#: (0.5 m), above this, so that their legs never start at their floor.
TRAJECTORY_CLEARANCE_M = 0.3


@dataclass(frozen=True)
class Waypoint:
    """A waypoint and, except for W0, the leg that reaches it.

    position: [m], world ENU, at or above the ground (``GROUND_Z_M``).  radius: autonext
    validation radius [m].  speed: reference speed on the leg [m/s].  corridor: corridor radius
    on the leg [m] (None: no corridor).
    """

    name: str
    position: np.ndarray
    type: WaypointType = WaypointType.STOP
    radius: float | None = None
    speed: float | None = None
    corridor: float | None = None
    heading: AngleBehaviour | None = None
    elevation: AngleBehaviour | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec3(self.position, f"waypoint {self.name} position"))
        object.__setattr__(self, "type", WaypointType(self.type))
        if self.type is WaypointType.AUTONEXT and not (self.radius is not None and self.radius > 0):
            raise PlanError(f"waypoint {self.name}: an autonext waypoint needs a radius > 0, got {self.radius}")
        if self.speed is not None and not (math.isfinite(self.speed) and self.speed > 0):
            raise PlanError(f"waypoint {self.name}: speed must be > 0, got {self.speed}")
        if self.corridor is not None and not (math.isfinite(self.corridor) and self.corridor > 0):
            raise PlanError(f"waypoint {self.name}: corridor must be > 0, got {self.corridor}")
        if self.position[2] < GROUND_Z_M:
            raise PlanError(f"waypoint {self.name}: z = {self.position[2]:g} m is below the ground (z = {GROUND_Z_M:g}, "
                            f"z up): no trajectory may go there")


@dataclass(frozen=True)
class Limits:
    """Vehicle and video limits (Sec. III-B), SI units.

    speed_max: lateral speed bound [m/s]; climb_max / descent_max: vertical speed bounds [m/s];
    acc_max: a_max at zero airspeed [m/s^2]; drag: lambda [1/s]; jerk_max: j_max [m/s^3];
    camera_rate_max: camera rotation speed bound [rad/s]; clearance_m: the least distance from
    the planned trajectory (the vehicle's centre) to any solid geom of the world [m] (None: the
    vehicle's radius plus a margin, ``longtake.plan_clearance``).
    """

    speed_max: float = 8.0
    climb_max: float = 2.0
    descent_max: float = 1.5
    acc_max: float = 3.0
    drag: float = 0.25
    jerk_max: float = 4.0
    camera_rate_max: float = math.radians(30.0)
    clearance_m: float | None = None

    def __post_init__(self) -> None:
        if self.clearance_m is not None and not (math.isfinite(self.clearance_m) and self.clearance_m >= 0):
            raise PlanError(f"limits.clearance_m must be >= 0 [m], got {self.clearance_m}")
        for name in ("speed_max", "climb_max", "descent_max", "acc_max", "jerk_max", "camera_rate_max"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise PlanError(f"limits.{name} must be > 0, got {v}")
        if not (math.isfinite(self.drag) and self.drag >= 0):
            raise PlanError(f"limits.drag must be >= 0, got {self.drag}")


@dataclass(frozen=True)
class FlightPlan:
    """N+1 waypoints W0..WN (W0 the start, a stop), limits, mean wind, horizon, POIs.

    initial_heading / initial_elevation: the camera angles at W0 [rad].
    horizon: receding waypoint horizon N_H (Sec. III-C); None plans the whole plan at once.
    smooth_order: degree of the smooth camera transitions: 3, the paper's cubic (angle and rate
    continuity), or 5, a quintic that also keeps the angular acceleration continuous (default).
    """

    waypoints: tuple[Waypoint, ...]
    limits: Limits = field(default_factory=Limits)
    wind: np.ndarray = field(default_factory=lambda: np.zeros(3))
    horizon: int | None = None
    pois: dict = field(default_factory=dict)
    initial_heading: float = 0.0
    initial_elevation: float = 0.0
    name: str = "plan"
    smooth_order: int = 5

    def __post_init__(self) -> None:
        wps = tuple(self.waypoints)
        object.__setattr__(self, "waypoints", wps)
        object.__setattr__(self, "wind", _vec3(self.wind, "wind"))
        if len(wps) < 2:
            raise PlanError(f"a flight plan needs at least 2 waypoints, got {len(wps)}")
        if wps[0].type is not WaypointType.STOP:
            raise PlanError(f"waypoint {wps[0].name}: the start W0 must be a stop waypoint")
        for a, b in zip(wps[:-1], wps[1:]):
            if np.linalg.norm(b.position - a.position) < 1e-6:
                raise PlanError(f"waypoints {a.name} and {b.name} coincide")
            if b.speed is None:
                raise PlanError(f"waypoint {b.name}: the leg reaching it needs a speed")
        if self.smooth_order not in (3, 5):
            raise PlanError(f"smooth_order must be 3 (cubic) or 5 (quintic), got {self.smooth_order}")
        if self.horizon is not None and self.horizon < 1:
            raise PlanError(f"horizon must be >= 1, got {self.horizon}")

    @property
    def n_legs(self) -> int:
        return len(self.waypoints) - 1

    @functools.cached_property
    def positions(self) -> np.ndarray:
        """(N + 1, 3) waypoint positions [m], read-only (computed once: the receding windows ask
        for them about four times per window)."""
        out = np.stack([w.position for w in self.waypoints])
        out.setflags(write=False)
        return out
