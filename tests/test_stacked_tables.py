"""Per-Gamma tables behind the flat-measure figure's panels (b) and (c) (analysis.ensemble_tests).

Synthetic frictionless taps are uniform over the stable arrangements of their M (tests/synthetic),
so their stacked-gap profile must follow the flat measure's prediction."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import synthetic as syn

from analysis import ensemble_tests as et


@pytest.fixture(scope="module")
def steady() -> pd.DataFrame:
    taps = syn.synthetic_taps(seed=7, widths=(1.846,), taps_per_step=1, steady_taps=400)
    return taps[(taps["protocol"] == "steady") & ~taps["frictional"]]


def test_n_stacked_fractions_are_the_pooled_distribution_per_gamma(steady: pd.DataFrame) -> None:
    table = et.n_stacked_fractions(steady)
    assert sorted(table["gamma_nominal"].unique()) == sorted(syn.STEADY_GAMMAS)
    for g, rows in table.groupby("gamma_nominal"):
        counts = steady.loc[steady["gamma_nominal"] == g, "n_stacked"].value_counts().sort_index()
        np.testing.assert_array_equal(rows["n_stacked"], counts.index)
        np.testing.assert_array_equal(rows["count"], counts.to_numpy())
        assert rows["fraction"].sum() == pytest.approx(1.0, abs=1e-12)


def test_stacked_profiles_follow_the_flat_measure(steady: pd.DataFrame) -> None:
    table = et.stacked_profiles(steady)
    N = int(steady["N"].iloc[0])
    for g, prof in table.groupby("gamma_nominal"):
        codes = steady.loc[steady["gamma_nominal"] == g, "gap_code"].tolist()
        one = et.stacked_profile(codes)
        np.testing.assert_array_equal(prof["position"], one["position"])
        np.testing.assert_array_equal(prof["observed"], one["observed"])
        assert len(prof) == N - 1
        # each indicator's mean over n taps: within 5 binomial standard errors of the prediction
        n = len(codes)
        e = prof["expected"].to_numpy()
        se = np.sqrt(np.maximum(e * (1 - e), 1e-12) / n)
        assert (np.abs(prof["observed"].to_numpy() - e) <= 5 * se + 1e-12).all()
        assert prof["expected"].iloc[[0, -1]].max() == 0.0  # the model never stacks the end gaps


def test_a_gamma_without_on_model_taps_has_no_profile(steady: pd.DataFrame) -> None:
    off = steady.assign(on_model=steady["gamma_nominal"] != syn.STEADY_GAMMAS[0])
    table = et.stacked_profiles(off)
    assert syn.STEADY_GAMMAS[0] not in set(table["gamma_nominal"])
    assert set(table["gamma_nominal"]) == set(syn.STEADY_GAMMAS[1:])
