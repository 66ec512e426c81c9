"""Which taps, widths and Gamma values the figures show (analysis.selection)."""

from __future__ import annotations

import pandas as pd
import pytest
import synthetic as syn

from analysis import selection
from analysis.steps import STEADY_KEYS, STEP_KEYS


@pytest.fixture(scope="module")
def taps() -> pd.DataFrame:
    return syn.synthetic_taps(seed=2, taps_per_step=5, steady_taps=30)


def test_extreme_columns_are_the_lowest_and_highest_phi_of_each_width(taps: pd.DataFrame) -> None:
    chosen = selection.extreme_columns(taps)
    assert chosen["H"].tolist() == [1.48, 1.48, 1.846, 1.846]  # increasing H, low then high
    assert chosen["which"].tolist() == ["low", "high", "low", "high"]
    for H, rows in chosen.groupby("H"):
        at_h = taps[taps["H"] == H]
        assert rows.loc[rows["which"] == "low", "phi"].item() == at_h["phi"].min()
        assert rows.loc[rows["which"] == "high", "phi"].item() == at_h["phi"].max()
    assert set(taps.columns) <= set(chosen.columns)  # whole rows: Fig. 1 draws their disks


def test_a_width_whose_taps_are_one_column_gives_one_row(taps: pd.DataFrame) -> None:
    one = taps.iloc[[0]]
    chosen = selection.extreme_columns(one)
    assert len(chosen) == 1 and chosen["which"].item() == "low"


def test_nearest_width_takes_the_closest_and_the_smaller_on_a_tie() -> None:
    assert selection.nearest_width([1.28, 1.48, 1.846], 1.5) == 1.48
    assert selection.nearest_width([2.0, 1.0], 1.5) == 1.0
    assert selection.nearest_width([1.846, 1.846], 1.8460000001, tol=1e-6) == 1.846
    with pytest.raises(ValueError, match=r"^H=1.5: no width within 1e-06 \(have \[1.48, 1.846\]\)"):
        selection.nearest_width([1.846, 1.48], 1.5, tol=1e-6)
    with pytest.raises(ValueError, match="no widths"):
        selection.nearest_width([], 1.5)


def test_steady_taps_are_frictionless_minus_the_transient_of_every_chain(
    taps: pd.DataFrame,
) -> None:
    chosen = selection.frictionless_taps(taps, "steady", transient=10)
    assert not chosen["frictional"].any() and (chosen["protocol"] == "steady").all()
    chains = chosen.groupby(list(STEADY_KEYS))["tap"]
    assert chains.ngroups == len(syn.STEADY_GAMMAS) * 2  # one frictionless scene, two instances
    assert (chains.min() == 10).all() and (chains.size() == 30 - 10).all()


def test_ramp_taps_are_the_last_taps_averaged_of_every_step(taps: pd.DataFrame) -> None:
    chosen = selection.frictionless_taps(taps, "ramp", taps_averaged=3)
    assert not chosen["frictional"].any() and (chosen["protocol"] == "ramp").all()
    ramp = taps[(taps["protocol"] == "ramp") & ~taps["frictional"]]
    last = ramp.groupby(list(STEP_KEYS))["tap"].max()
    kept = chosen.groupby(list(STEP_KEYS))["tap"]
    assert (kept.size() == 3).all()
    assert (kept.min() == last - 2).all() and (kept.max() == last).all()


def test_unknown_protocol_is_named(taps: pd.DataFrame) -> None:
    with pytest.raises(ValueError, match=r"protocol='cycle': expected 'steady' or 'ramp'"):
        selection.frictionless_taps(taps, "cycle")  # type: ignore[arg-type]


def test_evenly_spread_keeps_both_ends_and_at_most_most() -> None:
    values = [float(v) for v in range(10)]
    assert selection.evenly_spread(values, 4) == [0.0, 3.0, 6.0, 9.0]
    assert selection.evenly_spread(values, 6) == [0.0, 2.0, 4.0, 5.0, 7.0, 9.0]
    assert selection.evenly_spread(values, 10) == values
    assert selection.evenly_spread(values, 99) == values
    with pytest.raises(ValueError, match="most=0"):
        selection.evenly_spread(values, 0)
