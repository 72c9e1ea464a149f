# The paper's Example 2 (Sec. III-C, Fig. 4): 5 waypoints W0..W4 planned with a receding
# waypoint horizon N_H = 3: first W0..W3 (W3 forced to stop), then P1..W4.
# A riverside traveling shot: along the bank, camera ahead and slightly down.
name: example2
description: "Example 2 (Fig. 4): 5 waypoints, receding waypoint horizon N_H = 3"
limits:
  speed_max: 6.0
  climb_max: 2.0
  descent_max: 1.5
  acc_max: 3.0
  drag: 0.25
  jerk_max: 4.0
  camera_rate_max_deg: 30
wind: [0.0, 0.0, 0.0]
horizon: 3
waypoints:
  - {name: W0, position: [0, 0, 2], type: stop, heading_deg: 31, elevation_deg: -8}
  - {name: W1, position: [10, 6, 3], type: autonext, radius: 1.5, speed: 4.0, corridor: 2.5,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -8}}
  - {name: W2, position: [20, 4, 4], type: lock, speed: 4.0, corridor: 2.5,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -8}}
  - {name: W3, position: [28, 12, 4], type: autonext, radius: 1.5, speed: 4.0, corridor: 2.5,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -8}}
  - {name: W4, position: [33, 22, 3], type: stop, speed: 3.0, corridor: 2.5,
     heading: {mode: smooth, to_deg: 90}, elevation: {mode: smooth, to_deg: 0}}
seed: 12
# Bounds calibrated on headless flights with the FOH-MPC (measured values about half of
# each bound; see tests/test_scenarios.py, which holds every scenario to them).
# Re-measured with the online wind estimate (sim.wind_estimate: observer, the default;
# 2026-12-15): framing RMS 0.123 deg, max 0.299 deg, jolt 10.7 deg/s^3, tracking RMS 0.57 mm
# (told the true mean wind instead, sim.wind_estimate: true_mean: 0.63 mm).
# Re-measured under the default camera, eis (the Bebop 2's digital stabilisation, 2026-12-24):
# framing RMS 0.122 deg, max 0.309 deg, jolt 112 deg/s^3, tracking RMS 0.48 mm (ideal camera: 0.121,
# 0.314, 10.4).
expect:
  framing_rms_deg: 0.25
  framing_max_deg: 0.65
  jolt_max: 250
  tracking_rms_m: 0.01
