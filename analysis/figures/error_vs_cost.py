"""Error against cost of the accuracy studies' settings, with the Pareto front and the target."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

TARGET = 0.002  # issue 6's accuracy target for mean phi


def error_vs_cost(
    cost: Sequence[float],
    error: Sequence[float],
    on_front: Sequence[bool],
    labels: Sequence[str],
    path: Path,
    xlabel: str,
    ylabel: str,
    error_bars: Sequence[float] | None = None,
) -> None:
    """Log-log scatter of the settings (front in red, joined), the target line, saved to path."""
    cost, error, on_front = np.asarray(cost), np.asarray(error), np.asarray(on_front, bool)
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for i, (x, y, front, label) in enumerate(zip(cost, error, on_front, labels, strict=True)):
        yerr = None if error_bars is None else error_bars[i]
        ax.errorbar(x, y, yerr=yerr, fmt="o", color="C3" if front else "C0", ms=5)
        ax.annotate(
            label,
            (x, y),
            fontsize=7,
            xytext=(4, 3 - 12 * (i % 2)),  # alternate above and below: neighbours stay legible
            textcoords="offset points",
        )
    order = np.argsort(cost[on_front])
    ax.plot(cost[on_front][order], error[on_front][order], "C3-", lw=1, label="Pareto front")
    ax.axhline(TARGET, color="grey", ls=":", label=rf"$|\Delta\phi| = {TARGET}$")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)
