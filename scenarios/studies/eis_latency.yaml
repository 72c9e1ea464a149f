# How much of the picture does the Bebop 2's digital stabilisation lose to the age of its attitude
# estimate? The EIS latency (no measured value for the Bebop; 5 ms is the default's assumption) as a
# numeric axis against the gusts, the paper's FOH-MPC, the outdoor flight and the orbit. Each repeat
# draws its gusts (seed base_seed + k), the same for every latency (common random numbers).
# Run it with `longtake sweep scenarios/studies/eis_latency.yaml` (renders/studies/eis_latency/).
name: eis_latency
description: "Outdoor flight and orbit under eis, latency 0-20 ms, gusts 0-1.5 m/s RMS"
scenarios: [../outdoor_flight.yaml, ../orbit_short.yaml]
axes:
  camera.latency_s: [0.0, 0.005, 0.01, 0.02]
  wind.gusts.intensity: [0.0, 0.75, 1.5]                            # RMS per axis [m/s]
repeats: 3
base_seed: 0
video: false
