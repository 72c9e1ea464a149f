# A long survey (Sec. III-C): 56 waypoints along a meandering river valley, planned with a
# receding waypoint horizon N_H = 5. The camera looks ahead and down over the water, turns
# smoothly to frame three landmarks as it passes them (a radio tower, a chapel, a bridge),
# stops once for a still view to the north, and lands on the far bank.
# Altitudes 2 to 24.9 m, reference speeds 2 to 6 m/s, a light breeze with gusts.
# (Coordinates generated once from a seeded meander, then rounded to 0.1 m.)
name: long_plan
description: "A 56-waypoint winding survey of a river valley, receding horizon N_H = 5"
limits:
  speed_max: 8.0
  climb_max: 2.0
  descent_max: 1.5
  acc_max: 3.0
  drag: 0.25
  jerk_max: 4.0
  camera_rate_max_deg: 30
wind: {mean: [1.0, 0.5, 0.0], gusts: {intensity: 0.3, time_constant_s: 2.0}}
horizon: 5
pois:
  tower: [127.2, 24.0, 18.0]   # radio tower, top
  chapel: [261.0, -15.1, 6.0]   # chapel roof
  bridge: [354.6, 38.0, 2.0]   # bridge deck
waypoints:
  - {name: W0, position: [0.0, 0.0, 2.0], type: stop, heading_deg: 48, elevation_deg: -15}
  - {name: W1, position: [8.1, 8.9, 4.5], type: autonext, radius: 2.0, speed: 4.6, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W2, position: [16.2, 17.0, 8.0], type: autonext, radius: 2.0, speed: 5.4, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W3, position: [24.3, 23.5, 11.5], type: autonext, radius: 2.0, speed: 5.6, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W4, position: [32.4, 28.0, 14.9], type: autonext, radius: 2.0, speed: 5.4, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W5, position: [40.5, 30.1, 17.5], type: autonext, radius: 2.0, speed: 5.7, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W6, position: [48.6, 30.2, 19.8], type: autonext, radius: 2.0, speed: 6.0, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W7, position: [56.7, 28.4, 21.9], type: autonext, radius: 2.0, speed: 5.5, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W8, position: [64.8, 25.3, 23.5], type: autonext, radius: 2.0, speed: 6.0, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W9, position: [72.9, 21.7, 24.5], type: autonext, radius: 2.0, speed: 5.9, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W10, position: [81.0, 18.0, 24.9], type: lock, speed: 5.2, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W11, position: [89.1, 14.7, 24.6], type: autonext, radius: 2.0, speed: 4.6, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W12, position: [97.2, 11.9, 23.6], type: autonext, radius: 2.0, speed: 4.1, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W13, position: [105.3, 9.7, 22.2], type: autonext, radius: 2.0, speed: 3.5, corridor: 4.0,
     heading: smooth, elevation: smooth}
  - {name: W14, position: [113.4, 7.8, 20.2], type: autonext, radius: 2.0, speed: 3.0, corridor: 4.0,
     heading: {mode: poi, poi: tower}, elevation: {mode: poi, poi: tower}}
  - {name: W15, position: [121.5, 5.8, 18.1], type: autonext, radius: 2.0, speed: 2.9, corridor: 4.0,
     heading: {mode: poi, poi: tower}, elevation: {mode: poi, poi: tower}}
  - {name: W16, position: [129.6, 3.4, 15.9], type: autonext, radius: 2.0, speed: 2.5, corridor: 4.0,
     heading: {mode: poi, poi: tower}, elevation: {mode: poi, poi: tower}}
  - {name: W17, position: [137.7, 0.0, 13.7], type: autonext, radius: 2.0, speed: 2.7, corridor: 4.0,
     heading: {mode: poi, poi: tower}, elevation: {mode: poi, poi: tower}}
  - {name: W18, position: [145.8, -4.4, 11.9], type: autonext, radius: 2.0, speed: 2.3, corridor: 4.0,
     heading: smooth, elevation: smooth}
  - {name: W19, position: [153.9, -9.8, 10.4], type: autonext, radius: 2.0, speed: 2.1, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W20, position: [162.0, -15.9, 9.3], type: autonext, radius: 2.0, speed: 2.6, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W21, position: [170.1, -22.1, 8.7], type: autonext, radius: 2.0, speed: 2.0, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W22, position: [178.2, -27.8, 8.6], type: autonext, radius: 2.0, speed: 2.2, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W23, position: [186.3, -32.2, 8.7], type: autonext, radius: 2.0, speed: 3.1, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W24, position: [194.4, -34.7, 9.2], type: stop, speed: 3.0, corridor: 4.0,
     heading: {mode: smooth, to_deg: 90}, elevation: {mode: smooth, to_deg: -5}}  # still view north
  - {name: W25, position: [202.5, -34.8, 9.7], type: autonext, radius: 2.0, speed: 3.5, corridor: 4.0,
     heading: smooth, elevation: smooth}
  - {name: W26, position: [210.6, -32.4, 10.2], type: autonext, radius: 2.0, speed: 4.4, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W27, position: [218.7, -27.5, 10.5], type: autonext, radius: 2.0, speed: 4.9, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W28, position: [226.8, -20.7, 10.6], type: autonext, radius: 2.0, speed: 5.7, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W29, position: [234.9, -12.7, 10.3], type: autonext, radius: 2.0, speed: 5.8, corridor: 4.0,
     heading: smooth, elevation: smooth}
  - {name: W30, position: [243.0, -4.1, 9.6], type: autonext, radius: 2.0, speed: 3.0, corridor: 4.0,
     heading: {mode: poi, poi: chapel}, elevation: {mode: poi, poi: chapel}}
  - {name: W31, position: [251.1, 4.0, 8.5], type: autonext, radius: 2.0, speed: 3.0, corridor: 4.0,
     heading: {mode: poi, poi: chapel}, elevation: {mode: poi, poi: chapel}}
  - {name: W32, position: [259.2, 11.1, 7.2], type: autonext, radius: 2.0, speed: 3.0, corridor: 4.0,
     heading: {mode: poi, poi: chapel}, elevation: {mode: poi, poi: chapel}}
  - {name: W33, position: [267.3, 16.5, 5.7], type: autonext, radius: 2.0, speed: 5.4, corridor: 4.0,
     heading: smooth, elevation: smooth}
  - {name: W34, position: [275.4, 20.2, 4.2], type: autonext, radius: 2.0, speed: 5.3, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W35, position: [283.5, 22.2, 3.0], type: autonext, radius: 2.0, speed: 5.4, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W36, position: [291.6, 22.7, 3.0], type: lock, speed: 4.5, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W37, position: [299.7, 22.2, 3.0], type: autonext, radius: 2.0, speed: 4.2, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W38, position: [307.8, 21.3, 3.0], type: autonext, radius: 2.0, speed: 3.4, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W39, position: [315.9, 20.4, 3.0], type: autonext, radius: 2.0, speed: 3.7, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W40, position: [324.0, 19.8, 3.0], type: autonext, radius: 2.0, speed: 2.6, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W41, position: [332.1, 19.5, 4.7], type: autonext, radius: 2.0, speed: 2.3, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W42, position: [340.2, 19.5, 7.0], type: autonext, radius: 2.0, speed: 2.6, corridor: 4.0,
     heading: smooth, elevation: smooth}
  - {name: W43, position: [348.3, 19.3, 9.6], type: autonext, radius: 2.0, speed: 2.1, corridor: 4.0,
     heading: {mode: poi, poi: bridge}, elevation: {mode: poi, poi: bridge}}
  - {name: W44, position: [356.4, 18.6, 12.3], type: autonext, radius: 2.0, speed: 2.3, corridor: 4.0,
     heading: {mode: poi, poi: bridge}, elevation: {mode: poi, poi: bridge}}
  - {name: W45, position: [364.5, 16.8, 15.0], type: autonext, radius: 2.0, speed: 2.2, corridor: 4.0,
     heading: {mode: poi, poi: bridge}, elevation: {mode: poi, poi: bridge}}
  - {name: W46, position: [372.6, 13.5, 17.5], type: autonext, radius: 2.0, speed: 2.5, corridor: 4.0,
     heading: smooth, elevation: smooth}
  - {name: W47, position: [380.7, 8.7, 19.6], type: autonext, radius: 2.0, speed: 2.1, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W48, position: [388.8, 2.3, 21.2], type: autonext, radius: 2.0, speed: 3.0, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W49, position: [396.9, -5.2, 21.0], type: autonext, radius: 2.0, speed: 3.4, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W50, position: [405.0, -13.2, 18.0], type: lock, speed: 4.2, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W51, position: [413.1, -21.1, 15.0], type: autonext, radius: 2.0, speed: 4.2, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W52, position: [421.2, -27.8, 12.0], type: autonext, radius: 2.0, speed: 4.9, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W53, position: [429.3, -32.8, 9.0], type: autonext, radius: 2.0, speed: 4.8, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W54, position: [437.4, -35.4, 6.0], type: autonext, radius: 2.0, speed: 5.5, corridor: 4.0,
     heading: {mode: tangent}, elevation: {mode: constant, deg: -15}}
  - {name: W55, position: [445.5, -35.5, 3.0], type: stop, speed: 5.7, corridor: 4.0,
     heading: {mode: smooth, to_deg: 0}, elevation: {mode: smooth, to_deg: 0}}
seed: 5
render: {width: 640, height: 360, fps: 30}
# Bounds calibrated on headless flights with the FOH-MPC (measured values about half of
# each bound; see tests/test_scenarios.py, which holds every scenario to them).
# Re-measured with the online wind estimate (sim.wind_estimate: observer, the default;
# 2026-12-15): framing RMS 0.113 deg, max 0.452 deg, jolt 7.8 deg/s^3, tracking RMS 3.5 mm
# (told the true mean wind instead, sim.wind_estimate: true_mean: 9.0 mm).
# Re-measured under the default camera, eis (the Bebop 2's digital stabilisation, 2026-12-24):
# framing RMS 0.114 deg, max 0.520 deg, jolt 88.5 deg/s^3, tracking RMS 3.5 mm (ideal camera: 0.112,
# 0.514, 7.7).
expect:
  framing_rms_deg: 0.25
  framing_max_deg: 1.2
  jolt_max: 200
  tracking_rms_m: 0.012
