"""The presets are points the accuracy-cost study measured, and the README reports that data."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis import presets
from tapcolumn import config as cfg

REPO = Path(__file__).resolve().parent.parent
SUMMARY = REPO / "benchmarks" / "accuracy_cost_summary.csv"


def builtin_presets() -> dict:
    return cfg.load_schema()["properties"]["presets"]["default"]


def test_every_builtin_preset_is_a_study_setting():
    rows = presets.preset_rows(pd.read_csv(SUMMARY), builtin_presets())
    assert list(rows.preset) == ["fast", "standard", "accurate"]


def test_presets_are_ordered_by_accuracy_and_cost():
    rows = presets.preset_rows(pd.read_csv(SUMMARY), builtin_presets()).set_index("preset")
    # stiffer contacts: smaller overlap bias of the measured phi and smaller overlaps, more CPU
    assert rows.overlap_bias.is_monotonic_decreasing
    assert rows.max_settled_overlap.is_monotonic_decreasing
    assert rows.cpu_per_tap.is_monotonic_increasing
    assert rows.loc["accurate", "max_settled_overlap"] < 0.01  # below 1 % of sigma


def test_readme_preset_table_is_the_study_data():
    table = presets.preset_table(pd.read_csv(SUMMARY), builtin_presets())
    assert table in (REPO / "README.md").read_text(), "regenerate the README's preset table"
