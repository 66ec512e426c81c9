"""From the steps table to the scaled phi(Gamma) curves of Fig. 4 (analysis.scaling)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import synthetic as syn

from analysis import scaling
from analysis import steps as step_stats


@pytest.fixture(scope="module")
def steps() -> pd.DataFrame:
    taps = syn.synthetic_taps(seed=6, taps_per_step=30, steady_widths=())
    return step_stats.aggregate_steps(taps, taps_averaged=30)


@pytest.mark.parametrize("direction", ["down", "up"])
def test_each_ramp_curve_is_scaled_onto_unit_range(steps: pd.DataFrame, direction: str) -> None:
    table = scaling.scaled_ramp_curves(steps, direction)  # type: ignore[arg-type]
    assert set(table["direction"]) == {direction}
    assert table.groupby("scene").ngroups == 4  # two widths x two frictions
    for _, c in table.groupby("scene"):
        assert c["phi_scaled"].min() == pytest.approx(0.0, abs=1e-12)
        assert c["phi_scaled"].max() == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(c["gamma_scaled"] * c["gamma_min"], c["gamma_nominal"])
        # the synthetic compactivity peaks at Gamma = 5: the loosest packing is there
        assert 3.0 <= c["gamma_min"].iloc[0] <= 8.0


def test_all_pools_both_ramps_into_one_curve_per_scene(steps: pd.DataFrame) -> None:
    table = scaling.scaled_ramp_curves(steps, "all")
    assert "direction" not in table.columns
    assert (table.groupby(["scene", "gamma_nominal"]).size() == 1).all()
    # each point averages both directions of both cycles and instances
    assert (table["count"] == 2 * 2 * 2).all()


def test_unknown_direction_is_named(steps: pd.DataFrame) -> None:
    with pytest.raises(ValueError, match=r"direction='sideways': expected 'down', 'up' or 'all'"):
        scaling.scaled_ramp_curves(steps, "sideways")  # type: ignore[arg-type]
