"""Statistics over independent pours: one record per pour, pooled without the taps.

A study's unit is the pour: a fresh column (seed p) tapped k times at one setting. Deterministic,
very inelastic taps lock a pour into one packing (or a short cycle), so successive taps of a pour
are correlated and only the spread between pours gives honest error bars. A pour's record keeps,
for its kept taps (the first `transient` dropped), the count n, mean and sum of squared
deviations M2 of phi, phi_rigid, V and V_rigid; pooled moments of many pours follow exactly from
these (Chan et al.'s parallel update), so a summary never needs the per-tap tables again. It also
keeps every kept tap's V_rigid (TAP_VOLUMES), for the summaries that need the taps' distribution
itself (a histogram, a canonical fit): records made before that column existed lack it, and
``tap_volumes`` then gives a pour's volumes only when it kept one tap (its mean).

Units: sigma = 1 (V in sigma^2), phi dimensionless, time in sqrt(sigma / g).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

MOMENTS = ("phi", "phi_rigid", "V", "V_rigid")  # per-tap columns whose moments a record keeps
PACKING_DECIMALS = 3  # V_rigid rounded to 1e-3 sigma^2 names a packing
TAP_VOLUMES = "V_rigid_taps"  # the kept taps' V_rigid in order, space-separated


def lag1(values: Sequence[float]) -> float:
    """Lag-1 autocorrelation of a chain; NaN for fewer than 3 values, or when the chain without
    its first or its last value is constant (a chain locked into one packing after one tap)."""
    v = np.asarray(values, dtype=float)
    if len(v) < 3 or v[:-1].std() == 0 or v[1:].std() == 0:
        return math.nan
    return float(np.corrcoef(v[:-1], v[1:])[0, 1])


def sem(values: Sequence[float] | pd.Series) -> float:
    """Standard error of the mean, std (ddof 1) / sqrt(n); inf for fewer than two values."""
    v = np.asarray(values, dtype=float)
    return float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else math.inf


def means_with_se(group: pd.DataFrame, columns: Sequence[str]) -> dict[str, float]:
    """Per column its mean over the rows (pours) and that mean's standard error (`sem`), as
    `<column>` and `<column>_se` (NaN for one row)."""
    out: dict[str, float] = {}
    for col in columns:
        out[col] = float(group[col].mean())
        out[f"{col}_se"] = sem(group[col]) if len(group) > 1 else math.nan
    return out


def packings(v_rigid: Sequence[float]) -> str:
    """The distinct packings of a chain: its V_rigid values rounded to 1e-3, space-separated."""
    rounded = sorted(set(np.round(np.asarray(v_rigid, dtype=float), PACKING_DECIMALS).tolist()))
    return " ".join(f"{v:.{PACKING_DECIMALS}f}" for v in rounded)


def format_volumes(values: Sequence[float]) -> str:
    """Volumes as text, space-separated, each the shortest decimal that reads back bit for bit
    (repr): a frictionless V_rigid lies on the model's lattice to ~1e-14 sigma^2, and a fixed
    number of decimals would move it off by the rounding."""
    return " ".join(repr(float(v)) for v in values)


def tap_volumes(pour: Mapping[str, Any]) -> NDArray[np.float64] | None:
    """The kept taps' V_rigid of one pour record (sigma^2), in tap order.

    From its TAP_VOLUMES text; a record made before that column existed (missing or empty)
    gives its V_rigid_mean when it kept one tap (one tap is exactly its mean), else None (the
    taps are not recoverable from the moments). A text whose count differs from `kept` is a
    ValueError naming the column."""
    text = pour.get(TAP_VOLUMES)
    kept = pour.get("kept")
    if isinstance(text, str) and text.strip():
        values = np.array([float(v) for v in text.split()])
        if kept is not None and not pd.isna(kept) and len(values) != int(kept):
            raise ValueError(f"{TAP_VOLUMES}: {len(values)} volumes for kept = {int(kept)} taps")
        return values
    if kept is not None and not pd.isna(kept) and int(kept) == 1:
        mean = pour.get("V_rigid_mean")
        if mean is not None and not pd.isna(mean):
            return np.array([float(mean)])
    return None


def pour_record(taps: pd.DataFrame, transient: int) -> dict[str, Any]:
    """Record of one pour from its per-tap table (the runner's taps.parquet rows).

    Moments, overlaps, packings and autocorrelations are over the kept taps; cpu_per_tap and
    steps_per_tap over every tap (the transient costs too), *_kept over the kept ones.
    """
    if not 0 <= transient < len(taps):
        raise ValueError(f"transient = {transient} must leave at least one of {len(taps)} taps")
    kept = taps.iloc[transient:]
    rec: dict[str, Any] = {"kept": len(kept)}
    for col in MOMENTS:
        v = kept[col].to_numpy(dtype=float)
        rec[f"{col}_mean"] = float(v.mean())
        rec[f"{col}_m2"] = float(((v - v.mean()) ** 2).sum())
    overlaps = np.maximum(kept.pair_overlap.to_numpy(float), kept.wall_overlap.to_numpy(float))
    last = taps.iloc[-1]
    cpu_kept = kept.cpu_seconds.to_numpy(dtype=float)
    rec |= {
        "phi_autocorr1": lag1(kept.phi),
        "phi_rigid_autocorr1": lag1(kept.phi_rigid),
        "overlap_bias": float((kept.phi - kept.phi_rigid).mean()),
        "max_settled_overlap": float(overlaps.max()),
        "packings": packings(kept.V_rigid),
        TAP_VOLUMES: format_volumes(kept.V_rigid),
        "n_distinct": int(kept.V_rigid.round(PACKING_DECIMALS).nunique()),
        "phi_last": float(last.phi),
        "phi_rigid_last": float(last.phi_rigid),
        "gap_code_last": str(last.gap_code),
        "cpu_per_tap": float(taps.cpu_seconds.mean()),
        "steps_per_tap": float(taps.steps.mean()),
        "cpu_per_tap_kept": float(cpu_kept.mean()),
        "cpu_kept_min": float(cpu_kept.min()),
        "cpu_kept_max": float(cpu_kept.max()),
        "steps_per_tap_kept": float(kept.steps.mean()),
        "settle_time_kept": float(kept.settle_time.mean()),
        "sleeps": int(taps.sleeps.sum()),
    }
    return rec


def pooled(counts: Sequence[int], means: Sequence[float], m2s: Sequence[float]) -> tuple:
    """(n, mean, M2) of the union of groups of n_i values with means m_i and M2_i (exact)."""
    n = np.asarray(counts, dtype=float)
    m = np.asarray(means, dtype=float)
    total = n.sum()
    if total == 0:
        return 0, math.nan, math.nan
    mean = float((n * m).sum() / total)
    m2 = float(np.asarray(m2s, dtype=float).sum() + (n * (m - mean) ** 2).sum())
    return int(total), mean, m2


def pooled_mean(pours: pd.DataFrame, column: str) -> float:
    """Mean of `column` over every kept tap of the pours (each pour weighted by its taps)."""
    return pooled(pours.kept, pours[f"{column}_mean"], pours[f"{column}_m2"])[1]


def pooled_var(pours: pd.DataFrame, column: str) -> float:
    """Variance (ddof 1) of `column` over every kept tap of the pours."""
    n, _, m2 = pooled(pours.kept, pours[f"{column}_mean"], pours[f"{column}_m2"])
    return m2 / (n - 1) if n > 1 else math.nan


def within_share(pours: pd.DataFrame, column: str) -> float:
    """Share of the total (ddof 0) variance of `column` that lies within pours: 1 for chains
    that explore the ensemble by themselves, 0 for chains locked into their pour's packing."""
    n, _, m2 = pooled(pours.kept, pours[f"{column}_mean"], pours[f"{column}_m2"])
    total = m2 / n
    within = float((pours[f"{column}_m2"] / pours.kept).mean())
    return within / total if total > 0 else math.nan


def jackknife_se(pours: pd.DataFrame, stat: Callable[[pd.DataFrame], float]) -> float:
    """Standard error of stat(pours) by leaving out one pour at a time; NaN below two pours."""
    if len(pours) < 2:
        return math.nan
    return jackknife_spread([stat(pours.drop(index=i)) for i in pours.index])


def jackknife_spread(leave_one_out: Sequence[float]) -> float:
    """Jackknife standard error from the k leave-one-out values of a statistic,
    sqrt((k - 1) / k sum (theta_i - mean theta)^2); NaN below two values."""
    loo = np.asarray(leave_one_out, dtype=float)
    k = len(loo)
    if k < 2:
        return math.nan
    return float(math.sqrt((k - 1) / k * ((loo - loo.mean()) ** 2).sum()))


def distinct_packings(pours: pd.DataFrame) -> int:
    """Distinct packings over all kept taps of the pours (union of their packings)."""
    return len({v for text in pours.packings for v in str(text).split()})
