"""Do taps change the packing? The summary of benchmarks/tap_memory.py (stored in
data/studies/tap_memory.csv): per engine, friction and Gamma, the share of fresh pours whose
packing (gap code) after three taps is still the pour's, and the stacked gaps and phi_rigid of
the pour and after the taps, with standard errors over the pours.
"""

from __future__ import annotations

import pandas as pd

from analysis.pour_stats import means_with_se


def memory_summary(pours: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for (engine, mu, gamma), g in pours.groupby(["engine", "mu", "gamma"], sort=True):
        row = {"engine": engine, "mu": mu, "gamma": gamma, "pours": len(g)}
        row["kept_pour_packing"] = float(g.last_is_pour.astype(bool).mean())
        row |= means_with_se(
            g, ("stacked_pour", "stacked_last", "phi_rigid_pour", "phi_rigid_last")
        )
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
