"""Mean phi and sigma_V^2 of two engines tapping the same scenes, per Gamma (cross-engine check)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

MARKERS = {"liggghts": "o", "lammps": "s"}
OFFSETS = {"liggghts": -0.08, "lammps": 0.08}  # of Gamma / 5: the engines' points side by side


def cross_engine(rows: pd.DataFrame, path: Path) -> None:
    """2 x 2 panels (phi, sigma_V^2 by width) with 1 s.e. error bars; LAMMPS open markers."""
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5), sharex=True)
    scenes = sorted({(h, mu) for h, mu in zip(rows.H, rows.mu, strict=True)}, reverse=True)
    widths = sorted(set(rows.H), reverse=True)[:2]
    for i, (h, mu) in enumerate(scenes):
        col = widths.index(h) if h in widths else 1
        for eng in sorted(set(rows.engine), key=list(MARKERS).index):
            sel = rows[(rows.H == h) & (rows.mu == mu) & (rows.engine == eng)].sort_values("gamma")
            kw = dict(
                color=f"C{i}",
                marker=MARKERS.get(eng, "^"),
                capsize=2,
                lw=1,
                mfc="none" if eng == "lammps" else f"C{i}",
                label=f"H={h:g}, mu={mu:g}, {eng}",
            )
            x = sel.gamma + OFFSETS.get(eng, 0.0) * sel.gamma / 5
            axes[0, col].errorbar(x, sel.phi_mean, sel.phi_se, **kw)
            axes[1, col].errorbar(x, sel.V_var, sel.V_var_se, **kw)
    gammas = sorted(set(rows.gamma))
    for j, h in enumerate(widths):
        axes[0, j].set_title(f"H = {h:g}")
    for j in range(2):
        axes[0, j].set_ylabel(r"$\langle\phi\rangle$")
        axes[1, j].set_ylabel(r"$\sigma_V^2$")
        axes[1, j].set_xlabel(r"$\Gamma$")
        axes[1, j].set_xscale("log")
        axes[1, j].set_xticks(gammas, [f"{g:g}" for g in gammas])
        axes[1, j].minorticks_off()
        if axes[0, j].get_legend_handles_labels()[0]:
            axes[0, j].legend(fontsize=6)
    fig.suptitle("LIGGGHTS (filled) vs LAMMPS (open), same scene and preset; error bars 1 SE")
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)
