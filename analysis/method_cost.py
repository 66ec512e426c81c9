"""Accuracy against cost of every method at the wide channel: the soft presets and the Box2D
settings, each as its error against the soft rigid limit phi_inf and its CPU per tap (no I/O).

The soft settings' errors come from the many-pour study (paired_pours' table: error_rigid =
phi_rigid - phi_inf over its pours); Box2D's from hard_vs_soft (dphi_inf over the pours Box2D
ran, and each ablation's phi_rigid against that cell's phi_inf). One row per setting over the
cells it ran: the worst |error| with its s.e. and cell, the mean |error|, the mean CPU per tap.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from analysis.pareto import pareto_front
from analysis.studies import HARD_PAPER

CELL = ["H", "mu", "gamma"]


def _summarise(errors: pd.DataFrame, method: str) -> pd.DataFrame:
    rows = []
    # a setting none of whose pours ran through (e.g. never came to rest) has no error
    ran = errors.dropna(subset=["error"]).reset_index(drop=True)
    for setting, g in ran.groupby("setting", sort=False):
        worst = g.loc[g.error.abs().idxmax()]
        rows.append(
            {
                "method": method,
                "setting": setting,
                "cells": len(g),
                "worst_abs_error": abs(float(worst.error)),
                "worst_error_se": float(worst.error_se),
                "worst_cell": f"μ = {worst.mu:g}, Γ = {worst.gamma:g}",
                "mean_abs_error": float(g.error.abs().mean()),
                "cpu_per_tap": float(g.cpu_per_tap.mean()),
            }
        )
    return pd.DataFrame(rows)


def method_costs(
    pours: pd.DataFrame, hard: pd.DataFrame, ablations: pd.DataFrame, H: float = 1.846
) -> pd.DataFrame:
    """Every soft setting of ``pours`` (paired_pours' table) and every Box2D setting of ``hard``
    (hard_vs_soft's table: its HARD_PAPER rows) and ``ablations`` (its ablation table;
    soft-engine ablations are left out) at channel width H, against the soft rigid limit,
    with the Pareto front of (CPU per tap, worst |error|) over all of them. Settings that did
    not run every cell of H are compared over the cells they ran (column cells)."""
    soft = pours[np.isclose(pours.H, H)].assign(
        error=pours.error_rigid, error_se=pours.error_rigid_sem
    )
    hard = hard[np.isclose(hard.H, H) & (hard.setting == HARD_PAPER)]
    paper = hard.assign(error=hard.dphi_inf, error_se=hard.dphi_inf_se)
    limit = hard.set_index("cell")[["phi_inf", "phi_inf_se"]]
    box2d = ablations[np.isclose(ablations.H, H) & (ablations.reference == HARD_PAPER)]
    box2d = box2d.join(limit, on="cell")
    box2d = box2d.assign(
        error=box2d.phi_rigid_mean - box2d.phi_inf,
        error_se=np.hypot(box2d.phi_rigid_se, box2d.phi_inf_se),
    )
    cols = ["setting", *CELL, "error", "error_se", "cpu_per_tap"]
    table = pd.concat(
        [
            _summarise(soft[cols], "LIGGGHTS (soft)"),
            _summarise(paper[cols], "Box2D (hard)"),
            _summarise(box2d[cols], "Box2D (hard)"),
        ],
        ignore_index=True,
    )
    table["pareto"] = pareto_front(table.cpu_per_tap, table.worst_abs_error)
    return table.sort_values("cpu_per_tap", kind="stable").reset_index(drop=True)


def method_cost_table(table: pd.DataFrame, labels: Mapping[str, str] | None = None) -> str:
    """Markdown table of ``method_costs``, cheapest first; ``labels`` names settings (e.g. the
    preset a soft setting is)."""
    labels = labels or {}
    lines = [
        "| method | setting | cells | worst abs(φ − φ_∞) (s.e., cell) | mean abs(φ − φ_∞) "
        "| CPU s / tap | Pareto |",
        "| --- | --- | ---: | --- | ---: | ---: | --- |",
    ]
    for r in table.itertuples(index=False):
        lines.append(
            f"| {r.method} | {labels.get(r.setting, r.setting)} | {r.cells} "
            f"| {r.worst_abs_error:.4f} ({r.worst_error_se:.4f}, {r.worst_cell}) "
            f"| {r.mean_abs_error:.4f} "
            f"| {r.cpu_per_tap:.3g} | {'yes' if r.pareto else ''} |"
        )
    return "\n".join(lines)
