$schema: "https://json-schema.org/draft/2020-12/schema"
title: tapcolumn studies
description: >
  The long studies (accuracy against cost, many pours, cross-engine, ...) as declarative sweeps:
  settings x cells x pours, each run a fresh pour tapped `taps` times by the workflow's runner.
  Read by workflow/rules/studies.smk and `python -m tapcolumn.studies`; default file
  config/studies.yaml. Reduced units as in config.schema.yaml (sigma = 1, g = 1).
type: object
additionalProperties: false
required: [studies]
properties:
  studies:
    description: One entry per study; the key names the study and its outputs, results/studies/<name>/.
    type: object
    propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_]*$"}
    additionalProperties:
      $ref: "#/$defs/study"

$defs:
  study:
    type: object
    additionalProperties: false
    required: [settings, cells, pours, taps]
    properties:
      description:
        description: What the study measures and why (one paragraph).
        type: string
        default: ""
      base_config:
        description: >
          The tapcolumn config whose material and presets every run starts from (its scenes and
          protocol are not used); a relative path is relative to the repository (the Snakefile's
          directory).
        type: string
        default: config.yaml
      gamma_max:
        description: >
          Largest Gamma the time step is chosen for (the deck's dt is dt_fraction x the Hertz
          collision time at this impact speed); 20 is the production ramp's. Taps above it are
          refused. `own`: each cell's own Gamma (the largest of a pour's jittered taps), as a
          workflow segment under the config's `time_step: segment`. A setting may override it.
        $ref: "#/$defs/gamma_max"
        default: 20.0
      taps:
        description: Taps per pour, the transient included.
        type: integer
        minimum: 1
      transient:
        description: The first taps of every pour that are not measured (0 <= transient < taps).
        type: integer
        minimum: 0
        default: 0
      volume:
        description: >
          Which volume the summary's phi and sigma_V^2 use - `rigid` (phi_rigid, V_rigid: the
          soft-contact overlaps removed, the hard-disk volume) or `measured` (the soft column).
        type: string
        enum: [measured, rigid]
        default: measured
      defaults:
        description: Knobs shared by every run of the study; a setting or a cell may override them.
        $ref: "#/$defs/knobs"
        unevaluatedProperties: false
        default: {}
      settings:
        description: >
          The settings compared, by name (the name is a path component: letters, digits, _ . + -).
          Each is a set of knobs, plus optionally `pours` (overrides of the study's pour plan for
          this setting) and `only` (the cells it runs: knob -> allowed values).
        type: object
        minProperties: 1
        propertyNames: {pattern: "^[A-Za-z0-9_.+-]+$"}
        additionalProperties:
          $ref: "#/$defs/setting"
      cells:
        description: >
          The cells every setting runs: a list of grids, each a mapping knob -> value or list of
          values; a grid is the product of its lists, the cells are the union of the grids. A knob
          may be a setting's or a cell's, not both. A grid may carry `pours`: overrides of the
          study's pour plan for its cells (a setting's own `pours` override both).
        type: array
        minItems: 1
        items:
          type: object
          minProperties: 1
          properties:
            pours:
              type: object
          additionalProperties:
            type: [number, string, array]
      pours:
        $ref: "#/$defs/pours"
      failures:
        description: >
          What a pour that fails in the engine (e.g. a disk that never settles) does: it is
          recorded as a failed pour; more than `allowed` failed pours in one (setting, cell) stop its
          job with the last failure.
        type: object
        additionalProperties: false
        default: {}
        properties:
          allowed:
            description: Failed pours tolerated per (setting, cell).
            type: integer
            minimum: 0
            default: 0
          replace:
            description: A failed pour is replaced by the next seed (fixed pour counts only).
            type: boolean
            default: false
      keep_failed:
        description: Keep the engine directory of a failed pour under results/studies/<study>/failed/.
        type: boolean
        default: true
      resources:
        description: Resources of one (setting, cell) job (a SLURM job under the slurm profile).
        type: object
        additionalProperties: false
        default: {}
        properties:
          runtime:
            description: Minutes of wall time of one (setting, cell) job.
            type: integer
            minimum: 1
            default: 60
          mem_mb:
            description: Memory of one (setting, cell) job.
            type: integer
            minimum: 100
            default: 500

  setting:
    type: object
    $ref: "#/$defs/knobs"
    unevaluatedProperties: false
    properties:
      pours:
        description: Overrides of the study's pour plan for this setting (e.g. a smaller max).
        type: object
      gamma_max:
        description: >
          The study's gamma_max for this setting's cells: a number, or `own` (dt from each cell's
          own Gamma).
        $ref: "#/$defs/gamma_max"
      only:
        description: Restricts the setting to the cells whose knobs take one of these values.
        type: object
        additionalProperties:
          type: array
          minItems: 1

  gamma_max:
    description: A Gamma > 0, or `own` (each cell's own Gamma).
    oneOf:
      - {type: number, exclusiveMinimum: 0}
      - {type: string, enum: [own]}

  pours:
    description: >
      Which pours (seeds) each (setting, cell) runs. Pour k has seed first_seed + k seed_step and is
      the same pour at every setting. Either a fixed `count`, or adaptive: rounds of `round` pours
      until the standard error of the mean of `of` over the pours is <= target_sem (after at least
      `min` pours), at most `max` pours.
    type: object
    additionalProperties: false
    properties:
      first_seed:
        type: integer
        minimum: 1
        default: 1
      seed_step:
        type: integer
        minimum: 1
        default: 1
      count:
        description: Pours per (setting, cell) (fixed plan).
        type: integer
        minimum: 1
      target_sem:
        description: Standard error of the mean sought (adaptive plan).
        type: number
        exclusiveMinimum: 0
      of:
        description: The per-pour value whose mean's s.e. is sought (a column of the runs table).
        type: string
        enum: [phi_rigid_mean, phi_mean, phi_rigid_last, phi_last]
        default: phi_rigid_mean
      min:
        description: Pours before the target is checked (adaptive plan).
        type: integer
        minimum: 2
        default: 20
      max:
        description: Most pours per (setting, cell), failed ones included (adaptive plan).
        type: integer
        minimum: 1
      round:
        description: Pours added per round (adaptive plan).
        type: integer
        minimum: 1
        default: 20

  knobs:
    description: >
      What a run is: preset knobs (on top of the base preset), scene knobs, the engine and the tap.
      Unset knobs take the base config's values (N: equal column height; restitution: the
      material's; preset: the base config's).
    type: object
    properties:
      preset:
        description: Base preset (a preset of the base config) the preset knobs override.
        type: string
      engine:
        description: DEM engine of the runs.
        type: string
        enum: [liggghts, lammps, box2d]
      youngs_modulus:
        description: Young's modulus of the Hertz contact.
        type: number
        exclusiveMinimum: 0
      dt_fraction:
        description: Time step as a fraction of the Hertz collision time at gamma_max.
        type: number
        exclusiveMinimum: 0
        maximum: 0.2
      settle_ke:
        description: Settling threshold on the largest disk kinetic energy (m sigma g).
        type: number
        exclusiveMinimum: 0
      settle_check_steps:
        type: integer
        minimum: 1
      settle_budget:
        type: number
        exclusiveMinimum: 0
      sleep_after:
        type: number
        minimum: 0
      sleep_time:
        type: number
        exclusiveMinimum: 0
      sleep_ke:
        type: number
        exclusiveMinimum: 0
      H:
        description: Channel width, 1 < H < 1 + sqrt(3/4).
        type: number
        exclusiveMinimum: 1
        exclusiveMaximum: 1.8660254037844386
      N:
        description: Number of disks.
        type: integer
        minimum: 2
      mu:
        description: Coulomb friction coefficient (disk-disk, and the walls' unless wall_mu is set).
        type: number
        minimum: 0
      wall_mu:
        description: >
          Friction coefficient of the side walls and the base (default: mu); 0 makes them
          frictionless with disk-disk friction kept (the cross-engine ablation). Needs the scene
          knob wall_mu of the decks.
        type: number
        minimum: 0
      restitution:
        type: number
        exclusiveMinimum: 0
        maximum: 1
      tap:
        description: How a tap is applied (kick, comoving or sine; see the config schema's scene tap).
        type: string
        enum: [kick, comoving, sine]
      sine_frequency:
        type: number
        exclusiveMinimum: 0
      gamma:
        description: Tap intensity of every tap of the pour.
        type: number
        minimum: 0
      gamma_jitter:
        description: Relative tap-to-tap jitter eps, Gamma (1 + eps xi), xi ~ N(0, 1).
        type: number
        minimum: 0
        maximum: 0.5
      disk_mass:
        description: Mass of one disk (the column weighs N x disk_mass); default the base config's total_mass / N.
        type: number
        exclusiveMinimum: 0
      box2d:
        description: >
          Solver choices of engine box2d (the keys of the config's box2d section,
          workflow/schemas/config.schema.yaml), merged over the base config's section; a
          setting's keys override the study defaults' one by one. Engine box2d only.
        type: object
        additionalProperties: false
        properties:
          dt: {type: number, exclusiveMinimum: 0}
          velocity_iterations: {type: integer, minimum: 1}
          position_iterations: {type: integer, minimum: 1}
          warm_starting: {type: boolean}
          continuous: {type: boolean}
          sleeping: {type: boolean}
          restitution_threshold: {type: number, exclusiveMinimum: 0}
          linear_slop: {type: number, exclusiveMinimum: 0}
          body_order: {type: string, pattern: "^(poured|reversed|shuffled-[0-9]+)$"}
