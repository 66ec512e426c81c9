"""The presets are points the accuracy-cost study measured, and the README reports that data."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis import presets
from tapcolumn import config as cfg

REPO = Path(__file__).resolve().parent.parent
SUMMARY = REPO / "data" / "studies" / "accuracy_cost_summary.csv"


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
    assert table in (REPO / "docs" / "accuracy.md").read_text(), (
        "regenerate the README's preset table"
    )


POURS = REPO / "data" / "studies" / "paired_pours.csv"


def test_readme_pour_table_is_the_study_data():
    table = presets.pour_table(pd.read_csv(POURS), builtin_presets())
    assert table in (REPO / "docs" / "accuracy.md").read_text(), (
        "regenerate the README's pour-study table"
    )


def pour_rows(preset: str) -> pd.DataFrame:
    """The many-pour study's rows of a built-in preset (the paired_pours study)."""
    study, p = pd.read_csv(POURS), builtin_presets()[preset]
    return study[
        (study.youngs_modulus == p["youngs_modulus"])
        & (study.dt_fraction == p["dt_fraction"])
        & (study.settle_ke == p["settle_ke"])
    ]


def test_accurate_preset_reaches_the_target_standard_error():
    """Issue 6: at H = 1.846 and 1.28, both frictions, Gamma = 3 and 10, the accurate preset's
    mean phi has a standard error <= 0.002 over independent pours."""
    rows = pour_rows("accurate")
    assert sorted(set(rows.H)) == [1.28, 1.846]
    assert len(rows) == 8  # two widths x two frictions x two Gamma
    assert (rows.phi_rigid_sem <= 0.002).all(), rows[["H", "mu", "gamma", "pours", "phi_rigid_sem"]]


def test_rigid_limit_is_anchored_stiffer_than_accurate():
    """The rigid limit is fitted through a setting stiffer than accurate at the same s.e."""
    study = pd.read_csv(POURS)
    accurate = builtin_presets()["accurate"]["youngs_modulus"]
    for _, cell in study.groupby(["H", "mu", "gamma"]):
        stiffest = cell.loc[cell.youngs_modulus.idxmax()]
        assert stiffest.youngs_modulus >= 4 * accurate
        assert stiffest.phi_rigid_sem <= 0.002


def test_accurate_is_within_0_002_of_the_rigid_limit_at_two_standard_errors():
    """Issue 6's accurate preset: |phi - phi_inf| <= 0.002 within twice its error bar in every
    cell; fast is not (it selects other packings at Gamma = 10), so the study tells them apart."""
    accurate = pour_rows("accurate")
    margin = accurate.error_rigid.abs() - 2 * accurate.error_rigid_sem
    assert (margin <= 0.002).all(), accurate[["H", "mu", "gamma", "error_rigid", "error_rigid_sem"]]
    fast = pour_rows("fast")
    assert ((fast.error_rigid.abs() - 2 * fast.error_rigid_sem) > 0.002).any()
