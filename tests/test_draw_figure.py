"""draw_figure: options given as text become the draw parameters' types, bad ones fail in one
line naming the figure and the option, and every file a figure writes is one it declares."""

from __future__ import annotations

import importlib
from pathlib import Path

import pandas as pd
import pytest
import synthetic as syn

from analysis import figures
from analysis import steps as step_stats
from analysis.figures import declared_outputs, draw_figure, fig5_histograms, option_types

FIGURES = (
    "fig1_columns",
    "fig2_analytic",
    "fig3_phi_gamma",
    "fig4_scaled",
    "fig5_histograms",
    "fig6_fluctuations",
    "flat_measure",
    "tap_movie",
    "phi_trace",
    "cost_per_gamma",
)


@pytest.fixture(scope="module")
def tables() -> dict[str, pd.DataFrame]:
    taps = syn.synthetic_taps(seed=0, taps_per_step=6, steady_taps=80)
    return {"taps": taps, "steps": step_stats.aggregate_steps(taps, taps_averaged=4)}


@pytest.mark.parametrize("name", FIGURES)
def test_every_figure_declares_its_files_and_typed_options(name: str) -> None:
    module = importlib.import_module(f"analysis.figures.{name}")
    assert module.OUTPUTS and all(s.startswith(".") for s in module.OUTPUTS)
    for key, kind in option_types(name).items():
        assert figures._describe(kind), key  # a supported type: a value can be converted


def test_declared_outputs_are_the_stem_suffixes_and_the_named_files(tmp_path: Path) -> None:
    stem = tmp_path / "f"
    assert declared_outputs("fig5_histograms", stem) == [
        stem.with_suffix(s) for s in (".png", ".pdf", ".csv")
    ]
    assert declared_outputs("flat_measure", stem)[-1] == stem.with_suffix(".csv")
    assert declared_outputs("tap_movie", stem) == [stem.with_suffix(".gif")]
    strip = tmp_path / "other" / "strip.png"
    assert declared_outputs("tap_movie", stem, {"strip": str(strip)}) == [
        stem.with_suffix(".gif"),
        strip,
    ]


def test_text_options_draw_the_same_figure_as_typed_ones(
    tables: dict[str, pd.DataFrame], tmp_path: Path
) -> None:
    typed = fig5_histograms.draw(
        taps=tables["taps"], out=tmp_path / "typed", H=1.846, transient=None
    )
    text = draw_figure(
        "fig5_histograms",
        taps=tables["taps"],
        out=tmp_path / "text",
        options={"H": "1.846", "transient": "None"},
    )
    assert [p.name for p in text] == ["text.png", "text.pdf", "text.csv"]
    assert text[2].read_bytes() == typed[2].read_bytes()  # the fit table, number for number
    assert text[0].read_bytes() == typed[0].read_bytes()
    zero = draw_figure(
        "fig5_histograms", taps=tables["taps"], out=tmp_path / "zero", options={"transient": "0"}
    )
    assert (pd.read_csv(zero[2])["n"] == 2 * 80).all()  # transient=0 is the integer 0: none dropped


def test_bool_literal_int_and_tuple_options_convert(
    tables: dict[str, pd.DataFrame], tmp_path: Path
) -> None:
    written = draw_figure(
        "fig4_scaled",
        steps=tables["steps"],
        out=tmp_path / "f4",
        options={"direction": "all", "window": "3"},
    )
    assert [p.suffix for p in written] == [".png", ".pdf"] and written[0].stat().st_size > 1000
    written = draw_figure(
        "fig6_fluctuations", steps=tables["steps"], out=tmp_path / "f6", options={"exact": "FALSE"}
    )
    assert written[0].stat().st_size > 1000
    assert figures._convert("1.3, 1.5", option_types("fig2_analytic")["widths"]) == (1.3, 1.5)
    assert figures._convert("true", bool) is True and figures._convert("False", bool) is False
    assert figures._convert("None", option_types("tap_movie")["strip"]) is None
    assert figures._convert("a/b.png", option_types("tap_movie")["strip"]) == Path("a/b.png")


@pytest.mark.parametrize(
    ("name", "options", "message"),
    [
        (
            "fig4_scaled",
            {"colour": "red"},
            "figure fig4_scaled: unknown option colour= (its options: direction, window)",
        ),
        (
            "fig3_phi_gamma",
            {"window": "5"},
            "figure fig3_phi_gamma: unknown option window= (it takes no options)",
        ),
        (
            "fig4_scaled",
            {"window": "five"},
            "figure fig4_scaled: option window='five': expected an integer",
        ),
        (
            "fig4_scaled",
            {"window": "None"},
            "figure fig4_scaled: option window='None': expected an integer",
        ),
        (
            "fig4_scaled",
            {"direction": "sideways"},
            "figure fig4_scaled: option direction='sideways': expected one of down, up, all",
        ),
        (
            "fig6_fluctuations",
            {"exact": "yes"},
            "figure fig6_fluctuations: option exact='yes': expected true or false",
        ),
        (
            "fig5_histograms",
            {"H": "nan"},
            "figure fig5_histograms: option H='nan': expected a finite number",
        ),
        (
            "fig5_histograms",
            {"transient": "1.5"},
            "figure fig5_histograms: option transient='1.5': expected an integer or None",
        ),
        (
            "fig2_analytic",
            {"widths": "1.3,wide"},
            "figure fig2_analytic: option widths='1.3,wide': "
            "expected a comma-separated list, each a finite number",
        ),
        ("tap_movie", {}, "figure tap_movie: option movie= is required (a path)"),
        ("tap_movie", {"movie": ""}, "figure tap_movie: option movie='': expected a path"),
        ("nosuch", {}, "figure nosuch: no figure module analysis.figures.nosuch"),
        ("style", {}, "figure style: analysis.figures.style is not a figure (no draw and OUTPUTS)"),
        (
            "error_vs_cost",
            {},
            "figure error_vs_cost: analysis.figures.error_vs_cost is not a figure "
            "(no draw and OUTPUTS)",
        ),
        ("../tapcolumn", {}, "figure ../tapcolumn: no figure module analysis.figures.../tapcolumn"),
    ],
)
def test_bad_options_fail_in_one_line_naming_figure_and_option(
    name: str,
    options: dict[str, str],
    message: str,
    tables: dict[str, pd.DataFrame],
    tmp_path: Path,
) -> None:
    with pytest.raises(ValueError) as info:
        draw_figure(name, **tables, out=tmp_path / "x", options=options)
    assert str(info.value) == message
    assert list(tmp_path.iterdir()) == []  # rejected before anything is drawn


def test_a_figure_writing_an_undeclared_file_is_a_bug(
    tables: dict[str, pd.DataFrame], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(fig5_histograms, "OUTPUTS", (".png", ".pdf"))  # forget the csv
    with pytest.raises(RuntimeError, match=r"fig5_histograms wrote .*\.csv.* but declares"):
        draw_figure("fig5_histograms", taps=tables["taps"], out=tmp_path / "f5", options={})


def test_a_figure_s_own_errors_come_out_named(tmp_path: Path) -> None:
    with pytest.raises(ValueError) as info:
        draw_figure("fig3_phi_gamma", out=tmp_path / "f3", options={})
    assert str(info.value) == (
        "figure fig3_phi_gamma: fig3_phi_gamma needs a non-empty steps table (--steps)"
    )
    no_phi = pd.DataFrame({"H": [1.846], "tap": [0]})
    with pytest.raises(ValueError, match=r"^figure fig1_columns: missing column or key 'phi'$"):
        draw_figure("fig1_columns", taps=no_phi, out=tmp_path / "f1", options={})
