"""Ramp instances from the spread over pours (analysis.instance_sizing), the first piece's
summary (tapcolumn.studies.summarise.reproduction_spreads) on synthetic pours, and the
reproduction's config against its stored ramps' own spread."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_studies import synthetic_pours

from analysis import instance_sizing
from tapcolumn import config as cfg
from tapcolumn import protocol, stored
from tapcolumn.claims import stored_claims
from tapcolumn.studies import summarise

REPO = Path(__file__).resolve().parent.parent


def test_instances_reach_the_target_and_one_fewer_does_not():
    for sd, target, samples in [(0.03, 0.003, 4), (0.0025, 0.001, 4), (0.012, 0.003, 2)]:
        n = instance_sizing.instances_needed(sd, target, samples)
        assert sd / np.sqrt(n * samples) <= target * (1 + 1e-12)
        assert n == 1 or sd / np.sqrt((n - 1) * samples) > target
    # the design's H = 1.846 count: (0.03 / 0.003)^2 = 100 samples, 4 per instance
    assert instance_sizing.instances_needed(0.03, 0.003, 4) == 25
    assert instance_sizing.instances_needed(0.0, 0.003, 4) == 1


@pytest.mark.parametrize("args", [(0.01, 0.0, 4), (0.01, 0.003, 0), (float("nan"), 0.003, 4)])
def test_instances_refuse_a_meaningless_target(args):
    with pytest.raises(ValueError):
        instance_sizing.instances_needed(*args)


@pytest.mark.parametrize(
    ("instances", "se", "target", "needed"),
    [(10, 0.0043, 0.003, 21), (2, 0.0009, 0.001, 2), (10, 0.0006, 0.003, 1)],
)
def test_instances_for_a_measured_se_scale_with_its_square(instances, se, target, needed):
    n = instance_sizing.instances_for_se(instances, se, target)
    assert n == needed
    assert se * math.sqrt(instances / n) <= target * (1 + 1e-12)
    assert n == 1 or se * math.sqrt(instances / (n - 1)) > target


@pytest.mark.parametrize("engine", ["liggghts", "box2d"])
def test_the_reproduction_config_asks_for_what_its_stored_ramps_spread_needs(engine):
    """Every scene's instances in config/reproduction.yaml for a run of the engine (its
    `engine_instances`, else `instances`) are at least what the engine's stored ramp's largest
    point s.e. asks for (the claims' "the design" row), so running the config to its end meets
    the target s.e. at the spread measured so far, for LIGGGHTS and for the paper's method."""
    study = cfg.load(REPO / "config" / "reproduction.yaml")
    counts = {
        s["name"]: protocol.instances({**study, "engine": engine}, s) for s in study["scenes"]
    }
    copy = REPO / "data" / ("reproduction" if engine == "liggghts" else "reproduction_box2d")
    assert stored.read_origin(copy)["engine"] == engine
    claims = stored_claims(copy)
    rows = claims[claims.claim == "point_precision"].dropna(subset=["value"])
    assert len(rows) >= 7, rows
    stored_instances = stored.contents(copy).set_index("scene").instances
    for row in rows.itertuples():
        needed = instance_sizing.instances_for_se(
            int(stored_instances[row.scene]), row.value, row.reference
        )
        assert counts[row.scene] >= needed, (row.scene, counts[row.scene], needed)


def test_the_largest_spread_over_gamma_sets_a_scenes_instances():
    cells = pd.DataFrame(
        {
            "setting": ["accurate"] * 2,
            "H": [1.78, 1.78],
            "mu": [0.5, 0.5],
            "N": [22, 22],
            "gamma": [3.0, 10.0],
            "pours": [20, 20],
            "phi_rigid_mean": [0.70, 0.71],
            "phi_rigid_se": [0.02 / np.sqrt(20), 0.03 / np.sqrt(20)],
        }
    )
    spreads = instance_sizing.pour_spreads(cells)
    assert spreads.phi_rigid_sd.tolist() == pytest.approx([0.02, 0.03])
    sizes = instance_sizing.scene_instances(spreads, {1.78: 0.003}, 4)
    assert sizes.worst_gamma.tolist() == [10.0] and sizes.instances.tolist() == [25]


def test_reproduction_spreads_summary_sizes_each_scene(tmp_path):
    """Synthetic pours with a known spread per cell: the summary's sd is the sample standard
    deviation of the pours' phi_rigid and its instances follow from it."""
    rng = np.random.default_rng(4)
    rows = []
    for h, sd in [(1.48, 0.005), (1.78, 0.02)]:
        for gamma in (3.0, 10.0):
            for seed, phi in enumerate(0.7 + sd * rng.standard_normal(20), start=1001):
                rows.append({"H": h, "gamma": gamma, "seed": seed, "phi": phi})
    pours = pd.DataFrame(rows)
    runs = synthetic_runs(pours)
    summarise.reproduction_spreads(runs, {"cells": [{"transient": 2, "taps": 3}]}, tmp_path)
    table = pd.read_csv(tmp_path / "reproduction_spreads.csv")
    for (h, gamma), g in pours.groupby(["H", "gamma"]):
        row = table[(table.H == h) & (table.gamma == gamma)].iloc[0]
        assert row.phi_rigid_sd == pytest.approx(g.phi.std(ddof=1), rel=1e-9)
    text = (tmp_path / "reproduction_spreads.md").read_text()
    assert "instances" in text and "4 samples per instance" in text


def synthetic_runs(pours: pd.DataFrame) -> pd.DataFrame:
    """Runs-table rows of one kept tap per pour (the columns pour_cells reads)."""
    parts = []
    for (h, gamma), g in pours.groupby(["H", "gamma"]):
        n = len(g)
        part = synthetic_pours("accurate", g.seed.tolist(), g.phi.tolist(), ["zz"] * n, [10.0] * n)
        parts.append(part.assign(H=h, gamma=gamma, cell=f"H{h:g}_mu0.5_G{gamma:g}", N=18))
    return pd.concat(parts, ignore_index=True)
