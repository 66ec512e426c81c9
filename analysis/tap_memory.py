"""Do taps change the packing? The summary of benchmarks/tap_memory.py (stored in
data/studies/tap_memory.csv): per engine, friction and Gamma, the share of fresh pours whose
packing (gap code) after three taps is still the pour's, and the stacked gaps and phi_rigid of
the pour and after the taps, with standard errors over the pours.
"""

from __future__ import annotations

import math

import pandas as pd


def memory_summary(pours: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for (engine, mu, gamma), g in pours.groupby(["engine", "mu", "gamma"], sort=True):
        n = len(g)
        row = {"engine": engine, "mu": mu, "gamma": gamma, "pours": n}
        row["kept_pour_packing"] = float(g.last_is_pour.astype(bool).mean())
        for col in ("stacked_pour", "stacked_last", "phi_rigid_pour", "phi_rigid_last"):
            row[col] = float(g[col].mean())
            row[f"{col}_se"] = float(g[col].std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def memory_table(summary: pd.DataFrame) -> str:
    lines = [
        "| engine | μ | Γ | pours | packing after 3 taps = the pour's | stacked: pour → after "
        "| φ_rigid: pour → after |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in summary.sort_values(["mu", "gamma", "engine"]).itertuples():
        lines.append(
            f"| {r.engine} | {r.mu:g} | {r.gamma:g} | {r.pours} | {r.kept_pour_packing:.0%} | "
            f"{r.stacked_pour:.2f} ± {r.stacked_pour_se:.2f} → "
            f"{r.stacked_last:.2f} ± {r.stacked_last_se:.2f} | "
            f"{r.phi_rigid_pour:.4f} ± {r.phi_rigid_pour_se:.4f} → "
            f"{r.phi_rigid_last:.4f} ± {r.phi_rigid_last_se:.4f} |"
        )
    return "\n".join(lines)
