"""The co-moving launch (`tap: comoving`): container and disks get v0 together, no launch impact.

In the container's frame nothing happens at launch: gravity is off for the flight of 2 v0 / g
(container and disks fall together), the column's own elastic compression relaxes, and on
landing the container stops dead (every disk gets -v0), as in the kick. The kick instead throws
the container up under the resting column, whose base strikes it at launch. Units: sigma = 1,
g = 1, disk mass 1 (short columns with total_mass = N), the default (fast) preset.
"""

from __future__ import annotations

import copy
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from deck_text import deck_commands
from disk_probes import run_check

from tapcolumn import box2d_engine as b2e
from tapcolumn import config as cfg
from tapcolumn import contact, scene
from tapcolumn.deck import RADIUS, DeckFiles, DeckPhysics
from tapcolumn.errors import EngineError
from tapcolumn.render import render_deck
from tapcolumn.segment import run_segment

REPO = Path(__file__).resolve().parent.parent
CONFIG = cfg.load(REPO / "config.yaml")
H_WIDE = 1.846
GAMMA = 2.0
TARGET_RESTITUTION = 0.058
RESTITUTION_TOLERANCE = 0.003  # soft engines, as tests/test_engine_physics.py
BOX2D_RESTITUTION_TOLERANCE = 1e-4  # Box2D applies e exactly, in float32 (tests/test_box2d.py)
STATIC_OVERLAP_TOLERANCE = 0.01  # relative to the Hertz static overlap of a disk on the base
BOX2D_REST_TOLERANCE = 1e-6  # sigma: a Box2D column without gravity or load stays put (float32)

SOFT = [pytest.param("liggghts", marks=pytest.mark.engine)]
SOFT += [pytest.param("lammps", marks=[pytest.mark.engine, pytest.mark.lammps])]
ENGINES = [*SOFT, pytest.param("box2d", marks=pytest.mark.engine)]


def short_scene(n: int, mu: float, tap: str, seed: int = 1) -> DeckPhysics:
    config = copy.deepcopy(CONFIG)
    config["material"]["total_mass"] = float(n)
    sc = cfg.derive_scene({"H": H_WIDE, "mu": mu, "N": n, "tap": tap}, config)
    return scene.deck_physics(sc, config, gamma_max=5.0, seed=seed)


def settled_frame(dump: Path, n: int) -> np.ndarray:
    """The last frame of a settled dump (id type x y z vx vy radius), sorted by id."""
    rows = np.loadtxt(Path(dump).read_text().splitlines()[-n:], ndmin=2)
    return rows[np.argsort(rows[:, 0])]


def elastic_energy(params: DeckPhysics, x: np.ndarray, y: np.ndarray) -> float:
    """Hertz energy (8/15) E* sqrt(R*) delta^(5/2) of every disk-disk and disk-wall overlap."""
    pair, wall = contact.disk_contacts(params.mass, RADIUS, params.youngs, params.poisson)

    def energy(c: contact.Contact, delta: float) -> float:
        return 8.0 / 15.0 * c.e_eff * math.sqrt(c.r_eff) * max(delta, 0.0) ** 2.5

    total = 0.0
    for i in range(len(x)):
        total += energy(wall, RADIUS - x[i]) + energy(wall, x[i] - (params.H - RADIUS))
        total += energy(wall, RADIUS - y[i])
        for j in range(i + 1, len(x)):
            total += energy(pair, 2 * RADIUS - math.hypot(x[i] - x[j], y[i] - y[j]))
    return total


def first_flight(params: DeckPhysics, engine: str, work: Path) -> tuple[np.ndarray, np.ndarray]:
    """(launch, flight end): a settled column's (x, y, vx, vy) per disk, and the same at the end
    of one flight at GAMMA before the landing (the deck knob flight_end_dump)."""
    run_segment(params, [1.0], work / "settle", engine=engine)
    launch = settled_frame(work / "settle" / "settled.dump", params.N)[:, [2, 3, 5, 6]]
    restart = (work / "settle" / "final.restart").resolve()
    flight = work / "flight"
    flight.mkdir()
    (flight / "gammas.txt").write_text(f"{GAMMA}\n")
    files = DeckFiles(restart_in=str(restart), flight_end_dump="flight_end.dump")
    run_check(render_deck(params, files, engine), engine, flight, "in.tap")
    end = np.loadtxt(flight / "flight_end.dump", skiprows=9, ndmin=2)
    return launch, end[np.argsort(end[:, 0])][:, 1:5]


def test_comoving_deck_is_the_kick_without_the_launch_velocity() -> None:
    """Render only: the comoving tap runs the kick's commands less its launch `velocity` line;
    the flight-end dump sits between the flight run and the landing as in the kick."""
    for engine in ("liggghts", "lammps"):
        kick = deck_commands(render_deck(short_scene(6, 0.5, "kick"), engine=engine))
        comoving = deck_commands(render_deck(short_scene(6, 0.5, "comoving"), engine=engine))
        flight = next(i for i, c in enumerate(kick) if c[:2] == ["variable", "flight_steps"])
        assert kick[flight + 1][:2] == ["velocity", "all"] and "-${v0}" in kick[flight + 1]
        assert comoving == kick[: flight + 1] + kick[flight + 2 :]
        assert sum(c[0] == "velocity" and "-${v0}" in c for c in comoving) == 1
        probed = render_deck(
            short_scene(6, 0.5, "comoving"), DeckFiles(flight_end_dump="e.dump"), engine
        )
        probed_cmds = deck_commands(probed)
        run = next(i for i, c in enumerate(probed_cmds) if c[:2] == ["run", "${flight_steps}"])
        assert probed_cmds[run + 1][0] == "write_dump" and probed_cmds[run + 2] == ["quit"]
        assert probed_cmds[run + 3][0] == "velocity"


@pytest.mark.parametrize("engine", SOFT)
def test_soft_comoving_flight_only_relaxes_the_column(engine: str, tmp_path: Path) -> None:
    """Frictionless N = 6 at Gamma = 2. No gravity, fixed walls and no launch impulse: the disks'
    energy in the container frame cannot grow, so every disk stays slower than
    v_max = sqrt(2 (U + K) / m) (U the Hertz energy of the launch overlaps, K the launch kinetic
    energy) and within v_max T of its launch position (T = 2 Gamma / g). The kick's launch gives
    the column -v0 against the base: its disks end the flight more than 10 v_max T away and
    faster than 10 v_max (measured: 19x and 20x)."""
    moved = {}
    for tap in ("comoving", "kick"):
        params = short_scene(6, 1e-5, tap)
        launch, end = first_flight(params, engine, tmp_path / tap)
        kinetic = 0.5 * params.mass * float(np.sum(launch[:, 2:] ** 2))
        v_max = math.sqrt(2.0 * (elastic_energy(params, launch[:, 0], launch[:, 1]) + kinetic))
        bound = v_max * 2.0 * GAMMA / params.gravity
        shift = float(np.max(np.hypot(*(end[:, :2] - launch[:, :2]).T)))
        speed = float(np.max(np.hypot(end[:, 2], end[:, 3])))
        moved[tap] = (shift, speed, bound, v_max)
    shift, speed, bound, v_max = moved["comoving"]
    assert shift <= bound and speed <= v_max, moved
    assert bound < 0.5  # the relaxation is a small motion: U is tiny at settled overlaps
    shift, speed, bound, v_max = moved["kick"]
    assert shift > 10.0 * bound and speed > 10.0 * v_max, moved


@pytest.mark.engine
@pytest.mark.parametrize("mu", [1e-5, 0.5])
def test_box2d_comoving_flight_leaves_the_column_in_place(mu: float, tmp_path: Path) -> None:
    """Hard disks, N = 6, Gamma = 2: without gravity or a launch impulse no contact is loaded,
    so the comoving flight ends where it began (within float32 rounding, 1e-6) and the landing
    gives every disk -v0 (within the settle criterion's speed); the kick's column has moved by
    more than 0.01 (measured 0.09 frictional, 3.6 frictionless)."""
    shifts = {}
    for tap in ("comoving", "kick"):
        params = short_scene(6, mu, tap)
        run_segment(params, [1.0], tmp_path / tap, engine="box2d")
        state = b2e.read_restart(tmp_path / tap / "final.restart", params.N)
        column = b2e.Column(b2e.box2d_physics(params), b2e.Box2DSettings(), state)
        getattr(column, tap)(GAMMA)
        after = column.state()
        shift = np.hypot(np.subtract(after.x, state.x), np.subtract(after.y, state.y))
        shifts[tap] = float(shift.max())
        if tap == "comoving":
            # the launch state is at rest only to the settle criterion: each disk slower than
            # sqrt(2 settle_ke_abs / m) (Box2D's contacts then stop what pressed on them)
            v_rest = math.sqrt(2.0 * params.settle_ke_abs / params.mass)
            assert shifts[tap] <= BOX2D_REST_TOLERANCE
            assert np.max(np.abs(np.add(after.vy, GAMMA))) <= v_rest
            assert np.max(np.abs(after.vx)) <= v_rest
    assert shifts["kick"] > 0.01, shifts


def movie_trajectory(path: Path) -> np.ndarray:
    """(step, y, vy) of the single disk in every frame of a movie dump."""
    lines = Path(path).read_text().splitlines()
    rows = []
    for i, line in enumerate(lines):
        if line == "ITEM: TIMESTEP":
            atom = lines[i + 9].split()
            rows.append((int(lines[i + 1]), float(atom[3]), float(atom[6])))
    return np.array(rows)


@pytest.mark.parametrize("engine", ENGINES)
def test_single_disk_lands_at_v0_rebounds_with_e_and_resettles(engine: str, tmp_path: Path):
    """One disk resting on the base, comoving tap at Gamma = 2, every step in the movie: it
    strikes the base at speed 2 (within 1e-3: only its relaxed static overlap moves it during
    the flight), leaves with e = 0.058 (soft: +- 0.003, gravity's impulse g t_contact added
    back, as the calibration impacts have no gravity; Box2D: e (v0 + g dt) exactly, +- 1e-4),
    and settles where it started (soft: within 1 % of the static overlap; Box2D: within its
    penetration allowance b2_linearSlop)."""
    params = short_scene(1, 1e-5, "comoving")
    table = run_segment(params, [GAMMA], tmp_path, engine=engine, movie_every=1)
    track = movie_trajectory(tmp_path / "movie.dump")
    _, y, vy = track.T
    if engine == "box2d":
        dt = b2e.box2d_physics(params).dt
        flight = round(2.0 * GAMMA / params.gravity / dt)
        # Box2D resolves the landing within the step that follows it: frame `flight` is the
        # last of the flight (at rest on the base), the next one leaves at e |v_in|
        assert np.all(vy[:flight] == 0.0) and np.all(y[:flight] == y[0])
        e = vy[flight] / (GAMMA + params.gravity * dt)
        assert abs(e - TARGET_RESTITUTION) <= BOX2D_RESTITUTION_TOLERANCE, e
        assert abs(table.heights.iloc[0][0] - y[0]) <= b2e.LINEAR_SLOP
    else:
        dt = params.dt
        landing = int(np.argmax(vy < -0.5 * GAMMA))
        first_in = landing + int(np.argmax(y[landing:] < RADIUS))
        out = first_in + int(np.argmax(y[first_in:] >= RADIUS))
        v_in = -vy[first_in - 1]
        assert abs(v_in - GAMMA) <= 1e-3, v_in
        e = (vy[out] + params.gravity * (out - first_in) * dt) / v_in
        assert abs(e - TARGET_RESTITUTION) <= RESTITUTION_TOLERANCE, e
        wall = contact.disk_contacts(params.mass, RADIUS, params.youngs, params.poisson)[1]
        delta = contact.static_overlap(wall, params.mass * params.gravity)
        settled = table.heights.iloc[0][0]
        assert abs(settled - (RADIUS - delta)) <= STATIC_OVERLAP_TOLERANCE * delta, settled
    flight_steps = round(2.0 * GAMMA / params.gravity / dt)
    assert table.steps.iloc[0] > flight_steps and table.settle_time.iloc[0] > 0


@pytest.mark.parametrize("engine", ENGINES)
def test_same_seed_same_comoving_rows(engine: str, tmp_path: Path) -> None:
    """N = 6, mu = 0.5, three comoving taps: two runs give identical rows but for cpu_seconds,
    and the rows are not the kick's (the tap is the one the scene names)."""
    gammas = [5.0, 1.5, 3.0]
    tables = {}
    for name, tap in (("a", "comoving"), ("b", "comoving"), ("kick", "kick")):
        params = short_scene(6, 0.5, tap)
        table = run_segment(params, gammas, tmp_path / name, engine=engine)
        tables[name] = table.drop(columns=["cpu_seconds"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(tables["a"], tables["b"], check_exact=True)
    heights = zip(tables["a"].heights, tables["kick"].heights, strict=True)
    assert any(np.max(np.abs(np.subtract(a, k))) > 1e-6 for a, k in heights)


def test_box2d_refuses_only_the_sine_tap(tmp_path: Path) -> None:
    """box2d runs kick and comoving; the sine tap stops with one line naming the scene's tap."""
    assert b2e.TAPS == ("kick", "comoving")
    sine = replace(short_scene(2, 1e-5, "kick"), tap="sine")
    with pytest.raises(EngineError, match="tap = 'sine' is not built in engine box2d"):
        b2e.run_chain(sine, [1.0], tmp_path, DeckFiles())
