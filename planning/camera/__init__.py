"""The camera's references along a trajectory and their rate limit (Secs. II, III-B).

- :mod:`.pieces`: the polynomial pieces (constant, ramp, smooth transitions);
- :mod:`.direction`: tangent and POI angles on one segment, blended where undefined;
- :mod:`.reference`: :class:`CameraReference`, the heading and elevation of a plan or a window;
- :mod:`.rate`: the exact largest camera rate per leg, the camera-rate constraint of (2) and
  the straight-line lower bound of the legs' durations;
- :mod:`.steps`: the steps between legs that the plan asks for.
"""
from .rate import camera_rate, camera_ratio_function, joint_max_rates, leg_min_durations, max_rates, with_lead
from .reference import CameraReference, camera_reference, window_reference
from .steps import CameraStep, camera_steps, format_steps, plan_camera_steps

__all__ = ["CameraReference", "CameraStep", "camera_rate", "camera_ratio_function", "camera_reference",
           "camera_steps", "format_steps", "joint_max_rates", "leg_min_durations", "max_rates",
           "plan_camera_steps", "window_reference", "with_lead"]
