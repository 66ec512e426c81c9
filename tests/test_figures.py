"""Every table figure draws non-empty PNG and PDF files, and only its declared files, from a small
synthetic table."""

from __future__ import annotations

import importlib
from pathlib import Path

import pandas as pd
import pytest
import synthetic as syn

from analysis import steps as step_stats
from analysis.figures import declared_outputs
from tapcolumn.cli import main

FIGURES = ("fig3_phi_gamma", "fig4_scaled", "fig5_histograms", "fig6_fluctuations", "flat_measure")


@pytest.fixture(scope="module")
def tables() -> dict[str, pd.DataFrame]:
    taps = syn.synthetic_taps(seed=0, taps_per_step=6, steady_taps=80)
    return {"taps": taps, "steps": step_stats.aggregate_steps(taps, taps_averaged=4)}


def test_synthetic_table_covers_the_design(tables: dict[str, pd.DataFrame]) -> None:
    taps = tables["taps"]
    ramp = taps[taps["protocol"] == "ramp"]
    assert ramp.groupby(["H", "frictional", "direction", "instance"]).ngroups == 2 * 2 * 2 * 2
    assert (taps["protocol"] == "steady").any()
    assert (taps["gap_code"].str.len() == taps["N"] - 1).all()


@pytest.mark.parametrize("name", FIGURES)
def test_figure_writes_png_pdf_and_only_its_declared_files(
    name: str, tables: dict[str, pd.DataFrame], tmp_path: Path
) -> None:
    module = importlib.import_module(f"analysis.figures.{name}")
    written = module.draw(**tables, out=tmp_path / name)
    assert written[:2] == [tmp_path / f"{name}.png", tmp_path / f"{name}.pdf"]
    assert written == declared_outputs(name, tmp_path / name)
    assert sorted(tmp_path.iterdir()) == sorted(written)  # nothing undeclared beside them
    for path in written[:2]:
        assert path.stat().st_size > 1000
    for path in written[2:]:  # the tables beside: a header and rows
        assert len(pd.read_csv(path)) > 0
    assert written[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert written[1].read_bytes()[:5] == b"%PDF-"


def test_fig5_writes_its_fit_table(tables: dict[str, pd.DataFrame], tmp_path: Path) -> None:
    from analysis.figures import fig5_histograms

    fig5_histograms.draw(taps=tables["taps"], out=tmp_path / "fig5", H=1.846, transient=0)
    fits = pd.read_csv(tmp_path / "fig5.csv")
    assert {"scene", "gamma", "lam_chi", "lam_chi_err", "n", "p"} <= set(fits.columns)
    assert len(fits) == len(syn.STEADY_GAMMAS)
    assert (fits["n"] == 2 * 80).all()  # two instances, nothing dropped
    assert fits["lam_chi"].gt(0).all()


def test_flat_measure_writes_its_p_value_table(
    tables: dict[str, pd.DataFrame], tmp_path: Path
) -> None:
    from analysis.figures import flat_measure

    flat_measure.draw(taps=tables["taps"], out=tmp_path / "flat", protocol="ramp", taps_averaged=4)
    table = pd.read_csv(tmp_path / "flat.csv")
    assert {"position_p", "pair_p", "flat_p", "gof_p", "on_model_fraction"} <= set(table.columns)
    assert set(table["H"]) == {1.48, 1.846}
    assert (table["on_model_fraction"] == 1.0).all()  # synthetic frictionless taps are on-model


def test_figures_run_through_the_cli_with_string_options(
    tables: dict[str, pd.DataFrame], tmp_path: Path
) -> None:
    taps, steps = tmp_path / "taps.parquet", tmp_path / "steps.parquet"
    tables["taps"].to_parquet(taps)
    tables["steps"].to_parquet(steps)
    rc = main(
        [
            "figure",
            "fig4_scaled",
            "--steps",
            str(steps),
            "--out",
            str(tmp_path / "f4"),
            "--option",
            "direction=all",
            "--option",
            "window=5",
        ]
    )
    assert rc == 0 and (tmp_path / "f4.png").stat().st_size > 1000


def test_figure_without_its_table_says_which(tmp_path: Path) -> None:
    from analysis.figures import fig3_phi_gamma

    with pytest.raises(ValueError, match="steps"):
        fig3_phi_gamma.draw(out=tmp_path / "x")
