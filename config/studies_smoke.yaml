# A tiny many-pour study for the test suite (tests/test_studies.py), about a minute:
#   snakemake paired_pours --configfile config.yaml config/studies_smoke.yaml
# 2 settings x 1 cell x 2 pours at the fast preset's time step, N = 12. The adaptive plan stops
# after its first round: the s.e. of 2 pours is far below target_sem = 1.
studies:
  paired_pours:
    description: Smoke of the many-pour study (2 settings x 1 cell x 2 pours).
    gamma_max: 5.0
    taps: 3
    transient: 1
    defaults: {N: 12, disk_mass: 1.0}
    settings:
      E1e+07_dt0.05: {youngs_modulus: 1.0e+7}
      E3e+07_dt0.05: {youngs_modulus: 3.0e+7}
    cells:
      - {H: 1.846, mu: 0.5, gamma: 3.0}
    pours: {first_seed: 1001, target_sem: 1.0, min: 2, max: 4, round: 2}
    resources: {runtime: 10}
