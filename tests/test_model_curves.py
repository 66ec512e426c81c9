"""Large-N curves of the Bowles-Ashwin model along theta (analysis.model_curves)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from analysis import bowles_ashwin as ba
from analysis import model_curves as mc

WIDTHS = (1.28, 1.48, 1.78, 1.846)


@pytest.mark.parametrize("H", WIDTHS)
def test_branches_run_from_the_densest_to_the_loosest_packing(H: float) -> None:
    curves = mc.large_n_curves(H, n=400)
    marks = mc.landmarks(H)
    dense, loose = (curves[curves["branch"] == b] for b in ("dense", "loose"))
    assert dense["theta"].max() < ba.THETA_SMAX < loose["theta"].min()
    assert dense["phi"].iloc[0] == pytest.approx(marks["phi_max"], abs=1e-12)  # theta -> 0
    assert loose["phi"].iloc[-1] == pytest.approx(marks["phi_min"], abs=1e-12)  # theta -> 1/2
    # more stacked gaps, looser packing (equal only where theta is below float resolution of phi)
    assert (np.diff(curves["phi"]) <= 0).all()
    # chi > 0 on the dense side of the entropy maximum, < 0 (inverted population) beyond it; the
    # last loose sample is theta = 1/2 in float, where chi is -0
    assert (dense["lam_chi"] > 0).all() and (loose["lam_chi"].iloc[:-1] < 0).all()
    assert curves["S_per_disk"].max() <= marks["S_smax"] + 1e-12
    assert curves["V_var_per_disk"].max() <= marks["V_var_max"] * (1 + 1e-12)


def test_entropy_maximum_is_the_log_of_the_golden_ratio() -> None:
    # Omega(N, M) = C(N - 2 - M, M) summed over M grows like the Fibonacci numbers
    assert mc.landmarks(1.846)["S_smax"] == pytest.approx(math.log((1 + math.sqrt(5)) / 2), 1e-12)


def test_compactivity_reaches_zero_at_both_ends() -> None:
    curves = mc.large_n_curves(1.846)  # the geometric end samples exist for this
    ends = curves.iloc[[0, -1]]["lam_chi"].abs()
    assert (ends < 0.01).all()


@pytest.mark.parametrize("H", WIDTHS)
def test_large_n_fluctuations_are_n_times_the_per_disk_variance(H: float) -> None:
    N = 24
    curve = mc.large_n_fluctuation_curve(N, H, num=2001)
    np.testing.assert_allclose(
        curve["V_var"], N * np.asarray(ba.volume_variance_per_disk(curve["theta"], H)), rtol=1e-14
    )
    marks = mc.landmarks(H)
    peak = curve.loc[curve["V_var"].idxmax()]
    step = float(np.abs(np.diff(curve["phi"])).max())
    assert abs(peak["phi"] - marks["phi_sigma_max"]) <= step
    assert peak["V_var"] == pytest.approx(N * marks["V_var_max"], rel=1e-4)
