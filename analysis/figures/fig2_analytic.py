"""Fig. 2: large-N entropy, compactivity and volume fluctuations of the Bowles-Ashwin model vs phi.

Pure theory (no tables): (a) S/(lambda N), (b) lambda*chi, (c) sigma_V^2/N against the packing
fraction for each channel width, with the loosest (up triangle) and densest (down triangle)
packings and arrows at phi_Smax, as in the paper's Fig. 2.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from analysis import bowles_ashwin as ba  # noqa: E402

COLOURS = ("black", "red", "blue", "green")  # the paper's order of widths
CHI_LIMIT = 1.0  # |lambda chi| (sigma^2) shown: chi diverges at phi_Smax, the rest is O(0.1-1)


def _branches(n: int = 2000) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    # theta on either side of THETA_SMAX; chi -> 0 only like 1/ln(theta) at the ends, so the ends
    # are sampled geometrically down to 1e-100 for the chi curves to reach the limit markers
    ends = np.geomspace(1e-100, 1e-2, n // 4)
    near_smax = np.geomspace(1e-7, 1e-2, n // 4)
    dense = np.unique(
        np.concatenate(
            [ends, np.linspace(1e-2, ba.THETA_SMAX - 1e-2, n), ba.THETA_SMAX - near_smax]
        )
    )
    loose = np.unique(
        np.concatenate(
            [
                ba.THETA_SMAX + near_smax,
                np.linspace(ba.THETA_SMAX + 1e-2, 0.5 - 1e-2, n),
                0.5 - ends,
            ]
        )
    )
    return dense, loose


def _arrow(ax: Axes, x: float, y: float, colour: str) -> None:
    # downward arrow with its tip at (x, y); a fixed length in points reads the same on log axes
    ax.annotate(
        "",
        xy=(x, y),
        xytext=(0, 20),
        textcoords="offset points",
        arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.0, "shrinkA": 0, "shrinkB": 1},
    )


def _limit_markers(ax: Axes, H: float, y: float | None) -> None:
    # phi_min (up) and phi_max (down) as black solid triangles; y=None puts them on the x axis
    lim = ba.phi_limits(H)
    transform = ax.get_xaxis_transform() if y is None else ax.transData
    yy = 0.0 if y is None else y
    kw = {"color": "black", "ms": 6, "transform": transform, "clip_on": False, "zorder": 5}
    ax.plot([lim["phi_min"]], [yy], marker="^", **kw)
    ax.plot([lim["phi_max"]], [yy], marker="v", **kw)


def draw(out: Path, widths: Sequence[float] = (1.28, 1.48, 1.78, 1.846), **_: object) -> list[Path]:
    """Draw Fig. 2 for channel widths ``widths`` (sigma); write out.png and out.pdf, return them."""
    out = Path(out)
    widths = [float(w) for w in widths]
    colours = [COLOURS[k % len(COLOURS)] for k in range(len(widths))]
    # 11 pt at 10.5 in wide stays >= 7 pt when the figure is set at the paper's text width
    with plt.rc_context({"font.size": 11, "legend.fontsize": 9}):
        fig, (ax_s, ax_chi, ax_var) = plt.subplots(1, 3, figsize=(10.5, 3.5), layout="constrained")
        dense, loose = _branches()
        for H, colour in zip(widths, colours, strict=True):
            lim = ba.phi_limits(H)
            for theta in (dense, loose):
                # two branches per curve: joining them would draw a false line at chi's divergence
                phi = ba.phi_of_theta(theta, H)
                ax_s.plot(phi, ba.entropy_per_disk(theta), color=colour, lw=1.4)
                ax_chi.plot(phi, ba.compactivity(theta, H), color=colour, lw=1.4)
                ax_var.plot(phi, ba.volume_variance_per_disk(theta, H), color=colour, lw=1.4)
            ax_s.plot([], [], color=colour, lw=1.4, label=f"$H = {H:g}$")
            var_smax = float(ba.volume_variance_per_disk(ba.THETA_SMAX, H))
            _arrow(ax_s, lim["phi_smax"], float(ba.entropy_per_disk(ba.THETA_SMAX)), colour)
            _arrow(ax_chi, lim["phi_smax"], 0.0, colour)
            _arrow(ax_var, lim["phi_smax"], var_smax, colour)
            var_max = float(ba.volume_variance_per_disk(ba.theta_sigma_max(H), H))
            ax_var.plot([lim["phi_sigma_max"]], [var_max], "o", mfc="white", mec=colour, ms=5)
            _limit_markers(ax_s, H, 0.0)
            _limit_markers(ax_chi, H, 0.0)
            _limit_markers(ax_var, H, None)  # sigma_V^2 -> 0 at the ends: off a log axis

        peaks = [float(ba.volume_variance_per_disk(ba.theta_sigma_max(H), H)) for H in widths]
        ax_s.set_ylim(0.0, 1.15 * float(ba.entropy_per_disk(ba.THETA_SMAX)))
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
        phis = [
            v for H in widths for v in (ba.phi_limits(H)["phi_min"], ba.phi_limits(H)["phi_max"])
        ]
        for ax, tag in zip((ax_s, ax_chi, ax_var), "abc", strict=True):
            ax.set_xlabel(r"$\phi$")
            ax.set_xlim(min(phis) - 0.015, max(phis) + 0.02)
            ax.text(0.03, 0.97, f"({tag})", transform=ax.transAxes, va="top")
        ax_s.legend(loc="upper right", frameon=False)

        written = [out.with_suffix(".png"), out.with_suffix(".pdf")]
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(written[0], dpi=200)
        fig.savefig(written[1])
        plt.close(fig)
    return written
