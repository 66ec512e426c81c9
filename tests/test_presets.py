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


DAMPED = REPO / "data" / "studies" / "paired_pours_damped.csv"


def test_law_change_difference_and_error_are_those_of_independent_means():
    """after - before and its s.e. sqrt(se_a^2 + se_b^2), on a cell made up for the test."""
    from analysis.law_change import law_change

    row = {"setting": "E4e+08_dt0.05", "H": 1.846, "mu": 0.5, "gamma": 3.0}
    row |= {"youngs_modulus": 4e8, "dt_fraction": 0.05, "settle_ke": 1e-8, "pours": 100}
    before = pd.DataFrame([row | {"phi_rigid_mean": 0.70, "phi_rigid_sem": 0.003}])
    after = pd.DataFrame([row | {"phi_rigid_mean": 0.71, "phi_rigid_sem": 0.004}])
    for t in (before, after):
        t["error_rigid"], t["error_rigid_sem"] = 0.0, 0.001
    change = law_change(before, after).iloc[0]
    assert abs(change.dphi - 0.01) < 1e-12
    assert abs(change.dphi_se - 0.005) < 1e-12
    assert abs(change.dphi_z - 2.0) < 1e-9


def test_docs_law_change_table_is_the_study_data():
    """docs/accuracy.md's table of what moved with the frictional law is the stored summaries'."""
    from analysis.law_change import law_change, law_change_table

    change = law_change(pd.read_csv(DAMPED), pd.read_csv(POURS))
    assert sorted(set(change.H)) == [1.28, 1.846] and set(change.mu) == {0.5}
    table = law_change_table(change, builtin_presets())
    assert table in (REPO / "docs" / "accuracy.md").read_text(), (
        "regenerate docs/accuracy.md (benchmarks/readme_tables.py)"
    )
