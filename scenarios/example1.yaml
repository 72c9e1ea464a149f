# The paper's Example 1 (Sec. III-B, Fig. 3): 6 waypoints, stop, autonext, lock, autonext,
# autonext, stop. A garden: the drone travels out along a hedge, turns up to a lock point
# beside a fountain, circles it keeping it framed, and settles facing south.
name: example1
description: "Example 1 (Fig. 3): stop, autonext, lock, autonext, autonext, stop around a fountain"
limits:
  speed_max: 6.0
  climb_max: 2.0
  descent_max: 1.5
  acc_max: 3.0
  drag: 0.25
  jerk_max: 4.0
  camera_rate_max_deg: 30
wind: [0.0, 0.0, 0.0]
pois:
  fountain: [9.0, 14.0, 1.0]     # the fountain's top basin
waypoints:
  - {name: W0, position: [0, 0, 1.5], type: stop, heading_deg: 18, elevation_deg: -5}
  - {name: W1, position: [12, 4, 3], type: autonext, radius: 1.5, speed: 4.0, corridor: 2.5,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -5}}
  - {name: W2, position: [20, 14, 5], type: lock, speed: 4.0, corridor: 2.5,
     heading: smooth, elevation: smooth}
  - {name: W3, position: [14, 25, 6], type: autonext, radius: 2.0, speed: 3.5, corridor: 3.0,
     heading: {mode: poi, poi: fountain}, elevation: {mode: poi, poi: fountain}}
  - {name: W4, position: [1, 22, 4], type: autonext, radius: 2.0, speed: 3.0, corridor: 3.0,
     heading: {mode: poi, poi: fountain}, elevation: {mode: poi, poi: fountain}}
  - {name: W5, position: [-4, 10, 2], type: stop, speed: 3.0, corridor: 3.0,
     heading: {mode: smooth, to_deg: -90}, elevation: {mode: smooth, to_deg: 0}}
seed: 11
# Bounds calibrated on headless flights with the FOH-MPC (measured values about half of
# each bound; see tests/test_scenarios.py, which holds every scenario to them).
# Re-measured with the online wind estimate (sim.wind_estimate: observer, the default;
# 2026-12-15): framing RMS 0.158 deg, max 0.307 deg, jolt 5.5 deg/s^3, tracking RMS 0.30 mm
# (told the true mean wind instead, sim.wind_estimate: true_mean: 0.33 mm).
# Re-measured under the default camera, eis (the Bebop 2's digital stabilisation, 2026-12-24):
# framing RMS 0.159 deg, max 0.308 deg, jolt 48.9 deg/s^3, tracking RMS 0.30 mm (ideal camera:
# 0.158, 0.307, 5.8).
expect:
  framing_rms_deg: 0.35
  framing_max_deg: 0.7
  jolt_max: 100
  tracking_rms_m: 0.01
