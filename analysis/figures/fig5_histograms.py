"""Fig. 5: steady-state volume histograms at one width (default H = 1.846), one panel per Gamma.

Reads the taps table (protocol 'steady'; the first ``transient`` taps of every chain dropped, see
``analysis.steps.steady_taps``; instances pooled).  Frictional (black) and frictionless (red) taps
as normalised histograms over V (fraction of taps per bin; bins a quarter of the lattice spacing
V_{M+1} - V_M wide and centred on the allowed volumes, so a frictionless bar is the frequency of
its state M).  Blue line: exact finite-N canonical probabilities Omega_M exp(-V_M/lam_chi)/Z at the
maximum-likelihood lam_chi of the frictionless taps (value and standard error in the legend).
Blue squares on the axis: the allowed volumes V_M of the model.

``fit_table`` gives the fits of every (frictionless scene, Gamma) with a G-test p-value
(``analysis.ensemble_tests.canonical_gof``); ``draw`` writes it to out.csv.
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
from analysis import ensemble_tests as et  # noqa: E402
from analysis.figures.style import save
from analysis.steps import steady_taps  # noqa: E402

DEFAULT_H = 1.846
BINS_PER_STATE = 4
FIT_KEYS = ["run", "scene", "H", "N", "mu", "gamma_nominal"]


def _transient(value: object) -> int | None:
    return None if value is None or value == "None" else int(value)  # type: ignore[arg-type]


def fit_table(taps: pd.DataFrame, transient: int | None = None) -> pd.DataFrame:
    """Canonical fits of the frictionless steady taps, one row per (scene, Gamma).

    Columns: run, scene, H, N, mu, gamma (nominal), lam_chi and lam_chi_err (sigma^2), n, G, dof
    and p (G-test of the M histogram against the fitted canonical pmf).
    """
    steady = steady_taps(taps, transient)
    steady = steady[~steady["frictional"].astype(bool)]
    rows = []
    for key, grp in steady.groupby(FIT_KEYS, sort=True):
        gof = et.canonical_gof(grp["V"].to_numpy(float), int(key[3]), float(key[2]))
        rows.append(
            {
                **dict(zip(FIT_KEYS, key, strict=True)),
                "lam_chi": gof["lam_chi"],
                "lam_chi_err": gof["lam_chi_err"],
                "n": int(gof["n"]),
                "G": gof["G"],
                "dof": int(gof["dof"]),
                "p": gof["p"],
            }
        )
    table = pd.DataFrame(
        rows, columns=[*FIT_KEYS, "lam_chi", "lam_chi_err", "n", "G", "dof", "p"]
    ).rename(columns={"gamma_nominal": "gamma"})
    return table


def _pick_width(steady: pd.DataFrame, H: float) -> float:
    widths = np.sort(steady["H"].unique())
    if widths.size == 0:
        raise ValueError("fig5_histograms: the taps table has no steady-state rows")
    near = widths[np.argmin(np.abs(widths - H))]
    if abs(near - H) > 1e-6:
        raise ValueError(f"fig5_histograms: no steady taps at H={H:g} (have {widths.tolist()})")
    return float(near)


def _fmt_lam(lam: float, err: float) -> str:
    if math.isnan(err):
        return rf"$\lambda\chi = {lam:.3g}$"
    return rf"$\lambda\chi = {lam:.2f} \pm {err:.2f}$"


def draw(
    steps: pd.DataFrame | None = None,
    taps: pd.DataFrame | None = None,
    *,
    out: Path,
    H: float | str = DEFAULT_H,
    transient: int | str | None = None,
    **options: object,
) -> list[Path]:
    """Draw Fig. 5 from the taps table; write out.png, out.pdf and out.csv (``fit_table``).

    Returns the paths of the figure files.  ``transient``: steady taps dropped per chain (None:
    ``analysis.steps.steady_taps``'s default).
    """
    if taps is None or taps.empty:
        raise ValueError("fig5_histograms needs a non-empty taps table (--taps)")
    out = Path(out)
    transient = _transient(transient)
    steady = steady_taps(taps, transient)
    H = _pick_width(steady, float(H))
    steady = steady[np.isclose(steady["H"], H)]
    fits = fit_table(steady, transient=0)
    N = int(steady["N"].iloc[0])
    states = ba.allowed_states(N, H)
    v_states = states["V"].to_numpy(float)
    spacing = float(v_states[1] - v_states[0]) if len(v_states) > 1 else 1.0
    width = spacing / BINS_PER_STATE
    lo = min(v_states[0], steady["V"].min()) - spacing / 2
    hi = max(v_states[-1], steady["V"].max()) + spacing / 2
    # edges half a bin either side of every allowed volume (lattice points at bin centres)
    k_lo = math.floor((lo - v_states[0]) / width) - 0.5
    edges = v_states[0] + width * np.arange(k_lo, (hi - v_states[0]) / width + 1.0)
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
            at_g = steady[steady["gamma_nominal"] == g]
            # frictionless filled underneath, frictional outlined on top: both stay visible
            styles = ((False, "red", "frictionless", True), (True, "black", "frictional", False))
            for frictional, colour, name, fill in styles:
                v = at_g.loc[at_g["frictional"].astype(bool) == frictional, "V"].to_numpy(float)
                if v.size:
                    counts, _ = np.histogram(v, bins=edges)
                    frac = counts / v.size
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
            fit = fits[np.isclose(fits["gamma"], g)]
            if len(fit) and np.isfinite(fit["lam_chi"].iloc[0]) and fit["lam_chi"].iloc[0] != 0:
                lam, err = float(fit["lam_chi"].iloc[0]), float(fit["lam_chi_err"].iloc[0])
                pmf = ba.canonical_pmf(N, H, lam)
                top = max(top, float(pmf.max()))
                line = ax.plot(v_states, pmf, color="blue", lw=1.2, marker=".", ms=4)[0]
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
    fit_table(taps, transient).to_csv(out.with_suffix(".csv"), index=False)
    return written
