"""Canonical (Edwards) fits of lam_chi to the volumes of independent pours (no I/O).

The paper fits lam_chi to 1000 steady taps of one chain (Fig. 5: 0.52, 0.58 and 0.38 at
Gamma = 1.9, 5.1 and 14.4, H = 1.846, frictionless). A deterministic chain stays near one packing
(docs/reproduction.md), so its histogram is a few packings visited many times; the many-pour
studies keep one tap of each independent pour, which samples the packings a tap at Gamma leads
to from anywhere. ``pour_fits`` fits the same canonical law, Omega(N, M) exp(-V_M / lam_chi), to
those pours' rigid volumes (frictionless cells only: the model's states are frictionless ones),
with the G-test of analysis.ensemble_tests; ``lam_chi_table`` sets them beside the paper's.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from analysis import ensemble_tests as et
from analysis.studies import succeeded

# Fig. 5 of the paper (H = 1.846, N = 24, frictionless): Gamma -> lam_chi (sigma^2)
PAPER_LAM_CHI = {1.9: 0.52, 5.1: 0.58, 14.4: 0.38}
FRICTIONLESS_MU = 1e-3  # mu below this is a frictionless scene (the paper's 1e-5)
POUR_KEYS = ("study", "setting", "engine", "H", "N", "gamma")


def pour_fits(
    runs: pd.DataFrame, keys: Sequence[str] = POUR_KEYS, volume: str = "V_rigid_mean"
) -> pd.DataFrame:
    """lam_chi (ML, sigma^2) and its s.e., n and the G-test p of every frictionless group of
    ``keys`` among the pours that ran; ``volume`` is each pour's kept volume (one kept tap per
    pour in the hard_vs_soft and paired_pours protocols: its V_rigid)."""
    ok = succeeded(runs)
    ok = ok[ok.mu < FRICTIONLESS_MU]
    rows = []
    for key, grp in ok.groupby(list(keys), sort=True, dropna=False):
        fields = dict(zip(keys, key, strict=True))
        gof = et.canonical_gof(grp[volume].to_numpy(float), int(fields["N"]), float(fields["H"]))
        rows.append({**fields, **{k: gof[k] for k in ("n", "lam_chi", "lam_chi_err", "G", "p")}})
    return pd.DataFrame(rows, columns=[*keys, "n", "lam_chi", "lam_chi_err", "G", "p"])


def _fit(lam: float, err: float, n: float, p: float) -> str:
    if not np.isfinite(lam):
        return "-"
    if lam == 0.0:  # the ML estimate of a sample in one state: no temperature to fit
        return f"0: one packing ({int(n)})"
    test = f", p = {p:.2g}" if np.isfinite(p) else ""
    return f"{lam:.3f} ± {err:.3f} ({int(n)}{test})"


def lam_chi_table(rows: pd.DataFrame) -> str:
    """Markdown table, one line per (source, Gamma): the paper's lam_chi beside tapcolumn's.

    ``rows``: columns source (what was fitted), gamma, n, lam_chi, lam_chi_err, p; the paper's
    numbers are added as their own lines at their Gamma values."""
    paper = pd.DataFrame(
        {
            "source": "the paper (Box2D, one chain of 1000 steady taps)",
            "gamma": list(PAPER_LAM_CHI),
            "lam_chi": list(PAPER_LAM_CHI.values()),
        }
    )
    table = pd.concat([paper, rows], ignore_index=True).sort_values("gamma", kind="stable")
    lines = [
        "| Γ | source | λχ ± s.e. (samples, G-test p) |",
        "|---:|---|---|",
    ]
    for r in table.itertuples(index=False):
        fit = (
            f"{r.lam_chi:.2f}"
            if pd.isna(getattr(r, "n", np.nan))
            else _fit(r.lam_chi, r.lam_chi_err, r.n, r.p)
        )
        lines.append(f"| {r.gamma:g} | {r.source} | {fit} |")
    return "\n".join(lines)
