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
frictionless scene and Gamma, with a G-test p-value) to out.csv.  ``panels``, ``volume_panel`` and
``finish_panels`` draw the panels; analysis.figures.fig5_pours draws the many-pour study's with
them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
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


# frictionless filled underneath, frictional outlined on top: both stay visible
STYLES = ((False, "red", "frictionless", True), (True, "black", "frictional", False))
RC = {"font.size": 11, "legend.fontsize": 8.5}


def panels(nrows: int, ncols: int) -> tuple[plt.Figure, np.ndarray]:
    """The figure and its nrows x ncols axes (never squeezed), y shared, at the paper's size."""
    with plt.rc_context(RC):
        return plt.subplots(
            nrows,
            ncols,
            figsize=(3.9 * ncols, 3.6 * nrows),
            layout="constrained",
            squeeze=False,
            sharey=True,
        )


def volume_panel(
    ax: plt.Axes,
    edges: np.ndarray,
    v_states: np.ndarray,
    fractions: dict[bool, np.ndarray],
    line: tuple | None,
    tag: str,
) -> float:
    """One Fig. 5 panel: the fraction of taps per bin (``fractions``: frictional -> one value
    per bin of ``edges``, sigma^2; a missing or empty one is not drawn), the canonical pmf
    ``line`` = (V_M, p_M, legend text) if given, the allowed volumes ``v_states`` as squares on
    the axis, and ``tag`` in the corner. Returns the highest value drawn."""
    top = 0.0
    with plt.rc_context(RC):
        for frictional, colour, name, fill in STYLES:
            frac = np.asarray(fractions.get(frictional, []), dtype=float)
            if not frac.size:
                continue
            top = max(top, float(frac.max()))
            alpha = 0.45 if fill else 1.0
            ax.stairs(frac, edges, color=colour, lw=1.2, fill=fill, alpha=alpha, label=name)
            if fill:
                ax.stairs(frac, edges, color=colour, lw=0.8)
        if line is not None:
            v, p, text = line
            top = max(top, float(np.max(p)))
            drawn = ax.plot(v, p, color="blue", lw=1.2, marker=".", ms=4)[0]
            ax.legend([drawn], [text], loc="upper right", frameon=False)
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
        ax.text(0.03, 0.97, tag, transform=ax.transAxes, va="top")
    return top


def finish_panels(
    fig: plt.Figure,
    axes: np.ndarray,
    top: float,
    title: str,
    out: Path,
    rows: Sequence[str] = (),
) -> list[Path]:
    """Shared y range with headroom for the labels, one legend of every series drawn, the
    title, ``rows`` (one name per row of panels, if given) before the y label; writes out.png
    and out.pdf (``style.save``) and returns their paths."""
    with plt.rc_context(RC):
        axes.flat[0].set_ylim(0.0, 1.3 * top)
        for i, ax in enumerate(axes[:, 0]):
            name = f"{rows[i]}\n" if i < len(rows) else ""
            ax.set_ylabel(f"{name}fraction of taps")
        labels: dict[str, object] = {}
        for ax in axes.flat:
            for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
                labels.setdefault(label, handle)
        fig.legend(
            list(labels.values()),
            list(labels),
            loc="outside lower center",
            ncols=len(labels),
            frameon=False,
        )
        fig.suptitle(title, fontsize=11)
        return save(fig, out)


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
    fig, axes = panels(1, len(gammas))
    top = 0.0
    for k, (ax, g) in enumerate(zip(axes.flat, gammas, strict=True)):
        at_g = hist[hist["gamma_nominal"] == g]
        fractions = {
            frictional: at_g.loc[at_g["frictional"] == frictional, "fraction"].to_numpy(float)
            for frictional in (False, True)
        }
        fit = pmfs[np.isclose(pmfs["gamma"], g)]
        fit = fit[fit["scene"] == fit["scene"].iloc[0]] if len(fit) else fit  # one scene
        line = None
        if len(fit):
            lam, err = float(fit["lam_chi"].iloc[0]), float(fit["lam_chi_err"].iloc[0])
            line = (fit["V"], fit["p"], f"canonical, {_fmt_lam(lam, err)}")
        tag = f"({'abcdefgh'[k]}) $\\Gamma = {g:g}$"
        top = max(top, volume_panel(ax, edges, v_states, fractions, line, tag))
    written = finish_panels(fig, axes, top, f"$H = {H:g}$, $N = {N}$", out)
    csv = out.with_suffix(".csv")
    canonical_fits.fit_table(taps, transient).to_csv(csv, index=False)
    return [*written, csv]
