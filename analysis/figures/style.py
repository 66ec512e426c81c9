"""What every figure shares: writing PNG and PDF, and the axis labels with units."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

GAMMA_LABEL = r"$\Gamma$ ($\sqrt{\sigma g}$)"


def width_panels(widths: list[float]) -> tuple[plt.Figure, object]:
    """One panel per channel width, two columns, at paper size (axes array, never squeezed)."""
    ncols = min(2, len(widths))
    nrows = math.ceil(len(widths) / ncols)
    return plt.subplots(
        nrows, ncols, figsize=(4.6 * ncols, 3.6 * nrows), layout="constrained", squeeze=False
    )


def save(fig: plt.Figure, out: Path) -> list[Path]:
    """Write out.png (200 dpi) and out.pdf, close the figure, return both paths.

    The PDF carries no creation date, so rebuilding a figure from the same table gives the
    same bytes.
    """
    written = [out.with_suffix(".png"), out.with_suffix(".pdf")]
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(written[0], dpi=200)
    fig.savefig(written[1], metadata={"CreationDate": None})
    plt.close(fig)
    return written
