# Default study: all eight scenes of the paper on a short ramp, minutes on a laptop.
# The paper's full protocol is config/paper.yaml. Every key is described in
# workflow/schemas/config.schema.yaml (with its default).
run: default
engine: liggghts
preset: fast

material:
  restitution: 0.058
  poisson_ratio: 0.3
  total_mass: 24.0

scenes:
  - {H: 1.28, mu: 0.5}
  - {H: 1.28, mu: 1.0e-5}
  - {H: 1.48, mu: 0.5}
  - {H: 1.48, mu: 1.0e-5}
  - {H: 1.78, mu: 0.5}
  - {H: 1.78, mu: 1.0e-5}
  - {H: 1.846, mu: 0.5}
  - {H: 1.846, mu: 1.0e-5}

protocol:
  gamma_max: 20.0
  gamma_min: 1.0
  gamma_step: 4.75
  taps_per_step: 6
  taps_averaged: 4
  cycles: 1
  instances: 1
  seed: 1
  taps_per_job: 100

steady:
  widths: [1.846]
  gammas: [1.9, 5.1, 14.4]
  taps: 30
  transient: 5
