"""The vibrating-base protocol (`tap: sine`): one period of base displacement A sin(2 pi nu t).

In the container frame the base's acceleration enters as gravity g (1 - Gamma sin(2 pi nu t));
the disks leave the base only when Gamma > 1 (peak acceleration above g).
"""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from tapcolumn import config as cfg
from tapcolumn import scene
from tapcolumn.deck import DeckPhysics
from tapcolumn.render import render_deck
from tapcolumn.segment import run_segment

REPO = Path(__file__).resolve().parent.parent
CONFIG = cfg.load(REPO / "config.yaml")


def sine_scene(n: int = 8, mu: float = 1e-5) -> DeckPhysics:
    config = copy.deepcopy(CONFIG)
    config["material"]["total_mass"] = float(n)
    sc = cfg.derive_scene(
        {"H": 1.846, "mu": mu, "N": n, "tap": "sine", "sine_frequency": 1.0}, config
    )
    return scene.deck_physics(sc, config, gamma_max=5.0)


def test_only_a_sine_scene_has_the_time_dependent_gravity():
    sine = render_deck(sine_scene())
    kick = render_deck(scene.deck_physics(CONFIG["scenes"][0], CONFIG))
    assert "v_g_sine" in sine and "v_g_sine" not in kick
    assert "move/mesh" not in sine  # exact in the container frame: no moving walls


@pytest.mark.engine
def test_sine_pulse_below_one_g_leaves_the_column_in_place(tmp_path):
    # Gamma = 0.5: the base never accelerates down faster than g, so the disks never lose
    # contact: the packing stays (same gap sequence, same overlap-free volume to 1e-9 H) and
    # the heights move only by elastic settling, < 1e-3 sigma
    params = sine_scene()
    table = run_segment(params, [0.5, 0.5], tmp_path / "low")
    first, second = table.heights.iloc[0], table.heights.iloc[1]
    assert max(abs(a - b) for a, b in zip(first, second, strict=True)) < 1e-3
    assert table.gap_code.iloc[0] == table.gap_code.iloc[1]
    assert abs(table.V_rigid.iloc[0] - table.V_rigid.iloc[1]) < 1e-9 * params.H
    assert table.order_ok.all()


@pytest.mark.engine
def test_sine_pulse_above_one_g_throws_and_resettles(tmp_path):
    # Gamma = 4: take-off; the tap must last longer than the one-period pulse (1/nu = 1) and the
    # column must settle on the model again (frictionless: every gap zigzag or stacked)
    params = sine_scene()
    table = run_segment(params, [4.0] * 3, tmp_path / "high")
    pulse_steps = round(1.0 / params.dt)
    assert (table.steps > pulse_steps).all()
    assert table.on_model.all() and table.order_ok.all()
