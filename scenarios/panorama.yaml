# The paper's panorama (Sec. III-B): two waypoints 2 m apart, a 120 deg heading ramp at a
# camera rate of at most 5 deg/s, so the leg cannot take less than 24 s. From a hilltop,
# the camera sweeps from east to north-west over the valley while the drone drifts sideways.
name: panorama
description: "A 120 deg heading panorama at 5 deg/s between two close waypoints (lower bound 24 s)"
limits:
  camera_rate_max_deg: 5
wind: [0.0, 0.0, 0.0]
waypoints:
  - {name: W0, position: [0, 0, 3], type: stop, heading_deg: 0, elevation_deg: 0}
  - name: W1
    position: [0, 2, 3]
    type: stop
    speed: 1.0
    heading: {mode: ramp, from_deg: 0, to_deg: 120}
    elevation: {mode: constant, deg: 0}
seed: 3
# Bounds calibrated on headless flights with the FOH-MPC (measured values about half of
# each bound; see tests/test_scenarios.py, which holds every scenario to them).
# Re-measured with the online wind estimate (sim.wind_estimate: observer, the default;
# 2026-12-15): framing RMS 0.087 deg, max 0.677 deg, jolt 15.1 deg/s^3, tracking RMS 0.003 mm
# (told the true mean wind instead, sim.wind_estimate: true_mean: 0.003 mm).
# Re-measured under the default camera, eis (the Bebop 2's digital stabilisation, 2026-12-24):
# framing RMS 0.087 deg, max 0.675 deg, jolt 22.6 deg/s^3, tracking RMS 0.003 mm (ideal camera:
# 0.087, 0.677, 15.1).
expect:
  framing_rms_deg: 0.2
  framing_max_deg: 1.4
  jolt_max: 45
  tracking_rms_m: 0.01
