"""How many ramp instances a scene needs for a stated standard error of its phi(Gamma) points.

A deterministic, very inelastic tap keeps a chain near its packing, so a ramp step gives about
one independent sample of phi_rigid per instance, per branch and per cycle (docs/reproduction.md).
The spread of phi_rigid over independent pours at one Gamma is the spread of those samples, so a
point averaged over n instances x s samples each has s.e. sd / sqrt(n s), and n follows from a
target s.e. Measured at a few Gamma values, the largest spread sets the scene's count.

Units: phi dimensionless.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

TARGET_SE = {1.28: 0.001, 1.48: 0.003, 1.78: 0.003, 1.846: 0.003}
"""The reproduction's target s.e. of a phi(Gamma) point per studied width (issue 19: 0.003,
0.001 at H = 1.28, where the model's whole phi range is 0.02)."""


def target_se(h: float) -> float:
    """The target s.e. of a phi(Gamma) point at width h: the studied width's, else 0.003."""
    return TARGET_SE.get(round(float(h), 3), 0.003)


def instances_needed(sd: float, target_se: float, samples_per_instance: int) -> int:
    """Smallest n with sd / sqrt(n * samples_per_instance) <= target_se (at least one)."""
    if not target_se > 0 or samples_per_instance < 1:
        raise ValueError("target_se must be > 0 and samples_per_instance >= 1")
    if not np.isfinite(sd):
        raise ValueError(f"spread {sd!r} is not finite")
    return max(1, math.ceil((sd / target_se) ** 2 / samples_per_instance - 1e-9))


def instances_for_se(instances: int, se: float, target_se: float) -> int:
    """The instances that bring a point measured at s.e. ``se`` from ``instances`` to the target
    (s.e. falls as one over the square root of the instances; at least one)."""
    if not target_se > 0 or instances < 1 or not np.isfinite(se):
        raise ValueError(f"need target_se > 0, instances >= 1, a finite se (got {se!r})")
    return max(1, math.ceil(instances * (se / target_se) ** 2 - 1e-9))


def pour_spreads(cells: pd.DataFrame) -> pd.DataFrame:
    """Per (setting, H, mu, Gamma) of a pour_cells table (one kept tap per pour): the standard
    deviation of phi_rigid over pours, from its s.e. (sd = se sqrt(pours))."""
    out = cells[["setting", "H", "mu", "N", "gamma", "pours", "phi_rigid_mean", "phi_rigid_se"]]
    return out.assign(phi_rigid_sd=out.phi_rigid_se * np.sqrt(out.pours))


def scene_instances(
    spreads: pd.DataFrame, target_se: dict[float, float], samples_per_instance: int
) -> pd.DataFrame:
    """Per (setting, H, mu): the largest spread over the measured Gamma values and the instances
    it needs for the width's target s.e. (target_se maps H to it)."""
    rows = []
    for (setting, h, mu), g in spreads.groupby(["setting", "H", "mu"], sort=True):
        worst = g.loc[g.phi_rigid_sd.idxmax()]
        se = target_se[float(h)]
        rows.append(
            {
                "setting": setting,
                "H": h,
                "mu": mu,
                "N": int(worst.N),
                "worst_gamma": worst.gamma,
                "phi_rigid_sd": worst.phi_rigid_sd,
                "target_se": se,
                "samples_per_instance": samples_per_instance,
                "instances": instances_needed(worst.phi_rigid_sd, se, samples_per_instance),
            }
        )
    return pd.DataFrame(rows)
