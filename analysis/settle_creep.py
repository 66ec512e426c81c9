"""Does the packing change while a column creeps after landing? The summary of the settle-creep
measurement (benchmarks/settle_creep.py, stored in data/studies/settle_creep.csv): per engine,
friction and Gamma, the stacked gaps per column 5 and 20 time units after the landing and at
rest (each gap named by the nearer of the model's two values, so a moving column has a code),
when the code last changed, and when the settle ended. Times in sqrt(sigma/g) from the launch.
"""

from __future__ import annotations

import pandas as pd

from analysis.pour_stats import means_with_se

STAGES = ("stacked_landing_plus_5", "stacked_landing_plus_20", "stacked_final")


def creep_summary(pours: pd.DataFrame) -> pd.DataFrame:
    """One row per (engine, mu, gamma): pours, mean stacked gaps at each stage with s.e., mean
    settle end and last change of the code (and the latest over the pours)."""
    rows = []
    for (engine, mu, gamma), g in pours.groupby(["engine", "mu", "gamma"], sort=True):
        row = {"engine": engine, "mu": mu, "gamma": gamma, "pours": len(g)}
        row |= means_with_se(g, STAGES)
        row["landing"] = float(g.landing.mean())
        row["last_change"] = float(g.last_change.mean())
        row["last_change_max"] = float(g.last_change.max())
        row["settle_end"] = float(g.settle_end.mean())
        rows.append(row)
    return pd.DataFrame(rows)


def creep_table(summary: pd.DataFrame) -> str:
    """Markdown table of `creep_summary`, engines side by side per (mu, Gamma)."""
    lines = [
        "| μ | Γ | engine | pours | stacked at landing + 5 | + 20 | at rest | "
        "code last changed (latest) | settled at |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in summary.sort_values(["mu", "gamma", "engine"]).itertuples():
        stages = [f"{getattr(r, c):.2f} ± {getattr(r, c + '_se'):.2f}" for c in STAGES]
        lines.append(
            f"| {r.mu:g} | {r.gamma:g} | {r.engine} | {r.pours} | {' | '.join(stages)} | "
            f"{r.last_change:.1f} ({r.last_change_max:.1f}) | {r.settle_end:.1f} |"
        )
    return "\n".join(lines)
