"""Large-N curves of the Bowles-Ashwin model along the stacked fraction theta, as tidy tables.

The model's large-N thermodynamics is parametrised by theta = M/N in (0, 1/2) (M stacked gaps):
packing fraction phi(theta), entropy S/(lambda N) (paper eq. 1), compactivity lambda*chi (eq. 2,
sigma^2) and volume variance sigma_V^2/N (eq. 3, sigma^4), all from ``analysis.bowles_ashwin``.
The entropy is maximal at THETA_SMAX, where chi diverges and changes sign, so a curve against phi
is two branches: 'dense' (0 < theta < THETA_SMAX, chi > 0) and 'loose' (THETA_SMAX < theta < 1/2,
chi < 0, inverted population); drawing them joined would draw a false line across the
divergence.  No I/O.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from analysis import bowles_ashwin as ba

CURVE_COLUMNS = ("branch", "theta", "phi", "S_per_disk", "lam_chi", "V_var_per_disk")


def theta_branches(n: int = 2000) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Sorted theta samples of the dense and the loose branch, each excluding THETA_SMAX.

    chi -> 0 only like 1/ln(theta) at the ends (theta -> 0 and 1/2), so each end is sampled
    geometrically down to 1e-100 for chi to reach its limit; THETA_SMAX is approached
    geometrically to 1e-7; ``n`` points are linear in between.
    """
    ends = np.geomspace(1e-100, 1e-2, n // 4)
    near_smax = np.geomspace(1e-7, 1e-2, n // 4)
    dense = np.unique(
        np.concatenate(
            [ends, np.linspace(1e-2, ba.THETA_SMAX - 1e-2, n), ba.THETA_SMAX - near_smax]
        )
    )
    loose = np.unique(
        np.concatenate(
            [
                ba.THETA_SMAX + near_smax,
                np.linspace(ba.THETA_SMAX + 1e-2, 0.5 - 1e-2, n),
                0.5 - ends,
            ]
        )
    )
    return dense, loose


def large_n_curves(H: float, n: int = 2000) -> pd.DataFrame:
    """phi, S/(lambda N), lambda*chi (sigma^2) and sigma_V^2/N (sigma^4) along both branches.

    Columns CURVE_COLUMNS; the 'dense' rows (theta increasing) come first, then the 'loose' ones.
    """
    parts = []
    for branch, theta in zip(("dense", "loose"), theta_branches(n), strict=True):
        parts.append(
            pd.DataFrame(
                {
                    "branch": branch,
                    "theta": theta,
                    "phi": ba.phi_of_theta(theta, H),
                    "S_per_disk": ba.entropy_per_disk(theta),
                    "lam_chi": ba.compactivity(theta, H),
                    "V_var_per_disk": ba.volume_variance_per_disk(theta, H),
                }
            )
        )
    return pd.concat(parts, ignore_index=True)


def landmarks(H: float) -> dict[str, float]:
    """The marked points of the large-N curves at width H (sigma).

    phi_min, phi_max, phi_smax, phi_sigma_max (``phi_limits``); S_smax, the entropy per disk at
    its maximum THETA_SMAX; V_var_smax, sigma_V^2/N there; V_var_max, the largest sigma_V^2/N
    (at ``theta_sigma_max``).
    """
    return {
        **ba.phi_limits(H),
        "S_smax": float(ba.entropy_per_disk(ba.THETA_SMAX)),
        "V_var_smax": float(ba.volume_variance_per_disk(ba.THETA_SMAX, H)),
        "V_var_max": float(ba.volume_variance_per_disk(ba.theta_sigma_max(H), H)),
    }


def large_n_fluctuation_curve(N: int, H: float, num: int = 600) -> pd.DataFrame:
    """Large-N sigma_V^2 = N sigma_V^2/N (sigma^4) against phi for an N-disk column (eq. 3).

    ``num`` theta values evenly spaced over [1e-4, 1/2 - 1e-4] (both branches in one: the variance
    is finite at THETA_SMAX).  Columns: theta, phi, V_var.
    """
    theta = np.linspace(1e-4, 0.5 - 1e-4, num)
    return pd.DataFrame(
        {
            "theta": theta,
            "phi": np.asarray(ba.phi_of_theta(theta, H)),
            "V_var": N * np.asarray(ba.volume_variance_per_disk(theta, H)),
        }
    )
