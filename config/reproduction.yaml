# The reproduction of issue 19, from the design of docs/reproduction.md: the eight scenes of the
# paper on an annealed ramp Gamma 20 -> 1.25 -> 20 in steps of 1.25 (16 values per branch, the
# bottom and top values tapped once per branch), 2 cycles, 3 taps per step of which the steps
# table averages the last two (analysis.taps_averaged; protocol.taps_averaged stays the 1 the
# stored segments ran with): about one independent sample of phi per instance, branch and
# cycle. The information is
# in independent pours, so the instances are set per scene from the spread of phi over pours
# (data/studies/paired_pours.csv at H = 1.846 and 1.28, data/studies/reproduction_spreads.md at
# 1.48 and 1.78, LIGGGHTS accurate), then, once a scene's stored ramp has 10 instances, set
# by that ramp's own spread (the claims' "the design" row, about 1.2x the count it asks for):
# 25 at H = 1.846, 14 and 11 (mu = 0.5, 1e-5) at 1.78, 3 and 2 at 1.48 and 1.28
# (tests/test_studies.py and tests/test_instance_sizing.py check the counts meet them). Box2D's
# spread differs (its frictional columns keep compacting through the first cycle), so its run
# has counts of its own where its stored ramps ask for more (engine_instances, the same 1.2x).
# Fig. 5's steady states come from pours too (200 x 7 taps), which the chains cannot express
# yet: they are off here (config/histograms.yaml is the paper's own 1000-tap chain). Totals: docs/reproduction.md, "The budget". The Box2D run of the same
# design:
#   snakemake --configfile config/reproduction.yaml --config engine=box2d run=reproduction_box2d
run: reproduction
engine: liggghts
preset: accurate

material:
  restitution: 0.058
  poisson_ratio: 0.3
  total_mass: 24.0

scenes:
  - {H: 1.28, mu: 0.5, instances: 3}
  - {H: 1.28, mu: 1.0e-5, instances: 2}
  - {H: 1.48, mu: 0.5, instances: 3}
  - {H: 1.48, mu: 1.0e-5, instances: 2}
  - {H: 1.78, mu: 0.5, instances: 14, engine_instances: {box2d: 20}}
  - {H: 1.78, mu: 1.0e-5, instances: 11, engine_instances: {box2d: 16}}
  - {H: 1.846, mu: 0.5, instances: 25, engine_instances: {box2d: 52}}
  - {H: 1.846, mu: 1.0e-5, instances: 25}

protocol:
  gamma_max: 20.0
  gamma_min: 1.25
  gamma_step: 1.25
  taps_per_step: 3
  taps_averaged: 1
  cycles: 2
  # every scene sets its own instances
  seed: 1
  # 4 Gamma steps per job (16 segments per chain, each within one branch of one cycle): 6-44 s
  # of engine at the accurate preset (tapcolumn.resources, 23 s on average), against a few
  # seconds of job start-up
  taps_per_job: 12

# what a segment keeps: its rows, restart and gzipped log, not the per-tap settled dumps (the
# taps table holds the settled positions)
outputs:
  settled_dumps: false

steady:
  widths: []

# about one independent sample per step: Fig. 6 pools every instance, cycle and branch of a
# Gamma (jackknife error bars over instances), as the claims do
analysis:
  fluctuations_pool: all
  # a step's last 2 of its 3 taps: a deterministic tap can hold a chain in a 2-cycle (one defect
  # flipping each tap), which one kept tap samples at one phase; tap 2 keeps no measurable
  # memory of the previous Gamma (docs/reproduction.md, "Where the information comes from")
  taps_averaged: 2
