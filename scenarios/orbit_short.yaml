# A short orbit shot: a half circle around a fountain at 10 m, the camera locked on it.
# Short on purpose: the regression tests render it at low resolution to check the image-measured
# framing against the geometric one.
name: orbit_short
description: "Half orbit around a POI with POI heading and elevation; rendered in the tests"
limits:
  camera_rate_max_deg: 30
wind: [0.0, 0.0, 0.0]
pois:
  fountain: [0.0, 0.0, 1.5]
waypoints:
  - {name: W0, position: [0, -10, 4], type: stop, heading_deg: 90, elevation_deg: -14}
  - name: W1
    position: [10, 0, 5]
    type: autonext
    radius: 2.5
    speed: 3.0
    corridor: 4.0
    heading: {mode: poi, poi: fountain}
    elevation: {mode: poi, poi: fountain}
  - name: W2
    position: [0, 10, 4]
    type: stop
    speed: 3.0
    corridor: 4.0
    heading: {mode: poi, poi: fountain}
    elevation: {mode: poi, poi: fountain}
seed: 3
render: {width: 640, height: 360, fps: 30}
# Bounds calibrated on headless flights with the FOH-MPC (measured values about half of
# each bound; see tests/test_scenarios.py, which holds every scenario to them).
# Re-measured with the online wind estimate (sim.wind_estimate: observer, the default;
# 2026-12-15): framing RMS 0.252 deg, max 0.321 deg, jolt 2.9 deg/s^3, tracking RMS 0.33 mm
# (told the true mean wind instead, sim.wind_estimate: true_mean: 0.35 mm).
# Re-measured under the default camera, eis (the Bebop 2's digital stabilisation, 2026-12-24):
# framing RMS 0.253 deg, max 0.330 deg, jolt 50.4 deg/s^3, tracking RMS 0.33 mm (ideal camera:
# 0.252, 0.321, 2.9).
expect:
  framing_rms_deg: 0.5
  framing_max_deg: 0.65
  jolt_max: 100
  tracking_rms_m: 0.01
