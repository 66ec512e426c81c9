"""What moved when the frictional contact law changed (issue 15): the many-pour study's frictional
cells with tangential damping (the former law, LIGGGHTS' default damping without the Coulomb cap
at a run's start) against the same cells without it (today's law, both engines).

Both sides are the paired_pours study's summary rows (one per setting and cell: pours, mean
phi_rigid and its standard error over independent pours, the error against that law's own rigid
limit). The pours are independent samples on each side, so a difference of means has the
standard error sqrt(se_a^2 + se_b^2).
"""

from __future__ import annotations

import math

import pandas as pd

CELL = ["setting", "H", "mu", "gamma"]
KNOBS = ["youngs_modulus", "dt_fraction", "settle_ke"]


def law_change(before: pd.DataFrame, after: pd.DataFrame) -> pd.DataFrame:
    """Per (setting, H, mu, Gamma) present in both summaries: mean phi_rigid before and after,
    their difference with its standard error and z, and the error against each law's rigid limit.
    """
    keep = [
        *CELL,
        *KNOBS,
        "pours",
        "phi_rigid_mean",
        "phi_rigid_sem",
        "error_rigid",
        "error_rigid_sem",
    ]
    both = before[keep].merge(after[keep], on=[*CELL, *KNOBS], suffixes=("_before", "_after"))
    if both.empty:
        raise ValueError("the two summaries share no (setting, H, mu, gamma) cell")
    both["dphi"] = both.phi_rigid_mean_after - both.phi_rigid_mean_before
    both["dphi_se"] = [
        math.hypot(a, b)
        for a, b in zip(both.phi_rigid_sem_before, both.phi_rigid_sem_after, strict=True)
    ]
    both["dphi_z"] = both.dphi / both.dphi_se
    return both.sort_values(["H", "mu", "gamma", "setting"]).reset_index(drop=True)


def law_change_table(change: pd.DataFrame, presets: dict[str, dict]) -> str:
    """Markdown table of `law_change` for the built-in presets' settings and the stiffest one."""
    names = {p["youngs_modulus"]: name for name, p in presets.items()}
    steps = {(p["dt_fraction"], p["settle_ke"]) for p in presets.values()}
    lines = [
        "| setting | H | Γ | pours before / after | φ_rigid before (s.e.) | after (s.e.) | "
        "after − before (s.e.) | z | φ_rigid − φ_∞ before | after (s.e.) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in change.itertuples():
        if (r.dt_fraction, r.settle_ke) not in steps:
            continue  # the levers (settle KE, dt) are in the study's own table
        label = names.get(r.youngs_modulus)
        setting = f"E = {r.youngs_modulus:.2g}" + (f" (`{label}`)" if label else "")
        lines.append(
            f"| {setting} | {r.H:g} | {r.gamma:g} | {r.pours_before} / {r.pours_after} | "
            f"{r.phi_rigid_mean_before:.4f} ({r.phi_rigid_sem_before:.4f}) | "
            f"{r.phi_rigid_mean_after:.4f} ({r.phi_rigid_sem_after:.4f}) | "
            f"{r.dphi:+.4f} ({r.dphi_se:.4f}) | {r.dphi_z:+.1f} | "
            f"{r.error_rigid_before:+.4f} | "
            f"{r.error_rigid_after:+.4f} ({r.error_rigid_sem_after:.4f}) |"
        )
    return "\n".join(lines)
