"""Fig. 5: steady-state volume histograms at one width (default H = 1.846), one panel per Gamma.

Reads the taps table (protocol 'steady'; the first ``transient`` taps of every chain dropped, see
``analysis.steps.steady_taps``; instances pooled).  Frictional (black) and frictionless (red) taps
as normalised histograms over V (fraction of taps per bin; bins a quarter of the lattice spacing
V_{M+1} - V_M wide and centred on the allowed volumes, so a frictionless bar is the frequency of
its state M; ``analysis.volume_histograms``).  Blue line: exact finite-N canonical probabilities
Omega_M exp(-V_M/lam_chi)/Z at the maximum-likelihood lam_chi of the frictionless taps (value and
standard error in the legend; ``analysis.canonical_fits``).  Blue squares on the axis: the allowed
volumes V_M of the model.

``draw`` also writes ``analysis.canonical_fits.fit_table`` of all the steady taps (every
frictionless scene and Gamma, with a G-test p-value) to out.csv.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from analysis import bowles_ashwin as ba  # noqa: E402
from analysis import canonical_fits, volume_histograms  # noqa: E402
from analysis.figures.style import save  # noqa: E402
from analysis.selection import nearest_width  # noqa: E402
from analysis.steps import steady_taps  # noqa: E402

DEFAULT_H = 1.846
OUTPUTS: tuple[str, ...] = (".png", ".pdf", ".csv")
"""Every file ``draw`` writes: the stem ``out`` with these suffixes."""
READS = ("taps",)
TAPS_ROWS = {"protocol": "steady"}
TAPS_COLUMNS = (
    *("protocol", "run", "scene", "H", "N", "mu", "frictional"),
    *("gamma_nominal", "instance", "tap", "V"),
)
"""The taps ``draw`` uses: the steady chains' rows, these columns."""


def _fmt_lam(lam: float, err: float) -> str:
    if math.isnan(err):
        return rf"$\lambda\chi = {lam:.3g}$"
    return rf"$\lambda\chi = {lam:.2f} \pm {err:.2f}$"


def draw(
    steps: pd.DataFrame | None = None,
    taps: pd.DataFrame | None = None,
    *,
    out: Path,
    H: float = DEFAULT_H,
    transient: int | None = None,
) -> list[Path]:
    """Draw Fig. 5 from the taps table; write out.png, out.pdf and out.csv (the fit table).

    Returns the paths written.  ``H``: the width shown (sigma; a steady width within 1e-6);
    ``transient``: steady taps dropped per chain (None: ``analysis.steps.steady_taps``'s default).
    """
    if taps is None or taps.empty:
        raise ValueError("fig5_histograms needs a non-empty taps table (--taps)")
    out = Path(out)
    steady = steady_taps(taps, transient)
    if steady.empty:
        raise ValueError("fig5_histograms: the taps table has no steady-state rows")
    H = nearest_width(steady["H"], H, tol=1e-6)
    steady = steady[np.isclose(steady["H"], H)]
    pmfs = canonical_fits.fitted_pmfs(canonical_fits.fit_table(steady, transient=0))
    N = int(steady["N"].iloc[0])
    v_states = ba.allowed_states(N, H)["V"].to_numpy(float)
    edges = volume_histograms.lattice_edges(v_states, steady["V"])
    hist = volume_histograms.histogram_table(steady, edges)
    gammas = sorted(steady["gamma_nominal"].unique())
    ncols = len(gammas)
    with plt.rc_context({"font.size": 11, "legend.fontsize": 8.5}):
        fig, axes = plt.subplots(
            1,
            ncols,
            figsize=(3.9 * ncols, 3.6),
            layout="constrained",
            squeeze=False,
            sharey=True,
        )
        top = 0.0
        for k, (ax, g) in enumerate(zip(axes.flat, gammas, strict=True)):
            at_g = hist[hist["gamma_nominal"] == g]
            # frictionless filled underneath, frictional outlined on top: both stay visible
            styles = ((False, "red", "frictionless", True), (True, "black", "frictional", False))
            for frictional, colour, name, fill in styles:
                frac = at_g.loc[at_g["frictional"] == frictional, "fraction"].to_numpy(float)
                if frac.size:
                    top = max(top, float(frac.max()))
                    ax.stairs(
                        frac,
                        edges,
                        color=colour,
                        lw=1.2,
                        fill=fill,
                        alpha=0.45 if fill else 1.0,
                        label=name,
                    )
                    if fill:
                        ax.stairs(frac, edges, color=colour, lw=0.8)
            fit = pmfs[np.isclose(pmfs["gamma"], g)]
            fit = fit[fit["scene"] == fit["scene"].iloc[0]] if len(fit) else fit  # one scene
            if len(fit):
                lam, err = float(fit["lam_chi"].iloc[0]), float(fit["lam_chi_err"].iloc[0])
                top = max(top, float(fit["p"].max()))
                line = ax.plot(fit["V"], fit["p"], color="blue", lw=1.2, marker=".", ms=4)[0]
                ax.legend(
                    [line], [f"canonical, {_fmt_lam(lam, err)}"], loc="upper right", frameon=False
                )
            ax.plot(
                v_states,
                np.zeros_like(v_states),
                ls="",
                marker="s",
                ms=4,
                color="blue",
                clip_on=False,
                zorder=5,
                label="allowed $V_M$",
            )
            ax.set_xlim(edges[0], edges[-1])
            ax.set_xlabel(r"$V$ ($\sigma^2$)")
            ax.text(
                0.03, 0.97, f"({'abcdefgh'[k]}) $\\Gamma = {g:g}$", transform=ax.transAxes, va="top"
            )
        axes.flat[0].set_ylim(0.0, 1.3 * top)  # shared: headroom for the labels
        axes.flat[0].set_ylabel("fraction of taps")
        handles, labels = axes.flat[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), frameon=False)
        fig.suptitle(f"$H = {H:g}$, $N = {N}$", fontsize=11)
        written = save(fig, out)
    csv = out.with_suffix(".csv")
    canonical_fits.fit_table(taps, transient).to_csv(csv, index=False)
    return [*written, csv]
