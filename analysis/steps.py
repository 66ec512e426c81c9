"""Per-Gamma-step statistics of tapping chains (tidy tables in, tidy tables out, no I/O).

Units: phi dimensionless, V in sigma^2 (2D area), sigma_V^2 in sigma^4, Gamma in sqrt(sigma g).

* ``aggregate_steps``: ramp taps -> one row per Gamma step of a chain (the paper averages the last
  30 of the 130 taps of each step).
* ``steady_summary``: steady taps -> one row per steady chain (scene, Gamma, instance).
* ``ramp_curves``: step rows -> mean phi(Gamma) per scene and direction over cycles and instances
  (Fig. 3, 4).
* ``pool_cycles`` / ``fluctuations``: step rows -> sigma_V^2 per instance pooled over cycles, then
  mean and spread over instances (Fig. 6); ``pooled_fluctuations`` pools every instance too.
* ``pooled_moments``: the one exact pooling of step rows' (n, mean, variance) behind them and the
  claims' bootstrap (analysis.paper_claims).

Per group: ``n`` taps, ``gamma`` (mean applied Gamma), ``phi_mean``, ``phi_sem`` (std ddof=1 /
sqrt(n); taps are treated as independent, see ``phi_autocorr1``), ``V_mean``, ``V_var`` (ddof=1),
``n_distinct`` (distinct packings: distinct gap codes for frictionless on-model taps, distinct V
rounded to 1e-3 sigma^2 otherwise) and ``phi_autocorr1``, the lag-1 autocorrelation
``sum (phi_t - m)(phi_{t+1} - m) / sum (phi_t - m)^2`` in tap order (NaN with fewer than 3 taps or
constant phi).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numpy as np
import pandas as pd

T = TypeVar("T", pd.Series, np.ndarray)

STEP_KEYS: tuple[str, ...] = (
    "run",
    "scene",
    "H",
    "N",
    "mu",
    "frictional",
    "instance",
    "cycle",
    "step",
    "direction",
    "gamma_nominal",
)
STEADY_KEYS: tuple[str, ...] = (
    "run",
    "scene",
    "H",
    "N",
    "mu",
    "frictional",
    "gamma_nominal",
    "instance",
)
CURVE_KEYS: tuple[str, ...] = (
    "run",
    "scene",
    "H",
    "N",
    "mu",
    "frictional",
    "direction",
    "gamma_nominal",
)
DEFAULT_TRANSIENT = 50
"""Steady taps discarded per chain when the caller does not know the config's transient (the
schema default), capped at half the chain."""

_NEEDED = ("tap", "phi", "V", "gamma", "gap_code", "on_model")
SUMMARY_COLUMNS = (
    "n",
    "gamma",
    "phi_mean",
    "phi_sem",
    "V_mean",
    "V_var",
    "n_distinct",
    "phi_autocorr1",
)


def _packing_key(taps: pd.DataFrame) -> pd.Series:
    # what makes two settled columns "the same packing": the gap sequence when it is on the model
    # (frictionless), else the volume to 1e-3 sigma^2
    by_code = (~taps["frictional"].astype(bool)) & taps["on_model"].astype(bool)
    rounded = np.rint(taps["V"].to_numpy(float) * 1e3).astype(np.int64).astype(str)
    return pd.Series(
        np.where(by_code, "g" + taps["gap_code"].astype(str), "v" + pd.Series(rounded).values),
        index=taps.index,
    )


def _summarise(taps: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    # taps sorted by keys then tap; one output row per group
    df = taps[list(dict.fromkeys([*keys, *_NEEDED, "frictional"]))]
    df = df.assign(_packing=_packing_key(df))
    g = df.groupby(keys, sort=True, dropna=False, observed=True)
    out = g.agg(
        n=("phi", "size"),
        gamma=("gamma", "mean"),
        phi_mean=("phi", "mean"),
        phi_std=("phi", "std"),
        V_mean=("V", "mean"),
        V_var=("V", "var"),
        n_distinct=("_packing", "nunique"),
    )
    dev = df["phi"] - g["phi"].transform("mean")
    nxt = dev.groupby([df[k] for k in keys], sort=False, dropna=False).shift(-1)
    gk = [df[k] for k in keys]
    num = (dev * nxt).groupby(gk, sort=True, dropna=False).sum(min_count=1)
    den = (dev**2).groupby(gk, sort=True, dropna=False).sum()
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (num / den).to_numpy(float)
    out["phi_autocorr1"] = np.where((out["n"].to_numpy() >= 3) & (den.to_numpy() > 0), r, np.nan)
    out["phi_sem"] = out["phi_std"] / np.sqrt(out["n"])
    out = out.drop(columns="phi_std").reset_index()
    out["n"] = out["n"].astype(np.int64)
    out["n_distinct"] = out["n_distinct"].astype(np.int64)
    for col in ("gamma", "phi_mean", "phi_sem", "V_mean", "V_var", "phi_autocorr1"):
        out[col] = out[col].astype(np.float64)
    return out[[*keys, *SUMMARY_COLUMNS]].sort_values(keys, kind="stable").reset_index(drop=True)


def last_taps(taps: pd.DataFrame, taps_averaged: int) -> pd.DataFrame:
    """The last ``taps_averaged`` taps (by tap) of every Gamma step of the ramp rows, sorted."""
    if taps_averaged < 1:
        raise ValueError(f"taps_averaged={taps_averaged} must be >= 1")
    keys = list(STEP_KEYS)
    ramp = taps.loc[taps["protocol"] == "ramp"].sort_values([*keys, "tap"], kind="stable")
    rank = ramp.groupby(keys, sort=False, dropna=False, observed=True).cumcount(ascending=False)
    return ramp.loc[rank < taps_averaged]


def aggregate_steps(taps: pd.DataFrame, taps_averaged: int) -> pd.DataFrame:
    """One row per ramp Gamma step: STEP_KEYS + n, gamma, phi_mean, phi_sem, V_mean, V_var,
    n_distinct, phi_autocorr1 over the step's last ``taps_averaged`` taps; sorted by STEP_KEYS."""
    return _summarise(last_taps(taps, taps_averaged), list(STEP_KEYS))


def steady_taps(taps: pd.DataFrame, transient: int | None = None) -> pd.DataFrame:
    """Steady rows minus the first ``transient`` taps (by tap) of each chain, sorted.

    ``transient=None``: the config is unknown; discard ``min(DEFAULT_TRANSIENT, len // 2)`` per
    chain (a chain is STEADY_KEYS).
    """
    keys = list(STEADY_KEYS)
    steady = taps.loc[taps["protocol"] == "steady"].sort_values([*keys, "tap"], kind="stable")
    g = steady.groupby(keys, sort=False, dropna=False, observed=True)
    rank = g.cumcount()
    if transient is None:
        drop = np.minimum(DEFAULT_TRANSIENT, g["tap"].transform("size") // 2)
    else:
        if transient < 0:
            raise ValueError(f"transient={transient} must be >= 0")
        drop = transient
    return steady.loc[rank >= drop]


def steady_summary(taps: pd.DataFrame, transient: int | None = 0) -> pd.DataFrame:
    """One row per steady chain (STEADY_KEYS) with the columns of ``aggregate_steps``.

    The first ``transient`` taps of each chain are dropped first (None: see ``steady_taps``).
    """
    return _summarise(steady_taps(taps, transient), list(STEADY_KEYS))


def _present(keys: tuple[str, ...], table: pd.DataFrame, drop: tuple[str, ...] = ()) -> list[str]:
    return [k for k in keys if k in table.columns and k not in drop]


def ramp_curves(steps: pd.DataFrame, split_directions: bool = True) -> pd.DataFrame:
    """Mean phi(Gamma) of each scene (and direction) over its cycles and instances.

    Columns: CURVE_KEYS (without direction if not split), gamma (mean applied), phi_mean (mean of
    the step means), phi_sem (their std ddof=1 / sqrt(count); NaN for one), count.
    """
    keys = _present(CURVE_KEYS, steps, () if split_directions else ("direction",))
    g = steps.groupby(keys, sort=True, dropna=False, observed=True)
    out = g.agg(
        gamma=("gamma", "mean"),
        phi_mean=("phi_mean", "mean"),
        phi_std=("phi_mean", "std"),
        count=("phi_mean", "size"),
    )
    out["phi_sem"] = out["phi_std"] / np.sqrt(out["count"])
    out = out.drop(columns="phi_std").reset_index()
    out["count"] = out["count"].astype(np.int64)
    return out[[*keys, "gamma", "phi_mean", "phi_sem", "count"]]


def pooled_moments(
    n: T, phi_mean: T, V_mean: T, V_var: T, total: Callable[[T], T]
) -> tuple[T, T, T, T]:
    """Step rows -> their taps pooled exactly within groups: n, phi mean, V mean and V variance
    (ddof=1, NaN for one tap), each broadcast to every row of its group.

    ``total(x)`` gives each row the sum of ``x`` over the row's group: a groupby transform for
    tables, ``x.sum(axis=-1, keepdims=True)`` for arrays. The variance is the within-step plus
    the between-step sum of squares about the pooled mean (exactly 0 for identical taps). A step
    of one tap has V_var NaN and adds no within-step spread.
    """
    taps = total(n)
    v_mean = total(n * V_mean) / taps
    squares = total((n - 1) * np.nan_to_num(V_var) + n * (V_mean - v_mean) ** 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        v_var = squares / (taps - 1)
    v_var = (
        v_var.where(taps > 1) if isinstance(v_var, pd.Series) else np.where(taps > 1, v_var, np.nan)
    )
    return taps, total(n * phi_mean) / taps, v_mean, v_var


def _pooled_groups(steps: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """One row per group of ``keys`` (sorted): n, phi_mean, V_mean, V_var of its taps pooled."""
    groups = steps.groupby(keys, sort=False, dropna=False, observed=True)
    moments = pooled_moments(
        *(steps[c] for c in ("n", "phi_mean", "V_mean", "V_var")),
        total=lambda x: x.groupby([steps[k] for k in keys], dropna=False, observed=True).transform(
            "sum"
        ),
    )
    out = pd.DataFrame(dict(zip(("n", "phi_mean", "V_mean", "V_var"), moments, strict=True)))
    out[keys] = steps[keys]
    first = groups.head(1).index
    out = out.loc[first].set_index(keys).sort_index()
    out["n"] = out["n"].astype(np.int64)
    return out


def pool_cycles(steps: pd.DataFrame) -> pd.DataFrame:
    """Per instance and Gamma step (CURVE_KEYS + instance): taps of all cycles pooled exactly.

    Columns: n, phi_mean and V_mean (tap-weighted), V_var (ddof=1 variance of the pooled taps,
    from the steps' n, means and variances), cycles.
    """
    keys = [*_present(CURVE_KEYS, steps), "instance"]
    out = _pooled_groups(steps, keys)
    out["cycles"] = steps.groupby(keys, sort=True, dropna=False, observed=True).size()
    out["cycles"] = out["cycles"].astype(np.int64)
    return out.reset_index()


def pooled_fluctuations(steps: pd.DataFrame) -> pd.DataFrame:
    """sigma_V^2 per scene and Gamma from the taps of every instance, cycle and branch pooled
    exactly, with its standard error by jackknife over instances (delete one instance).

    For designs with few taps per step and many instances (config/reproduction.yaml), where
    ``fluctuations``' per-instance variances rest on a handful of taps each. Columns: as
    ``fluctuations``, direction ``both``; V_var_std is the jackknife s.e. (NaN for one instance).
    """
    keys = _present(CURVE_KEYS, steps, ("direction",))
    whole = _pooled_groups(steps, keys)
    by_instance = steps.groupby([*keys, "instance"], sort=True, dropna=False, observed=True)
    members = by_instance.size().index.to_frame(index=False)
    k = members.groupby(keys, sort=True, dropna=False).size().reindex(whole.index)
    left_out = []
    for instance, curves in members.groupby("instance"):
        others = _pooled_groups(steps[steps["instance"] != instance], keys)["V_var"]
        left_out.append(others.reindex(pd.MultiIndex.from_frame(curves[keys])))
    jack = pd.concat(left_out).groupby(level=keys, sort=True, dropna=False)
    spread = jack.agg(lambda v: float(((v - v.mean()) ** 2).sum())).reindex(whole.index)
    out = pd.DataFrame(
        {
            "phi_mean": whole["phi_mean"],
            "V_var": whole["V_var"],
            "V_var_std": np.sqrt((k - 1) / k * spread).where(k > 1),
            "instances": k.astype(np.int64),
            "n": whole["n"],
        }
    ).reset_index()
    if "direction" in steps.columns:
        out.insert(
            keys.index("gamma_nominal") if "gamma_nominal" in keys else len(keys),
            "direction",
            "both",
        )
    return out


def fluctuations(steps: pd.DataFrame) -> pd.DataFrame:
    """sigma_V^2 per Gamma step: mean and std (ddof=1) over instances of the cycle-pooled V_var.

    Columns: CURVE_KEYS, phi_mean (mean over instances), V_var, V_var_std (NaN for one instance),
    instances, n (taps over all instances).
    """
    pooled = pool_cycles(steps)
    keys = _present(CURVE_KEYS, steps)
    g = pooled.groupby(keys, sort=True, dropna=False, observed=True)
    out = g.agg(
        phi_mean=("phi_mean", "mean"),
        V_var=("V_var", "mean"),
        V_var_std=("V_var", "std"),
        instances=("V_var", "size"),
        n=("n", "sum"),
    ).reset_index()
    out["instances"] = out["instances"].astype(np.int64)
    out["n"] = out["n"].astype(np.int64)
    return out
