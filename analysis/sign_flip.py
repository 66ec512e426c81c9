"""Is any one Gamma's paired difference non-zero? A sign-flip test of the largest |z| over Gamma.

The annealed ramp's claims pair a chain's steps (down minus up branch, first minus last cycle)
at every Gamma. A chain's steps are correlated from one Gamma to the next, so sixteen per-Gamma
z-scores are neither independent nor each a test at its nominal level. Under the null (no
difference at any Gamma) each unit's vector of differences (one per chain and cycle, or chain
and branch) is as likely as its negative; flipping the sign of whole vectors keeps their
correlation over Gamma, and the largest |z| over Gamma of the flipped data is the null
distribution of the observed one: an exact test when every flip is enumerated, with no
assumption on how the Gammas are correlated.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

MAX_ENUMERATED = 12
"""Up to this many units every one of the 2^n sign patterns is used; above, FLIPS random ones."""
FLIPS = 4096
"""Random sign patterns when the units are too many to enumerate (the observed one added)."""


@dataclass(frozen=True)
class SignFlip:
    """The observed largest |z| over Gamma, where it is, its p-value and the 95 % critical
    value of the null distribution, and the smallest p-value the units allow."""

    max_z: float
    at: int  # column of the largest |z|
    p_value: float
    critical: float
    smallest_p: float
    units: int


def _z(
    sums: NDArray[np.float64], sumsq: NDArray[np.float64], counts: NDArray[np.float64]
) -> NDArray[np.float64]:
    """|z| of each mean over the units present at each column (rows: sign patterns)."""
    mean = sums / counts
    var = (sumsq - counts * mean**2) / (counts - 1)
    # units that all give one difference leave only rounding in var: call it zero
    var = np.where(var <= 1e-12 * sumsq / counts, 0.0, var)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.abs(mean) / np.sqrt(np.maximum(var, 0.0) / counts)
    # a column every unit gives the same difference: no evidence either way when it is zero,
    # infinite when it is not (it can only be so when a sign pattern keeps it)
    z[np.isclose(mean, 0.0, rtol=0.0, atol=1e-15) & (var == 0.0)] = 0.0
    return np.where(counts > 1, z, 0.0)


def sign_flip_max_z(differences: NDArray[np.float64], seed: int = 0) -> SignFlip:
    """The test on ``differences`` (units x columns, NaN where a unit lacks a column)."""
    d = np.asarray(differences, dtype=float)
    units = d.shape[0]
    present = ~np.isnan(d)
    counts = present.sum(axis=0).astype(float)
    filled = np.where(present, d, 0.0)
    sumsq = (filled**2).sum(axis=0)
    if units <= MAX_ENUMERATED:
        signs = np.array(list(itertools.product((1.0, -1.0), repeat=units)))
    else:
        rng = np.random.default_rng(seed)
        drawn = rng.choice((1.0, -1.0), size=(FLIPS, units))
        signs = np.vstack([np.ones(units), drawn])
    null = _z(signs @ filled, sumsq, counts).max(axis=1)
    observed = _z(filled.sum(axis=0, keepdims=True), sumsq, counts)[0]
    at = int(np.argmax(observed))
    max_z = float(observed[at])
    # a pattern and its negative give the same |z|: at best two of the 2^n patterns reach it
    smallest = 2.0 / 2.0**units if units <= MAX_ENUMERATED else 1.0 / len(signs)
    return SignFlip(
        max_z=max_z,
        at=at,
        p_value=float(np.mean(null >= max_z * (1.0 - 1e-12))),
        critical=float(np.quantile(null, 0.95, method="higher")),
        smallest_p=smallest,
        units=units,
    )
