"""The vehicle's sensors, each a small seeded object sampled at its own rate on the flight loop.

- :mod:`.noisy_state`: white noise on the true state (the ``noisy_state`` estimator, kept bit
  for bit for reproduction of earlier results);
- :mod:`.imu`: gyroscope and accelerometer (noise density, bias random walk, turn-on bias);
- :mod:`.gps`: position and velocity at 5 Hz, 120 ms late, the position error a correlated
  (Gauss-Markov) process, dropouts;
- :mod:`.barometer`: altitude with noise and drift;
- :mod:`.magnetometer`: the Earth's field in the body frame;
- :mod:`.range_finder`: the ultrasonic height above the ground, valid below its range;
- :mod:`.optical_flow`: the downward camera's flow (body velocity over height), valid below its
  range;
- :mod:`.suite`: the set of them with their rates checked against the control period.

Defaults and their sources: docs/sensors.md. Nothing here imports MuJoCo at module level (the
scenario loader reads the parameter classes).
"""
from .noisy_state import NoisySensor, SensorNoise, perturb_attitude

__all__ = ["NoisySensor", "SensorNoise", "perturb_attitude"]
