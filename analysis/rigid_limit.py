"""The rigid (E -> infinity) limit of a mean over pours, and its error bars by a paired bootstrap.

Soft contacts bias which packings a tap makes; the overlaps themselves are removed geometrically
(phi_rigid), so what is left falls off with the contact's overlap scale, delta ~ E^(-2/5) for
Hertz contacts. The limit is the intercept of a weighted straight line in x = E^(-2/5) through
the stiffest few settings only: a soft setting at a hard tap selects other packings altogether
and sits outside the asymptotic form (issue 6).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

HERTZ_EXPONENT = -0.4  # overlap at a given impact speed scales as E^(-2/5)
FIT_POINTS = 3  # stiffest settings the fit goes through by default


def rigid_limit(
    means: np.ndarray, sems: np.ndarray, youngs: np.ndarray, points: int | None = FIT_POINTS
) -> float:
    """Intercept at E^(-2/5) = 0 of the weighted linear fit over the `points` stiffest settings
    (all of them if None); one setting alone is its own limit."""
    order = np.argsort(youngs)
    keep = order if points is None else order[-points:]
    means, sems, youngs = means[keep], sems[keep], youngs[keep]
    if len(keep) < 2:
        return float(means[0])
    x = youngs**HERTZ_EXPONENT
    return float(np.polyfit(x, means, 1, w=1.0 / np.maximum(sems, 1e-6))[1])


def paired_bootstrap_means(
    values: Mapping[str, pd.Series], rng: np.random.Generator, n_boot: int
) -> dict[str, np.ndarray]:
    """Bootstrap replicates of every setting's mean, drawing pours (the Series' index) with
    replacement from the union of pours: a drawn pour counts at every setting that ran it, so
    the replicates keep the correlation between settings that the shared pours give."""
    pours = np.array(sorted(set().union(*(v.index for v in values.values()))))
    ran = {s: np.isin(pours, v.index) for s, v in values.items()}
    filled = {s: v.reindex(pours).fillna(0.0).to_numpy(dtype=float) for s, v in values.items()}
    out = {s: np.empty(n_boot) for s in values}
    for b in range(n_boot):
        weight = np.bincount(rng.integers(0, len(pours), len(pours)), minlength=len(pours))
        for s in values:
            w = weight * ran[s]
            out[s][b] = (w * filled[s]).sum() / max(w.sum(), 1)
    return out


def stiffness_sweep(meta: pd.DataFrame, base: Mapping[str, float]) -> list[str]:
    """The settings (meta's index) of the stiffness sweep the rigid limit is fitted over: those
    whose every other preset knob (the columns of meta that `base` also names, Young's modulus
    aside; a column no setting recorded is skipped) has the base preset's value."""
    keep = np.ones(len(meta), dtype=bool)
    for key, value in base.items():
        if key != "youngs_modulus" and key in meta and meta[key].notna().any():
            keep &= np.isclose(meta[key].to_numpy(dtype=float), float(value), rtol=1e-9, atol=0)
    return [s for s, k in zip(meta.index, keep, strict=True) if k]
