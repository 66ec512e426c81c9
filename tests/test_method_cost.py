"""Every method on one accuracy-cost table: the soft presets' errors from the many-pour table,
Box2D's against the same rigid limit, ablations against that cell's limit, the Pareto front."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from analysis.method_cost import method_cost_table, method_costs

CELLS = [(0.5, 3.0), (0.5, 10.0), (1e-5, 3.0), (1e-5, 10.0)]


def cell(mu: float, gamma: float) -> str:
    return f"H1.846_mu{mu:g}_G{gamma:g}"


def soft_table() -> pd.DataFrame:
    rows = []
    for setting, error, cpu in (("cheap", 0.02, 0.5), ("dear", 0.002, 2.0)):
        for i, (mu, gamma) in enumerate(CELLS):
            rows.append(
                {
                    "setting": setting,
                    "H": 1.846,
                    "mu": mu,
                    "gamma": gamma,
                    "error_rigid": error * (-1) ** i * (1 + i) / 4,
                    "error_rigid_sem": 0.001,
                    "cpu_per_tap": cpu,
                }
            )
    # another channel width: not part of the comparison at H = 1.846
    rows.append(
        {
            "setting": "cheap",
            "H": 1.28,
            "mu": 0.5,
            "gamma": 3.0,
            "error_rigid": 0.5,
            "error_rigid_sem": 0.001,
            "cpu_per_tap": 9.0,
        }
    )
    return pd.DataFrame(rows)


def hard_tables() -> tuple[pd.DataFrame, pd.DataFrame]:
    hard = pd.DataFrame(
        [
            {
                "setting": setting,
                "cell": cell(mu, gamma),
                "H": 1.846,
                "mu": mu,
                "gamma": gamma,
                "phi_rigid_mean": 0.66,
                "phi_rigid_se": 0.003,
                "phi_inf": 0.70,
                "phi_inf_se": 0.004,
                "dphi_inf": -0.04 - 0.01 * i,
                "dphi_inf_se": 0.005,
                "cpu_per_tap": 0.1,
            }
            for i, (mu, gamma) in enumerate(CELLS)
            for setting in ("box2d", "iter100")  # hard_vs_soft's table has every setting
        ]
    )
    ablations = pd.DataFrame(
        [
            {
                "setting": "iter100",
                "reference": "box2d",
                "cell": cell(0.5, 10.0),
                "H": 1.846,
                "mu": 0.5,
                "gamma": 10.0,
                "phi_rigid_mean": 0.62,
                "phi_rigid_se": 0.003,
                "cpu_per_tap": 0.4,
            },
            {
                "setting": "liggghts_comoving",
                "reference": "E4e+08_dt0.05 (soft)",
                "cell": cell(0.5, 10.0),
                "H": 1.846,
                "mu": 0.5,
                "gamma": 10.0,
                "phi_rigid_mean": 0.70,
                "phi_rigid_se": 0.003,
                "cpu_per_tap": 1.0,
            },
        ]
    )
    return hard, ablations


def test_each_method_is_its_worst_cell_against_the_rigid_limit_with_the_pareto_front():
    hard, ablations = hard_tables()
    table = method_costs(soft_table(), hard, ablations).set_index("setting")
    assert set(table.index) == {"cheap", "dear", "box2d", "iter100"}  # soft ablation left out
    assert table.loc["cheap", "cells"] == 4 and table.loc["cheap", "worst_abs_error"] == (
        pytest.approx(0.02)
    )
    assert table.loc["cheap", "mean_abs_error"] == pytest.approx(0.02 * 10 / 16)
    assert table.loc["box2d", "worst_abs_error"] == pytest.approx(0.07)
    assert table.loc["box2d", "worst_cell"] == "μ = 1e-05, Γ = 10"
    # an ablation: its phi against that cell's limit, errors in quadrature
    assert table.loc["iter100", "worst_abs_error"] == pytest.approx(0.08)
    assert table.loc["iter100", "worst_error_se"] == pytest.approx(math.hypot(0.003, 0.004))
    # box2d (0.1 s, 0.07) is cheapest; cheap (0.5, 0.02) and dear (2.0, 0.002) each beat the
    # rest on one count; iter100 (0.4, 0.08) is beaten by box2d on both
    assert table.pareto.to_dict() == {"box2d": True, "iter100": False, "cheap": True, "dear": True}
    lines = method_cost_table(table.reset_index(), {"dear": "`accurate`"}).split("\n")
    assert len(lines) == 2 + 4 and "| `accurate` |" in lines[-1]
