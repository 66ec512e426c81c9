"""lam_chi fitted to independent pours: the canonical law's own samples give back its lam_chi,
frictional and failed pours are left out, and the table sets the paper's numbers beside."""

from __future__ import annotations

import numpy as np
import pandas as pd

from analysis import bowles_ashwin as ba
from analysis.pour_canonical import PAPER_LAM_CHI, lam_chi_table, pour_fits


def pours(volumes, mu: float, failure: str = "", setting: str = "box2d") -> pd.DataFrame:
    n = len(volumes)
    return pd.DataFrame(
        {
            "study": "s",
            "setting": setting,
            "engine": "box2d",
            "H": 1.846,
            "N": 24,
            "mu": mu,
            "gamma": 3.0,
            "failure": [failure] * n,
            "V_rigid_mean": volumes,
        }
    )


def test_canonical_samples_give_back_their_lam_chi_within_three_standard_errors():
    v = ba.sample_volumes(24, 1.846, 0.45, 400, rng=7)
    runs = pd.concat(
        [
            pours(v, 1e-5),
            pours(np.full(50, 40.0), 0.5),  # frictional: not a model state, left out
            pours(np.full(5, 40.0), 1e-5, failure="never came to rest"),
        ],
        ignore_index=True,
    )
    fits = pour_fits(runs)
    assert len(fits) == 1
    fit = fits.iloc[0]
    assert fit.n == 400
    assert abs(fit.lam_chi - 0.45) < 3 * fit.lam_chi_err
    assert 0.005 < fit.lam_chi_err < 0.05
    # drawn from the law itself: the G-test has no reason to reject it
    assert fit.p > 0.001


def test_lam_chi_table_lists_the_paper_beside_each_source_by_gamma():
    rows = pd.DataFrame(
        {
            "source": ["x"],
            "gamma": [3.0],
            "n": [100],
            "lam_chi": [0.4],
            "lam_chi_err": [0.01],
            "p": [0.5],
        }
    )
    lines = lam_chi_table(rows).split("\n")
    assert len(lines) == 2 + len(PAPER_LAM_CHI) + 1
    body = [line.split(" | ")[0].strip("| ") for line in lines[2:]]
    assert body == ["1.9", "3", "5.1", "14.4"]
    assert "0.400 ± 0.010 (100, p = 0.5)" in lines[3]
    assert lines[2].endswith("| 0.52 |")
