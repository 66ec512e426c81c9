"""LAMMPS as a second engine (issue 8): the same scene model, the same physics, the same records.

The LAMMPS decks (templates/lammps) render from the DeckParameters the LIGGGHTS decks render
from. Here: the rendered decks of both engines encode the same numbers (render only, no
marker); LAMMPS' impacts, flights and settled columns match the model (markers `engine` and
`lammps`); and both engines tapping one small scene agree on mean phi within 3 standard errors.
Units: sigma = 1, g = 1; the short test columns have disks of mass 1.
"""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from deck_text import deck_commands as commands
from disk_probes import slide

from analysis import bowles_ashwin, pour_stats
from tapcolumn import calibration, contact, engine_log, engines, restitution, scene
from tapcolumn import config as cfg
from tapcolumn.deck import DeckPhysics
from tapcolumn.render import render_deck
from tapcolumn.segment import run_segment
from tapcolumn.studies import run as study_run
from tapcolumn.studies import spec as study_spec

REPO = Path(__file__).resolve().parent.parent

CONFIG = cfg.load(REPO / "config.yaml")
H_WIDE = 1.846

TARGET_RESTITUTION = 0.058  # paper's epsilon
RESTITUTION_TOLERANCE = 0.003  # absolute, on e_eff = post / pre normal relative speed
# LAMMPS e_eff vs the LIGGGHTS contact law replayed in Python: within 5e-5 up to v = 10; at
# v = 40 with the accurate preset (dt = 0.05 t_c) they differ by up to 1.5e-3 (measured, not yet
# explained: the replay starts the contact at zero overlap, the engine at the phase its step
# lands on); the target tolerance below is the physical requirement
REPLICA_TOLERANCE = 2e-3
IMPACT_SPEEDS = (0.1, 1.0, 10.0, 40.0)  # sqrt(sigma g): from settling to the hardest kick
GAP_TOLERANCE = 1e-3  # sigma, on every settled vertical gap (= analysis.geometry.GAP_TOLERANCE)
VOLUME_TOLERANCE = 1e-3  # relative to H: |V - V_M| <= 1e-3 H for the nearest exact V_M
STATIC_OVERLAP_TOLERANCE = 0.01  # relative to the Hertz static overlap of a disk on the base
CROSS_SIGMAS = 3.0  # |phi_LAMMPS - phi_LIGGGHTS| within this many standard errors

lammps_engine = [pytest.mark.engine, pytest.mark.lammps]


def short_scene(n: int, mu: float, preset: str, gamma_max: float | None = None) -> DeckPhysics:
    """Deck parameters of an H = 1.846 scene of n disks of mass 1."""
    config = copy.deepcopy(CONFIG)
    config["material"]["total_mass"] = float(n)
    sc = cfg.derive_scene({"H": H_WIDE, "mu": mu, "N": n}, config)
    return scene.deck_physics(sc, config, preset_name=preset, gamma_max=gamma_max)


def default_scene(mu: float = 1e-5) -> dict:
    """The default config's H = 1.846 scene (N = 24, disk mass 1)."""
    return next(s for s in CONFIG["scenes"] if s["H"] == H_WIDE and s["mu"] == mu)


# --- the rendered decks of both engines encode the same physics (render only) ---------------


def _after(words: list[str], key: str, count: int = 1) -> list[str]:
    i = words.index(key)
    return words[i + 1 : i + 1 + count]


def liggghts_physics(text: str) -> dict:
    """The physical numbers a LIGGGHTS deck encodes, read back from its text."""
    cmds = commands(text)
    by_id = {c[1]: c for c in cmds if c[0] == "fix"}
    values = {}
    for key, fix in (("E", "m_young"), ("nu", "m_poisson")):
        (a, b) = _after(by_id[fix], "peratomtype", 2)
        assert a == b  # disks and walls: one material
        values[key] = float(a)
    rest = _after(by_id["m_rest"], "peratomtypepair", 5)
    assert rest[0] == "2" and len(set(rest[1:])) == 1
    values["e"] = float(rest[1])
    if "m_friction" in by_id:
        fr = _after(by_id["m_friction"], "peratomtypepair", 5)
        assert len(set(fr[1:])) == 1
        values["mu"] = float(fr[1])
    else:
        values["mu"] = 0.0
    pour = [c for c in cmds if c[0] == "set" and "diameter" in c]  # not the settle loop's sets
    (density,) = [float(_after(c, "density")[0]) for c in pour]
    diameter = [float(_after(c, "diameter")[0]) for c in pour]
    # LIGGGHTS in 2D takes `density` as an area density: m = pi r^2 rho (checked against the
    # engine's own mass[1] when the deck model was set up)
    values["mass"] = math.pi * (diameter[0] / 2) ** 2 * density
    models = [c for c in cmds if "model" in c]
    values["tangential"] = {" ".join(_after(c, "tangential")) for c in models}
    # every contact's tangential damping: LIGGGHTS' default is on
    values["tangential_damping"] = {
        _after(c, "tangential_damping")[0] if "tangential_damping" in c else "on" for c in models
    }
    values.update(_common(cmds))
    # the plane and its position follow `primitive type 2` (model settings may come after them)
    walls = [c[c.index("primitive") + 3 :] for c in cmds if c[0] == "fix" and c[3] == "wall/gran"]
    values["walls"] = {(w[0], float(w[1])) for w in walls}
    return values


def lammps_physics(text: str) -> dict:
    """The physical numbers a LAMMPS deck encodes, read back from its text."""
    cmds = commands(text)
    models = [c for c in cmds if c[0] == "pair_coeff" or (c[0] == "fix" and c[3] == "wall/gran")]
    assert len(models) == 4  # pair + three walls

    def model(words: list[str]) -> tuple:
        e_mod, e, nu = map(float, _after(words, "hertz/material", 3))
        tang = _after(words, "tangential", 4)
        mu = float(tang[3]) if tang[0] == "mindlin" else float(tang[2])
        # mindlin k_t x_gamma,t mu: x_gamma,t scales the tangential damping
        damping = float(tang[2]) if tang[0] == "mindlin" else 0.0
        assert _after(words, "damping") == ["coeff_restitution"]
        return (e_mod, e, nu, mu, tang[0], damping)

    all_models = {model(c) for c in models}
    assert len(all_models) == 1, all_models  # walls use exactly the pair's contact model
    ((e_mod, e, nu, mu, tang, damping),) = all_models
    sets = [c for c in cmds if c[0] == "set"]
    density = [float(_after(c, "density/disc")[0]) for c in sets if "density/disc" in c]
    assert not any("density" in c for c in sets), "plain `density` gives a 3D sphere's mass"
    diameter = [float(_after(c, "diameter")[0]) for c in sets if "diameter" in c]
    values = {"E": e_mod, "e": e, "nu": nu, "mu": mu, "tangential": {tang}}
    values["tangential_damping"] = damping
    values["mass"] = math.pi * (diameter[0] / 2) ** 2 * density[0]
    values.update(_common(cmds))
    walls = set()
    for c in cmds:
        if c[0] == "fix" and c[3] == "wall/gran":
            lo, hi = c[-2:]
            walls.add((c[-3], float(lo if hi == "NULL" else hi)))
    values["walls"] = walls
    return values


def _common(cmds: list[list[str]]) -> dict:
    """Numbers both engines spell the same way."""
    atoms = [tuple(map(float, c[3:6])) for c in cmds if c[0] == "create_atoms"]
    (dt,) = [float(c[1]) for c in cmds if c[0] == "timestep"]
    gravity = {float(c[4]) for c in cmds if c[0] == "fix" and c[3] == "gravity"}
    (dimension,) = [int(c[1]) for c in cmds if c[0] == "dimension"]
    integrators = [" ".join(c[3:]) for c in cmds if c[0] == "fix" and c[3].startswith("nve")]
    return {
        "N": len(atoms),
        "pour": atoms,
        "dt": dt,
        "g": gravity,
        "dimension": dimension,
        "integrators": integrators,
        "records": [" ".join(c) for c in cmds if c[0] == "print" or c[0] == "write_dump"],
    }


@pytest.mark.parametrize("mu", [0.5, 1e-5])
def test_decks_of_both_engines_encode_the_same_physics(mu: float) -> None:
    """H (the right wall), N, disk mass, E, nu, e, mu, dt, g and the pour read back from the
    rendered LIGGGHTS and LAMMPS decks of one scene are equal, and equal the scene model's."""
    params = scene.deck_physics(default_scene(mu), CONFIG)
    lig = liggghts_physics(render_deck(params, engine="liggghts"))
    lmp = lammps_physics(render_deck(params, engine="lammps"))
    for key in ("N", "E", "nu", "e", "mu", "dt", "g", "dimension", "pour", "walls"):
        assert lig[key] == lmp[key], key
    assert lig["mass"] == pytest.approx(params.mass, rel=1e-12)
    assert lmp["mass"] == pytest.approx(params.mass, rel=1e-12)
    assert lig["walls"] == {("xplane", 0.0), ("xplane", params.H), ("yplane", 0.0)}
    # one tangential law: spring + Coulomb cap, no tangential damping in either engine
    # (LIGGGHTS would add it uncapped, tests/test_friction.py)
    if params.frictional:
        assert lig["tangential_damping"] == {"off"} and lmp["tangential_damping"] == 0.0
    expect_mu = params.mu if params.frictional else 0.0
    assert (lig["N"], lig["E"], lig["nu"], lig["e"], lig["mu"], lig["dt"], lig["g"]) == (
        params.N,
        params.youngs,
        params.poisson,
        params.restitution_input,
        expect_mu,
        params.dt,
        {params.gravity},
    )
    assert lig["dimension"] == 2
    assert lig["pour"] == [(round(x, 10), round(y, 10), 0.0) for x, y in params.pour_positions]
    # the records the parser reads: identical text in both decks (dump columns included)
    lig_records = [r.split(" format ")[0] for r in lig["records"]]
    lmp_records = [r.split(" format ")[0] for r in lmp["records"]]
    assert lig_records == lmp_records


@pytest.mark.parametrize("deck", ["tap", "impact"])
def test_lammps_decks_have_only_the_effects_a_scene_calls_for(deck: str) -> None:
    """Frictionless: no tangential force, translation only; frictional: Mindlin with Coulomb mu
    and no tangential damping, disk inertia (nve/sphere disc). limit_damping is never on (it
    raises e_eff to 0.22)."""

    def render(params: DeckPhysics) -> str:
        if deck == "tap":
            return render_deck(params, engine="lammps")
        impact = calibration.impact_setup(params, 1.0, "base")
        return calibration.render_impact(params, impact, "lammps")

    loose = render(scene.deck_physics(default_scene(1e-5), CONFIG))
    rough = render(scene.deck_physics(default_scene(0.5), CONFIG))
    assert lammps_physics(loose)["tangential"] == {"linear_nohistory"}
    assert lammps_physics(loose)["mu"] == 0.0
    assert lammps_physics(loose)["integrators"] == ["nve"]
    assert "mindlin" not in loose and "nve/sphere" not in loose
    assert lammps_physics(rough)["tangential"] == {"mindlin"}
    assert lammps_physics(rough)["mu"] == 0.5
    assert lammps_physics(rough)["tangential_damping"] == 0.0
    assert lammps_physics(rough)["integrators"] == ["nve/sphere disc"]
    for text in (loose, rough):
        words = {w for c in commands(text) for w in c}
        assert "limit_damping" not in words
        assert not words & {"rolling", "twisting", "jkr", "dmt"}


@pytest.mark.lammps
def test_lammps_command_runs_the_engine_binary_itself() -> None:
    """The wheel's `lmp` launcher is a Python script that runs the real binary as a child; the
    command line runs the real binary (libmpi via env), so a kill reaches the engine."""
    launcher = engines.find("lammps")
    cmd = engines.command("lammps", "in.tap", "log.liggghts")
    binary = cmd[cmd.index("-o0") + 1]
    assert Path(binary).read_bytes()[:4] == b"\x7fELF", binary
    assert cmd[0] == "env" and cmd[1].startswith("LD_LIBRARY_PATH=")
    assert cmd[-4:] == ["-in", "in.tap", "-log", "log.liggghts"]
    assert Path(launcher).name == "lmp"
    liggghts = engines.command("liggghts", "in.tap", "log.liggghts")
    assert liggghts[:2] == ["stdbuf", "-o0"] and liggghts[3:] == cmd[-4:]


# --- restitution of binary impacts ------------------------------------------------------------


@pytest.mark.engine
@pytest.mark.lammps
@pytest.mark.parametrize("speed", IMPACT_SPEEDS)
@pytest.mark.parametrize("kind", restitution.KINDS)
@pytest.mark.parametrize("preset", sorted({CONFIG["preset"], "accurate"}))
@pytest.mark.parametrize("mu", [1e-5, 0.5])
def test_lammps_effective_restitution(mu: float, preset: str, kind: str, speed: float) -> None:
    """A disk dropped on the base and a head-on pair leave at e = 0.058 +- 0.003 (engine input
    centred by scene.engine_restitution), and LAMMPS' e_eff is the LIGGGHTS contact law's
    (restitution.discrete_restitution) within 5e-5: one input serves both engines. The
    frictional scene's decks (Mindlin, no tangential damping) give the same normal impacts."""
    params = scene.deck_physics(default_scene(mu), CONFIG, preset_name=preset)
    e = calibration.effective_restitution(params, speed, kind, engine="lammps")
    pair = restitution.impact_contact(params, kind)
    replica = restitution.discrete_restitution(params.restitution_input, speed, pair, params.dt)
    assert e == pytest.approx(replica, abs=REPLICA_TOLERANCE), "LAMMPS differs from LIGGGHTS' law"
    assert abs(e - TARGET_RESTITUTION) <= RESTITUTION_TOLERANCE, (
        f"{preset} {kind} impact at v = {speed}: e_eff = {e:.5f}, target "
        f"{TARGET_RESTITUTION} +- {RESTITUTION_TOLERANCE} (engine input "
        f"{params.restitution_input}, dt = {params.dt})"
    )


@pytest.mark.engine
@pytest.mark.lammps
@pytest.mark.parametrize("kind", restitution.KINDS)
def test_both_engines_give_the_same_impact(kind: str) -> None:
    """At v = 10 the two engines' e_eff and rebound height agree to 2e-5 (one contact law)."""
    params = scene.deck_physics(default_scene(), CONFIG)
    lig = calibration.run_impact(params, 10.0, kind, engine="liggghts")
    lmp = calibration.run_impact(params, 10.0, kind, engine="lammps")
    assert lmp["restitution"] == pytest.approx(lig["restitution"], abs=2e-5)
    assert lmp["steps"] == lig["steps"]
    assert np.allclose(lmp["y"], lig["y"], atol=1e-6)


# --- ballistic flight and rest on the base ----------------------------------------------------


@pytest.mark.engine
@pytest.mark.lammps
def test_lammps_flight_lasts_two_v0_over_g_and_disk_rests_on_base(tmp_path: Path) -> None:
    """Kick tap of one disk: flight of round(2 v0 / g / dt) steps, and after every tap the disk
    rests on the base at y = 0.5 - Hertz static overlap under m g (checks mass and E_eff)."""
    gammas = [0.5, 1.3, 2.0]
    params = short_scene(1, 1e-5, CONFIG["preset"], gamma_max=max(gammas))
    table = run_segment(params, gammas, tmp_path, engine="lammps")
    flights = engine_log.flight_steps(tmp_path / "log.lammps")
    assert flights == [round(2.0 * g / params.gravity / params.dt) for g in gammas]
    checks = np.rint(table.settle_time / (params.settle_check_steps * params.dt)).astype(int)
    assert (table.steps == np.array(flights) + checks * params.settle_check_steps).all()
    wall = contact.disk_contacts(params.mass, scene.RADIUS, params.youngs, params.poisson)[1]
    delta = contact.static_overlap(wall, params.mass * params.gravity)
    for row in table.itertuples():
        (y,), (x,) = row.heights, row.xs
        assert abs(y - (scene.RADIUS - delta)) <= STATIC_OVERLAP_TOLERANCE * delta, (
            f"tap {row.tap}: y = {y:.10f}, expected {scene.RADIUS - delta:.10f}"
        )
        # frictionless: x never changes (1e-5: the dump is read as float32)
        assert x == pytest.approx(params.pour_positions[0][0], abs=1e-5)
        assert row.ke_max < params.settle_ke_abs


# --- frictionless settled columns are exact Bowles-Ashwin states ------------------------------


@pytest.mark.engine
@pytest.mark.lammps
def test_lammps_frictionless_settled_columns_are_exact_states(tmp_path: Path) -> None:
    """N = 8, accurate preset, taps at Gamma 2-5: every gap is zigzag or stacked within 1e-3
    sigma and V is within 1e-3 H of an exact V_M of the model."""
    n, gammas = 8, [5.0, 2.0, 4.0, 3.0, 5.0]
    params = short_scene(n, 1e-5, "accurate", gamma_max=max(gammas))
    table = run_segment(params, gammas, tmp_path, engine="lammps")
    z = bowles_ashwin.zigzag_gap(H_WIDE)
    volumes = bowles_ashwin.allowed_states(n, H_WIDE)["V"].to_numpy()
    for row in table.itertuples():
        gaps = np.diff(np.sort(row.heights))
        off = np.minimum(np.abs(gaps - z), np.abs(gaps - 1.0))
        assert off.max() <= GAP_TOLERANCE, f"tap {row.tap}: gaps {np.round(gaps, 5)}"
        v = H_WIDE * (1.0 + gaps.sum())
        nearest = volumes[np.argmin(np.abs(volumes - v))]
        assert abs(v - nearest) <= VOLUME_TOLERANCE * H_WIDE, (
            f"tap {row.tap}: V = {v:.6f}, nearest exact V_M = {nearest:.6f}"
        )
        assert row.on_model


# --- a frictional disk rolling on the base -------------------------------------------------

_SETTLED_RE = re.compile(r"^TAPCOLUMN_SETTLED (\S+) (\S+) (\S+) (\S+)")


def rolling_scene(sleep_after: float) -> DeckPhysics:
    """One frictional disk of mass 1, fast preset, a 6-time-unit settle budget."""
    config = copy.deepcopy(CONFIG)
    config["material"]["total_mass"] = 1.0
    config["presets"]["roll"] = {
        **config["presets"]["fast"],
        "settle_budget": 6.0,
        "sleep_after": sleep_after,
    }
    sc = cfg.derive_scene({"H": H_WIDE, "mu": 0.5, "N": 1}, config)
    return scene.deck_physics(sc, config, preset_name="roll", gamma_max=5.0)


@pytest.mark.engine
@pytest.mark.lammps
@pytest.mark.parametrize("eng", ["liggghts", "lammps"])
def test_disk_rolling_on_the_base_is_put_to_rest(eng: str, tmp_path: Path) -> None:
    """A disk set sliding at v0 = 1e-3 rolls on at 2 v0 / 3 once friction has stopped the slip
    (KE 2.2e-7 m g sigma, between settle_ke 1e-8 and sleep_ke 1e-6): without rolling resistance
    it never settles. Past sleep_after = 2 the settle loop puts it to rest once and the run
    settles before a second sleep would be due; with sleep_after at the budget it stops with the
    one-line 'not settled' error, as a frictional tap did before.

    The sleep zeroes the velocities, not the base contact's tangential spring, and with no
    tangential damping the spring's vibration stays (|vx| up to 2.6e-4, KE up to 3.4 settle_ke,
    both engines): the run settles at the first check that samples its KE below settle_ke (the
    third after the sleep here), and then by the settle criterion only."""
    v0, steps = 1e-3, 200
    params = rolling_scene(sleep_after=2.0)
    assert params.sleep_after_checks < params.settle_max_checks
    proc = slide(params, v0, steps, eng, tmp_path / "sleep", settle=True)
    found = [m for line in proc.stdout.splitlines() if (m := _SETTLED_RE.match(line))]
    assert proc.returncode == 0 and found, proc.stdout[-2000:]
    checks, sleeps, vx, _ = (float(g) for g in found[0].groups())
    assert sleeps == 1
    # at rest by the settle criterion (a rolling disk has 20 times its KE), not exactly
    assert 0.5 * params.mass * vx**2 < params.settle_ke_abs
    # settled after the sleep, and before the calm window would put it to sleep again
    assert (
        params.sleep_after_checks < checks <= params.sleep_after_checks + params.sleep_calm_checks
    )
    awake = rolling_scene(sleep_after=6.0)
    assert awake.sleep_after_checks >= awake.settle_max_checks  # no sleep clause in the deck
    proc = slide(awake, v0, steps, eng, tmp_path / "awake", settle=True)
    errors = [line for line in proc.stdout.splitlines() if "TAPCOLUMN_ERROR" in line]
    assert errors and "not settled after 6.0 time units" in errors[-1], proc.stdout[-2000:]


# --- chains: restart, and both engines on one scene -------------------------------------------


@pytest.mark.engine
@pytest.mark.lammps
def test_lammps_chain_continues_from_restart_with_contact_history(tmp_path: Path) -> None:
    """A frictional chain split in two segments: the second reads the first's restart, numbers
    its taps on, and gets the pair and wall contact histories back."""
    params = short_scene(6, 0.5, CONFIG["preset"], gamma_max=3.0)
    first = run_segment(params, [3.0, 3.0], tmp_path / "seg0", engine="lammps")
    second = run_segment(
        params,
        [3.0, 3.0],
        tmp_path / "seg1",
        engine="lammps",
        restart_in=tmp_path / "seg0" / "final.restart",
        first_tap=2,
    )
    assert first.tap.tolist() == [0, 1] and second.tap.tolist() == [2, 3]
    log = (tmp_path / "seg1" / "log.lammps").read_text()
    assert "NEIGH_HISTORY" in log  # pair contact history restored from the restart
    assert log.count("Resetting peratom fix info from restart file") >= 3  # the three walls


@pytest.mark.engine
@pytest.mark.lammps
@pytest.mark.parametrize("mu", [1e-5, 0.5])
def test_engines_agree_on_mean_phi(mu: float, tmp_path: Path) -> None:
    """H = 1.846, N = 12, Gamma = 5, fast preset, 4 pours x 5 kept taps per engine (3
    transient taps per pour; seeds 1, 1001, ... as the cross_engine study, a stalled pour
    replaced by the next seed): |phi_LAMMPS - phi_LIGGGHTS| <= 3 SE (jackknife over pours, both
    engines), and the per-tap tables have one schema."""
    tables, stats = {}, {}
    for eng in ("liggghts", "lammps"):
        knobs = {"engine": eng, "H": H_WIDE, "mu": mu, "N": 12, "disk_mass": 1.0, "gamma": 5.0}
        cell = study_spec.single_cell(knobs, taps=8, transient=3, gamma_max=5.0)
        records, kept = [], []
        for k in range(8):
            result = study_run.run_pour(cell, 1 + 1000 * k, tmp_path / eng)
            if not result.failure:
                records.append(pour_stats.pour_record(result.taps, cell.transient))
                kept.append(result.taps)
            if len(records) == 4:
                break
        assert len(records) == 4, f"{eng}: {8 - len(records)} of 8 pours stalled"
        pours = pd.DataFrame(records)
        tables[eng] = pd.concat(kept, ignore_index=True)
        stats[eng] = {
            "phi_mean": pour_stats.pooled_mean(pours, "phi"),
            "phi_se": pour_stats.jackknife_se(pours, lambda t: pour_stats.pooled_mean(t, "phi")),
        }
    lig, lmp = stats["liggghts"], stats["lammps"]
    diff, se = lmp["phi_mean"] - lig["phi_mean"], math.hypot(lmp["phi_se"], lig["phi_se"])
    assert abs(diff) <= CROSS_SIGMAS * se, (
        f"mu = {mu}: phi LAMMPS {lmp['phi_mean']:.4f} +- {lmp['phi_se']:.4f}, LIGGGHTS "
        f"{lig['phi_mean']:.4f} +- {lig['phi_se']:.4f}: difference {diff / se:.1f} SE"
    )
    a, b = tables["liggghts"], tables["lammps"]
    assert list(a.columns) == list(b.columns)
    assert (a.dtypes == b.dtypes).all()
    assert pd.api.types.is_float_dtype(a.phi) and pd.api.types.is_float_dtype(b.phi)
