"""The stored hard-vs-soft measurements (issue 16) and the doc page generated from them."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis.settle_creep import creep_summary, creep_table

REPO = Path(__file__).resolve().parent.parent
DATA = REPO / "data" / "studies"
DOC = REPO / "docs" / "hard_vs_soft.md"


def creep() -> pd.DataFrame:
    return creep_summary(pd.read_csv(DATA / "settle_creep.csv"))


def test_creep_summary_means_are_the_pours_means():
    pours = pd.read_csv(DATA / "settle_creep.csv")
    summary = creep().set_index(["engine", "mu", "gamma"])
    for key, g in pours.groupby(["engine", "mu", "gamma"]):
        assert summary.loc[key, "pours"] == len(g)
        assert abs(summary.loc[key, "stacked_final"] - g.stacked_final.mean()) < 1e-12


def test_soft_frictionless_column_loses_stacked_gaps_after_landing_plus_20_and_box2d_keeps_them():
    """The measured finding the doc page states: at Gamma = 10 frictionless both engines hold
    the same stacked gaps 20 time units after landing (within 2 s.e.); at rest the soft column
    has fewer by more than 3 s.e., Box2D's changed by less than one gap."""
    s = creep().set_index(["engine", "mu", "gamma"])
    soft, hard = s.loc[("liggghts", 1e-5, 10.0)], s.loc[("box2d", 1e-5, 10.0)]
    mid = "stacked_landing_plus_20"
    se = (soft[f"{mid}_se"] ** 2 + hard[f"{mid}_se"] ** 2) ** 0.5
    assert abs(soft[mid] - hard[mid]) < 2 * se
    se = (soft.stacked_final_se**2 + hard.stacked_final_se**2) ** 0.5
    assert hard.stacked_final - soft.stacked_final > 3 * se
    assert hard[mid] - hard.stacked_final < 1.0


def test_doc_creep_table_is_the_stored_data():
    assert creep_table(creep()) in DOC.read_text(), "regenerate (benchmarks/readme_tables.py)"


def test_doc_hard_vs_soft_tables_are_the_stored_data():
    from tapcolumn.studies import summarise

    text = DOC.read_text()
    assert summarise.hard_table(pd.read_csv(DATA / "hard_vs_soft.csv")) in text
    assert summarise.ablation_table(pd.read_csv(DATA / "hard_vs_soft_ablations.csv")) in text


def test_box2d_frictionless_taps_keep_the_poured_packing_and_soft_taps_do_not():
    """The stored tap-memory measurement: the two methods pour the same columns (mean stacked
    gaps within 2 s.e.); at least 80 % of Box2D's frictionless pours keep their packing through
    three taps at Gamma = 10, at most 20 % of LIGGGHTS' do."""
    from analysis.tap_memory import memory_summary, memory_table

    s = memory_summary(pd.read_csv(DATA / "tap_memory.csv")).set_index(["engine", "mu", "gamma"])
    hard, soft = s.loc[("box2d", 1e-5, 10.0)], s.loc[("liggghts", 1e-5, 10.0)]
    se = (hard.stacked_pour_se**2 + soft.stacked_pour_se**2) ** 0.5
    assert abs(hard.stacked_pour - soft.stacked_pour) < 2 * se
    assert hard.kept_pour_packing >= 0.8 and soft.kept_pour_packing <= 0.2
    assert memory_table(s.reset_index()) in DOC.read_text()


def test_doc_paper_number_tables_are_the_stored_data():
    """The steady chains, lambda chi and method-cost tables of the page, regenerated from the
    stored data as benchmarks/readme_tables.py writes them."""
    from tapcolumn import config as cfg
    from tapcolumn.studies import summarise

    text = DOC.read_text()
    builtin = cfg.load_schema()["properties"]["presets"]["default"]
    for table in summarise.paper_number_tables(DATA, builtin):
        assert table in text, "regenerate (benchmarks/readme_tables.py)"


def test_box2d_frictionless_chains_keep_one_packing_and_the_soft_chain_explores_at_high_gamma():
    """The stored Fig. 5 chains: every Box2D frictionless chain (1000 taps) is one packing at
    every Gamma; LIGGGHTS' Gamma = 14.4 chain visits at least 4 packings and its canonical fit
    is within 3 s.e. of the paper's 0.38."""
    chains = pd.read_csv(DATA / "histogram_chains.csv").set_index(["run", "mu", "gamma"])
    box2d = chains.loc["histograms_box2d"].loc[1e-5]
    assert (box2d.packings == 1).all() and (box2d.taps == 1000).all()
    soft = chains.loc[("histograms_liggghts", 1e-5, 14.4)]
    assert soft.packings >= 4
    assert abs(soft.lam_chi - 0.38) < 3 * soft.lam_chi_err
