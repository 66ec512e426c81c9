# Smoke test: one width, both frictions, a two-segment ramp and one steady-state Gamma (< 1 min).
run: smoke
engine: liggghts
preset: fast
scenes:
  - {H: 1.846, mu: 0.5}
  - {H: 1.846, mu: 1.0e-5}
protocol:
  gamma_max: 10.0
  gamma_min: 2.0
  gamma_step: 4.0
  taps_per_step: 3
  taps_averaged: 2
  cycles: 1
  instances: 1
  seed: 1
  taps_per_job: 10
steady:
  widths: [1.846]
  gammas: [5.0]
  taps: 6
  transient: 1
