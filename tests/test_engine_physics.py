"""Physics of the LIGGGHTS engine as the decks configure it (issue 3).

Every engine test runs a tiny scene (one or two disks, or a short column) and states its
tolerance next to the assertion. Units: sigma = 1, g = 1, disk mass 1 unless said otherwise
(the default config's N = 24 scene; the short test columns get total_mass = N so their disks
weigh 1 as well). The whole file takes well under three minutes on one core.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from deck_text import deck_commands

from analysis import bowles_ashwin
from tapcolumn import calibration, contact, engine_log, restitution, scene
from tapcolumn import config as cfg
from tapcolumn.deck import DeckPhysics
from tapcolumn.render import render_deck
from tapcolumn.segment import run_segment

REPO = Path(__file__).resolve().parent.parent
CONFIG = cfg.load(REPO / "config.yaml")
H_WIDE = 1.846

TARGET_RESTITUTION = 0.058  # paper's epsilon
RESTITUTION_TOLERANCE = 0.003  # absolute, on e_eff = post / pre normal relative speed
IMPACT_SPEEDS = (0.1, 1.0, 10.0, 40.0)  # sqrt(sigma g): from settling to the hardest kick
GAP_TOLERANCE = 1e-3  # sigma, on every settled vertical gap (= analysis.geometry.GAP_TOLERANCE)
VOLUME_TOLERANCE = 1e-3  # relative to H: |V - V_M| <= 1e-3 H for the nearest exact V_M
OVERLAP_LIMIT = 0.01  # sigma: deepest overlap anywhere, at any time of a Gamma = 20 tap
OVERLAP_MONITOR_EVERY = 5  # steps; the peak of an impact lasting >= 30 steps is missed by < 3 %
STATIC_OVERLAP_TOLERANCE = 0.01  # relative to the Hertz static overlap of a disk on the base


def short_scene(
    n: int, mu: float, preset: str, gamma_max: float | None = None, unit_mass: bool = True
) -> DeckPhysics:
    """Deck parameters of an H = 1.846 scene of n disks, each of mass 1 if unit_mass."""
    config = copy.deepcopy(CONFIG)
    if unit_mass:
        config["material"]["total_mass"] = float(n)
    sc = cfg.derive_scene({"H": H_WIDE, "mu": mu, "N": n}, config)
    return scene.deck_physics(sc, config, preset_name=preset, gamma_max=gamma_max)


def default_scene(mu: float = 1e-5) -> dict[str, Any]:
    """The default config's H = 1.846 scene (N = 24, disk mass 1)."""
    return next(s for s in CONFIG["scenes"] if s["H"] == H_WIDE and s["mu"] == mu)


# --- restitution of binary impacts -----------------------------------------------------------


@pytest.mark.engine
@pytest.mark.parametrize("speed", IMPACT_SPEEDS)
@pytest.mark.parametrize("kind", restitution.KINDS)
@pytest.mark.parametrize("preset", sorted({CONFIG["preset"], "accurate"}))
@pytest.mark.parametrize("mu", [1e-5, 0.5])
def test_effective_restitution(mu: float, preset: str, kind: str, speed: float) -> None:
    """A disk dropped on the base and a head-on pair leave at e = 0.058 +- 0.003, in the
    frictional scene's decks (tangential history, no tangential damping) as in the frictionless."""
    params = scene.deck_physics(default_scene(mu), CONFIG, preset_name=preset)
    e = calibration.effective_restitution(params, speed, kind)
    pair = restitution.impact_contact(params, kind)
    ratio = params.dt / contact.collision_time(pair, speed)
    replica = restitution.discrete_restitution(params.restitution_input, speed, pair, params.dt)
    assert abs(e - TARGET_RESTITUTION) <= RESTITUTION_TOLERANCE, (
        f"{preset} {kind} impact at v = {speed}: e_eff = {e:.5f}, target "
        f"{TARGET_RESTITUTION} +- {RESTITUTION_TOLERANCE} (engine input "
        f"{params.restitution_input}, dt = {params.dt} = {ratio:.4f} t_c(v); the discrete "
        f"replica predicts {replica:.5f})"
    )


@pytest.mark.engine
@pytest.mark.parametrize("kind", restitution.KINDS)
@pytest.mark.parametrize("preset", sorted({CONFIG["preset"], "accurate"}))
def test_discrete_replica_reproduces_engine_restitution(preset: str, kind: str) -> None:
    """restitution.discrete_restitution (the engine's contact arithmetic replayed in Python, the
    basis of any input correction) gives the engine's e_eff within 2e-5 at v = 10."""
    params = scene.deck_physics(default_scene(), CONFIG, preset_name=preset)
    e = calibration.effective_restitution(params, 10.0, kind)
    pair = restitution.impact_contact(params, kind)
    replica = restitution.discrete_restitution(params.restitution_input, 10.0, pair, params.dt)
    assert e == pytest.approx(replica, abs=2e-5)


# --- ballistic flight and rest on the base ----------------------------------------------------


@pytest.mark.engine
def test_flight_lasts_two_v0_over_g_and_single_disk_rests_on_base(tmp_path: Path) -> None:
    """Kick tap of one disk: flight of round(2 v0 / g / dt) steps (within one dt of 2 v0 / g),
    and after every tap the disk is back at rest on the base at y = 0.5 - static overlap."""
    gammas = [0.5, 1.3, 2.0]
    params = short_scene(1, 1e-5, CONFIG["preset"], gamma_max=max(gammas))
    table = run_segment(params, gammas, tmp_path)
    flights = engine_log.flight_steps(tmp_path / "log.liggghts")
    assert len(flights) == len(gammas)
    for gamma, steps in zip(gammas, flights, strict=True):
        flight_time = 2.0 * gamma / params.gravity
        assert steps == round(flight_time / params.dt)
        assert abs(steps * params.dt - flight_time) <= params.dt
    # a tap's steps are its flight plus its settle chunks: nothing else runs
    checks = np.rint(table.settle_time / (params.settle_check_steps * params.dt)).astype(int)
    assert (table.steps == np.array(flights) + checks * params.settle_check_steps).all()
    wall = contact.disk_contacts(params.mass, scene.RADIUS, params.youngs, params.poisson)[1]
    delta = contact.static_overlap(wall, params.mass * params.gravity)
    for row in table.itertuples():
        (y,), (x,) = row.heights, row.xs
        assert abs(y - (scene.RADIUS - delta)) <= STATIC_OVERLAP_TOLERANCE * delta, (
            f"tap {row.tap}: y = {y:.10f}, expected {scene.RADIUS - delta:.10f} "
            f"(0.5 - static overlap {delta:.3g})"
        )
        assert scene.RADIUS <= x <= params.H - scene.RADIUS  # frictionless: x never changes
        assert row.ke_max < params.settle_ke_abs


# --- frictionless settled columns are exact Bowles-Ashwin states ------------------------------


@pytest.mark.engine
def test_frictionless_settled_columns_are_exact_states(tmp_path: Path) -> None:
    """N = 8, accurate preset, taps at Gamma 2-5: every gap is zigzag or stacked within 1e-3
    sigma and V is within 1e-3 H of an exact V_M of the model.

    N = 8 and unit disk mass keep the elastic compression of the column's Hertz contacts below
    the volume tolerance (it grows with the load: ~5e-4 H at N = 8, ~1e-3 H at N = 12).
    """
    n, gammas = 8, [5.0, 2.0, 4.0, 3.0, 5.0]
    params = short_scene(n, 1e-5, "accurate", gamma_max=max(gammas))
    table = run_segment(params, gammas, tmp_path)
    z = bowles_ashwin.zigzag_gap(H_WIDE)
    volumes = bowles_ashwin.allowed_states(n, H_WIDE)["V"].to_numpy()
    for row in table.itertuples():
        gaps = np.diff(np.sort(row.heights))
        off = np.minimum(np.abs(gaps - z), np.abs(gaps - 1.0))
        assert off.max() <= GAP_TOLERANCE, f"tap {row.tap}: gaps {np.round(gaps, 5)}"
        v = H_WIDE * (1.0 + gaps.sum())
        assert v == pytest.approx(row.V, abs=1e-9)  # the table uses the same convention
        nearest = volumes[np.argmin(np.abs(volumes - v))]
        assert abs(v - nearest) <= VOLUME_TOLERANCE * H_WIDE, (
            f"tap {row.tap}: V = {v:.6f}, nearest exact V_M = {nearest:.6f}"
        )
        # with the contact overlaps removed the packing is exactly that state: the remaining
        # offset of V is the elastic compression of the column, nothing else
        assert row.V_rigid == pytest.approx(nearest, abs=1e-6 * H_WIDE)


# --- overlaps stay small at the hardest tap -------------------------------------------------


@pytest.mark.engine
def test_overlap_below_one_percent_at_gamma_20(tmp_path: Path) -> None:
    """N = 24, accurate preset, one tap at Gamma = 20: the deepest pair or wall overlap during
    the whole tap stays below 1 % sigma, and no disk ever leaves the channel."""
    params = scene.deck_physics(default_scene(), CONFIG, preset_name="accurate")
    table = run_segment(params, [20.0], tmp_path, monitor_overlap_every=OVERLAP_MONITOR_EVERY)
    (row,) = table.itertuples()
    assert row.max_overlap < OVERLAP_LIMIT, f"max overlap {row.max_overlap:.4g} sigma"
    monitor = np.loadtxt(tmp_path / "overlaps.txt", comments="#", ndmin=2)
    tap = monitor[monitor[:, 0] == 0]
    assert len(tap) > row.steps // OVERLAP_MONITOR_EVERY - 2  # the monitor covered the tap
    pair, left, right, base = tap[:, 1:].max(axis=0)
    # wall penetrations are the distance of a disk's edge beyond x = 0, x = H, y = 0
    assert max(pair, left, right, base) < OVERLAP_LIMIT, (pair, left, right, base)
    xs, ys = np.asarray(row.xs), np.asarray(row.heights)
    assert (xs > 0.5 - OVERLAP_LIMIT).all() and (xs < params.H - 0.5 + OVERLAP_LIMIT).all()
    assert (ys > 0.5 - OVERLAP_LIMIT).all()
    (tmp_path / "overlaps.txt").unlink()  # ~100 MB; pytest keeps its last temp directories


# --- determinism --------------------------------------------------------------------------


@pytest.mark.engine
def test_same_seed_gives_identical_taps(tmp_path: Path) -> None:
    """Two runs of one scene and seed give the same taps.parquet, except engine time."""
    params = short_scene(6, 0.5, CONFIG["preset"], gamma_max=5.0)
    gammas = [5.0, 1.5, 3.0]
    tables = []
    for i in range(2):
        run_segment(params, gammas, tmp_path / f"run{i}")
        tables.append(pd.read_parquet(tmp_path / f"run{i}" / "taps.parquet"))
    physics = [t.drop(columns=["cpu_seconds"]) for t in tables]
    assert list(physics[0].columns) == [c for c in tables[0].columns if c != "cpu_seconds"]
    pd.testing.assert_frame_equal(physics[0], physics[1], check_exact=True)


# --- frictionless decks carry no friction machinery (render only) -----------------------------


def friction_machinery(text: str) -> dict[str, Any]:
    commands = deck_commands(text)
    contact_lines = [
        c for c in commands if c[0] == "pair_style" or (c[0] == "fix" and c[3] == "wall/gran")
    ]
    tangential = {
        " ".join(c[c.index("tangential") : c.index("tangential") + 2]) for c in contact_lines
    }
    integrators = [c[3] for c in commands if c[0] == "fix" and c[3].startswith("nve")]
    friction = [c for c in commands if c[0] == "fix" and "coefficientFriction" in c]
    damping_off = [c for c in contact_lines if " ".join(c[-2:]) == "tangential_damping off"]
    return {
        "contacts": len(contact_lines),
        "tangential": tangential,
        "integrators": integrators,
        "friction": len(friction),
        "damping_off": len(damping_off),
    }


@pytest.mark.parametrize("deck", ["tap", "impact"])
def test_frictionless_decks_have_no_tangential_history_or_rotation(deck: str) -> None:
    frictionless = scene.deck_physics(default_scene(1e-5), CONFIG)
    frictional = scene.deck_physics(default_scene(0.5), CONFIG)
    assert not frictionless.frictional and frictional.frictional

    def render(params: DeckPhysics) -> str:
        if deck == "tap":
            return render_deck(params)
        return calibration.render_impact(params, calibration.impact_setup(params, 1.0, "base"))

    loose, rough = friction_machinery(render(frictionless)), friction_machinery(render(frictional))
    # pair style + three walls, each with a tangential model named
    assert loose["contacts"] == rough["contacts"] == 4
    assert loose["tangential"] == {"tangential off"}
    assert loose["integrators"] == ["nve"]
    assert loose["friction"] == 0
    assert rough["tangential"] == {"tangential history"}
    # no tangential damping on any frictional contact: LIGGGHTS adds it without the Coulomb cap
    # (tests/test_friction.py); frictionless contacts have no tangential model to set
    assert (loose["damping_off"], rough["damping_off"]) == (0, 4)
    assert rough["integrators"] == ["nve/sphere"]
    assert rough["friction"] == 1
    assert "history" not in render(frictionless)
    assert "nve/sphere" not in render(frictionless)
