"""A flight: the closed loop and everything that rides on it.

- :mod:`~longtake.flight.loop`: the one flight loop (controller at T_S, physics, hooks);
- :mod:`~longtake.flight.step`: the step the hooks share and the hook interface;
- :mod:`~longtake.flight.hooks`: the sensor, heading-chain, yaw-stage, camera and progress hooks;
- :mod:`~longtake.flight.record`: the typed record of a flight (the recorder hook);
- :mod:`~longtake.flight.setup`: a planned scenario turned into a loop with its hooks;
- :mod:`~longtake.flight.score`: a record scored against its targets (the math of
  :mod:`longtake.scoring`), flight.csv.

``longtake run``'s work (plan, fly, score, write the outputs and the report) is
:mod:`longtake.run`, above this package, the online planner and the reports.

The package imports nothing itself: each module is imported where it is used (start-up time).
"""
