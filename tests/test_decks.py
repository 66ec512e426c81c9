"""The committed decks: current with the templates, and only the effects each scene calls for."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tapcolumn import config as cfg
from tapcolumn import scene
from tapcolumn.commands import render_all
from tapcolumn.render import render_deck

REPO = Path(__file__).resolve().parent.parent


def test_committed_decks_are_current():
    study = cfg.load(REPO / "config.yaml")
    files = render_all(study, REPO / "decks")
    stale = [
        str(p.relative_to(REPO))
        for p, text in files.items()
        if not p.exists() or p.read_text() != text
    ]
    assert not stale, f"stale decks (run `tapcolumn render`): {stale}"
    assert len(files) == 2 * len(study["scenes"])


def commands(deck: str) -> list[str]:
    return [line.split("#")[0].strip() for line in deck.splitlines() if line.split("#")[0].strip()]


@pytest.mark.parametrize("mu", [1e-5, 0.0])
def test_frictionless_deck_has_no_tangential_history_or_rotation(mu):
    study = cfg.load(REPO / "config.yaml")
    sc = cfg.derive_scene({"H": 1.846, "mu": mu}, study)
    deck = commands(render_deck(scene.deck_physics(sc, study)))
    text = "\n".join(deck)
    assert "tangential history" not in text
    assert "coefficientFriction" not in text
    assert "nve/sphere" not in text and re.search(r"^fix\s+integrate all nve$", text, re.M)
    assert all("tangential off" in line for line in deck if "model hertz" in line)
    assert "cohesion" not in text and "rolling_friction" not in text


def test_frictional_deck_has_tangential_history_and_rotation():
    study = cfg.load(REPO / "config.yaml")
    sc = cfg.derive_scene({"H": 1.846, "mu": 0.5}, study)
    text = "\n".join(commands(render_deck(scene.deck_physics(sc, study))))
    hertz = [line for line in text.splitlines() if "model hertz" in line]
    assert len(hertz) == 4 and all("tangential history" in line for line in hertz)
    assert "coefficientFriction peratomtypepair 2 0.5 0.5 0.5 0.5" in text
    assert "nve/sphere" in text
    assert "cohesion" not in text and "rolling_friction" not in text


@pytest.mark.parametrize("mu", [1e-5, 0.5])
def test_settle_loop_puts_a_slow_frictional_column_to_rest_only_past_sleep_after(mu):
    study = cfg.load(REPO / "config.yaml")
    sc = cfg.derive_scene({"H": 1.846, "mu": mu}, study)
    params = scene.deck_physics(sc, study)
    preset = study["presets"][study["preset"]]
    chunk = preset["settle_check_steps"] * params.dt
    assert params.sleep_after_checks == pytest.approx(preset["sleep_after"] / chunk, abs=1)
    assert params.sleep_ke_abs == pytest.approx(preset["sleep_ke"] * params.mass * params.gravity)
    deck = commands(render_deck(params))
    assert params.sleep_calm_checks == pytest.approx(preset["sleep_time"] / chunk, abs=1)
    calm = f'"$(c_ke_max) < {params.sleep_ke_abs}" then "variable calm equal ${{calm}}+1"'
    sleep = f"${{checks}} >= {params.sleep_after_checks} && ${{calm}} >= {params.sleep_calm_checks}"
    # the pour's and the taps' settle loops, frictional scenes only (rolling needs friction)
    expected = 2 if params.frictional else 0
    assert sum(calm in line for line in deck) == expected
    assert sum(sleep in line for line in deck) == expected
    spin = [line for line in deck if line.startswith("set") and "omegaz 0.0" in line]
    assert len(spin) == expected
    study["presets"]["never"] = {**preset, "sleep_after": preset["settle_budget"]}
    never = scene.deck_physics(sc, study, preset_name="never")
    assert not any("_sleep" in line for line in commands(render_deck(never)))


def test_moving_meshes_only_in_no_default_scene():
    # the kick protocol is exact in the container frame: no scene pays for moving walls
    study = cfg.load(REPO / "config.yaml")
    for path, text in render_all(study, REPO / "decks").items():
        assert "move/mesh" not in text and "mesh/surface" not in text, path


@pytest.mark.parametrize("engine", ["liggghts", "lammps"])
def test_flight_end_dump_stops_right_after_the_first_flight(engine):
    """The flight measurements' knob: the state dumped between the flight run and the landing
    kick, then `quit`; without it the deck has neither (nothing else changes)."""
    from tapcolumn.deck import DeckFiles

    study = cfg.load(REPO / "config.yaml")
    physics = scene.deck_physics(study["scenes"][0], study)
    plain = commands(render_deck(physics, engine=engine))
    probed = commands(render_deck(physics, DeckFiles(flight_end_dump="end.dump"), engine))
    flight = next(i for i, c in enumerate(probed) if c.startswith("run") and "flight_steps" in c)
    assert probed[flight + 1].startswith("write_dump") and " end.dump " in probed[flight + 1]
    assert probed[flight + 2] == "quit"
    assert probed[flight + 3].startswith("velocity") and "-${v0}" in probed[flight + 3]
    assert [c for i, c in enumerate(probed) if i not in (flight + 1, flight + 2)] == plain
    assert not any(c == "quit" for c in plain)
