"""Canonical fits of steady frictionless taps (analysis.canonical_fits), on synthetic taps drawn
from the exact canonical law at a known compactivity (tests/synthetic.py)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import synthetic as syn

from analysis import bowles_ashwin as ba
from analysis import canonical_fits

STEADY = 300  # taps per steady chain; two instances are pooled


@pytest.fixture(scope="module")
def taps() -> pd.DataFrame:
    return syn.synthetic_taps(seed=5, taps_per_step=2, steady_taps=STEADY)


@pytest.fixture(scope="module")
def fits(taps: pd.DataFrame) -> pd.DataFrame:
    return canonical_fits.fit_table(taps, transient=0)


def test_fit_recovers_the_compactivity_the_taps_were_drawn_at(fits: pd.DataFrame) -> None:
    assert list(fits.columns) == list(canonical_fits.FIT_COLUMNS)
    assert sorted(fits["gamma"]) == sorted(syn.STEADY_GAMMAS)  # one frictionless steady scene
    assert (fits["n"] == 2 * STEADY).all()
    for _, fit in fits.iterrows():
        true = syn.lam_chi_of_gamma(fit["gamma"], frictional=False)
        assert abs(fit["lam_chi"] - true) < 4 * fit["lam_chi_err"], fit.to_dict()
        assert fit["lam_chi_err"] < 0.2 * true  # 600 taps pin lam_chi to better than 20 %
        assert fit["p"] > 1e-3  # the canonical law they were drawn from passes its G-test


def test_fit_drops_the_transient_of_every_chain(taps: pd.DataFrame) -> None:
    fits = canonical_fits.fit_table(taps, transient=100)
    assert (fits["n"] == 2 * (STEADY - 100)).all()


def test_fitted_pmf_is_normalised_and_matches_the_mean_volume(
    taps: pd.DataFrame, fits: pd.DataFrame
) -> None:
    pmfs = canonical_fits.fitted_pmfs(fits)
    steady = taps[(taps["protocol"] == "steady") & ~taps["frictional"]]
    for (scene, gamma), pmf in pmfs.groupby(["scene", "gamma"]):
        fit = fits[(fits["scene"] == scene) & (fits["gamma"] == gamma)].iloc[0]
        states = ba.allowed_states(int(fit["N"]), float(fit["H"]))
        np.testing.assert_array_equal(pmf["V"], states["V"])
        assert pmf["p"].sum() == pytest.approx(1.0, abs=1e-12)
        # the ML condition of an exponential family: E[V] under the fit = the sample mean of V
        v = steady.loc[steady["gamma_nominal"] == gamma, "V"]
        assert float(pmf["p"] @ pmf["V"]) == pytest.approx(v.mean(), rel=1e-9)


def test_fits_without_a_usable_compactivity_give_no_pmf(fits: pd.DataFrame) -> None:
    bad = fits.iloc[:2].assign(lam_chi=[0.0, math.nan])
    pmfs = canonical_fits.fitted_pmfs(bad)
    assert pmfs.empty and list(pmfs.columns) == [
        "scene",
        "gamma",
        "lam_chi",
        "lam_chi_err",
        "M",
        "V",
        "p",
    ]
    kept = canonical_fits.fitted_pmfs(pd.concat([bad, fits.iloc[[2]]]))
    assert set(kept["gamma"]) == {fits["gamma"].iloc[2]}


def test_steady_chain_table_counts_packings_and_the_densest_share(taps: pd.DataFrame) -> None:
    """Per (scene, Gamma): the taps pooled over instances, as many packings as distinct rigid
    volumes, the densest share the taps at the model's M = 0 volume, and the canonical fit on
    the frictionless rows only (the same numbers as fit_table)."""
    table = canonical_fits.steady_chain_table(taps, transient=0)
    steady = taps[taps["protocol"] == "steady"].assign(V_rigid=lambda t: t["V"])
    fits = canonical_fits.fit_table(taps, transient=0).set_index(["scene", "gamma"])
    for row in table.itertuples():
        grp = steady[(steady["scene"] == row.scene) & (steady["gamma_nominal"] == row.gamma)]
        assert row.taps == len(grp) == 2 * STEADY
        assert row.packings == grp["V_rigid"].round(3).nunique()
        assert row.phi_rigid_min <= row.phi_rigid_mean <= row.phi_rigid_max
        if grp["frictional"].iloc[0]:
            assert math.isnan(row.densest_share) and math.isnan(row.lam_chi)
            continue
        densest = ba.exact_volume(int(row.N), 0, float(row.H))
        assert row.densest_share == pytest.approx(np.mean(np.isclose(grp["V_rigid"], densest)))
        assert row.lam_chi == fits.loc[(row.scene, row.gamma), "lam_chi"]
    assert table["densest_share"].notna().any() and table["lam_chi"].isna().any()
