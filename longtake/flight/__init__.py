"""A flight: the closed loop and everything that rides on it.

- :mod:`~longtake.flight.loop`: the one flight loop (controller at T_S, physics, hooks);
- :mod:`~longtake.flight.step`: the step the hooks share and the hook interface;
- :mod:`~longtake.flight.hooks`: the sensor, heading-chain, yaw-stage, camera and progress hooks;
- :mod:`~longtake.flight.record`: the typed record of a flight (the recorder hook);
- :mod:`~longtake.flight.setup`: a planned scenario turned into a loop with its hooks;
- :mod:`~longtake.flight.framing`, :mod:`~longtake.flight.jolts`: the framing error and the
  jolts of the camera, the math the scores are made of;
- :mod:`~longtake.flight.score`: a record scored against its targets, flight.csv;
- :mod:`~longtake.flight.run`: ``longtake run``'s work: plan, fly, score, write.

The package imports nothing itself: each module is imported where it is used (start-up time).
"""
