# The paper's outdoor flight (Sec. V-B): 5 waypoints, stop, autonext, autonext, lock, stop.
# A park: the drone takes off west of a statue, travels east looking ahead, turns smoothly
# towards the statue, arcs past it at 11 to 16 m keeping it framed, then eases into a still
# view to the south at eye level.
name: outdoor_flight
description: "Tangent + constant, smooth, POI, smooth to south: the paper's outdoor flight (Sec. V-B)"
limits:
  speed_max: 8.0
  climb_max: 2.0
  descent_max: 1.5
  acc_max: 3.0
  drag: 0.25
  jerk_max: 4.0
  camera_rate_max_deg: 30
wind:                     # a light outdoor breeze from the south-west, with gusts
  mean: [1.0, 0.8, 0.0]
  gusts: {intensity: 0.4, time_constant_s: 2.0}
pois:
  statue: [30.0, 18.0, 2.5]      # the statue's head, 2.5 m above the lawn
waypoints:
  - {name: W0, position: [0, 0, 2], type: stop, heading_deg: 0, elevation_deg: -10}
  - name: W1
    position: [15, 0, 4]
    type: autonext
    radius: 2.0
    speed: 4.0
    corridor: 3.0
    heading: {mode: tangent}
    elevation: {mode: constant, deg: -10}
  - name: W2
    position: [30, 2, 6]
    type: autonext
    radius: 2.0
    speed: 3.0
    corridor: 3.0
    heading: {mode: smooth}
    elevation: {mode: smooth}
  - name: W3
    position: [44, 16, 6]
    type: lock
    speed: 2.5
    corridor: 3.0
    heading: {mode: poi, poi: statue}
    elevation: {mode: poi, poi: statue}
  - name: W4
    position: [40, 32, 3]
    type: stop
    speed: 2.5
    corridor: 3.0
    heading: {mode: smooth, to_deg: -90}     # smooth transition to south
    elevation: {mode: smooth, to_deg: 0}     # and to the horizontal
seed: 1
sim:                       # the controllers see the state through noisy sensors
  sensor_noise: {position_m: 0.01, velocity_m_s: 0.02, attitude_deg: 0.1, rate_deg_s: 0.3}
render: {width: 640, height: 360, fps: 30}
camera_control: {controller: foh_mpc}
# Bounds calibrated on headless flights with the FOH-MPC (measured values about half of
# each bound; see tests/test_scenarios.py, which holds every scenario to them).
# Re-measured with the online wind estimate (sim.wind_estimate: observer, the default;
# 2026-12-15): framing RMS 0.090 deg, max 0.196 deg, jolt 3.4 deg/s^3, tracking RMS 5.6 mm
# (told the true mean wind instead, sim.wind_estimate: true_mean: 13.2 mm).
# Re-measured under the default camera, eis (the Bebop 2's digital stabilisation, 2026-12-24):
# framing RMS 0.144 deg, max 0.464 deg, jolt 14,608 deg/s^3, tracking RMS 5.8 mm (ideal camera:
# 0.092, 0.195, 3.4); the jolts are the 0.1 deg of white attitude noise of sim.sensor_noise, which
# the crop follows at 200 Hz.
expect:
  framing_rms_deg: 0.2
  framing_max_deg: 0.9
  jolt_max: 30000
  tracking_rms_m: 0.015
