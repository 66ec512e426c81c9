"""One frictional contact law in both engines (issue 15): Hertz-Mindlin spring, Coulomb cap, no
tangential damping.

LIGGGHTS 3.8 adds the tangential damping -gamma_t v_t without the Coulomb cap whenever the spring
is below mu F_n (every contact onset, and the first force of every `run`, which does not update
the history); LAMMPS caps spring plus damping. With damping off both engines are spring + cap,
and these checks hold in both, on one disk so that every contact force is known:

* a disk set sliding on the base decelerates at mu g (with damping LIGGGHTS lost a further
  dt/2 gamma_t v0 / m = 0.018 at the start of the run);
* a disk wedged between the walls (normal force 3 m g per wall, it cannot roll) and tapped once
  with the tap deck's own kick slides at the Coulomb deceleration after the launch and after the
  landing, and the engines agree step for step (with damping LIGGGHTS was 0.09 off at Gamma 2);
* |F_t| <= mu |F_n| at every force evaluation of that tap, the first one of each `run`
  included (recovered from the velocities: no output shows it), and of an oblique impact on the
  base (with damping LIGGGHTS reached 371 mu F_n at the tap's launch, 5.9 in the impact);
* friction leaves the normal restitution alone: the oblique impact's normal restitution is the
  head-on impact's;
* on a tilted base a disk rolls at g sin a / (1 + I / m r^2) (tan a <= 3 mu) and slides at
  g (sin a - mu cos a) beyond.

Units: sigma = 1, g = 1, disk mass 1 (fast preset, dt from Gamma_max = 10). Each engine run takes
about a second.
"""

from __future__ import annotations

import copy
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from disk_probes import run_dumped, run_slide

from tapcolumn import calibration, contact, scene
from tapcolumn import config as cfg
from tapcolumn.deck import RADIUS, DeckPhysics

REPO = Path(__file__).resolve().parent.parent
CONFIG = cfg.load(REPO / "config.yaml")
H_WIDE = 1.846
MU = 0.5

ENGINES = [
    pytest.param("liggghts", marks=pytest.mark.engine),
    pytest.param("lammps", marks=[pytest.mark.engine, pytest.mark.lammps]),
]
both_engines = [pytest.mark.engine, pytest.mark.lammps]

# absolute, on a velocity (sqrt(g sigma)): measured +3.9e-5 in both engines, the spring loading
# to mu F_n in the first steps; the damping kick was 0.018
SLIDE_TOLERANCE = 1e-4
# absolute, on vy: measured -1.9e-4 and -2.2e-4, each run's first evaluation seeing the
# sticking spring of the previous one and gravity switched on the step; the kick was 0.09
WEDGE_TOLERANCE = 1e-3
ENGINES_AGREE = 1e-9  # on vy over the whole tap: measured 1.0e-12
# relative, on |F_t| / mu |F_n|: measured within 1e-12 of 1 (F_n of the wedge from the dumped
# overlaps, x written to 17 digits); a sliding contact sits exactly at the cap
CAP_TOLERANCE = 1e-9
NORMAL_RESTITUTION_AGREE = 1e-12  # oblique vs head-on e_n: measured 3e-17
# relative, on the acceleration: rolling measured 2e-5 (the undamped tangential spring's
# vibration moves x by that much); sliding 3e-13
ROLL_TOLERANCE = 1e-4
SLIDE_ACCEL_TOLERANCE = 1e-9


def disk_scene() -> DeckPhysics:
    """One frictional disk of mass 1 in the H = 1.846 channel, fast preset."""
    config = copy.deepcopy(CONFIG)
    config["material"]["total_mass"] = 1.0
    sc = cfg.derive_scene({"H": H_WIDE, "mu": MU, "N": 1}, config)
    return scene.deck_physics(sc, config, preset_name="fast", gamma_max=10.0)


# --- a disk sliding on the base ----------------------------------------------------------------


@pytest.mark.parametrize("eng", ENGINES)
def test_sliding_disk_decelerates_at_mu_g(eng: str, tmp_path: Path) -> None:
    """A disk at rest on the base set sliding at v0 = 1: t = 0.2 later (it rolls only after
    v0 / (3 mu g) = 0.67) its velocity is v0 - mu g t within 1e-4. A `run` starting with the disk
    sliding gives no kick (with damping LIGGGHTS' first, uncapped, force took 0.018 off)."""
    params = disk_scene()
    v0, steps = 1.0, round(0.2 / params.dt)
    coulomb = v0 - params.mu * params.gravity * steps * params.dt
    vx = run_slide(params, v0, steps, eng, tmp_path)["vx"]
    assert abs(vx - coulomb) <= SLIDE_TOLERANCE, f"{eng}: vx = {vx:.6f}, Coulomb {coulomb:.6f}"


# --- a disk wedged between the walls, tapped -----------------------------------------------------

PRESS = 3.0  # normal force per wall, in m g: friction (up to 2 mu 3 m g = 3 m g) holds the disk
WEDGE_GAMMA = 2.0
WEDGE_CHUNKS = 3  # settle chunks after the landing, all while the disk still slides
WEDGE_PROBE = 200  # steps after the launch at which the flight's velocity is checked


def wedged_scene() -> tuple[DeckPhysics, contact.Contact]:
    """The disk scene with the walls 1 - 2 delta apart (delta: the overlap of PRESS m g), tall
    enough that the disk never reaches the base; and the disk-wall contact."""
    params = disk_scene()
    wall = contact.disk_contacts(params.mass, RADIUS, params.youngs, params.poisson)[1]
    h = 1.0 - 2.0 * contact.static_overlap(wall, PRESS * params.mass * params.gravity)
    return replace(params, H=h, box_xhi=h + 0.25, box_yhi=12.0), wall


@pytest.fixture(scope="module")
def wedged_tap(tmp_path_factory: pytest.TempPathFactory):  # noqa: ANN201
    """The wedged disk's tap in one engine (run once per engine and module): every step's dump,
    the steps of launch, landing and end."""
    runs: dict[str, tuple[dict[str, np.ndarray], dict[str, int]]] = {}

    def run(eng: str) -> tuple[dict[str, np.ndarray], dict[str, int]]:
        if eng not in runs:
            params, _ = wedged_scene()
            state = {
                "press": PRESS,
                "x": params.H / 2,
                "y": 10.0,
                "gamma": WEDGE_GAMMA,
                "rest_steps": 2000,
                "chunks": WEDGE_CHUNKS,
            }
            work = tmp_path_factory.mktemp(f"wedged-{eng}")
            runs[eng] = run_dumped("wedged_tap.in.j2", params, state, eng, work)
        return runs[eng]

    return run


def wedge_forces(
    dump: dict[str, np.ndarray], marks: dict[str, int], params: DeckPhysics, wall: contact.Contact
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Tangential (both walls, along y) and normal (both walls) contact force of every force
    evaluation of the wedged tap: the dumped ones (one per step) and the first one of each `run`.

    The first evaluation of a run is its setup, which no dump shows; velocity Verlet gives it from
    v(n + 1) = v'(n) + dt / 2m (f_first(n) + f(n + 1)), v'(n) the velocity after the tap's
    velocity sets. F_t = fy + m g (gravity off in the flight); F_n is the Hertz force of the
    dumped overlaps (the disk does not move in x, so no normal damping acts). Returns F_t, F_n per
    dumped step and F_t, F_n of the setups of the flight, the landing and the settle chunks.
    """
    m, dt, g = params.mass, params.dt, params.gravity
    step = dump["step"]
    assert step[0] == 0 and (np.diff(step) == 1).all(), "the dump must hold every step"
    launch, landing = marks["LAUNCH"], marks["LANDING"]
    assert landing - launch == round(2.0 * WEDGE_GAMMA / g / dt)
    x, vy, fy = dump["x"], dump["vy"], dump["fy"]
    k_hertz = 4.0 / 3.0 * wall.e_eff * math.sqrt(wall.r_eff)
    fn = k_hertz * (
        np.clip(RADIUS - x, 0, None) ** 1.5 + np.clip(x + RADIUS - params.H, 0, None) ** 1.5
    )
    gravity = np.where((step <= launch) | (step > landing), g, 0.0)
    ft = fy + m * gravity
    v_set = vy.copy()
    v_set[[launch, landing]] -= WEDGE_GAMMA
    f_first = 2.0 * m * (vy[1:] - v_set[:-1]) / dt - fy[1:]
    setups = [landing + k * params.settle_check_steps for k in range(WEDGE_CHUNKS)]
    setups = [launch, *setups]
    regular = np.ones(len(f_first), dtype=bool)
    regular[setups] = False
    # within a run the recovered first force is the previous step's own: the recovery is exact
    assert np.abs(f_first[regular] - fy[:-1][regular]).max() <= 1e-9 * m * g
    setup_gravity = np.array([0.0] + [g] * WEDGE_CHUNKS)
    return ft, fn, f_first[setups] + m * setup_gravity, fn[setups]


@pytest.mark.engine
@pytest.mark.lammps
def test_wedged_disk_tap_is_coulomb_and_the_engines_agree(wedged_tap) -> None:  # noqa: ANN001
    """The wedged disk gets -v0 (Gamma = 2) at the launch: it slides at 2 mu (3 m g) / m = 3 g up
    against its velocity (gravity off in the flight) until it sticks; it gets -v0 again at the
    landing and slides at 3 g - g = 2 g, still sliding three settle chunks later. Both velocities
    are the Coulomb prediction within 1e-3, and the engines' vy agree within 1e-9 at every step."""
    params, _ = wedged_scene()
    dt, g, v0 = params.dt, params.gravity, WEDGE_GAMMA
    decel = 2.0 * params.mu * PRESS * g
    runs = {eng: wedged_tap(eng) for eng in ("liggghts", "lammps")}
    for eng, (dump, marks) in runs.items():
        launch, landing, end = marks["LAUNCH"], marks["LANDING"], marks["END"]
        vy = dump["vy"]
        flight = vy[launch] - v0 + decel * WEDGE_PROBE * dt
        settle = vy[landing] - v0 + (decel - g) * (end - landing) * dt
        assert vy[end] < 0, f"{eng}: the disk must still slide at the end"
        assert abs(vy[launch + WEDGE_PROBE] - flight) <= WEDGE_TOLERANCE, (
            f"{eng}: flight vy = {vy[launch + WEDGE_PROBE]:.6f}, Coulomb {flight:.6f}"
        )
        assert abs(vy[end] - settle) <= WEDGE_TOLERANCE, (
            f"{eng}: vy after the tap {vy[end]:.6f}, Coulomb {settle:.6f}"
        )
    (lig, _), (lmp, _) = runs["liggghts"], runs["lammps"]
    assert np.array_equal(lig["step"], lmp["step"])
    diff = np.abs(lig["vy"] - lmp["vy"]).max()
    assert diff <= ENGINES_AGREE, f"LIGGGHTS and LAMMPS vy differ by up to {diff:.3g}"


@pytest.mark.parametrize("eng", ENGINES)
def test_coulomb_cap_holds_at_every_force_evaluation(eng: str, wedged_tap, tmp_path: Path) -> None:  # noqa: ANN001
    """|F_t| <= mu |F_n| (1 + 1e-9) at every force evaluation: of the wedged disk's tap (each
    `run`'s first evaluation recovered from the velocities, see wedge_forces) and of an oblique
    impact on the base at v_t = v_n = 1 (one run, without gravity: the disk's force is the
    contact's). Both reach the cap (they slide), so the bound is met with equality, not slack.

    Per-contact forces come from the one-disk dumps rather than the engines' local computes:
    the first force of a `run`, where LIGGGHTS' uncapped damping acted, is in no output, and
    the two engines' local computes do not report the same quantities."""
    params, wall = wedged_scene()
    dump, marks = wedged_tap(eng)
    ft, fn, ft_setup, fn_setup = wedge_forces(dump, marks, params, wall)
    ratio = np.abs(ft) / (params.mu * fn)
    setup_ratio = np.abs(ft_setup) / (params.mu * fn_setup)
    assert ratio.max() <= 1.0 + CAP_TOLERANCE, f"{eng}: |F_t| = {ratio.max():.6g} mu F_n in a run"
    assert setup_ratio.max() <= 1.0 + CAP_TOLERANCE, (
        f"{eng}: |F_t| / mu F_n at the runs' first evaluations {np.round(setup_ratio, 4)}"
    )
    assert ratio.max() >= 1.0 - CAP_TOLERANCE  # the flight and the landing slide

    oblique = disk_scene()
    dump, _ = run_dumped(
        "oblique_impact.in.j2", oblique, oblique_state(oblique, 1.0, 1.0), eng, tmp_path
    )
    touching = dump["fy"] != 0.0
    ratio = np.abs(dump["fx"][touching]) / (oblique.mu * np.abs(dump["fy"][touching]))
    assert touching.sum() > 20  # the contact lasted (some 70 steps)
    assert ratio.max() <= 1.0 + CAP_TOLERANCE, (
        f"{eng}: oblique impact |F_t| = {ratio.max():.4g} mu F_n"
    )
    assert ratio.max() >= 1.0 - CAP_TOLERANCE


def oblique_state(params: DeckPhysics, vt: float, vn: float) -> dict:
    """A disk 20 steps above the base moving at (vt, -vn); the run ends well after the contact."""
    gap = 20 * vn * params.dt
    return {"vx": vt, "vy": -vn, "x": params.H / 2, "y": RADIUS + gap, "steps": 220}


@pytest.mark.parametrize("eng", ENGINES)
def test_friction_leaves_normal_restitution_unchanged(eng: str, tmp_path: Path) -> None:
    """An oblique impact on the base (v_t = v_n = 1) leaves at the normal restitution of the
    head-on calibration impact at v_n = 1 within 1e-12, and that is e = 0.058 +- 0.003."""
    params = disk_scene()
    dump, _ = run_dumped(
        "oblique_impact.in.j2", params, oblique_state(params, 1.0, 1.0), eng, tmp_path
    )
    assert dump["y"][-1] > RADIUS  # off the base again
    e_oblique = dump["vy"][-1] / 1.0
    e_head_on = calibration.effective_restitution(params, 1.0, "base", eng)
    assert abs(e_oblique - e_head_on) <= NORMAL_RESTITUTION_AGREE, (e_oblique, e_head_on)
    assert abs(e_head_on - 0.058) <= 0.003


# --- a disk on an incline -----------------------------------------------------------------------


@pytest.mark.parametrize("eng", ENGINES)
@pytest.mark.parametrize("degrees", [20.0, 70.0])
def test_disk_rolls_or_slides_down_an_incline_at_the_analytic_acceleration(
    eng: str, degrees: float, tmp_path: Path
) -> None:
    """A disk left at rest on the base with gravity tilted by a rolls without slipping while
    tan a <= 3 mu: a = g sin a / (1 + I / m r^2) = 2/3 g sin a (I = m r^2 / 2), within 1e-4
    (from x after t = 1: a rolling contact vibrates, its x hardly). Beyond it slides:
    a = g (sin a - mu cos a), within 1e-9 (from vx at t = 0.5 and 1: the spring loads to the
    cap in the first steps)."""
    params = disk_scene()
    a, g = math.radians(degrees), params.gravity
    x0 = RADIUS + 0.05  # near the left wall, rolling away from it (the channel is 1.846 wide)
    if math.tan(a) <= 3.0 * params.mu:
        expected = g * math.sin(a) / 1.5
        steps = round(1.0 / params.dt)
        end = run_slide(params, 0.0, steps, eng, tmp_path, tilt=a, x=x0)
        measured = 2.0 * (end["x"] - x0) / (steps * params.dt) ** 2
        tolerance = ROLL_TOLERANCE
    else:
        expected = g * (math.sin(a) - params.mu * math.cos(a))
        ends = [
            run_slide(params, 0.0, round(t / params.dt), eng, tmp_path / f"t{t}", tilt=a, x=x0)
            for t in (0.5, 1.0)
        ]
        measured = (ends[1]["vx"] - ends[0]["vx"]) / (
            (ends[1]["step"] - ends[0]["step"]) * params.dt
        )
        tolerance = SLIDE_ACCEL_TOLERANCE
    assert abs(measured / expected - 1.0) <= tolerance, (
        f"{eng}, a = {degrees} deg: acceleration {measured:.8f}, analytic {expected:.8f}"
    )
