"""Flight plan -> minimum-jerk trajectory and camera references (Secs. II-III)."""
from .flight_plan import AngleBehaviour, AngleMode, FlightPlan, Limits, PlanError, Waypoint, WaypointType
from .polynomial import PiecewisePolynomial, quintic_hermite

__all__ = [
    "AngleBehaviour", "AngleMode", "FlightPlan", "Limits", "PlanError", "Waypoint", "WaypointType",
    "PiecewisePolynomial", "quintic_hermite",
]
from .camera import CameraReference, camera_reference, leg_min_durations, max_rates  # noqa: E402
__all__ += ["CameraReference", "camera_reference", "leg_min_durations", "max_rates"]
from .planner import LegReport, PlanResult, plan_trajectory  # noqa: E402
__all__ += ["LegReport", "PlanResult", "plan_trajectory"]
