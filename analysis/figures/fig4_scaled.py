"""Fig. 4: scaled packing fraction phi' vs scaled tap intensity Gamma' for every scene on one plot.

Reads the steps table.  Each scene's curve is the mean phi(Gamma) of ``ramp_curves`` (over cycles
and instances) of the down-ramps by default (``direction=up`` or ``direction=all``, pooling both
ramps, on request), scaled with its own extremes, phi' = (phi - min phi)/(max phi - min phi), and
Gamma' = Gamma/Gamma_min, where Gamma_min is the Gamma of the curve's phi minimum located by a
least-squares parabola through the 5 points (in Gamma order) around the lowest mean phi, falling
back to the Gamma of the lowest mean phi when the parabola opens downward or its vertex leaves
those points (``analysis.scaling.locate_minimum``; the plotted table is
``analysis.scaling.scaled_ramp_curves``).  Widths black, red, blue, green in increasing
H; frictional filled, frictionless open symbols.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.ticker import FixedLocator, FormatStrFormatter, NullFormatter  # noqa: E402

from analysis.figures.style import save
from analysis.scaling import WINDOW, Direction, scaled_ramp_curves  # noqa: E402

COLOURS = ("black", "red", "blue", "green")  # the paper's order of widths
MARKERS = ("o", "s", "^", "D")
OUTPUTS: tuple[str, ...] = (".png", ".pdf")
"""Every file ``draw`` writes: the stem ``out`` with these suffixes."""
READS = ("steps",)
"""The tables ``draw`` reads: the steps table only (tapcolumn figure never loads the taps)."""


def draw(
    steps: pd.DataFrame | None = None,
    taps: pd.DataFrame | None = None,
    *,
    out: Path,
    direction: Direction = "down",
    window: int = WINDOW,
) -> list[Path]:
    """Draw Fig. 4 from the steps table; write out.png and out.pdf and return their paths.

    ``direction``: the ramps drawn ('down', 'up', or 'all' for both pooled); ``window``: points
    of the parabola that locates each curve's minimum.
    """
    if steps is None or steps.empty:
        raise ValueError("fig4_scaled needs a non-empty steps table (--steps)")
    out = Path(out)
    table = scaled_ramp_curves(steps, direction, window)
    widths = sorted(table["H"].unique())
    with plt.rc_context({"font.size": 11, "legend.fontsize": 8.5}):
        fig, ax = plt.subplots(figsize=(7.2, 4.4), layout="constrained")
        groups = sorted(table.groupby(["H", "frictional"]), key=lambda kv: (kv[0][0], not kv[0][1]))
        for (H, frictional), c in groups:  # frictional first within a width
            k = widths.index(H)
            colour = COLOURS[k % len(COLOURS)]
            for _, curve in c.groupby("scene", sort=True):
                curve = curve.sort_values("gamma_scaled")
                ax.plot(
                    curve["gamma_scaled"],
                    curve["phi_scaled"],
                    color=colour,
                    lw=0.7,
                    marker=MARKERS[k % len(MARKERS)],
                    ms=5,
                    mec=colour,
                    mfc=colour if frictional else "white",
                    label=f"$H = {H:g}$, {'frictional' if frictional else 'frictionless'}",
                )
        ax.axvline(1.0, color="0.6", lw=0.6, zorder=0)
        ax.set_xscale("log")  # Gamma' = 1/2 and 2 sit symmetrically about the minimum
        ax.xaxis.set_major_locator(FixedLocator([0.1, 0.2, 0.5, 1, 2, 5, 10, 20]))
        ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(r"$\Gamma' = \Gamma/\Gamma_{min}$")
        ax.set_ylabel(r"$\phi' = (\phi - \min\phi)/(\max\phi - \min\phi)$")
        ax.set_ylim(-0.05, 1.12)
        fig.legend(loc="outside right upper", frameon=False)
        ax.set_title(f"{'both ramps' if direction == 'all' else direction + '-ramps'}", fontsize=10)
        return save(fig, out)
