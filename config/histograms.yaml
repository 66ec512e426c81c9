# The paper's Fig. 5 measurement on its own terms (issue 16.4): H = 1.846, both frictions, one
# chain of 1000 steady-state taps at each of Gamma = 1.9, 5.1 and 14.4, for the canonical fits of
# lambda chi (the paper: 0.52, 0.58, 0.38, frictionless). The ramp is a token one (the steady
# states start from the pour). Engine and preset are set on the command line:
#   snakemake --configfile config/histograms.yaml --config engine=box2d run=histograms_box2d
run: histograms
engine: box2d
preset: accurate
scenes:
  - {H: 1.846, mu: 0.5}
  - {H: 1.846, mu: 1.0e-5}
protocol:
  gamma_max: 2.0
  gamma_min: 1.0
  gamma_step: 1.0
  taps_per_step: 1
  taps_averaged: 1
  cycles: 1
  instances: 1
  seed: 1
  taps_per_job: 250
steady:
  widths: [1.846]
  gammas: [1.9, 5.1, 14.4]
  taps: 1000
  transient: 50
