# Your own site (issue 24): a hall, a garden wall and a kiosk from mesh files (OBJ, STL, glTF,
# written by scenarios/sites/make_site.py) on the lawn, no seeded buildings, and a person at the
# POI. The drone climbs past the wall, turns to the visitor, holds it framed past the hall,
# and stops north of it. `longtake plan` measures the trajectory's clearance to the site's meshes
# (plan.clearance_min_m); a leg through the wall is refused (tests/test_world_site.py).
name: site_flight
description: "A mesh site: hall (OBJ), wall (STL), kiosk (glTF); tangent, POI lock on a visitor, smooth away"
limits: {speed_max: 6.0, climb_max: 2.0, descent_max: 1.5, acc_max: 3.0, drag: 0.25, jerk_max: 4.0, camera_rate_max_deg: 30}
pois:
  visitor: [26.0, 20.0, 1.62]     # a visitor's head, standing on the lawn by the hall
world:
  buildings: none
  meshes:
    - {file: sites/hall.obj, position: [45.0, 27.0, 0.0], rotation_deg: [0, 0, 15], texture: brick}
    - {file: sites/wall.stl, position: [20.0, 12.0, 0.0], texture: plaster}
    - {file: sites/kiosk.glb, position: [8.0, 22.0, 0.0], texture: wood}
  subjects:
    visitor: {model: person}
waypoints:
  - {name: W0, position: [0, 0, 2], type: stop, heading_deg: 0, elevation_deg: -5}
  - {name: W1, position: [18, 0, 4], type: autonext, radius: 2.0, speed: 3.0, corridor: 3.0, heading: {mode: tangent}, elevation: {mode: constant, deg: -5}}
  - {name: W2, position: [22, 4, 7], type: autonext, radius: 2.0, speed: 2.5, corridor: 3.0, heading: {mode: smooth}, elevation: {mode: smooth}}
  - {name: W3, position: [18, 24, 7], type: stop, speed: 2.5, corridor: 3.0, heading: {mode: poi, poi: visitor}, elevation: {mode: poi, poi: visitor}}
seed: 3
render: {width: 640, height: 360, fps: 30}
camera_control: {controller: foh_mpc}
# Bounds about twice what a flight measured (2026-12-24: framing RMS 0.43 deg, max 0.90 deg,
# jolt 7.8 deg/s^3, 17.7 after the camera models and sensors of issues 23 and 26, tracking RMS
# < 1 mm: still air).
expect:
  framing_rms_deg: 0.9
  framing_max_deg: 2.0
  jolt_max: 30
  tracking_rms_m: 0.015
