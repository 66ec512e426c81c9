"""The paper's own method as a reference engine: hard disks in Box2D 2.3.10, run in this process.

Built from the same `DeckPhysics` as the soft-contact decks and writing the same records, so
tapcolumn.observables turns its settled frames into the same per-tap table. What follows the
paper's "Simulation" section, and what is a choice of this engine:

* Bodies: N dynamic disks of diameter 1 and the scene's mass (moment of inertia m / 8, set
  explicitly), side walls x = 0, x = H and base y = 0 as static edges reaching far above any
  flight. Restitution e on both fixtures (Box2D mixes max(a, b)); friction mu on the disks and
  wall_mu^2 / mu on the walls (Box2D mixes sqrt(a b), so a disk-wall contact gets wall_mu); a
  frictionless scene (DeckPhysics.frictional false) gets friction 0 and fixed
  rotation, as the soft decks emit no tangential model.
* Solver: symplectic Euler, dt = 0.0031, 25 velocity and 25 position iterations, warm starting
  and continuous collision on (Box2D's defaults). Box2D 2.3 treats every impact slower than
  b2_velocityThreshold = 1.0 as perfectly inelastic (compiled in, not settable from Python).
  Every choice is a `Box2DSettings` field, set from the config's `box2d:` section
  (`box2d_settings`); the defaults are the paper's method.
* Threshold and slop by a change of units: Box2D's compiled constants cannot be set, but the
  units Box2D sees can. Column runs Box2D in length a x and time b t with
  a = 0.005 / linear_slop and b = a * restitution_threshold, so Box2D's b2_velocityThreshold
  1.0 is restitution_threshold and its b2_linearSlop 0.005 is linear_slop in the scene's units
  (b2_polygonRadius, the edges' skin, is then 2 linear_slop). Positions and radii are given x a,
  velocities x a / b, spins x 1 / b, gravity x a / b^2, the time step x b, moments of inertia
  x a^2 (mass keeps its unit), and every value read back is converted the other way. The
  equations of motion and Coulomb friction are the same in any units, so only the compiled
  tolerances move; with the defaults a = b = 1 and every multiplication is by 1.0 exactly
  (the rows are byte-identical to those of the unscaled engine). Box2D 2.3's other constants,
  in scene units: lengths scale as 1 / a - b2_maxTranslation 2.0 per step (2 / a per step),
  b2_maxLinearCorrection 0.2, b2_aabbExtension 0.1, the TOI target's 3 linearSlop; per-step or
  dimensionless ones do not move - b2_maxRotation pi/2 per step, b2_baumgarte 0.2,
  b2_toiBaugarte 0.75, b2_angularSlop 2 deg, b2_maxAngularCorrection 8 deg; Box2D's own
  sleeping (off by default) mixes both - b2_timeToSleep 0.5 is 0.5 / b, b2_linearSleepTolerance
  0.01 is 0.01 restitution_threshold, b2_angularSleepTolerance 2 deg per time unit is 2 deg / b.
* Body order: the disks are created bottom to top (`poured`), top to bottom (`reversed`) or in
  a fixed random order (`shuffled-<seed>`); Box2D's body and contact lists, and so the order its
  sequential-impulse solver visits the contacts, follow the creation order.
* Contact skin: an edge in Box2D has a radius of b2_polygonRadius = 2 b2_linearSlop = 0.01, so
  the edges sit that far outside x = 0, x = H and y = 0 and a disk touches a wall with its
  centre 1/2 from it; circles have no skin (two touch at r_a + r_b), so their radius is 1/2.
  What remains is Box2D's penetration allowance: its position solver pushes only contacts
  deeper than b2_linearSlop = 0.005 back to exactly that depth, and leaves shallower ones as
  they first touched. A settled contact therefore overlaps by 0 to 0.005 (0.005 after an impact
  faster than linearSlop / dt = 1.6, less after gentler ones), so no fixed radius makes every
  contact touch at sigma: a radius 0.5 + linearSlop / 2 puts the gentle contacts 0.005 apart
  (measured: gap codes off the model). Left overlapping, the packing's contact network is
  exact, and observables.tap_rows removes the overlaps geometrically as it does the soft
  contacts' (V, phi include them; V_rigid, phi_rigid, gap_code do not). Verified on settled
  frictionless columns by tests/test_box2d.py: every rigid gap on the model's zigzag or stacked
  value within 1e-3, overlaps within [0, linearSlop].
* Tap: the soft engines' kick, in the container's frame (an infinitely massive container): every
  disk gets -v0, free flight without gravity for round(2 v0 / g / dt) steps, -v0 again (dead
  stop), gravity on, settle. `tap: comoving` (Column.comoving): container and disks launched
  together, so only the flight without gravity and the dead stop (-v0).
* Rest criterion: the soft decks' settle loop in time units: the largest translational disk KE
  below settle_ke_abs at a check every round(settle_check_steps dt_soft / dt) steps, within
  settle_budget; frictional columns past sleep_after that stayed below sleep_ke for sleep_time
  are put to rest (every velocity and spin zeroed) exactly as the soft decks do. A settle that
  reaches its budget rebuilds its world once from the disks' state (Column.rebuild_world: no
  contact impulse carried over) and has a second budget; it fails only after that. Box2D's own
  sleeping is `Box2DSettings.sleeping`, off by default: with it, a body slower than 0.01 for
  0.5 time units freezes whatever the criterion says, and the column's rest then depends on
  Box2D's tolerances rather than on the scene's settle_ke (that is an ablation, not the default).
* One world per tap: every tap (and the pour) starts from a world built afresh from the settled
  positions, angles, velocities and spins (float32 values, as Box2D holds them). A restart file
  holds exactly those numbers, so a chain split into segments gives the same rows as one run
  (tests/test_box2d.py); the price is no warm-start impulse carried into a tap's first step.
"""

from __future__ import annotations

import json
import math
import re
import time
from collections.abc import Mapping, Sequence
from contextlib import ExitStack
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from tapcolumn.deck import RADIUS, DeckFiles, DeckPhysics
from tapcolumn.errors import DumpError, EngineError

RESTART_FORMAT = "tapcolumn-box2d-restart 1"
LOG_NAME = "log.box2d"
MOVIE_FILE = "movie.dump"  # tapcolumn.segment.MOVIE_FILE
DESCRIPTION_FILE = "in.tap"  # tapcolumn.segment.DECK_FILE: what was run, as JSON
LINEAR_SLOP = 0.005  # b2_linearSlop of Box2D 2.3 (b2Settings.h)
POLYGON_RADIUS = 2.0 * LINEAR_SLOP  # b2_polygonRadius: the skin of edges and polygons
VELOCITY_THRESHOLD = 1.0  # b2_velocityThreshold: slower impacts are perfectly inelastic
SKIN_WALL = POLYGON_RADIUS  # the edges sit this far outside x = 0, H and y = 0 (their skin)
WALL_TOP = 1.0e4  # the walls' height: above any column in any flight


@dataclass(frozen=True)
class Box2DSettings:
    """The Box2D solver's choices; the defaults are the paper's (and Box2D's) method."""

    dt: float = 0.0031
    velocity_iterations: int = 25
    position_iterations: int = 25
    warm_starting: bool = True
    continuous: bool = True
    sleeping: bool = False  # Box2D's own sleeping (see the module docstring)
    skin: bool = True  # edges outside the walls by their skin (False: on the walls, 0.01 narrower)
    restitution_threshold: float = VELOCITY_THRESHOLD  # slower impacts are perfectly inelastic
    linear_slop: float = LINEAR_SLOP  # Box2D's penetration allowance, in the scene's units
    body_order: str = "poured"  # poured | reversed | shuffled-<seed>: the disks' creation order

    @property
    def length_scale(self) -> float:
        """a: one unit of length is a of Box2D's (its linear slop is then `linear_slop`)."""
        return LINEAR_SLOP / self.linear_slop

    @property
    def time_scale(self) -> float:
        """b: one unit of time is b of Box2D's (its velocity threshold is then the setting's)."""
        return self.length_scale * self.restitution_threshold / VELOCITY_THRESHOLD

    def creation_order(self, n: int) -> list[int]:
        """The disk ids in the order their bodies are created."""
        if self.body_order == "poured":
            return list(range(n))
        if self.body_order == "reversed":
            return list(range(n - 1, -1, -1))
        seed = _shuffle_seed(self.body_order)
        return [int(i) for i in np.random.default_rng(seed).permutation(n)]


BODY_ORDER_RE = re.compile(r"^(poured|reversed|shuffled-[0-9]+)$")


def _shuffle_seed(order: str) -> int:
    if not BODY_ORDER_RE.match(order) or not order.startswith("shuffled-"):
        raise EngineError(
            f"box2d.body_order = {order!r} is not one of poured, reversed, shuffled-<seed>"
        )
    return int(order.removeprefix("shuffled-"))


SETTING_FIELDS = (
    "dt",
    "velocity_iterations",
    "position_iterations",
    "warm_starting",
    "continuous",
    "sleeping",
    "restitution_threshold",
    "linear_slop",
    "body_order",
)  # the config's box2d section (workflow/schemas/config.schema.yaml)


def box2d_settings(section: Mapping[str, Any] | None = None) -> Box2DSettings:
    """The settings of a config's `box2d:` section (missing keys: the paper's defaults)."""
    section = dict(section or {})
    unknown = sorted(set(section) - set(SETTING_FIELDS))
    if unknown:
        raise EngineError(
            f"box2d.{unknown[0]}: unknown Box2D setting (known: {', '.join(SETTING_FIELDS)})"
        )
    settings = Box2DSettings(**section)
    for name in ("dt", "restitution_threshold", "linear_slop"):
        value = getattr(settings, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise EngineError(f"box2d.{name} = {value!r} is out of range: must be a number > 0")
    settings.creation_order(1)  # a bad body_order fails here, before any world is built
    return settings


def box2d_physics(params: DeckPhysics, settings: Box2DSettings = Box2DSettings()) -> DeckPhysics:
    """The scene with Box2D's time step and its settle checks counted in Box2D steps.

    The check interval, settle budget, sleep_after and sleep_time keep their durations in time
    units, so the rest criterion is the soft decks' one; the restitution is the target itself
    (Box2D applies e exactly, above its velocity threshold).
    """
    dt = settings.dt
    check_time = params.settle_check_steps * params.dt
    steps = max(1, round(check_time / dt))
    chunk = steps * dt
    return replace(
        params,
        dt=dt,
        dt_fraction=math.nan,
        restitution_input=params.restitution,
        settle_check_steps=steps,
        settle_max_checks=max(1, math.ceil(params.settle_budget / chunk)),
        sleep_after_checks=math.ceil(params.sleep_after_checks * check_time / chunk),
        sleep_calm_checks=math.ceil(params.sleep_calm_checks * check_time / chunk),
    )


@dataclass
class ColumnState:
    """Positions, angles, velocities and spins of the disks, id order (bottom to top at pour)."""

    x: list[float]
    y: list[float]
    angle: list[float]
    vx: list[float]
    vy: list[float]
    omega: list[float]
    step: int = 0

    @classmethod
    def poured(cls, params: DeckPhysics) -> ColumnState:
        n = len(params.pour_positions)
        xs = [float(np.float32(x)) for x, _ in params.pour_positions]
        ys = [float(np.float32(y)) for _, y in params.pour_positions]
        return cls(xs, ys, [0.0] * n, [0.0] * n, [0.0] * n, [0.0] * n)


def write_restart(state: ColumnState, path: Path) -> None:
    """JSON of the state; repr of each float32-valued number round-trips it exactly."""
    body = {"format": RESTART_FORMAT, **asdict(state)}
    path.write_text(json.dumps(body, indent=0) + "\n")


def read_restart(path: Path, n: int) -> ColumnState:
    """The state of a Box2D restart file; DumpError naming the file if it is not one."""
    try:
        body = json.loads(Path(path).read_text())
        if body.pop("format") != RESTART_FORMAT:
            raise ValueError("format")
        state = ColumnState(**body)
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        raise DumpError(f"{path}: not a box2d restart file ({RESTART_FORMAT})") from None
    if len(state.x) != n:
        raise DumpError(f"{path}: has {len(state.x)} disks, the scene has {n}")
    return state


class Column:
    """One Box2D world holding the channel and the disks of a `ColumnState`."""

    def __init__(self, params: DeckPhysics, settings: Box2DSettings, state: ColumnState) -> None:
        self.params, self.settings, self.step = params, settings, state.step
        self.movie: tuple[int, Any] | None = None  # (every so many steps, open movie file)
        self._build_world(state)

    def _build_world(self, state: ColumnState) -> None:
        import Box2D as b2

        params, settings = self.params, self.settings
        # Box2D's units (module docstring): length a x, time b t; all 1.0 with the defaults
        a, b = settings.length_scale, settings.time_scale
        self.length, self.speed, self.rate = a, a / b, 1.0 / b
        self.dt = settings.dt * b
        world = b2.b2World(gravity=(0.0, 0.0), doSleep=settings.sleeping)
        world.warmStarting = settings.warm_starting
        world.continuousPhysics = settings.continuous
        frictional = params.frictional
        disk_mu = params.mu if frictional else 0.0
        wall_mu = params.wall_mu**2 / params.mu if frictional else 0.0
        # the edges' skin is b2_polygonRadius in Box2D's units, whatever the scale
        off = SKIN_WALL if settings.skin else 0.0
        h, top = a * params.H, a * WALL_TOP
        walls = world.CreateStaticBody()
        for p, q in (
            ((-off, -off), (-off, top)),
            ((h + off, -off), (h + off, top)),
            ((-off, -off), (h + off, -off)),
        ):
            walls.CreateFixture(
                shape=b2.b2EdgeShape(vertices=[p, q]),
                friction=wall_mu,
                restitution=params.restitution,
            )
        radius = a * RADIUS
        # the disk's mass, and its inertia m r^2 / 2 only where friction can spin it
        inertia = 0.5 * params.mass * radius**2 if frictional else 0.0
        v, w = self.speed, self.rate
        bodies: dict[int, Any] = {}
        for i in settings.creation_order(len(state.x)):
            body = world.CreateDynamicBody(
                position=(a * state.x[i], a * state.y[i]),
                angle=state.angle[i],
                linearVelocity=(v * state.vx[i], v * state.vy[i]),
                angularVelocity=w * state.omega[i],
                fixedRotation=not frictional,
                allowSleep=settings.sleeping,
            )
            body.CreateFixture(
                shape=b2.b2CircleShape(radius=radius),
                density=1.0,
                friction=disk_mu,
                restitution=params.restitution,
            )
            body.massData = b2.b2MassData(mass=params.mass, center=(0.0, 0.0), I=inertia)
            bodies[i] = body
        self.bodies = [bodies[i] for i in range(len(state.x))]  # id order, whatever the creation
        self.world = world

    def state(self) -> ColumnState:
        bs, a, v, w = self.bodies, self.length, self.speed, self.rate
        return ColumnState(
            [b.position[0] / a for b in bs],
            [b.position[1] / a for b in bs],
            [b.angle for b in bs],
            [b.linearVelocity[0] / v for b in bs],
            [b.linearVelocity[1] / v for b in bs],
            [b.angularVelocity / w for b in bs],
            self.step,
        )

    def rebuild_world(self) -> None:
        """The world built afresh from the disks' state, as a tap starts: the same positions,
        angles, velocities and spins (float32, as Box2D holds them), no contact impulses.

        A settle that reaches its budget does this once: a pair of frictional disks wedged
        across the channel can keep a normal impulse of ~1000 times its weight from step to step
        (warm starting), whose friction drives it up and down the walls for ever; built afresh,
        it falls onto the column and comes to rest (benchmarks/box2d_wedged_pair.py). A settle
        within its budget never rebuilds, so it gives what it gave before.
        """
        on = self.world.gravity[1] != 0.0
        self._build_world(self.state())
        self.gravity(on)

    def gravity(self, on: bool) -> None:
        g = self.params.gravity * self.speed * self.rate  # a / b^2
        self.world.gravity = (0.0, -g if on else 0.0)

    def run(self, steps: int) -> None:
        s, dt = self.settings, self.dt
        step = self.world.Step
        if self.movie is None:
            for _ in range(steps):
                step(dt, s.velocity_iterations, s.position_iterations)
            self.step += steps
            return
        every, fh = self.movie
        for _ in range(steps):
            step(dt, s.velocity_iterations, s.position_iterations)
            self.step += 1
            if self.step % every == 0:
                fh.write(dump_frame(self.params, self.state()))

    def add_velocity(self, dvy: float) -> None:
        dv = dvy * self.speed
        for b in self.bodies:
            vx, vy = b.linearVelocity
            b.linearVelocity = (vx, vy + dv)

    def ke_max(self) -> float:
        scale = 1.0 / self.speed**2
        m = self.params.mass
        return max(0.5 * m * b.linearVelocity.lengthSquared * scale for b in self.bodies)

    def y_max(self) -> float:
        return max(b.position[1] for b in self.bodies) / self.length

    def put_to_rest(self) -> None:
        for b in self.bodies:
            b.linearVelocity = (0.0, 0.0)
            b.angularVelocity = 0.0

    def settle(self, label: str, context: str) -> tuple[int, int]:
        """The soft decks' settle loop (templates/*/effects.j2); (checks, sleeps) when at rest."""
        p = self.params
        checks = sleeps = calm = 0
        sleeping = p.frictional and p.sleep_after_checks < p.settle_max_checks
        self.gravity(True)
        while True:
            self.run(p.settle_check_steps)
            checks += 1
            ke = self.ke_max()
            if not math.isfinite(ke):
                raise EngineError(f"{context}: {label}: non-finite disk velocity")
            if ke < p.settle_ke_abs:
                break
            if checks == p.settle_max_checks:
                self.rebuild_world()  # once, with a second budget
            if checks >= 2 * p.settle_max_checks:
                raise EngineError(
                    f"{context}: {label}: not settled after {2 * p.settle_budget} time units, "
                    f"its world rebuilt after {p.settle_budget} (max disk KE {ke:.6g})"
                )
            if sleeping:
                calm = calm + 1 if ke < p.sleep_ke_abs else 0
                if checks >= p.sleep_after_checks and calm >= p.sleep_calm_checks:
                    self.put_to_rest()
                    calm = 0
                    sleeps += 1
        self.gravity(False)
        return checks, sleeps

    def kick(self, v0: float) -> None:
        """Launch, free flight for 2 v0 / g and dead stop, in the container's frame."""
        self.add_velocity(-v0)
        self.run(round(2.0 * v0 / self.params.gravity / self.settings.dt))
        self.add_velocity(-v0)

    def comoving(self, v0: float) -> None:
        """Container and disks launched at v0 together (no launch impact, no velocity change in
        the container's frame), free flight for 2 v0 / g, dead stop of the container."""
        self.run(round(2.0 * v0 / self.params.gravity / self.settings.dt))
        self.add_velocity(-v0)


TAPS = ("kick", "comoving")  # the DeckPhysics.tap values this engine runs


def dump_frame(params: DeckPhysics, state: ColumnState) -> str:
    """One frame of LAMMPS `dump custom id type x y z vx vy radius`, as the soft decks write."""
    yhi = max(params.box_yhi, max(state.y) + 1.0)
    lines = [
        "ITEM: TIMESTEP",
        str(state.step),
        "ITEM: NUMBER OF ATOMS",
        str(len(state.x)),
        "ITEM: BOX BOUNDS ff fm pp",
        f"{params.box_xlo:.16e} {params.box_xhi:.16e}",
        f"{0.0:.16e} {yhi:.16e}",
        f"{-0.5:.16e} {0.5:.16e}",
        "ITEM: ATOMS id type x y z vx vy radius",
    ]
    for i in range(len(state.x)):
        lines.append(
            f"{i + 1} 1 {state.x[i]:.10g} {state.y[i]:.10g} 0 {state.vx[i]:.6g} "
            f"{state.vy[i]:.6g} {RADIUS:.6g}"
        )
    return "\n".join(lines) + "\n"


def run_chain(
    params: DeckPhysics,
    gammas: Sequence[float],
    run_dir: Path,
    files: DeckFiles,
    settings: Box2DSettings = Box2DSettings(),
) -> tuple[DeckPhysics, int, list[dict[str, float]]]:
    """Run the taps in this process; write the log, settled dump, restart and run description.

    Returns the physics the rows are computed with (Box2D's time step and checks), the start
    step and one record per tap, as tapcolumn.engine_log.parse_log gives them for the decks.
    """
    run_dir = Path(run_dir)
    if params.tap not in TAPS:
        raise EngineError(
            f"scene {params.name}: tap = {params.tap!r} is not built in engine box2d "
            f"(only {', '.join(TAPS)})"
        )
    soft = params
    params = box2d_physics(params, settings)
    context = f"scene {params.name}, taps {files.first_tap}-{files.first_tap + len(gammas) - 1}"
    description = {
        "engine": "box2d",
        "settings": asdict(settings),
        "wall_offset": (SKIN_WALL if settings.skin else 0.0) / settings.length_scale,
        "length_scale": settings.length_scale,
        "time_scale": settings.time_scale,
        "settle_check_time": soft.settle_check_steps * soft.dt,
        "physics": {k: v for k, v in asdict(params).items() if k != "pour_positions"},
        "restart_in": files.restart_in,
        "gammas": list(gammas),
    }
    (run_dir / DESCRIPTION_FILE).write_text(json.dumps(description, indent=1, default=str) + "\n")
    with ExitStack() as files_open:
        log = files_open.enter_context(open(run_dir / LOG_NAME, "w"))
        dump = files_open.enter_context(open(run_dir / files.dump_file, "w"))
        movie = None  # every disk every few steps of the taps (figures only)
        if files.movie_every > 0:
            movie = files_open.enter_context(open(run_dir / MOVIE_FILE, "w"))
        # as often in time as the decks' movie_every
        every = max(1, round(files.movie_every * soft.dt / params.dt))
        log.write(f"# tapcolumn box2d engine: {context}, {json.dumps(asdict(settings))}\n")
        log.write(f"timestep {params.dt}\n")  # as the decks echo it (analysis.tap_timeline)
        try:
            if files.restart_in:
                state = read_restart(Path(files.restart_in), params.N)
            else:
                column = Column(params, settings, ColumnState.poured(params))
                column.settle("pour", context)
                state = column.state()
                log.write(f"TAPCOLUMN_POURED {state.step}\n")
            start_step = state.step
            log.write(f"TAPCOLUMN_START {start_step}\n")
            records: list[dict[str, float]] = []
            for k, gamma in enumerate(gammas):
                cpu = time.process_time()
                column = Column(params, settings, state)
                if movie is not None:
                    column.movie = (every, movie)
                tap = column.kick if params.tap == "kick" else column.comoving
                tap(float(gamma))
                checks, sleeps = column.settle("settle", f"{context} (tap {files.first_tap + k})")
                state = column.state()
                rec = {
                    "tap": files.first_tap + k,
                    "gamma": float(gamma),
                    "step": state.step,
                    "settle_checks": checks,
                    "sleeps": sleeps,
                    "ke_max": column.ke_max(),
                    "y_max": column.y_max(),
                    "cpu_seconds": time.process_time() - cpu,
                }
                records.append(rec)
                dump.write(dump_frame(params, state))
                log.write(
                    f"TAPCOLUMN_TAP {rec['tap']} {gamma:.10g} {state.step} {checks} "
                    f"{rec['ke_max']:.6g} {rec['y_max']:.6g} {sleeps}\n"
                )
                log.flush()
        except EngineError as exc:  # the evidence in failed/ says why, as a deck's log does
            log.write(f"TAPCOLUMN_ERROR {exc}\n")
            raise
        write_restart(state, run_dir / files.restart_out)
        log.write(f"TAPCOLUMN_DONE {state.step}\n")
    return params, start_step, records
