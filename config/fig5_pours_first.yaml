# The first piece of Fig. 5's steady states (issue 19), within one session's two cores: the
# study fig5_pours of config/studies.yaml with Box2D's 200 pours per cell and LIGGGHTS `accurate`
# at 80 pours per cell (the frictionless cells ran first: the canonical lam_chi is their fit).
#   snakemake fig5_pours --cores 2 --configfile config.yaml config/fig5_pours_first.yaml
# A pour's cached row does not depend on the pour plan (tapcolumn.studies.spec fingerprint), so
# the full study (`snakemake fig5_pours --cores 2`) later reuses every pour run here.
studies:
  fig5_pours:
    description: >
      Steady-state V_rigid histograms of independent pours (a fresh pour, 2 transient taps, 5
      kept) per (setting, mu, Gamma) at the paper's Fig. 5 scene; for frictionless pours the
      canonical lam_chi (ML over every kept tap, jackknife s.e. over pours) with its G-test, and
      the share of taps in the densest state. First piece: LIGGGHTS 80 pours per cell.
    taps: 7
    transient: 2
    volume: rigid
    settings:
      accurate:
        engine: liggghts
        preset: accurate
        pours: {count: 80}
      box2d: {engine: box2d}
    cells:
      - {H: 1.846, mu: [0.5, 1.0e-5], gamma: [1.9, 5.1, 14.4]}
    pours: {first_seed: 1001, count: 200}
    failures: {allowed: 20, replace: true}
    resources: {runtime: 240}
