"""The accuracy presets as the accuracy-cost study measured them (`snakemake accuracy_cost`).

The README's preset table is generated from the stored study summary
(data/studies/accuracy_cost_summary.csv) by `preset_table`, and a test regenerates it, so the
documented error and cost of a preset cannot drift from the data.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

KEYS = ("youngs_modulus", "dt_fraction", "settle_ke")


def preset_rows(summary: pd.DataFrame, presets: dict[str, dict[str, Any]]) -> pd.DataFrame:
    """One row per preset: its study row (matched on E, dt fraction and settling threshold).

    Raises KeyError naming the preset if the study has no such setting.
    """
    rows = []
    for name, preset in presets.items():
        match = summary
        for key in KEYS:
            match = match[(match[key] - preset[key]).abs() <= 1e-9 * abs(preset[key])]
        if match.empty:
            raise KeyError(f"preset {name}: not a setting of the accuracy-cost study")
        rows.append({"preset": name, **match.iloc[0].to_dict()})
    return pd.DataFrame(rows)


def preset_table(summary: pd.DataFrame, presets: dict[str, dict[str, Any]]) -> str:
    """Markdown table of the presets' measured error and cost (the README's)."""
    rows = preset_rows(summary, presets)
    lines = [
        "| preset | E | dt / t_c | settle KE | overlap bias of measured φ | "
        "mean abs(φ_rigid − φ_∞) (s.e.m.) | largest settled overlap (σ) | e_eff (v = 0.1–40) | "
        "CPU s / tap |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows.itertuples():
        lines.append(
            f"| {r.preset} | {r.youngs_modulus:.0e} | {r.dt_fraction:g} | {r.settle_ke:.0e} | "
            f"{r.overlap_bias:.4f} | {r.abs_error_rigid:.4f} ({r.phi_sem:.4f}) | "
            f"{r.max_settled_overlap:.4f} | {r.e_eff_min:.4f}–{r.e_eff_max:.4f} | "
            f"{r.cpu_per_tap:.2f} |"
        )
    return "\n".join(lines)


def setting_presets(study: pd.DataFrame, presets: dict[str, dict[str, Any]]) -> dict[str, str]:
    """The preset name of each setting of a study table whose E, dt fraction and settling
    threshold are a preset's (the other settings are left out)."""
    names = {tuple(p[k] for k in KEYS): name for name, p in presets.items()}
    pairs = study.drop_duplicates("setting")
    return {
        r.setting: names[key]
        for r in pairs.itertuples()
        if (key := tuple(getattr(r, k) for k in KEYS)) in names
    }


def pour_table(study: pd.DataFrame, presets: dict[str, dict[str, Any]]) -> str:
    """Markdown table of the many-pour study (`snakemake paired_pours`): per setting and cell
    (H, mu, Gamma), mean phi_rigid with its standard error over independent pours, the paired
    difference from the stiffest setting on the same pours and how often the packing differs
    from it, and the error against the rigid limit."""
    names = {
        (p["youngs_modulus"], p["dt_fraction"], p["settle_ke"]): name for name, p in presets.items()
    }
    preset_settle_ke = {p["settle_ke"] for p in presets.values()}
    lines = [
        "| setting | H | μ | Γ | pours | φ_rigid (s.e.) | − stiffest, same pours (s.e.) | "
        "packing ≠ stiffest | φ_rigid − φ_∞ (s.e.) | CPU s / tap |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    ordered = study.sort_values(["H", "mu", "gamma", "youngs_modulus", "dt_fraction"])
    for r in ordered.itertuples():
        label = names.get((r.youngs_modulus, r.dt_fraction, r.settle_ke), "")
        setting = f"E = {r.youngs_modulus:.2g}, dt = {r.dt_fraction:g} t_c"
        if r.settle_ke not in preset_settle_ke:
            setting += f", settle KE {r.settle_ke:.0e}"
        setting += f" (`{label}`)" if label else ""
        paired = (
            "reference"
            if r.setting == r.reference
            else f"{r.paired_diff:+.4f} ({r.paired_diff_sem:.4f})"
        )
        lines.append(
            f"| {setting} | {r.H:g} | {r.mu:g} | {r.gamma:g} | {r.pours} | "
            f"{r.phi_rigid_mean:.4f} ({r.phi_rigid_sem:.4f}) | {paired} | "
            f"{r.gap_sequence_differs:.0%} | "
            f"{r.error_rigid:+.4f} ({r.error_rigid_sem:.4f}) | {r.cpu_per_tap:.2f} |"
        )
    return "\n".join(lines)
