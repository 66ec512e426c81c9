"""Engine CPU seconds per tap against Gamma, one line per scene: what a segment job will cost.

Reads the timings table (``timings``: the engine's CPU seconds of every tap) and, for each tap's
nominal Gamma, the taps table (``taps_table``, or a taps frame in memory); only the columns below
are read.  The two are joined on (scene, kind, instance, tap), so a jittered tap counts at its
step's nominal Gamma, ramp and steady-state taps together.  A point is the mean CPU seconds per
tap of a scene at one nominal Gamma, its error bar the standard deviation over those taps (none
with one tap).  These are the numbers ``tapcolumn.resources`` predicts a segment's runtime from.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter  # noqa: E402

from analysis.figures.phi_trace import read_columns  # noqa: E402  (the progress figures' reader)
from analysis.figures.style import GAMMA_LABEL, save  # noqa: E402

TAP_KEYS = ["scene", "kind", "instance", "tap"]
TIMING_COLUMNS: tuple[str, ...] = (*TAP_KEYS, "cpu_seconds")
TAPS_COLUMNS: tuple[str, ...] = (*TAP_KEYS, "gamma_nominal")
COST_COLUMNS = ("scene", "gamma_nominal", "n", "cpu_mean", "cpu_std")
OUTPUTS: tuple[str, ...] = (".png", ".pdf")
"""Every file ``draw`` writes: the stem ``out`` with these suffixes."""


def cost_table(timings: pd.DataFrame, taps: pd.DataFrame) -> pd.DataFrame:
    """One row per scene and nominal Gamma: n taps, mean and std (ddof=1) of cpu_seconds."""
    for name, table, needed in (
        ("timings", timings, TIMING_COLUMNS),
        ("taps", taps, TAPS_COLUMNS),
    ):
        missing = [c for c in needed if c not in table.columns]
        if missing:
            raise ValueError(f"cost_per_gamma: the {name} table has no column {missing[0]}")
    if timings.empty:
        raise ValueError("cost_per_gamma needs a non-empty timings table (--option timings=)")
    # the two tables' categories differ: join on text, which both sides hold the same way
    as_text = {"scene": str, "kind": str}
    joined = (
        timings[list(TIMING_COLUMNS)]
        .astype(as_text)
        .merge(
            taps[list(TAPS_COLUMNS)].astype(as_text), on=TAP_KEYS, how="left", validate="one_to_one"
        )
    )
    lost = joined["gamma_nominal"].isna()
    if lost.any():
        row = joined.loc[lost].iloc[0]
        raise ValueError(
            f"cost_per_gamma: timings row {row['scene']} {row['kind']} i{row['instance']} "
            f"tap {row['tap']} has no row in the taps table"
        )
    g = joined.groupby(["scene", "gamma_nominal"], sort=True)["cpu_seconds"]
    out = g.agg(n="size", cpu_mean="mean", cpu_std="std").reset_index()
    out["n"] = out["n"].astype(np.int64)
    return out[list(COST_COLUMNS)]


def cost_figure(costs: pd.DataFrame) -> plt.Figure:
    """Mean CPU seconds per tap against nominal Gamma, a line with error bars per scene."""
    fig, ax = plt.subplots(figsize=(5.6, 4.0), layout="constrained")
    for k, (scene, at) in enumerate(costs.groupby("scene", sort=True)):
        ax.errorbar(
            at["gamma_nominal"],
            at["cpu_mean"],
            yerr=at["cpu_std"].fillna(0.0),
            marker="o",
            ms=3.5,
            lw=0.9,
            capsize=2,
            color=f"C{k % 10}",
            label=str(scene),
            gid=str(scene),
        )
    if (costs["gamma_nominal"] > 0).all():  # the ramp's Gamma steps are even in log Gamma
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel(GAMMA_LABEL)
    ax.set_ylabel("engine CPU s per tap")
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize=7)
    return fig


def draw(
    steps: pd.DataFrame | None = None,
    taps: pd.DataFrame | None = None,
    *,
    out: Path,
    timings: Path,
    taps_table: Path | None = None,
) -> list[Path]:
    """Draw cost per tap against Gamma; write out.png and out.pdf and return their paths.

    ``timings`` is the run's timings.parquet; the nominal Gamma of each tap comes from
    ``taps_table`` (its taps.parquet, of which only TAPS_COLUMNS are read) or from ``taps``.
    """
    if taps_table is not None:
        taps = read_columns(taps_table, TAPS_COLUMNS)
    elif taps is None:
        raise ValueError("cost_per_gamma needs the taps table (--option taps_table= or --taps)")
    costs = cost_table(read_columns(timings, TIMING_COLUMNS), taps)
    return save(cost_figure(costs), Path(out))
