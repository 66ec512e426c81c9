"""What the reproduction has left to run (tapcolumn.remaining): configured instances against a
stored copy's, the ramp's own need, the cost at the stored CPU per instance, and the commands."""

from __future__ import annotations

import math

import pandas as pd
import pytest
from test_stored import fake_run

from tapcolumn import remaining, stored

SCENES = {"H1.846_N24_mu0.5": (1.846, 24), "H1.28_N17_mu0.5": (1.28, 17)}
CONFIG = """\
run: r
scenes:
  - {H: 1.846, mu: 0.5, instances: 5}
  - {H: 1.28, mu: 0.5, instances: 2}
"""


@pytest.mark.parametrize(
    ("ids", "runs"),
    [([], []), ([3], [(3, 3)]), ([5, 0, 1, 2], [(0, 2), (5, 5)]), ([1, 1, 2, 4], [(1, 2), (4, 4)])],
)
def test_instance_ranges_are_the_runs_of_consecutive_ids(ids, runs):
    assert remaining.instance_ranges(ids) == runs


def test_left_table_costs_the_missing_instances_and_names_their_commands(tmp_path):
    config = tmp_path / "reproduction.yaml"
    config.write_text(CONFIG)
    copy = tmp_path / "data"
    stored.store_tables(fake_run(tmp_path / "a", SCENES, 3), copy)  # instances 0, 1 of both
    stored.store_tables(
        fake_run(tmp_path / "b", {"H1.846_N24_mu0.5": (1.846, 24)}, 5, instances=(3,)), copy
    )
    claims = pd.DataFrame(
        {
            "claim": ["point_precision", "point_precision", "narrow_range"],
            "scene": ["H1.846_N24_mu0.5", "H1.28_N17_mu0.5", "H1.846_N24_mu0.5"],
            "value": [0.006, 0.0005, 0.1],
            "reference": [0.003, 0.001, 0.2],
        }
    )
    table = remaining.left_table({copy: claims}, config).set_index("scene")
    wide = table.loc["H1.846_N24_mu0.5"]
    assert (wide.configured, wide.stored) == (5, 3)
    assert wide.needed == 12  # 3 instances at twice the target s.e.: 3 x 2^2
    hours = stored.contents(copy).set_index("scene").core_hours
    assert wide.core_hours_per_instance == pytest.approx(hours["H1.846_N24_mu0.5"] / 3, rel=1e-12)
    assert wide.core_hours_left == pytest.approx(2 * wide.core_hours_per_instance, rel=1e-12)
    assert wide.commands == [
        "make reproduction-piece WIDTH=1.846 MU=0.5 INSTANCES=2-2",
        "make reproduction-piece WIDTH=1.846 MU=0.5 INSTANCES=4-4",
    ]
    narrow = table.loc["H1.28_N17_mu0.5"]
    assert (narrow.stored, narrow.needed, narrow.core_hours_left, narrow.commands) == (
        2,
        1,
        0.0,
        [],
    )
    text = remaining.left_markdown(table.reset_index())
    assert "| done |" in text and f"| {2 * wide.core_hours_per_instance:.2f} |" in text


def test_an_unstored_scene_is_left_whole_and_uncosted(tmp_path):
    config = tmp_path / "reproduction.yaml"
    config.write_text(CONFIG)
    copy = tmp_path / "data"
    only_narrow = fake_run(tmp_path / "a", {"H1.28_N17_mu0.5": (1.28, 17)}, 3, engine="box2d")
    stored.store_tables(only_narrow, copy)
    table = remaining.left_table(
        {copy: pd.DataFrame(columns=["claim", "scene", "value", "reference"])}, config
    )
    wide = table.set_index("scene").loc["H1.846_N24_mu0.5"]
    assert wide.stored == 0 and math.isnan(wide.needed) and math.isnan(wide.core_hours_left)
    assert wide.commands == [
        "make reproduction-piece WIDTH=1.846 MU=0.5 INSTANCES=0-4 GROUP=2 ENGINE=box2d"
    ]
    assert "1 scene not costed yet" in remaining.left_markdown(table)


def test_the_remaining_command_prints_the_table_for_the_stored_copies():
    import subprocess
    import sys
    from pathlib import Path

    repo = Path(__file__).resolve().parent.parent
    run = [sys.executable, "-m", "tapcolumn", "remaining"]
    out = subprocess.run(run, cwd=repo, capture_output=True, text=True, check=True).stdout
    assert out.startswith("| stored copy | scene | configured | stored |")
    assert out.count("total |") == 2, out
    bad = subprocess.run([*run, "--config", "nope.yaml"], cwd=repo, capture_output=True, text=True)
    assert bad.returncode == 2 and "nope.yaml: no such config" in bad.stderr
