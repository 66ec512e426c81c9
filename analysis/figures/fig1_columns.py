"""Fig. 1: settled columns from the simulations, drawn to scale in their channels.

Reads the taps table only.  For every width H present, the tap of lowest and the tap of highest
packing fraction phi among all taps of that width (both frictions, every protocol) are drawn: disks
as circles of diameter 1 at their settled centres (``heights``, ``xs``), the side walls at x = 0 and
x = H, the base at y = 0.  Each gap between vertically consecutive disks is shaded over its local
volume, the band H x (y_{i+1} - y_i), as in the paper's Fig. 1: dark for a zigzag gap (branch vector
across the channel), light for a stacked gap (branch vector along a wall), orange for a gap that is
neither; the branch vector itself is drawn between the two centres.  The class is the table's
``gap_code`` (classified on the overlap-free geometry, see ``analysis.geometry.rigid_gaps``).
Each column is labelled with H, mu, Gamma, phi and its number M of stacked gaps.  The columns
are chosen by ``analysis.selection.extreme_columns``.

``columns_figure`` builds the figure (its artists carry gids: ``disk``, ``gap-<z|s|x>`` for the
shaded bands and ``branch-<z|s|x>`` for the branch vectors); ``draw`` saves it.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle, Patch, Rectangle  # noqa: E402

from analysis import geometry  # noqa: E402
from analysis.figures.style import save
from analysis.selection import extreme_columns

# shading of a gap's local volume, and its branch vector, by class
GAP_STYLE = {
    geometry.ZIGZAG: {
        "face": "#3b5b92",
        "alpha": 0.60,
        "line": "#13234a",
        "name": "zigzag (across)",
    },
    geometry.STACKED: {
        "face": "#a9c8ee",
        "alpha": 0.75,
        "line": "#2f6db5",
        "name": "stacked (along wall)",
    },
    geometry.OTHER: {"face": "#f4a261", "alpha": 0.75, "line": "#b5520b", "name": "neither"},
}
MARGIN = 0.35  # sigma of channel shown outside each wall
WALL = 0.22  # drawn wall thickness (sigma)
INCH_PER_SIGMA = 0.26
WHICH_LABEL = {"low": "low $\\phi$", "high": "high $\\phi$"}
OUTPUTS: tuple[str, ...] = (".png", ".pdf")
"""Every file ``draw`` writes: the stem ``out`` with these suffixes."""
READS = ("taps",)
TAPS_COLUMNS = ("scene", "H", "mu", "gamma", "phi", "n_stacked", "gap_code", "tap", "heights", "xs")
"""The taps columns ``draw`` uses; the list columns are read for the chosen taps only."""
TAPS_REDUCE = extreme_columns
"""Per partition, then over all: the chosen taps are the extremes of the partitions' extremes."""


def _fmt_mu(mu: float) -> str:
    if mu > 0 and mu < 1e-3:
        exponent = math.floor(math.log10(mu))
        mantissa = mu / 10.0**exponent
        head = "" if math.isclose(mantissa, 1.0) else f"{mantissa:g}\\times"
        return f"${head}10^{{{exponent}}}$"
    return f"{mu:g}"


def _label(row: pd.Series) -> str:
    return "\n".join(
        [
            WHICH_LABEL[row["which"]],
            f"$H = {row['H']:g}$",
            rf"$\mu$ = {_fmt_mu(float(row['mu']))}",
            rf"$\Gamma = {row['gamma']:.3g}$",
            rf"$\phi = {row['phi']:.3f}$",
            f"$M = {int(row['n_stacked'])}$",
        ]
    )


def draw_column(ax: plt.Axes, row: pd.Series, top: float) -> None:
    """One settled column in its channel, to scale (equal aspect), gaps shaded by class."""
    H = float(row["H"])
    y = np.asarray(row["heights"], dtype=float)
    x = np.asarray(row["xs"], dtype=float)
    order = np.argsort(y, kind="stable")
    y, x = y[order], x[order]
    code = str(row["gap_code"])
    if len(code) != len(y) - 1:
        raise ValueError(
            f"scene {row['scene']}, tap {row['tap']}: gap_code has {len(code)} letters "
            f"for {len(y)} disks"
        )
    for k, cls in enumerate(code):
        style = GAP_STYLE.get(cls, GAP_STYLE[geometry.OTHER])
        ax.add_patch(
            Rectangle(
                (0.0, y[k]),
                H,
                y[k + 1] - y[k],
                facecolor=style["face"],
                alpha=style["alpha"],
                edgecolor="none",
                zorder=1,
                gid=f"gap-{cls}",
            )
        )
        ax.add_line(
            Line2D(
                x[k : k + 2],
                y[k : k + 2],
                color=style["line"],
                lw=1.1,
                zorder=4,
                gid=f"branch-{cls}",
            )
        )
    for xi, yi in zip(x, y, strict=True):
        ax.add_patch(
            Circle(
                (xi, yi),
                0.5,
                facecolor="white",
                edgecolor="black",
                lw=0.6,
                alpha=0.9,
                zorder=3,
                gid="disk",
            )
        )
    # walls and base (drawn outside the channel [0, H] x [0, top])
    wall = {"facecolor": "0.35", "edgecolor": "none", "zorder": 2}
    ax.add_patch(Rectangle((-WALL, -WALL), WALL, top + WALL, **wall, gid="wall"))
    ax.add_patch(Rectangle((H, -WALL), WALL, top + WALL, **wall, gid="wall"))
    ax.add_patch(Rectangle((-WALL, -WALL), H + 2 * WALL, WALL, **wall, gid="base"))
    ax.set_xlim(-MARGIN, H + MARGIN)
    ax.set_ylim(-MARGIN, top)
    ax.set_aspect("equal")
    ax.set_xticks([0.0, H], ["0", f"{H:g}"])
    ax.tick_params(labelsize=7, length=2)
    ax.set_title(_label(row), fontsize=7, loc="left", pad=3)
    for side in ("top", "right", "left"):
        ax.spines[side].set_visible(False)


def columns_figure(taps: pd.DataFrame) -> plt.Figure:
    """The figure: a low-phi and a high-phi settled column of every width, side by side."""
    if taps is None or taps.empty:
        raise ValueError("fig1_columns needs a non-empty taps table (--taps)")
    chosen = extreme_columns(taps)
    top = max(float(np.max(h)) for h in chosen["heights"]) + 0.5 + MARGIN
    widths = [float(H) + 2 * MARGIN for H in chosen["H"]]
    fig_w = max(3.0, INCH_PER_SIGMA * sum(widths) * 1.35 + 0.6)
    fig_h = INCH_PER_SIGMA * top + 1.9 + (0.0 if fig_w >= 5.0 else 0.35)
    fig, axes = plt.subplots(
        1,
        len(chosen),
        figsize=(fig_w, fig_h),
        layout="constrained",
        squeeze=False,
        sharey=True,
        gridspec_kw={"width_ratios": widths},
    )
    for ax, (_, row) in zip(axes.flat, chosen.iterrows(), strict=True):
        draw_column(ax, row, top)
    axes.flat[0].set_ylabel(r"$y$ ($\sigma$)", fontsize=8)
    axes.flat[0].tick_params(axis="y", labelsize=7)
    handles = [
        Patch(facecolor=s["face"], alpha=s["alpha"], edgecolor=s["line"], label=s["name"])
        for s in GAP_STYLE.values()
    ]
    ncols = 3 if fig_w >= 5.0 else 1  # a narrow figure (one width) stacks its legend
    fig.legend(handles=handles, loc="outside lower center", ncols=ncols, fontsize=7, frameon=False)
    return fig


def draw(
    steps: pd.DataFrame | None = None, taps: pd.DataFrame | None = None, *, out: Path
) -> list[Path]:
    """Draw Fig. 1 from the taps table; write out.png and out.pdf and return their paths."""
    return save(columns_figure(taps), Path(out))
