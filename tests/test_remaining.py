"""What the reproduction has left to run (tapcolumn.remaining): configured instances against a
stored copy's, the ramp's own need, the cost at the stored CPU per instance, and the commands."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest
from test_stored import fake_run

from tapcolumn import remaining, stored

REPO = Path(__file__).resolve().parent.parent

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

    repo = REPO
    run = [sys.executable, "-m", "tapcolumn", "remaining"]
    out = subprocess.run(run, cwd=repo, capture_output=True, text=True, check=True).stdout
    assert out.startswith("| stored copy | scene | configured | stored |")
    assert out.count("total |") == 2 + 1, out  # a total per copy, then the budget's
    assert "\n| study | setting | cells |" in out and "`fig5_pours`, box2d (box2d)" in out
    bad = subprocess.run([*run, "--config", "nope.yaml"], cwd=repo, capture_output=True, text=True)
    assert bad.returncode == 2 and "nope.yaml: no such config" in bad.stderr


def _study_runs(cells, counts: dict[tuple[str, str], list[tuple[str, float, str]]]) -> pd.DataFrame:
    """Stored runs rows: per (setting, cell) a list of (fingerprint or "own", cpu s, failure)."""
    rows = []
    for cell in cells:
        for fingerprint, cpu, failure in counts.get((cell.setting, cell.cell), []):
            own = cell.fingerprint() if fingerprint == "own" else fingerprint
            rows.append(
                {
                    "study": "fig5_pours",
                    "setting": cell.setting,
                    "cell": cell.cell,
                    "fingerprint": own,
                    "failure": failure,
                    "engine_cpu_seconds": cpu,
                    "phi_rigid_mean": 0.7,
                }
            )
    return pd.DataFrame(rows)


def test_a_pour_study_counts_its_own_physics_pours_and_costs_the_missing(tmp_path):
    """Fig. 5's study as config/studies.yaml plans it (200 pours a cell) against a stored runs
    table: a pour of other physics or a failed one is not a stored pour, a failed one's engine
    time is still spent, and the missing pours cost the cell's spent time per stored pour."""
    from tapcolumn.studies import spec

    cells = spec.load(REPO / "config" / "studies.yaml")["fig5_pours"].cells
    first, second = cells[0], cells[1]
    stored_runs = {
        (first.setting, first.cell): [("own", 10.0, "")] * 150
        + [("0123456789abcdef", 99.0, ""), ("own", 30.0, "never settled")],
        (second.setting, second.cell): [("own", 36.0, "")] * 200,
    }
    data = tmp_path / "studies"
    data.mkdir()
    _study_runs(cells, stored_runs).to_csv(data / "fig5_pours_runs.csv", index=False)
    table = remaining.study_left("fig5_pours", REPO / "config" / "studies.yaml", data)
    assert len(table) == len(cells) == 12
    one = table.iloc[0]
    assert (one.configured, one.stored) == (200, 150)
    assert one.core_hours_spent == pytest.approx((150 * 10.0 + 99.0 + 30.0) / 3600, rel=1e-12)
    per_pour = one.core_hours_spent / 150
    assert one.core_hours_left == pytest.approx(50 * per_pour, rel=1e-12)
    two = table.iloc[1]
    assert (two.stored, two.core_hours_left) == (200, 0.0)
    unrun = table.iloc[2]
    assert unrun.stored == 0 and math.isnan(unrun.core_hours_left)

    ramps = pd.DataFrame(
        {"copy": [], "engine": [], "core_hours_left": []}, dtype=object
    )  # no ramp copies: the budget of the study alone
    budget = remaining.budget_table(ramps, table)
    assert budget.part.tolist() == [
        "`fig5_pours`, accurate (liggghts)",
        "`fig5_pours`, box2d (box2d)",
    ]
    accurate = budget.iloc[0]
    assert accurate.spent == pytest.approx(one.core_hours_spent + 200 * 36.0 / 3600, rel=1e-12)
    assert accurate.uncosted == 4  # cells 3-6 of the setting: nothing stored to cost them by
    text = remaining.budget_markdown(budget)
    assert f"| {accurate.left:.2f} + 4 not costed yet |" in text
    total = budget.spent.sum() + budget.left.sum()
    assert text.rstrip().endswith(f"in all {total:.1f} |")
    assert "`make study-piece STUDY=fig5_pours`" in remaining.study_markdown(table)
