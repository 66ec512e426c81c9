engine: liggghts
material:
  gravity: 1.0
  poisson_ratio: 0.3
  restitution: 0.058
  total_mass: 24.0
outputs:
  engine_logs: compress
  settled_dumps: false
preset: accurate
presets:
  accurate:
    dt_fraction: 0.05
    settle_budget: 200.0
    settle_check_steps: 1000
    settle_ke: 1.0e-08
    sleep_after: 50.0
    sleep_ke: 1.0e-05
    sleep_time: 1.0
    youngs_modulus: 400000000.0
protocol:
  cycles: 2
  gamma_max: 20.0
  gamma_min: 1.25
  gamma_step: 1.25
  pour_settle_time: 100.0
  seed: 1
  taps_averaged: 1
  taps_per_job: 12
  taps_per_step: 3
run: reproduction
scenes:
- H: 1.48
  gamma_jitter: 0.0
  mu: 0.5
  sine_frequency: 1.0
  tap: kick
steady:
  gammas:
  - 1.9
  - 5.1
  - 14.4
  taps: 1000
  transient: 50
  widths: []
