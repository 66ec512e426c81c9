"""Histograms of settled column volumes on the model's volume lattice (Fig. 5; no I/O).

The allowed volumes of an N-disk column are evenly spaced, V_M = V_0 + M (V_1 - V_0) (sigma^2;
``analysis.bowles_ashwin.allowed_states``).  ``lattice_edges`` puts ``bins_per_state`` bins in
each lattice spacing, centred so every allowed volume is the centre of a bin: a frictionless
column (always on the lattice) falls in the bin of its state, and the fraction of taps in that bin
is the frequency of its M, comparable bar by bar with the canonical probabilities.  Frictional
columns (off the lattice) spread over the bins between.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

BINS_PER_STATE = 4


def lattice_edges(
    lattice: ArrayLike, volumes: ArrayLike, bins_per_state: int = BINS_PER_STATE
) -> NDArray[np.float64]:
    """Bin edges (sigma^2) covering the allowed volumes ``lattice`` and the observed ``volumes``.

    Bins are (V_1 - V_0)/bins_per_state wide (1/bins_per_state sigma^2 for a single state) with an
    allowed volume at the centre of every bins_per_state-th bin; the range reaches at least half a
    lattice spacing beyond the lowest and the highest of both.
    """
    if bins_per_state < 1:
        raise ValueError(f"bins_per_state={bins_per_state} must be >= 1")
    v_states = np.asarray(lattice, dtype=float)
    v = np.asarray(volumes, dtype=float)
    spacing = float(v_states[1] - v_states[0]) if len(v_states) > 1 else 1.0
    width = spacing / bins_per_state
    lo = min(v_states[0], v.min()) - spacing / 2
    hi = max(v_states[-1], v.max()) + spacing / 2
    # half a bin below a lattice point, so lattice points sit at bin centres
    k_lo = math.floor((lo - v_states[0]) / width) - 0.5
    return v_states[0] + width * np.arange(k_lo, (hi - v_states[0]) / width + 1.0)


def grouped_histograms(
    frame: pd.DataFrame, edges: ArrayLike, keys: Sequence[str], volume: str = "V"
) -> pd.DataFrame:
    """Fraction of rows per volume bin of every group of ``keys`` (sorted by group and bin).

    Columns: the keys, bin (0-based), V_lo and V_hi (the bin's edges, sigma^2), count, fraction
    (count / rows of the group, so a group's fractions sum to 1 when every ``volume`` lies
    within the edges).
    """
    e = np.asarray(edges, dtype=float)
    keys = list(keys)
    parts = []
    for key, grp in frame.groupby(keys, sort=True):
        v = grp[volume].to_numpy(float)
        counts, _ = np.histogram(v, bins=e)
        part = pd.DataFrame(
            {
                "bin": np.arange(len(counts), dtype=np.int64),
                "V_lo": e[:-1],
                "V_hi": e[1:],
                "count": counts.astype(np.int64),
                "fraction": counts / v.size,
            }
        )
        for name, value in reversed(list(zip(keys, key, strict=True))):
            part.insert(0, name, value)
        parts.append(part)
    if not parts:
        return pd.DataFrame(columns=[*keys, "bin", "V_lo", "V_hi", "count", "fraction"])
    return pd.concat(parts, ignore_index=True)


def histogram_table(taps: pd.DataFrame, edges: ArrayLike) -> pd.DataFrame:
    """Fraction of taps per volume bin, per (gamma_nominal, frictional), instances pooled.

    Columns: gamma_nominal, frictional, bin (0-based), V_lo and V_hi (the bin's edges, sigma^2),
    count, fraction (count / taps of the group, so a group's fractions sum to 1 when every volume
    lies within the edges).  One row per bin of every group present, sorted by group and bin.
    """
    frame = taps.assign(frictional=taps["frictional"].astype(bool))
    return grouped_histograms(frame, edges, ["gamma_nominal", "frictional"])
