# The long studies (issue 14): `snakemake <study> --cores N` (or --profile workflow/profiles/slurm).
# Every key is described in workflow/schemas/studies.schema.yaml. A study is settings x cells x
# pours; each (setting, cell) is one job that runs fresh pours through the workflow's runner and
# caches one row per pour under results/studies/<study>/cache/, so a stopped study resumes.
# Preset knobs go on top of the base config's preset (`fast` unless a setting says otherwise).
studies:
  # What accuracy costs: stiffness, time step and settling threshold against the error of mean phi
  # (against the rigid limit of the stiffness sweep) and CPU per tap. ~25 min on one core.
  accuracy_cost:
    description: >
      Error of mean phi against the rigid limit (weighted fit in E^(-2/5) over the three stiffest
      settings at dt = 0.05 t_c, settle KE 1e-8) against CPU per tap, 3 pours per cell.
    taps: 4
    transient: 1
    settings:
      E3e+06_dt0.05_ke1e-08: {youngs_modulus: 3.0e+6}
      E1e+07_dt0.05_ke1e-08: {youngs_modulus: 1.0e+7}
      E3e+07_dt0.05_ke1e-08: {youngs_modulus: 3.0e+7}
      E1e+08_dt0.05_ke1e-08: {youngs_modulus: 1.0e+8}
      E4e+08_dt0.05_ke1e-08: {youngs_modulus: 4.0e+8}
      E1e+08_dt0.02_ke1e-08: {youngs_modulus: 1.0e+8, dt_fraction: 0.02}
      E1e+08_dt0.1_ke1e-08: {youngs_modulus: 1.0e+8, dt_fraction: 0.1}
      E1e+08_dt0.05_ke1e-06: {youngs_modulus: 1.0e+8, settle_ke: 1.0e-6}
      E1e+08_dt0.05_ke1e-10: {youngs_modulus: 1.0e+8, settle_ke: 1.0e-10}
    cells:
      - {H: [1.846, 1.28], mu: [0.5, 1.0e-5], gamma: [3.0, 10.0]}
    pours: {first_seed: 101, count: 3}
    resources: {runtime: 60}

  # Mean phi to a standard error of 0.002 over independent pours (issue 6); pour p is the same
  # pour at every setting, so settings compare pour by pour. Hours per cell at H = 1.846.
  paired_pours:
    description: >
      Pours added in rounds of 20 until the s.e. of mean phi_rigid (last of 3 taps) is <= 0.002;
      the rigid limit is fitted through E = 1.6e9, four times the accurate preset's stiffness.
    taps: 3
    transient: 2
    settings:
      E1e+07_dt0.05: {youngs_modulus: 1.0e+7}
      E1e+08_dt0.05: {youngs_modulus: 1.0e+8}
      E4e+08_dt0.05: {youngs_modulus: 4.0e+8}
      E1.6e+09_dt0.05: {youngs_modulus: 1.6e+9}
      # levers measured at the wide channel only, on fewer pours
      E4e+08_dt0.1:
        youngs_modulus: 4.0e+8
        dt_fraction: 0.1
        only: {H: [1.846]}
        pours: {min: 16, max: 16}
      E4e+08_dt0.05_ke1e-06:
        youngs_modulus: 4.0e+8
        settle_ke: 1.0e-6
        only: {H: [1.846]}
        pours: {max: 40}
    cells:
      - {H: [1.846, 1.28], mu: [0.5, 1.0e-5], gamma: [3.0, 10.0]}
    pours: {first_seed: 1001, target_sem: 0.002, of: phi_rigid_mean, min: 20, max: 1000, round: 20}
    failures: {allowed: 1000}
    resources: {runtime: 720}

  # LIGGGHTS and LAMMPS tapping the same scenes under the same preset (same seeds, same decks),
  # at real statistics (issue 15): the paper's scenes (their N, equal total mass), `standard`.
  # ~7 s per pour per engine here: 40 pours per cell is ~1 core-hour per engine.
  cross_engine:
    description: >
      Mean phi_rigid and sigma_V^2 (of V_rigid) of both engines per (H, mu, Gamma) on the paper's
      scenes at the standard preset, jackknife errors over pours (a fresh pour, 1 transient and
      2 kept taps each; the same pours in both engines) until the s.e. of mean phi_rigid is
      <= 0.003; a pour that stalls is replaced.
    gamma_max: 10.0
    taps: 3
    transient: 1
    volume: rigid
    settings:
      liggghts: {engine: liggghts, preset: standard}
      lammps: {engine: lammps, preset: standard}
    cells:
      - {H: [1.846, 1.28], mu: [0.5, 1.0e-5], gamma: [2.0, 5.0, 10.0]}
    # rounds of 20 pours until the s.e. of mean phi_rigid is <= 0.003 (at least 40): H = 1.28
    # reaches it at 40, H = 1.846 needs ~100-160
    pours:
      {first_seed: 1, seed_step: 1000, target_sem: 0.003, of: phi_rigid_mean, min: 40, max: 160,
       round: 20}
    failures: {allowed: 10, replace: true}
    resources: {runtime: 720}

  # The ablation of the cross-engine check where the engines differ most: frictionless side walls
  # and base, disk-disk friction kept. Needs the decks' wall_mu knob.
  cross_engine_walls:
    description: Both engines at H = 1.28, mu = 0.5, Gamma = 10 with wall_mu = 0.
    gamma_max: 10.0
    taps: 11
    transient: 3
    defaults: {N: 12, disk_mass: 1.0, wall_mu: 0.0}
    settings:
      liggghts: {engine: liggghts}
      lammps: {engine: lammps}
    cells:
      - {H: 1.28, mu: 0.5, gamma: 10.0}
    pours: {first_seed: 1, seed_step: 1000, count: 5}
    failures: {allowed: 5, replace: true}

  # Does tap-intensity jitter make deterministic taps explore? Gamma (1 + eps xi), xi ~ N(0, 1).
  jitter_exploration:
    description: >
      Distinct packings, lag-1 autocorrelation and the within-chain share of phi_rigid's variance
      per (mu, eps) over 8 pours of 18 kept taps (the same pours for every eps).
    taps: 20
    transient: 2
    defaults: {H: 1.846, gamma: 5.0}
    settings:
      eps0: {gamma_jitter: 0.0}
      eps0.1: {gamma_jitter: 0.1}
      eps0.3: {gamma_jitter: 0.3}
    cells:
      - {mu: [0.5, 1.0e-5]}
    pours: {first_seed: 3, count: 8}

  # Cost per tap against column size N (unit disk mass): does it grow linearly?
  cost_vs_n:
    description: CPU seconds per tap at H = 1.846, Gamma = 5, N = 12-96, fast preset.
    taps: 3
    defaults: {H: 1.846, gamma: 5.0, disk_mass: 1.0}
    settings:
      fast: {preset: fast}
    cells:
      - {mu: [0.5, 1.0e-5], N: [12, 24, 48, 96]}
    pours: {first_seed: 5, count: 1}
    # a heavy frictionless column may not settle within the budget: reported, not timed
    failures: {allowed: 1}

  # Engine speed per accuracy preset (`make bench`): steps and CPU seconds per tap, and each
  # preset's CPU per tap over the paper's method's (Box2D at the paper's settings, the base
  # config's box2d section) on the same cells and pours, measured in the same run.
  engine_speed:
    description: >
      H = 1.846, N = 24 (disk mass 1), per preset, mu and Gamma one fresh pour, one warm-up tap
      and 4 measured taps; the production time step (Gamma_max = 20; Box2D its fixed dt), and
      each preset's CPU per tap over Box2D's at the same (mu, Gamma).
    taps: 5
    transient: 1
    defaults: {H: 1.846, N: 24, disk_mass: 1.0}
    settings:
      fast: {preset: fast}
      standard: {preset: standard}
      accurate: {preset: accurate}
      # the paper's method, the reference of the ratio column (analysis.studies.speed_table)
      box2d: {engine: box2d}
    cells:
      - {mu: [0.5, 1.0e-5], gamma: [1.0, 5.0, 20.0]}
    pours: {first_seed: 1, count: 1}

  # The paper's own method (engine box2d, hard disks, Box2D 2.3.10 at the paper's settings) on
  # paired_pours' pours and protocol, against its LIGGGHTS accurate setting and its fitted rigid
  # limit (read from its runs table, never rerun: results/studies/paired_pours/runs.csv, else
  # data/studies/paired_pours_runs.csv), and the Box2D choices ablated one at a time at the wide
  # channel (issue 16). Each ablation's settle times and failed pours say whether it came to rest.
  hard_vs_soft:
    description: >
      Hard disks (Box2D, the paper's method) against soft contacts (LIGGGHTS accurate and the
      rigid limit of the paired_pours study) on the same pours (a fresh pour, 2 transient taps,
      the third kept): mean phi, phi_rigid, stacked gaps per column, sigma_V^2 of V_rigid and
      cost per tap; then each Box2D choice changed alone at H = 1.846 against the paper's.
    taps: 3
    transient: 2
    volume: rigid
    defaults: {engine: box2d}
    settings:
      box2d: {}
      # ablations: the wide channel only, 40 pours each
      iter100:
        box2d: {velocity_iterations: 100, position_iterations: 100}
        only: {H: [1.846]}
        pours: {count: 40}
      iter400:
        box2d: {velocity_iterations: 400, position_iterations: 400}
        only: {H: [1.846]}
        pours: {count: 20}
      dt0.00103:
        box2d: {dt: 0.00103}
        only: {H: [1.846]}
        pours: {count: 40}
      # ten times smaller: up to 90 s a pour when it does not come to rest
      dt0.00031:
        box2d: {dt: 0.00031}
        only: {H: [1.846]}
        pours: {count: 10}
      threshold0.01:
        box2d: {restitution_threshold: 0.01}
        only: {H: [1.846]}
        pours: {count: 40}
      # without warm starting a pour may never come to rest: few pours
      no_warm_start:
        box2d: {warm_starting: false}
        only: {H: [1.846]}
        pours: {count: 10}
      reversed:
        box2d: {body_order: reversed}
        only: {H: [1.846]}
        pours: {count: 40}
      sleeping:
        box2d: {sleeping: true}
        only: {H: [1.846]}
        pours: {count: 40}
      # the co-moving launch: container and grains given v0 together (no launch impact)
      comoving: {tap: comoving, only: {H: [1.846]}, pours: {count: 40}}
      # the soft side's launch: LIGGGHTS accurate (paired_pours' E4e+08_dt0.05) launched co-moving,
      # against that study's kicked runs on the same pours
      liggghts_comoving:
        engine: liggghts
        youngs_modulus: 4.0e+8
        tap: comoving
        only: {H: [1.846]}
        pours: {count: 40}
    cells:
      - {H: 1.846, mu: [0.5, 1.0e-5], gamma: [3.0, 10.0], pours: {count: 100}}
      - {H: 1.28, mu: [0.5, 1.0e-5], gamma: [3.0, 10.0]}
    pours: {first_seed: 1001, count: 40}
    # a variant that never comes to rest fails its pours; they are counted, not fatal
    failures: {allowed: 40}
    resources: {runtime: 240}

  # Lever 1 of issue 17 (faster taps at unchanged accuracy): paired_pours' LIGGGHTS accurate
  # setting (E4e+08_dt0.05) with the time step chosen for each cell's own Gamma instead of
  # Gamma_max = 20 (the workflow's `time_step: segment`), on the same seeds and as many pours per
  # cell as paired_pours ran for that setting (data/studies/paired_pours_runs.csv), so the two
  # compare pour by pour. Not part of `snakemake studies`: its target is
  # results/studies/own_time_step/runs.csv.
  own_time_step:
    description: >
      LIGGGHTS accurate (E = 4e8, dt = 0.05 t_c) with dt from the cell's own Gamma, on
      paired_pours' pours (a fresh pour, 2 transient taps, the third kept), to compare with its
      E4e+08_dt0.05 setting (dt from Gamma = 20) pour by pour: mean phi_rigid and CPU per tap.
    taps: 3
    transient: 2
    settings:
      E4e+08_dt0.05_own: {youngs_modulus: 4.0e+8, gamma_max: own}
    cells:
      - {H: 1.846, mu: 0.5, gamma: 3.0, pours: {count: 280}}
      - {H: 1.846, mu: 0.5, gamma: 10.0, pours: {count: 180}}
      - {H: 1.846, mu: 1.0e-5, gamma: 3.0, pours: {count: 200}}
      - {H: 1.846, mu: 1.0e-5, gamma: 10.0, pours: {count: 180}}
      - {H: 1.28, mu: [0.5, 1.0e-5], gamma: [3.0, 10.0]}
    pours: {first_seed: 1001, count: 20}
    failures: {allowed: 1000}
    resources: {runtime: 720}

  # Fig. 5 of the paper (H = 1.846, N = 24, both frictions, Gamma = 1.9, 5.1, 14.4) from
  # independent pours (docs/reproduction.md: one deterministic chain stays near one packing):
  # 200 pours x (2 transient + 5 kept taps) = 1000 kept taps per histogram, as the paper's, for
  # LIGGGHTS at the accurate preset and for Box2D at the paper's settings (hard_vs_soft's
  # `box2d`). Every kept tap's V_rigid is in the pour's record (V_rigid_taps). ~4.3 core-hours
  # of taps (3.6 LIGGGHTS, 0.7 Box2D; docs/reproduction.md); a LIGGGHTS cell at Gamma = 14.4 is
  # ~1.5 h.
  fig5_pours:
    description: >
      Steady-state V_rigid histograms of independent pours (a fresh pour, 2 transient taps, 5
      kept) per (setting, mu, Gamma) at the paper's Fig. 5 scene; for frictionless pours the
      canonical lam_chi (ML over every kept tap, jackknife s.e. over pours) with its G-test, and
      the share of taps in the densest state.
    taps: 7
    transient: 2
    volume: rigid
    settings:
      # the accurate preset's knobs are those of paired_pours' E4e+08_dt0.05
      accurate: {engine: liggghts, preset: accurate}
      box2d: {engine: box2d}
    cells:
      - {H: 1.846, mu: [0.5, 1.0e-5], gamma: [1.9, 5.1, 14.4]}
    pours: {first_seed: 1001, count: 200}
    # a Box2D frictional pour may not come to rest (2 of 100 at Gamma = 10 in hard_vs_soft): it
    # is replaced by the next seed, so every cell has 200 pours
    failures: {allowed: 20, replace: true}
    resources: {runtime: 240}

  # The reproduction's first piece (issue 19, docs/reproduction.md): the spread of phi_rigid over
  # independent pours at the two widths no study measured (H = 1.48, N = 18; H = 1.78, N = 22),
  # which sets those scenes' ramp instances in config/reproduction.yaml; the dt of the ramp's
  # (Gamma_max = 20), LIGGGHTS at the accurate preset and the paper's Box2D. ~0.5 core-hours.
  reproduction_spreads:
    description: >
      Spread of phi_rigid over independent pours (a fresh pour, 2 transient taps, the third kept)
      at H = 1.48 and 1.78, both mu, Gamma = 3 and 10, and the ramp instances per scene it asks
      for (analysis.instance_sizing).
    taps: 3
    transient: 2
    volume: rigid
    settings:
      accurate: {engine: liggghts, preset: accurate}
      box2d: {engine: box2d}
    cells:
      - {H: [1.48, 1.78], mu: [0.5, 1.0e-5], gamma: [3.0, 10.0]}
    pours: {first_seed: 1001, count: 20}
    failures: {allowed: 20, replace: true}
    resources: {runtime: 120}
