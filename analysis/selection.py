"""Which taps, widths and Gamma values a figure shows (tidy tables in, tidy tables out, no I/O).

* ``extreme_columns``: the loosest and the densest settled column of every channel width (Fig. 1).
* ``nearest_width``: the width present closest to the one asked for, optionally within a
  tolerance (Fig. 5 wants exactly the steady width; the flat-measure figure takes the nearest).
* ``frictionless_taps``: the settled frictionless taps the ensemble tests use, of the steady chains
  (transient dropped) or of the ramps (last ``taps_averaged`` taps of every Gamma step).
* ``evenly_spread``: at most ``most`` of a sorted sequence, evenly spaced in rank, both ends kept.

Units: H in sigma, phi dimensionless, Gamma in sqrt(sigma g).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal, TypeVar

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from analysis.steps import last_taps, steady_taps

T = TypeVar("T")

Protocol = Literal["steady", "ramp"]


def extreme_columns(taps: pd.DataFrame) -> pd.DataFrame:
    """Lowest- and highest-phi tap of every width H (in increasing H), with ``which``.

    ``which`` is 'low' or 'high'; a width whose lowest and highest phi are the same tap gives one
    row ('low').  Ties go to the first tap in table order.  All columns of ``taps`` are kept.
    """
    rows = []
    for _, at_h in taps.groupby("H", sort=True):
        lo, hi = at_h["phi"].idxmin(), at_h["phi"].idxmax()
        rows.append(at_h.loc[[lo]].assign(which="low"))
        if hi != lo:
            rows.append(at_h.loc[[hi]].assign(which="high"))
    return pd.concat(rows, ignore_index=True)


def nearest_width(widths: ArrayLike, H: float, tol: float | None = None) -> float:
    """The width among ``widths`` (sigma) closest to ``H``; the smaller one on a tie.

    With ``tol``, a width farther than ``tol`` from H is a ValueError naming H and the widths.
    """
    w = np.unique(np.asarray(widths, dtype=float))
    if w.size == 0:
        raise ValueError(f"H={H:g}: no widths to choose from")
    near = float(w[np.argmin(np.abs(w - H))])
    if tol is not None and abs(near - H) > tol:
        raise ValueError(f"H={H:g}: no width within {tol:g} (have {w.tolist()})")
    return near


def frictionless_taps(
    taps: pd.DataFrame,
    protocol: Protocol = "steady",
    transient: int | None = None,
    taps_averaged: int = 30,
) -> pd.DataFrame:
    """Frictionless settled taps of one protocol.

    'steady': ``analysis.steps.steady_taps`` (the first ``transient`` taps of every chain dropped;
    None: that function's default).  'ramp': ``analysis.steps.last_taps`` (the last
    ``taps_averaged`` taps of every Gamma step, the ones the paper averages).
    """
    if protocol == "steady":
        chosen = steady_taps(taps, transient)
    elif protocol == "ramp":
        chosen = last_taps(taps, taps_averaged)
    else:
        raise ValueError(f"protocol={protocol!r}: expected 'steady' or 'ramp'")
    return chosen[~chosen["frictional"].astype(bool)]


def evenly_spread(values: Sequence[T], most: int) -> list[T]:
    """All of ``values`` if there are at most ``most``, else ``most`` of them evenly spread in
    rank (nearest ranks of ``linspace(0, len - 1, most)``; the first and, for most >= 2, the last
    are kept)."""
    if most < 1:
        raise ValueError(f"most={most} must be >= 1")
    values = list(values)
    if len(values) <= most:
        return values
    pick = np.unique(np.rint(np.linspace(0, len(values) - 1, most)).astype(int))
    return [values[i] for i in pick]
