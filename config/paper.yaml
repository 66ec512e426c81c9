# The paper's full protocol (cluster work): 8 scenes, Gamma 20 -> 1/3 -> 20 in steps of 1/3,
# 130 taps per step, 3 cycles (46 800 taps per chain), last 30 taps of each step averaged,
# 20 independent instances; 1000-tap steady states at Gamma = 1.9, 5.1, 14.4 for H = 1.846.
run: paper
engine: liggghts
preset: accurate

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
  gamma_min: 0.3333333333
  gamma_step: 0.3333333333
  taps_per_step: 130
  taps_averaged: 30
  cycles: 3
  instances: 20
  seed: 1
  # 8 Gamma steps per job: tens of minutes per cluster job at the accurate preset
  taps_per_job: 1040

# what a segment keeps: its rows, restart and gzipped log (about 0.3 KB per tap), not the
# per-tap settled dumps (1.6 KB per tap; the taps table holds the settled positions)
outputs:
  settled_dumps: false

steady:
  widths: [1.846]
  gammas: [1.9, 5.1, 14.4]
  taps: 1000
  transient: 100
