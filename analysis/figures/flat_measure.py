"""Beyond the paper: are tapped frictionless columns an Edwards ensemble, state by state?

Reads the taps table; uses frictionless taps only, of the steady chains by default (first
``transient`` taps of each chain dropped, see ``analysis.steps.steady_taps``) or, with
``protocol=ramp``, the last ``taps_averaged`` taps of every ramp step; taps are pooled over
instances (and ramp directions and cycles) per (scene, Gamma).

(a) Fraction of settled columns whose every gap is a model value (on-model) and whose gap
    sequence is one of the model's stable arrangements, vs Gamma, every frictionless scene.
(b) Distribution of n_stacked (gaps nearer to stacked than to zigzag) at each Gamma, one scene
    (``H``, default 1.846).
(c) Where the stacked gaps sit: observed fraction of taps with gap k stacked (symbols) vs the flat
    measure's prediction given each tap's M (lines), same scene.
(d) p-values per (scene, Gamma) of the flat-measure position test, the 's?s' pair test and the
    G-test of the canonical M histogram at the fitted lam_chi (``analysis.ensemble_tests``), with
    the 0.01 level.  p = 0 (e.g. an arrangement the model forbids) is drawn at the axis floor.

``draw`` also writes the table behind (a) and (d) (``ensemble_tests.ensemble_table``) to out.csv;
(b) and (c) are ``ensemble_tests.n_stacked_fractions`` and ``stacked_profiles``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from analysis import ensemble_tests as et  # noqa: E402
from analysis import selection  # noqa: E402
from analysis.figures.style import save  # noqa: E402

DEFAULT_H = 1.846
COLOURS = ("black", "red", "blue", "green")  # the paper's order of widths
P_FLOOR = 1e-12
TESTS = (
    ("position_p", "o", "positions"),
    ("pair_p", "s", "'s?s' pairs"),
    ("gof_p", "^", "canonical G"),
)
OUTPUTS: tuple[str, ...] = (".png", ".pdf", ".csv")
"""Every file ``draw`` writes: the stem ``out`` with these suffixes."""
READS = ("taps",)
TAPS_COLUMNS = (
    *("protocol", "run", "scene", "H", "N", "mu", "frictional", "instance", "tap"),
    *("cycle", "step", "direction", "gamma_nominal", "V", "gap_code", "on_model", "n_stacked"),
)
"""The taps columns ``draw`` uses."""


def TAPS_ROWS(protocol: selection.Protocol = "steady", **_: object) -> dict[str, object]:  # noqa: N802
    """The taps ``draw`` uses with these options: the frictionless ones of one protocol."""
    return {"protocol": protocol, "frictional": False}


def draw(
    steps: pd.DataFrame | None = None,
    taps: pd.DataFrame | None = None,
    *,
    out: Path,
    protocol: selection.Protocol = "steady",
    H: float = DEFAULT_H,
    transient: int | None = None,
    taps_averaged: int = 30,
    max_gammas: int = 6,
) -> list[Path]:
    """Draw the flat-measure figure from the taps table; write out.png, out.pdf and out.csv.

    Returns the paths written.  The taps are ``analysis.selection.frictionless_taps(taps,
    protocol, transient, taps_averaged)``; panels (b) and (c) show the width nearest ``H`` and at
    most ``max_gammas`` Gamma values, evenly spread over those present; (a), (d) and the table
    have all of them.
    """
    if taps is None or taps.empty:
        raise ValueError("flat_measure needs a non-empty taps table (--taps)")
    out = Path(out)
    chosen = selection.frictionless_taps(taps, protocol, transient, taps_averaged)
    if chosen.empty:
        raise ValueError(f"flat_measure: no frictionless {protocol} taps in the taps table")
    table = et.ensemble_table(chosen)
    widths = sorted(table["H"].unique())
    H_show = selection.nearest_width(widths, H)
    one = chosen[np.isclose(chosen["H"], H_show)]
    gammas = selection.evenly_spread(sorted(one["gamma_nominal"].unique()), max_gammas)
    fractions = et.n_stacked_fractions(one)
    profiles = et.stacked_profiles(one)
    cmap = plt.get_cmap("viridis")
    shade = {g: cmap(i / max(len(gammas) - 1, 1) * 0.9) for i, g in enumerate(gammas)}

    with plt.rc_context({"font.size": 11, "legend.fontsize": 8}):
        fig, axes = plt.subplots(2, 2, figsize=(10.0, 7.6), layout="constrained")
        ax_a, ax_b, ax_c, ax_d = axes.flat

        for (_, H_s), rows in table.groupby(["scene", "H"], sort=True):
            colour = COLOURS[widths.index(H_s) % len(COLOURS)]
            rows = rows.sort_values("gamma_nominal")
            ax_a.plot(
                rows["gamma_nominal"],
                rows["on_model_fraction"],
                "o-",
                color=colour,
                ms=4,
                lw=0.8,
                label=f"$H = {H_s:g}$ on-model",
            )
            ax_a.plot(
                rows["gamma_nominal"],
                rows["stable_fraction"],
                "o--",
                color=colour,
                ms=4,
                lw=0.8,
                mfc="white",
                label=f"$H = {H_s:g}$ stable",
            )
            for key, marker, _ in TESTS:
                p = rows[key].clip(lower=P_FLOOR)
                ax_d.plot(
                    rows["gamma_nominal"],
                    p,
                    marker=marker,
                    ls="",
                    color=colour,
                    ms=5,
                    mfc="white" if key != "gof_p" else colour,
                )
        ax_a.set_ylim(-0.03, 1.25)  # headroom for the legend above the usual 1.0
        ax_a.set_xlabel(r"$\Gamma$ ($\sqrt{\sigma g}$)")
        ax_a.set_ylabel("fraction of taps")
        ax_a.legend(loc="upper center", frameon=False, ncols=2)

        for g in gammas:
            d = fractions[fractions["gamma_nominal"] == g]
            ax_b.plot(
                d["n_stacked"],
                d["fraction"],
                "o-",
                color=shade[g],
                ms=4,
                lw=1.0,
                label=f"$\\Gamma = {g:g}$",
            )
            prof = profiles[profiles["gamma_nominal"] == g]
            if len(prof):
                ax_c.plot(prof["position"] + 1, prof["expected"], "-", color=shade[g], lw=1.2)
                ax_c.plot(
                    prof["position"] + 1,
                    prof["observed"],
                    "o",
                    color=shade[g],
                    ms=4,
                    label=f"$\\Gamma = {g:g}$",
                )
        ax_b.set_xlabel(r"$n_{stacked}$ (stacked gaps per column)")
        ax_b.set_ylabel("fraction of taps")
        ax_b.set_ylim(0.0, 1.3 * ax_b.get_ylim()[1])
        ax_b.legend(loc="upper right", frameon=False, ncols=2)
        ax_c.plot([], [], "-", color="0.4", label="flat measure")
        ax_c.plot([], [], "o", color="0.4", label="observed")
        ax_c.set_xlabel("gap index from the bottom")
        ax_c.set_ylabel("P(gap stacked)")
        ax_c.set_ylim(0.0, 1.45 * ax_c.get_ylim()[1])
        ax_c.legend(loc="upper center", frameon=False, ncols=3)

        ax_d.axhline(0.01, color="0.5", lw=0.8, ls=":")
        ax_d.set_yscale("log")
        finite = table[[k for k, _, _ in TESTS]].to_numpy(float)
        low = np.nanmin(finite) if np.isfinite(finite).any() else 1.0
        ax_d.set_ylim(min(max(low, P_FLOOR) / 10.0, 1e-3), 10.0)
        ax_d.set_xlabel(r"$\Gamma$ ($\sqrt{\sigma g}$)")
        ax_d.set_ylabel("p-value")
        for key, marker, name in TESTS:
            ax_d.plot(
                [],
                [],
                marker=marker,
                ls="",
                color="0.3",
                mfc="white" if key != "gof_p" else "0.3",
                label=name,
            )
        for H_s in widths:
            ax_d.plot(
                [],
                [],
                ls="-",
                color=COLOURS[widths.index(H_s) % len(COLOURS)],
                label=f"$H = {H_s:g}$",
            )
        ax_d.legend(loc="upper center", frameon=False, ncols=3)
        titles = (
            "(a) settled columns on the model",
            f"(b) stacked gaps, $H = {H_show:g}$",
            f"(c) stacked-gap positions, $H = {H_show:g}$",
            "(d) ensemble tests",
        )
        for ax, title in zip(axes.flat, titles, strict=True):
            ax.set_title(title, loc="left", fontsize=10.5)
        fig.suptitle(f"frictionless {protocol} taps", fontsize=11)
        written = save(fig, out)
    csv = out.with_suffix(".csv")
    table.to_csv(csv, index=False)
    return [*written, csv]
