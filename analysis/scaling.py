"""Scaling of phi(Gamma) curves onto one another (paper Fig. 4).

Each curve (one scene, optionally one ramp direction) is scaled with its own extremes,
``phi' = (phi - min phi) / (max phi - min phi)`` (the paper's "phi' = (phi - phi_min)/phi_max" is
a typo: its curves run from 0 to 1), and ``Gamma' = Gamma / Gamma_min`` with Gamma_min the tap
intensity (sqrt(sigma g)) of the curve's phi minimum, located by ``locate_minimum``.
``scaled_ramp_curves`` goes from the steps table to the scaled curves of one ramp direction.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

from analysis.steps import ramp_curves

WINDOW = 5
"""Points around the lowest mean phi fitted by the parabola of ``locate_minimum``."""

Direction = Literal["down", "up", "all"]

_CURVE_IDS = ("run", "scene", "H", "N", "mu", "frictional", "direction")


def locate_minimum(gamma: ArrayLike, phi: ArrayLike, window: int = WINDOW) -> float:
    """Gamma of the minimum of phi(Gamma): vertex of a least-squares parabola through the
    ``window`` points (in Gamma order) centred on the lowest phi, shifted inward at the ends.

    Falls back to the Gamma of the lowest phi when fewer than 3 finite points exist, the parabola
    opens downward, or its vertex lies outside the fitted points' Gamma range.
    """
    g = np.asarray(gamma, dtype=float)
    p = np.asarray(phi, dtype=float)
    ok = np.isfinite(g) & np.isfinite(p)
    g, p = g[ok], p[ok]
    if g.size == 0:
        return math.nan
    order = np.argsort(g, kind="stable")
    g, p = g[order], p[order]
    i = int(np.argmin(p))
    fallback = float(g[i])
    w = min(window, g.size)
    if w < 3 or np.unique(g).size < 3:
        return fallback
    start = min(max(i - w // 2, 0), g.size - w)
    gw, pw = g[start : start + w], p[start : start + w]
    a, b, _ = np.polyfit(gw, pw, 2)
    if not a > 0:
        return fallback
    vertex = -b / (2.0 * a)
    return float(vertex) if gw[0] <= vertex <= gw[-1] else fallback


def scale_curves(curves: pd.DataFrame, window: int = WINDOW) -> pd.DataFrame:
    """Add gamma_min, gamma_scaled (Gamma'/1) and phi_scaled (phi'/1) to ``ramp_curves`` rows.

    A curve is one value of the identifying columns present among run, scene, H, N, mu,
    frictional, direction; Gamma is the nominal Gamma of each step.  A flat curve gets NaN phi'.
    """
    ids = [k for k in _CURVE_IDS if k in curves.columns]
    parts = []
    for _, c in curves.groupby(ids, sort=True, dropna=False):
        c = c.sort_values("gamma_nominal").copy()
        g_min = locate_minimum(c["gamma_nominal"], c["phi_mean"], window)
        lo, hi = c["phi_mean"].min(), c["phi_mean"].max()
        span = hi - lo
        c["gamma_min"] = g_min
        c["gamma_scaled"] = c["gamma_nominal"] / g_min
        c["phi_scaled"] = (c["phi_mean"] - lo) / span if span > 0 else np.nan
        parts.append(c)
    if not parts:
        return curves.assign(gamma_min=[], gamma_scaled=[], phi_scaled=[])
    return pd.concat(parts, ignore_index=True)


def scaled_ramp_curves(
    steps: pd.DataFrame, direction: Direction = "down", window: int = WINDOW
) -> pd.DataFrame:
    """``scale_curves`` of the ``ramp_curves`` of one ramp direction of the steps table.

    ``direction``: 'down' or 'up' (the mean phi(Gamma) of that direction over cycles and
    instances), or 'all' (both directions pooled into one curve per scene).
    """
    if direction == "all":
        curves = ramp_curves(steps, split_directions=False)
    elif direction in ("down", "up"):
        curves = ramp_curves(steps)
        curves = curves[curves["direction"] == direction]
    else:
        raise ValueError(f"direction={direction!r}: expected 'down', 'up' or 'all'")
    return scale_curves(curves, window)
