"""Fig. 2: large-N entropy, compactivity and volume fluctuations of the Bowles-Ashwin model vs phi.

Pure theory (no tables): (a) S/(lambda N), (b) lambda*chi, (c) sigma_V^2/N against the packing
fraction for each channel width, with the loosest (up triangle) and densest (down triangle)
packings and arrows at phi_Smax, as in the paper's Fig. 2.  The curves and their marked points
are ``analysis.model_curves.large_n_curves`` and ``landmarks``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402

from analysis import model_curves  # noqa: E402
from analysis.figures.style import save  # noqa: E402

COLOURS = ("black", "red", "blue", "green")  # the paper's order of widths
CHI_LIMIT = 1.0  # |lambda chi| (sigma^2) shown: chi diverges at phi_Smax, the rest is O(0.1-1)
WIDTHS = (1.28, 1.48, 1.78, 1.846)
OUTPUTS: tuple[str, ...] = (".png", ".pdf")
"""Every file ``draw`` writes: the stem ``out`` with these suffixes."""
READS: tuple[str, ...] = ()
"""No table: the figure is the exact model's."""


def _arrow(ax: Axes, x: float, y: float, colour: str) -> None:
    # downward arrow with its tip at (x, y); a fixed length in points reads the same on log axes
    ax.annotate(
        "",
        xy=(x, y),
        xytext=(0, 20),
        textcoords="offset points",
        arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.0, "shrinkA": 0, "shrinkB": 1},
    )


def _limit_markers(ax: Axes, marks: dict[str, float], y: float | None) -> None:
    # phi_min (up) and phi_max (down) as black solid triangles; y=None puts them on the x axis
    transform = ax.get_xaxis_transform() if y is None else ax.transData
    yy = 0.0 if y is None else y
    kw = {"color": "black", "ms": 6, "transform": transform, "clip_on": False, "zorder": 5}
    ax.plot([marks["phi_min"]], [yy], marker="^", **kw)
    ax.plot([marks["phi_max"]], [yy], marker="v", **kw)


def draw(
    out: Path,
    *,
    steps: pd.DataFrame | None = None,
    taps: pd.DataFrame | None = None,
    widths: tuple[float, ...] = WIDTHS,
) -> list[Path]:
    """Draw Fig. 2 for channel widths ``widths`` (sigma); write out.png and out.pdf, return them.

    The tables are not read (the figure is pure theory).
    """
    widths = tuple(float(w) for w in widths)
    colours = [COLOURS[k % len(COLOURS)] for k in range(len(widths))]
    marks = {H: model_curves.landmarks(H) for H in widths}
    # 11 pt at 10.5 in wide stays >= 7 pt when the figure is set at the paper's text width
    with plt.rc_context({"font.size": 11, "legend.fontsize": 9}):
        fig, (ax_s, ax_chi, ax_var) = plt.subplots(1, 3, figsize=(10.5, 3.5), layout="constrained")
        for H, colour in zip(widths, colours, strict=True):
            mark = marks[H]
            curves = model_curves.large_n_curves(H)
            for branch in ("dense", "loose"):
                c = curves[curves["branch"] == branch]
                ax_s.plot(c["phi"], c["S_per_disk"], color=colour, lw=1.4)
                ax_chi.plot(c["phi"], c["lam_chi"], color=colour, lw=1.4)
                ax_var.plot(c["phi"], c["V_var_per_disk"], color=colour, lw=1.4)
            ax_s.plot([], [], color=colour, lw=1.4, label=f"$H = {H:g}$")
            _arrow(ax_s, mark["phi_smax"], mark["S_smax"], colour)
            _arrow(ax_chi, mark["phi_smax"], 0.0, colour)
            _arrow(ax_var, mark["phi_smax"], mark["V_var_smax"], colour)
            ax_var.plot(
                [mark["phi_sigma_max"]], [mark["V_var_max"]], "o", mfc="white", mec=colour, ms=5
            )
            _limit_markers(ax_s, mark, 0.0)
            _limit_markers(ax_chi, mark, 0.0)
            _limit_markers(ax_var, mark, None)  # sigma_V^2 -> 0 at the ends: off a log axis

        peaks = [marks[H]["V_var_max"] for H in widths]
        ax_s.set_ylim(0.0, 1.15 * marks[widths[0]]["S_smax"])
        ax_s.set_ylabel(r"$S/\lambda N$")
        ax_chi.set_ylim(-CHI_LIMIT, CHI_LIMIT)
        ax_chi.axhline(0.0, color="0.6", lw=0.6, zorder=0)
        ax_chi.set_ylabel(r"$\lambda\chi$ ($\sigma^2$)")
        ax_var.set_yscale("log")  # the widths' peaks span more than two decades
        ax_var.set_ylim(0.05 * min(peaks), 4.0 * max(peaks))
        ax_var.set_ylabel(r"$\sigma_V^2/N$ ($\sigma^4$)")
        ax_var.plot([], [], "o", mfc="white", mec="black", ms=5, ls="", label=r"max $\sigma_V^2$")
        ax_var.plot(
            [], [], marker=r"$\downarrow$", ms=9, color="black", ls="", label=r"$\phi_{S_{max}}$"
        )
        ax_var.legend(loc="upper right", frameon=False, handletextpad=0.2)
        phis = [v for H in widths for v in (marks[H]["phi_min"], marks[H]["phi_max"])]
        for ax, tag in zip((ax_s, ax_chi, ax_var), "abc", strict=True):
            ax.set_xlabel(r"$\phi$")
            ax.set_xlim(min(phis) - 0.015, max(phis) + 0.02)
            ax.text(0.03, 0.97, f"({tag})", transform=ax.transAxes, va="top")
        ax_s.legend(loc="upper right", frameon=False)
        return save(fig, Path(out))
