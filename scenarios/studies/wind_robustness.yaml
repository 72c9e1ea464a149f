# How do the camera controllers' framing and jolts degrade with wind and model error, and how
# does the wind reach the picture through each camera model (ideal: the paper's virtual gimbal;
# eis: the Bebop 2's digital stabilisation from the estimated attitude; gimbal: a mechanical
# three-axis gimbal)? (the paper's future work, Sec. VI). The EIS latency is the numeric axis of
# eis_latency.yaml beside this file (a full grid here would fly ideal and gimbal once per latency
# for nothing). The position controller is told no wind: it estimates it
# online (sim.wind_estimate: observer, the default); the planner's wind-aware acceleration bound
# uses the scenario's forecast, its wind.mean. Each repeat k draws its gusts (seed base_seed + k)
# and a mass error, the same draw for every controller and wind (common random numbers).
# Run it with `make study` (renders/studies/wind_robustness/); the README shows its summary.
name: wind_robustness
description: "Outdoor flight and orbit, four camera controllers, three camera models, mean wind 0-6 m/s, gusts 0-1.5 m/s RMS, mass error +-15 %"
scenarios: [../outdoor_flight.yaml, ../orbit_short.yaml]
axes:
  camera_control.controller: [foh_mpc, zoh_mpc, full_rate_mpc, pd]
  camera.model: [ideal, eis, gimbal]
  wind.mean: [[0.0, 0.0, 0.0], [2.4, 1.8, 0.0], [4.8, 3.6, 0.0]]    # 0, 3 and 6 m/s from the south-west
  wind.gusts.intensity: [0.0, 0.75, 1.5]                            # RMS per axis [m/s]
random:
  sim.mass_error: {uniform: [-0.15, 0.15]}
repeats: 10
base_seed: 0
video: false
