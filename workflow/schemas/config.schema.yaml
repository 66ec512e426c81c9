$schema: "https://json-schema.org/draft/2020-12/schema"
title: tapcolumn configuration
description: >
  One source of truth for a tapping study. Reduced units throughout: disk diameter sigma = 1,
  gravity g = 1, time in sqrt(sigma/g), velocity in sqrt(sigma g). Validated by Snakemake's
  validate() and by `tapcolumn check-config FILE` from this same file.
type: object
additionalProperties: false
properties:
  run:
    description: Name of the run; outputs go to results/<run>/.
    type: string
    pattern: "^[A-Za-z0-9_.-]+$"
    default: default
  only_instances:
    description: >
      The instances this run makes and tabulates, of every scene (default all of each scene's
      instances): a piece of a long study, whose chains `tapcolumn store-tables` stores beside
      the chains stored before (docs/reproduction.md). On the command line
      `--config only_instances=0-9` or a list. It is in no scene's share of the config, so a
      piece's chains are the same as the whole study's.
    type: array
    items:
      type: integer
      minimum: 0
    minItems: 1
    uniqueItems: true
  engine:
    description: DEM engine that runs the decks, or box2d, the paper's hard-disk Box2D method run in-process (docs/box2d.md).
    type: string
    enum: [liggghts, lammps, box2d]
    default: liggghts
  engine_driver:
    description: >
      How the liggghts engine runs a segment's deck (box2d, run in-process, ignores it): `process`, the `liggghts -in` executable, or
      `library`, the same deck run command by command through Debian's libliggghts.so.3 (package
      libliggghts3) in a child Python process (tapcolumn/liggghts_driver.py), supervised like the
      executable and writing the same files. With no driver_levers both give the same per-tap
      table to the byte.
    type: string
    enum: [process, library]
    default: process
  driver_levers:
    description: >
      Phases of the tap cycle the library driver (engine_driver library) replaces, each off
      unless listed. `skip_free_flight`: during a kick tap's flight, whenever no disk touches
      another disk or a wall, move the disks on their straight lines analytically up to just
      before the next contact (same physics; positions differ from stepping by rounding only, so
      the taps are statistically, not bytewise, the same). Runs with a movie or the overlap
      monitor step every flight.
    type: array
    items:
      type: string
      enum: [skip_free_flight]
    uniqueItems: true
    default: []
  box2d:
    description: >
      The solver choices of engine box2d (docs/box2d.md); the defaults are the paper's method
      (Box2D 2.3's own values). Read only when engine is box2d.
    type: object
    additionalProperties: false
    default: {}
    properties:
      dt:
        description: Box2D's fixed time step (paper 0.0031 sqrt(sigma/g)).
        type: number
        exclusiveMinimum: 0
        default: 0.0031
      velocity_iterations:
        description: Velocity iterations of the sequential-impulse solver per step (paper 25).
        type: integer
        minimum: 1
        default: 25
      position_iterations:
        description: Position (penetration) iterations per step (paper 25).
        type: integer
        minimum: 1
        default: 25
      warm_starting:
        description: Start each step's contact impulses from the previous step's (Box2D's default).
        type: boolean
        default: true
      continuous:
        description: Continuous collision (time of impact) for fast disks (Box2D's default).
        type: boolean
        default: true
      sleeping:
        description: >
          Box2D's own sleeping (a body slower than 0.01 for 0.5 time units freezes). Off: the
          rest criterion of the soft decks alone decides when a tap has settled.
        type: boolean
        default: false
      restitution_threshold:
        description: >
          Impact speed below which Box2D makes an impact perfectly inelastic (compiled
          b2_velocityThreshold 1.0), set exactly by a change of Box2D's units.
        type: number
        exclusiveMinimum: 0
        default: 1.0
      linear_slop:
        description: >
          Box2D's penetration allowance (compiled b2_linearSlop 0.005; the edges' skin is twice
          it), set exactly by a change of Box2D's units: settled contacts overlap by 0 to this.
        type: number
        exclusiveMinimum: 0
        default: 0.005
      body_order:
        description: >
          The order the disks' bodies are created in, which sets the order the solver visits
          their contacts: `poured` (bottom to top), `reversed`, or `shuffled-<seed>` (a fixed
          random order).
        type: string
        pattern: "^(poured|reversed|shuffled-[0-9]+)$"
        default: poured
  preset:
    description: Name of the accuracy preset (a key of `presets`) used by every scene.
    type: string
    default: fast
  time_step:
    description: >
      Which Gamma a deck engine segment's time step (dt_fraction x the Hertz collision time at
      the largest impact speed) is chosen for: `ceiling`, the config's largest Gamma (protocol
      gamma_max and the steady gammas) for every segment, so all segments of a scene step alike;
      or `segment`, the largest Gamma that segment applies (jitter included), so a low-Gamma
      segment takes the longer steps its softer impacts allow (t_c ~ v^(-1/5)). The engine's
      restitution input and the settle and sleep check counts follow each segment's dt; a chain
      continues from the previous segment's restart at its own dt. box2d ignores it.
    type: string
    enum: [ceiling, segment]
    default: ceiling
  material:
    description: Disk material shared by all scenes unless a scene overrides it.
    type: object
    additionalProperties: false
    default: {}
    properties:
      restitution:
        description: Normal coefficient of restitution e of disk-disk and disk-wall impacts (paper 0.058), 0 < e <= 1.
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.058
      poisson_ratio:
        description: Poisson ratio of the Hertz contact, 0 <= nu < 0.5.
        type: number
        minimum: 0
        exclusiveMaximum: 0.5
        default: 0.3
      total_mass:
        description: >
          Mass of the whole column. Each scene's disk density is tuned so that N disks weigh this
          much (the paper keeps total mass equal across widths). 24 gives unit disk mass at N = 24.
        type: number
        exclusiveMinimum: 0
        default: 24.0
      gravity:
        description: Gravitational acceleration (reduced units, 1).
        type: number
        exclusiveMinimum: 0
        default: 1.0
  presets:
    description: >
      Accuracy presets: contact stiffness, time step and settling criterion. Measured error of
      mean phi against the rigid limit over independent pours (the paired_pours study,
      H = 1.846 and 1.28, both frictions, Gamma = 3 and 10; tables in docs/accuracy.md, checked by
      tests/test_presets.py) and engine CPU per tap at H = 1.846, N = 24 (make bench):
      fast (E = 1e7): within 0.002 at Gamma = 3, biased by +0.013 / -0.025 (frictionless / frictional) at Gamma = 10 at
      H = 1.846; 0.14-1.26 s per tap at Gamma = 1-20; for the minutes-long default study.
      standard (E = 1e8): errors up to 0.0067 +- 0.0028; 0.24-2.66 s per tap.
      accurate (E = 4e8): within 0.002 at two standard errors in every cell; 0.33-4.01 s per tap.
      Extra presets may be defined here and picked with `preset`.
    type: object
    additionalProperties:
      $ref: "#/$defs/preset"
    default:
      fast: {youngs_modulus: 1.0e+7, dt_fraction: 0.05, settle_ke: 1.0e-8, settle_check_steps: 1000, settle_budget: 200.0}
      standard: {youngs_modulus: 1.0e+8, dt_fraction: 0.05, settle_ke: 1.0e-8, settle_check_steps: 1000, settle_budget: 200.0}
      accurate: {youngs_modulus: 4.0e+8, dt_fraction: 0.05, settle_ke: 1.0e-8, settle_check_steps: 1000, settle_budget: 200.0}
  scenes:
    description: "The systems simulated: one entry per (width, friction) pair."
    type: array
    minItems: 1
    items:
      $ref: "#/$defs/scene"
  protocol:
    description: The annealed tapping protocol of the paper (Gamma ramps down and up, repeated).
    type: object
    additionalProperties: false
    default: {}
    properties:
      gamma_max:
        description: Largest tap intensity Gamma = v0 / sqrt(sigma g) (paper about 20), Gamma >= 0.
        type: number
        minimum: 0
        default: 20.0
      gamma_min:
        description: Smallest tap intensity at the bottom of each ramp, 0 <= gamma_min <= gamma_max.
        type: number
        minimum: 0
        default: 1.0
      gamma_step:
        description: Change of Gamma between consecutive steps of the ramp (Delta Gamma > 0).
        type: number
        exclusiveMinimum: 0
        default: 1.0
      taps_per_step:
        description: Taps at each Gamma before it changes (paper 130).
        type: integer
        minimum: 1
        default: 130
      taps_averaged:
        description: The last taps of each step that are averaged (paper 30), <= taps_per_step.
        type: integer
        minimum: 1
        default: 30
      cycles:
        description: Repetitions of the down-and-up ramp (paper 3).
        type: integer
        minimum: 1
        default: 3
      instances:
        description: Independent replicas of every chain (paper 20 for error bars); instances differ in the initial pour. A scene's own `instances` overrides it for that scene.
        type: integer
        minimum: 1
        default: 1
      seed:
        description: Base random seed; chain (scene, instance) derives its engine seeds from it.
        type: integer
        minimum: 1
        default: 1
      taps_per_job:
        description: Taps simulated by one engine process (one Snakemake job, one segment of a chain between restart files).
        type: integer
        minimum: 1
        default: 200
      pour_settle_time:
        description: Time allowed for the initial pour to settle before the first tap.
        type: number
        exclusiveMinimum: 0
        default: 100.0
  steady:
    description: Steady-state runs at fixed Gamma for volume histograms (paper 1000 taps at 1.9, 5.1, 14.4 for H = 1.846).
    type: object
    additionalProperties: false
    default: {}
    properties:
      widths:
        description: Widths H whose scenes (both frictions) get steady-state runs (paper 1.846); empty (default) disables them.
        type: array
        items: {type: number, exclusiveMinimum: 1, exclusiveMaximum: 1.8660254037844386}
        default: []
      gammas:
        description: Tap intensities of the steady-state runs, each >= 0.
        type: array
        items: {type: number, minimum: 0}
        default: [1.9, 5.1, 14.4]
      taps:
        description: Taps recorded at each Gamma after the transient.
        type: integer
        minimum: 1
        default: 1000
      transient:
        description: Taps discarded at each Gamma before recording.
        type: integer
        minimum: 0
        default: 50
  analysis:
    description: How the tables and figures read the simulations.
    type: object
    additionalProperties: false
    default: {}
    properties:
      volume:
        description: "Which volume the tables' phi and V columns (and so every figure) use: `rigid` (default) removes the soft-contact overlaps geometrically - the hard-disk volume of the settled packing, comparable with the model and the paper's hard-body runs; `measured` keeps the soft-sphere column height. Both are kept as phi_rigid/V_rigid and phi_measured/V_measured."
        type: string
        enum: [rigid, measured]
        default: rigid
      taps_averaged:
        description: "How many of a ramp step's last taps the steps table averages, when not protocol.taps_averaged (null, the default). An analysis choice: changing it rebuilds the tables and figures, no engine job. config/reproduction.yaml averages 2 of its 3 taps per step: a deterministic tap can lock a chain in a 2-cycle, which one kept tap samples at one phase (docs/reproduction.md)."
        type: [integer, "null"]
        minimum: 1
        default: null
      fluctuations_pool:
        description: "How Fig. 6 pools the taps of a Gamma step: `cycles` (default) gives a point per branch, the mean over instances of each instance's cycle-pooled sigma_V^2 with the spread over instances as error bar; `all` gives a point per Gamma from every instance, cycle and branch pooled, with a jackknife error bar over instances (for designs with a few kept taps per step and many instances, config/reproduction.yaml)."
        type: string
        enum: [cycles, all]
        default: cycles
  outputs:
    description: What each engine run keeps.
    type: object
    additionalProperties: false
    default: {}
    properties:
      settled_dumps:
        description: >
          Keep the settled-state dump of every tap (1.6 KB per tap at N = 24; the figures do not
          read it: the taps table holds the settled positions, heights and xs, and the gap code).
        type: boolean
        default: true
      engine_logs:
        description: >
          The engine log of a finished segment, once its rows are written: `keep` it as written,
          `compress` it (gzip, about 10x smaller; nothing in the workflow reads it again), or keep
          it only for `failed_only` segments (a failed segment's log is always kept, in failed/).
          The animation's one-tap run keeps its log whatever this says (the movie reads it).
        type: string
        enum: [keep, compress, failed_only]
        default: compress
required: [scenes]

$defs:
  preset:
    type: object
    additionalProperties: false
    required: [youngs_modulus, dt_fraction, settle_ke, settle_check_steps, settle_budget]
    properties:
      youngs_modulus:
        description: Young's modulus Y of the Hertz contact (reduced units; disk mass ~1). Stiffer is closer to the rigid disks of the model and costs more.
        type: number
        exclusiveMinimum: 0
      dt_fraction:
        description: Time step as a fraction of the Hertz collision time at the scene's largest impact speed (0 < f <= 0.2; 0.2 is the stability bound).
        type: number
        exclusiveMinimum: 0
        maximum: 0.2
      settle_ke:
        description: The column is at rest when the largest kinetic energy of any disk is below this (units m sigma g with m the disk mass).
        type: number
        exclusiveMinimum: 0
      settle_check_steps:
        description: Steps between two checks of the settling criterion.
        type: integer
        minimum: 1
      settle_budget:
        description: Longest settling time allowed after a tap's landing; a tap that has not settled by then stops the chain with an error.
        type: number
        exclusiveMinimum: 0
      sleep_after:
        description: >
          Settling time after which a column that is nearly at rest is put to rest, as the paper's
          Box2D engine puts slow bodies to sleep: at a settle check past this time, if the largest
          disk kinetic energy has stayed below sleep_ke for sleep_time, every disk's velocity and
          spin are set to zero.
          Without it a frictional disk left rolling on the flat base (no rolling resistance) rolls
          on forever and the tap never settles. Frictional scenes only: frictionless disks cannot
          roll, and a tall frictionless column still creeping down the walls, stopped, falls into
          a large breathing oscillation instead. The tables count it per tap (`sleeps`); a value
          at or above settle_budget disables it.
        type: number
        minimum: 0
        default: 50.0
      sleep_time:
        description: >
          How long every disk of a frictional column must stay below sleep_ke before it is put to
          rest (as Box2D's time to sleep, 0.5 s = 1.6 time units for sigma = 1 m): a disk rolling
          steadily stays below it, a disk swinging through slow turning points does not.
        type: number
        exclusiveMinimum: 0
        default: 1.0
      sleep_ke:
        description: >
          Largest disk kinetic energy (units m sigma g) below which a frictional column past
          sleep_after is put to rest, >= settle_ke. 1e-5 is a speed of 4.5e-3 sqrt(g sigma), near
          Box2D's linear sleep tolerance (0.01 m/s for sigma = 1 m).
        type: number
        exclusiveMinimum: 0
        default: 1.0e-5
  scene:
    type: object
    additionalProperties: false
    required: [H, mu]
    properties:
      H:
        description: Channel width in disk diameters, 1 < H < 1 + sqrt(3/4) ~ 1.866 (single file, no passing).
        type: number
        exclusiveMinimum: 1
        exclusiveMaximum: 1.8660254037844386
      mu:
        description: Coulomb friction coefficient (static = dynamic), mu >= 0; paper 0.5 (frictional) and 1e-5 ("frictionless"). Below 1e-4 no tangential model is emitted.
        type: number
        minimum: 0
      N:
        description: Number of disks, N >= 2. Default gives equal column height across widths (N = 24 at H = 1.846, 17 at 1.28).
        type: integer
        minimum: 2
      restitution:
        description: Overrides material.restitution for this scene, 0 < e <= 1.
        type: number
        exclusiveMinimum: 0
        maximum: 1
      tap:
        description: How a tap is applied. `kick` is the paper's (container thrown at v0 = Gamma under the resting column, whose base strikes it; exact container frame); `comoving` launches container and disks at v0 together (no launch impact), the container stopping dead on landing as in the kick; `sine` is a lab-frame vibrating base.
        type: string
        enum: [kick, comoving, sine]
        default: kick
      sine_frequency:
        description: For tap = sine, the frequency nu of the one-period sine pulse of the base; the amplitude is A = Gamma g / (2 pi nu)^2.
        type: number
        exclusiveMinimum: 0
        default: 1.0
      wall_mu:
        description: Friction coefficient of the disks on the side walls and the base (default - the scene's mu). A knob for ablations such as frictionless walls with frictional disks; frictional scenes only.
        type: number
        minimum: 0
      instances:
        description: >
          Independent replicas of each of this scene's chains (ramp and steady); overrides
          protocol.instances for this scene. Instance k has the same seed whatever the count
          (protocol.chain_seed of seed, scene, k and kind), so it is the same chain in a study of
          2 or of 25 instances. The count is not part of the scene's share of the config
          (tapcolumn.config.scene_share), so changing it re-runs no finished segment: more
          instances add chains, fewer leave the others' segments on disk.
        type: integer
        minimum: 1
      engine_instances:
        description: >
          The scene's instances for a run of one engine, overriding `instances` for it (e.g.
          {box2d: 52}): the engines' spreads over pours differ, so the same target s.e. asks for
          another count (config/reproduction.yaml). Like `instances`, not part of the scene's
          share of the config.
        type: object
        propertyNames:
          enum: [liggghts, lammps, box2d]
        additionalProperties:
          type: integer
          minimum: 1
      gamma_jitter:
        description: Relative tap-to-tap jitter eps of the intensity, Gamma (1 + eps xi) with xi ~ N(0, 1); 0 disables it.
        type: number
        minimum: 0
        maximum: 0.5
        default: 0.0
