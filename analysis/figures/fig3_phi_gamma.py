"""Fig. 3: mean packing fraction phi vs tap intensity Gamma, one panel per channel width H.

Reads the steps table.  Each point is the mean over cycles and instances of the per-step mean phi
(last ``taps_averaged`` taps of a Gamma step), error bar their standard error (none with a single
cycle x instance).  Frictional black, frictionless blue; down-ramps filled, up-ramps open.
Horizontal lines: the model's large-N phi_max (red), phi_min (blue) and phi_Smax (green).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from analysis import bowles_ashwin as ba  # noqa: E402
from analysis.figures.style import save, width_panels
from analysis.steps import ramp_curves  # noqa: E402

FRICTION_COLOURS = {True: "black", False: "blue"}
LIMIT_LINES = (
    ("phi_max", "red", r"$\phi_{max}$"),
    ("phi_min", "blue", r"$\phi_{min}$"),
    ("phi_smax", "green", r"$\phi_{S_{max}}$"),
)
GAMMA_LABEL = r"$\Gamma$ ($\sqrt{\sigma g}$)"
OUTPUTS: tuple[str, ...] = (".png", ".pdf")
"""Every file ``draw`` writes: the stem ``out`` with these suffixes."""
READS = ("steps",)
"""The tables ``draw`` reads: the steps table only (tapcolumn figure never loads the taps)."""


def _legend_rank(label: str) -> tuple[int, str]:
    # data first (frictional, then frictionless; down before up), then the model's lines
    names = [name for _, _, name in LIMIT_LINES]
    if label in names:
        return 2, str(names.index(label))
    return (0 if label.startswith("frictional,") else 1), label


def draw(
    steps: pd.DataFrame | None = None, taps: pd.DataFrame | None = None, *, out: Path
) -> list[Path]:
    """Draw Fig. 3 from the steps table; write out.png and out.pdf and return their paths."""
    if steps is None or steps.empty:
        raise ValueError("fig3_phi_gamma needs a non-empty steps table (--steps)")
    out = Path(out)
    curves = ramp_curves(steps)
    widths = sorted(curves["H"].unique())
    with plt.rc_context({"font.size": 11, "legend.fontsize": 8.5}):
        fig, axes = width_panels(widths)
        ncols = axes.shape[1]
        for k, (ax, H) in enumerate(zip(axes.flat, widths, strict=False)):
            for (frictional, direction), c in curves[curves["H"] == H].groupby(
                ["frictional", "direction"], sort=True
            ):
                colour = FRICTION_COLOURS[bool(frictional)]
                c = c.sort_values("gamma_nominal")
                label = f"{'frictional' if frictional else 'frictionless'}, {direction}"
                ax.errorbar(
                    c["gamma_nominal"],
                    c["phi_mean"],
                    yerr=c["phi_sem"],
                    color=colour,
                    marker="o",
                    ms=4.5,
                    lw=0.6,
                    capsize=1.5,
                    mfc=colour if direction == "down" else "white",
                    mec=colour,
                    label=label,
                )
            lim = ba.phi_limits(float(H))
            for key, colour, name in LIMIT_LINES:
                ax.axhline(lim[key], color=colour, lw=1.0, ls="--", label=name)
            ax.set_xlabel(GAMMA_LABEL)
            ax.set_ylabel(r"$\phi$")
            ax.set_xlim(left=0.0)
            ax.text(0.03, 0.96, f"({'abcdefgh'[k]}) $H = {H:g}$", transform=ax.transAxes, va="top")
        for ax in list(axes.flat)[len(widths) :]:
            ax.set_visible(False)
        handles, labels = axes.flat[0].get_legend_handles_labels()
        order = sorted(range(len(labels)), key=lambda i: _legend_rank(labels[i]))
        fig.legend(
            [handles[i] for i in order],
            [labels[i] for i in order],
            loc="outside lower center",
            ncols=2 * ncols,  # four entries do not fit under a single panel
            frameon=False,
        )
        return save(fig, out)
