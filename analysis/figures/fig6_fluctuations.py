"""Fig. 6: volume fluctuations sigma_V^2 vs packing fraction phi, one panel per channel width H.

Reads the steps table. For every Gamma step (scene, direction, Gamma) each instance's sigma_V^2 is
the variance of its averaged taps pooled over cycles (``analysis.steps.pool_cycles``); a point is
the mean over instances against their mean phi, its error bar the standard deviation over instances
(none with one instance); with ``pool="all"`` a point pools every instance, cycle and branch of its
Gamma, error bars by jackknife over instances. Frictional red, frictionless blue; down-ramps
filled, up-ramps open. Solid black line: the large-N model, sigma_V^2 = N *
volume_variance_per_disk against phi_of_theta over the whole allowed range 0 < theta < 1/2 (paper
eq. 3); dashed grey: the exact finite-N canonical variance against the canonical mean phi (both
branches of lam_chi), which is what an N-disk column in the Edwards ensemble would show
(``analysis.model_curves``, ``analysis.ensemble_tests.exact_fluctuation_curve``). The arrow marks
phi_Smax.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from analysis import bowles_ashwin as ba  # noqa: E402
from analysis.ensemble_tests import exact_fluctuation_curve  # noqa: E402
from analysis.figures.style import save, width_panels  # noqa: E402
from analysis.model_curves import large_n_fluctuation_curve  # noqa: E402
from analysis.steps import fluctuations, pooled_fluctuations  # noqa: E402

FRICTION_COLOURS = {True: "red", False: "blue"}
EXACT_LABEL = "model, exact finite $N$"
OUTPUTS: tuple[str, ...] = (".png", ".pdf")
"""Every file ``draw`` writes: the stem ``out`` with these suffixes."""
READS = ("steps",)
"""The tables ``draw`` reads: the steps table only (tapcolumn figure never loads the taps)."""


def draw(
    steps: pd.DataFrame | None = None,
    taps: pd.DataFrame | None = None,
    *,
    out: Path,
    exact: bool = True,
    pool: Literal["cycles", "all"] = "cycles",
) -> list[Path]:
    """Draw Fig. 6 from the steps table; write out.png and out.pdf and return their paths.

    ``exact=False`` leaves out the finite-N canonical curve. ``pool="cycles"``: a point per
    instance-mean of cycle-pooled variances and branch, error bars the spread over instances
    (analysis.steps.fluctuations); ``pool="all"``: a point per Gamma from every instance, cycle
    and branch pooled, jackknife error bars over instances (analysis.steps.pooled_fluctuations).
    """
    if steps is None or steps.empty:
        raise ValueError("fig6_fluctuations needs a non-empty steps table (--steps)")
    out = Path(out)
    points = fluctuations(steps) if pool == "cycles" else pooled_fluctuations(steps)
    widths = sorted(points["H"].unique())
    with plt.rc_context({"font.size": 11, "legend.fontsize": 8.5}):
        fig, axes = width_panels(widths)
        ncols = axes.shape[1]
        for k, (ax, H) in enumerate(zip(axes.flat, widths, strict=False)):
            at_h = points[points["H"] == H]
            for (frictional, direction), c in sorted(
                at_h.groupby(["frictional", "direction"]), key=lambda kv: (not kv[0][0], kv[0][1])
            ):
                colour = FRICTION_COLOURS[bool(frictional)]
                ax.errorbar(
                    c["phi_mean"],
                    c["V_var"],
                    yerr=c["V_var_std"],
                    ls="",
                    marker="o",
                    ms=4.5,
                    color=colour,
                    mec=colour,
                    mfc="white" if direction == "up" else colour,
                    capsize=1.5,
                    lw=0.8,
                    label=f"{'frictional' if frictional else 'frictionless'}"
                    + ("" if direction == "both" else f", {direction}"),
                )
            data_hi = float(np.nanmax(at_h["V_var"] + at_h["V_var_std"].fillna(0.0)))
            curve_hi = 0.0
            for N in sorted(at_h["N"].unique()):
                large = large_n_fluctuation_curve(int(N), float(H))
                curve_hi = max(curve_hi, float(large["V_var"].max()))
                ax.plot(
                    large["phi"], large["V_var"], color="black", lw=1.2, label="model, large $N$"
                )
                if exact:
                    ex = exact_fluctuation_curve(int(N), float(H))
                    ax.plot(
                        ex["phi_mean"],
                        ex["V_var"],
                        color="0.45",
                        lw=1.1,
                        ls="--",
                        label=f"model, $N = {int(N)}$",
                    )
            lim = ba.phi_limits(float(H))
            top = 1.15 * max(curve_hi, data_hi)
            ax.set_ylim(0.0, top)
            ax.annotate(
                "",
                xy=(lim["phi_smax"], 0.0),
                xytext=(lim["phi_smax"], 0.22 * top),
                arrowprops={"arrowstyle": "-|>", "color": "green", "lw": 1.2},
            )
            ax.plot(
                [],
                [],
                marker=r"$\downarrow$",
                ms=9,
                color="green",
                ls="",
                label=r"$\phi_{S_{max}}$",
            )
            ax.set_xlim(lim["phi_min"] - 0.01, lim["phi_max"] + 0.01)
            ax.set_xlabel(r"$\phi$")
            ax.set_ylabel(r"$\sigma_V^2$ ($\sigma^4$)")
            ax.text(0.03, 0.96, f"({'abcdefgh'[k]}) $H = {H:g}$", transform=ax.transAxes, va="top")
        for ax in list(axes.flat)[len(widths) :]:
            ax.set_visible(False)
        handles, labels = axes.flat[0].get_legend_handles_labels()
        seen: dict[str, object] = {}
        for h, lab in zip(handles, labels, strict=True):
            seen.setdefault(EXACT_LABEL if lab.startswith("model, $N =") else lab, h)
        # data (frictional first) before the model's lines
        names = sorted(seen, key=lambda lab: (lab.startswith("model") or "phi" in lab, lab))
        fig.legend(
            [seen[n] for n in names],
            names,
            loc="outside lower center",
            ncols=2 * ncols,  # four entries do not fit under a single panel
            frameon=False,
        )
        return save(fig, out)
