"""Planning in flight (Sec. III-C): the receding windows planned while the plan is flown.

- :mod:`~longtake.online.planner`: the loop hook that starts a window at each validated waypoint,
  plans it within its budget and swaps the reference; the online flight and its scores;
- :mod:`~longtake.online.camera`: the camera references published C2 across the windows' switches.
"""
