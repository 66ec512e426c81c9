"""The stored cross-engine check (data/studies/cross_engine*.csv): it is what the summary code
makes of the stored pours, the docs show it, and the two engines agree on the paper's scenes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import studies

REPO = Path(__file__).resolve().parent.parent
DATA = REPO / "data" / "studies"


@pytest.fixture(scope="module")
def stored() -> dict[str, pd.DataFrame]:
    return {
        name: pd.read_csv(DATA / f"cross_engine{suffix}.csv")
        for name, suffix in (("runs", "_runs"), ("chains", "_chains"), ("comparison", ""))
    }


def test_stored_chains_are_the_summary_of_the_stored_pours(stored):
    rows = studies.engine_cells(stored["runs"], "rigid")
    merged = rows.merge(stored["chains"], on=["setting", "H", "mu", "gamma"], suffixes=("", "_s"))
    assert len(merged) == len(stored["chains"]) == 24
    for col in ("phi_mean", "phi_se", "V_var", "V_var_se"):
        assert np.allclose(merged[col], merged[f"{col}_s"], rtol=1e-12, atol=0.0), col
    comparison = studies.engine_comparison(rows)
    assert np.allclose(
        comparison.sort_values(["H", "mu", "gamma"]).dphi_z,
        stored["comparison"].sort_values(["H", "mu", "gamma"]).dphi_z,
        rtol=1e-12,
    )


def test_same_pours_in_both_engines(stored):
    """Both engines tap the same pours: one seed sequence, each (engine, cell) a prefix of it of
    at least 40 pours (the adaptive plan may stop the two engines at different rounds)."""
    runs = stored["runs"]
    for cell, g in runs.groupby("cell"):
        seeds = {e: sorted(s.seed) for e, s in g.groupby("engine")}
        short, long = sorted(seeds.values(), key=len)
        assert len(seeds) == 2 and len(short) >= 40, cell
        assert long[: len(short)] == short, cell


def test_engines_agree_within_two_standard_errors_on_every_scene(stored):
    """The one frictional law (no tangential damping): |z| < 2 for phi_rigid and sigma_V^2 in
    all 12 cells; with LIGGGHTS' uncapped damping H = 1.28, mu = 0.5 was at |z| up to 9.9."""
    table = stored["comparison"]
    assert len(table) == 12
    assert (table.dphi_z.abs() < 2.0).all(), table[["H", "mu", "gamma", "dphi_z"]]
    assert (table.dVvar_z.abs() < 2.0).all(), table[["H", "mu", "gamma", "dVvar_z"]]
    narrow = table[table.H == 1.28]
    assert (narrow.dphi.abs() < 0.001).all()


def test_docs_table_is_the_stored_comparison(stored):
    table = studies.engine_doc_table(stored["comparison"])
    assert table in (REPO / "docs" / "cross_engine.md").read_text(), (
        "regenerate it: .venv/bin/python benchmarks/readme_tables.py"
    )
