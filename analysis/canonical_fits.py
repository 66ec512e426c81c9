"""Canonical (Edwards) fits of the frictionless steady taps, per scene and Gamma (no I/O).

In the Edwards ensemble of the Bowles-Ashwin model an N-disk column of width H is in state M
(M stacked gaps, volume V_M in sigma^2) with probability Omega(N, M) exp(-V_M/lam_chi) / Z, where
lam_chi = lambda*chi (sigma^2) is the compactivity.  ``fit_table`` fits lam_chi by maximum
likelihood to the volumes of every (frictionless scene, Gamma) and tests the fitted law with a
G-test of the M histogram (``analysis.ensemble_tests.canonical_gof``); ``fitted_pmfs`` gives the
fitted probabilities of every allowed state for drawing beside the observed histogram.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from analysis import bowles_ashwin as ba
from analysis import ensemble_tests as et
from analysis.steps import steady_taps

FIT_KEYS = ("run", "scene", "H", "N", "mu", "gamma_nominal")
FIT_COLUMNS = (
    "run",
    "scene",
    "H",
    "N",
    "mu",
    "gamma",
    "lam_chi",
    "lam_chi_err",
    "n",
    "G",
    "dof",
    "p",
)


def fit_table(taps: pd.DataFrame, transient: int | None = None) -> pd.DataFrame:
    """Canonical fits of the frictionless steady taps, one row per (scene, Gamma), sorted.

    The first ``transient`` taps of every steady chain are dropped (None: the default of
    ``analysis.steps.steady_taps``); instances are pooled.  Columns (FIT_COLUMNS): run, scene,
    H (sigma), N, mu, gamma (the nominal Gamma, sqrt(sigma g)), lam_chi and lam_chi_err (ML
    estimate and its standard error, sigma^2), n (taps), G, dof and p (G-test of the M histogram
    against the fitted canonical pmf).
    """
    steady = steady_taps(taps, transient)
    steady = steady[~steady["frictional"].astype(bool)]
    fits = fits_by(steady, FIT_KEYS, "V")
    columns = [*FIT_KEYS, "lam_chi", "lam_chi_err", "n", "G", "dof", "p"]
    return fits[columns].rename(columns={"gamma_nominal": "gamma"})


def fits_by(frame: pd.DataFrame, keys: Sequence[str], volume: str) -> pd.DataFrame:
    """The canonical fit (analysis.ensemble_tests.canonical_gof) of the volumes in column
    ``volume`` of every group of ``keys``, sorted; ``keys`` include H and N. Columns: the keys,
    n (volumes), lam_chi, lam_chi_err, G, dof, p."""
    rows = []
    for key, grp in frame.groupby(list(keys), sort=True, dropna=False):
        fields = dict(zip(keys, key, strict=True))
        gof = et.canonical_gof(grp[volume].to_numpy(float), int(fields["N"]), float(fields["H"]))
        rows.append(fields | {k: gof[k] for k in ("lam_chi", "lam_chi_err", "G", "p")})
        rows[-1] |= {"n": int(gof["n"]), "dof": int(gof["dof"])}
    columns = [*keys, "n", "lam_chi", "lam_chi_err", "G", "dof", "p"]
    return pd.DataFrame(rows, columns=columns)


def fitted_pmfs(fits: pd.DataFrame) -> pd.DataFrame:
    """The fitted canonical probability of every allowed state, for each usable row of ``fits``.

    A row is usable when its lam_chi is finite and non-zero (a zero MLE puts all mass on one
    state and has no pmf to draw).  Columns: scene, gamma, lam_chi, lam_chi_err, M, V (V_M,
    sigma^2, from ``allowed_states``) and p (Omega exp(-V/lam_chi)/Z, summing to 1 per fit), in
    the order of ``fits`` and of M.
    """
    parts = []
    for _, fit in fits.iterrows():
        lam = float(fit["lam_chi"])
        if not math.isfinite(lam) or lam == 0:
            continue
        N, H = int(fit["N"]), float(fit["H"])
        states = ba.allowed_states(N, H)
        parts.append(
            pd.DataFrame(
                {
                    "scene": fit["scene"],
                    "gamma": float(fit["gamma"]),
                    "lam_chi": lam,
                    "lam_chi_err": float(fit["lam_chi_err"]),
                    "M": states["M"].to_numpy(np.int64),
                    "V": states["V"].to_numpy(float),
                    "p": np.asarray(ba.canonical_pmf(N, H, lam), dtype=float),
                }
            )
        )
    if not parts:
        return pd.DataFrame(columns=["scene", "gamma", "lam_chi", "lam_chi_err", "M", "V", "p"])
    return pd.concat(parts, ignore_index=True)


CHAIN_COLUMNS = (
    *FIT_KEYS[:-1],
    "gamma",
    "taps",
    "packings",
    "phi_rigid_mean",
    "phi_rigid_min",
    "phi_rigid_max",
    "densest_share",
    "lam_chi",
    "lam_chi_err",
    "n",
    "p",
)


def steady_chain_table(taps: pd.DataFrame, transient: int | None = None) -> pd.DataFrame:
    """One row per (scene, Gamma) of the steady taps, instances pooled: taps, distinct packings
    (V_rigid to 1e-3), mean, least and largest phi_rigid, the share of taps in the model's
    densest state (frictionless: M = 0, volume ba.exact_volume(N, 0, H); NaN when frictional),
    and the canonical fit of fit_table (frictionless only; NaN otherwise)."""
    steady = steady_taps(taps, transient)
    # the rigid volume where the engine's overlaps were removed (tables of every engine have it)
    v_col, phi_col = ("V_rigid", "phi_rigid") if "V_rigid" in steady else ("V", "phi")
    fits = fit_table(taps, transient).set_index(["scene", "gamma"])
    rows = []
    for key, grp in steady.groupby(list(FIT_KEYS), sort=True):
        row = dict(zip(FIT_KEYS, key, strict=True))
        gamma = row.pop("gamma_nominal")
        n, h = int(row["N"]), float(row["H"])
        v = grp[v_col].to_numpy(float)
        frictional = bool(grp["frictional"].iloc[0])
        densest = float(ba.exact_volume(n, 0, h))
        row |= {
            "gamma": gamma,
            "taps": len(grp),
            "packings": int(np.unique(np.round(v, 3)).size),
            "phi_rigid_mean": float(grp[phi_col].mean()),
            "phi_rigid_min": float(grp[phi_col].min()),
            "phi_rigid_max": float(grp[phi_col].max()),
            "densest_share": math.nan if frictional else float(np.mean(np.abs(v - densest) < 1e-3)),
        }
        fit = fits.loc[(row["scene"], gamma)] if (row["scene"], gamma) in fits.index else None
        for col in ("lam_chi", "lam_chi_err", "n", "p"):
            row[col] = math.nan if fit is None else float(fit[col])
        rows.append(row)
    return pd.DataFrame(rows, columns=list(CHAIN_COLUMNS))


def steady_chain_markdown(table: pd.DataFrame, names: dict[str, str] | None = None) -> str:
    """Markdown of ``steady_chain_table`` rows; ``names`` labels each run (e.g. its engine)."""
    names = names or {}
    lines = [
        "| method | μ | Γ | taps | packings | φ_rigid mean (min–max) | taps in the densest state "
        "| λχ ± s.e. (G-test p) |",
        "| --- | --- | --- | ---: | ---: | --- | --- | --- |",
    ]
    for r in table.itertuples(index=False):
        densest = "-" if math.isnan(r.densest_share) else f"{r.densest_share:.0%}"
        fit = "-" if math.isnan(r.lam_chi) else f"{r.lam_chi:.3f} ± {r.lam_chi_err:.3f} ({r.p:.2g})"
        lines.append(
            f"| {names.get(r.run, r.run)} | {r.mu:g} | {r.gamma:g} | {r.taps} | {r.packings} "
            f"| {r.phi_rigid_mean:.4f} ({r.phi_rigid_min:.4f}–{r.phi_rigid_max:.4f}) | {densest} "
            f"| {fit} |"
        )
    return "\n".join(lines)
