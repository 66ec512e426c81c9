"""phi against tap number for every chain: the traces behind every step mean.

Reads the taps table (only the columns below, from its file: option ``taps_table``, or a taps
frame already in memory) and, for the step means, the steps table.  One panel per scene; one
line per chain (kind x instance) with a point per tap, coloured by kind.  The averaged window of
each ramp step (its last ``taps_averaged`` taps, ``analysis.steps.last_taps``) is shaded grey,
and the step's mean phi from the steps table is drawn across its window as a short black line,
so a step mean can be checked by eye against the taps it averages.  ``instances`` keeps the
lowest-numbered instances of each kind (the rows are filtered as they are read).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
import pyarrow as pa  # noqa: E402
import pyarrow.dataset as ds  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from analysis.figures.style import save, width_panels  # noqa: E402
from analysis.steps import STEP_KEYS, last_taps  # noqa: E402

STEADY_PREFIX = "steady-G"  # tapcolumn.protocol's steady kinds (analysis imports no tapcolumn)

COLUMNS: tuple[str, ...] = tuple(dict.fromkeys([*STEP_KEYS, "protocol", "kind", "tap", "phi"]))
"""The taps columns this figure reads: what ``last_taps`` groups by, and the trace itself."""
WINDOW_KEYS = ["scene", "instance", "step"]  # a ramp step within one run (steps are ramp only)
WINDOWS_GID = "averaged windows"
MEANS_GID = "step means"
OUTPUTS: tuple[str, ...] = (".png", ".pdf")
"""Every file ``draw`` writes: the stem ``out`` with these suffixes."""


def read_columns(
    path: Path, columns: Sequence[str], filters: list[tuple] | None = None
) -> pd.DataFrame:
    """These columns (and rows, with pyarrow ``filters``) of the parquet table or dataset at path.

    Text columns come back categorical: a scene or kind name is stored once, not once per tap.
    """
    path = Path(path)
    if not path.exists():
        raise ValueError(f"{path}: no such table")
    # read as dictionaries, never as one Python string per row (GBs at the paper's 7.6 M taps)
    text = [f.name for f in ds.dataset(path, partitioning="hive").schema if _is_text(f.type)]
    return pd.read_parquet(
        path, columns=list(columns), filters=filters, read_dictionary=text
    ).astype(dict.fromkeys(set(text) & set(columns), "category"))


def _is_text(kind: pa.DataType) -> bool:
    return pa.types.is_string(kind) or pa.types.is_large_string(kind)


def _kind_order(kind: str) -> tuple[int, float]:
    # the ramp first, then the steady chains by Gamma (steady-G5 before steady-G14.4)
    if kind.startswith(STEADY_PREFIX):
        return 1, float(kind.removeprefix(STEADY_PREFIX))
    return 0, 0.0


def chain_label(kind: str, instance: int) -> str:
    """The gid of a chain's line: its kind and instance."""
    return f"{kind} i{instance}"


def windows(taps: pd.DataFrame, taps_averaged: int) -> pd.DataFrame:
    """First and last tap of each ramp step's averaged window: WINDOW_KEYS + first, last."""
    kept = last_taps(taps, taps_averaged)
    g = kept.groupby(WINDOW_KEYS, sort=True, observed=True)["tap"]
    return g.agg(first="min", last="max").reset_index()


def trace_figure(
    taps: pd.DataFrame,
    steps: pd.DataFrame | None,
    taps_averaged: int,
    instances: int | None = None,
) -> plt.Figure:
    """The figure (not yet saved): a line per chain, its windows shaded, its step means marked."""
    missing = [c for c in COLUMNS if c not in taps.columns]
    if missing:
        raise ValueError(f"phi_trace: the taps table has no column {missing[0]}")
    if instances is not None:
        taps = taps.loc[taps["instance"] < instances]
    if taps.empty:
        raise ValueError("phi_trace needs a non-empty taps table (--option taps_table=)")
    spans = windows(taps, taps_averaged)
    means = None
    if steps is not None and not steps.empty:
        keys = [*WINDOW_KEYS, "phi_mean"]
        means = (
            steps[keys]
            .astype({"scene": str})
            .merge(spans.astype({"scene": str}), on=WINDOW_KEYS, how="inner", validate="one_to_one")
        )
    scenes = sorted(str(s) for s in taps["scene"].unique())
    kinds = sorted((str(k) for k in taps["kind"].unique()), key=_kind_order)
    colours = {k: f"C{i % 10}" for i, k in enumerate(kinds)}
    fig, axes = width_panels(scenes)
    for ax, scene in zip(axes.flat, scenes, strict=False):
        at = taps.loc[taps["scene"] == scene]
        at_spans = spans.loc[spans["scene"].astype(str) == scene]
        # a window is the same taps in every instance of the ramp: shade each once
        shade = at_spans[["first", "last"]].drop_duplicates().to_numpy(float)
        ax.add_collection(
            PolyCollection(
                [[(a - 0.5, 0), (b + 0.5, 0), (b + 0.5, 1), (a - 0.5, 1)] for a, b in shade],
                transform=ax.get_xaxis_transform(),
                facecolor="0.85",
                edgecolor="none",
                zorder=0,
                gid=WINDOWS_GID,
            )
        )
        for (kind, instance), chain in at.groupby(["kind", "instance"], observed=True, sort=True):
            chain = chain.sort_values("tap", kind="stable")
            (line,) = ax.plot(
                chain["tap"].to_numpy(),
                chain["phi"].to_numpy(float),
                lw=0.6,
                alpha=0.8,
                color=colours[str(kind)],
                rasterized=True,  # a paper-scale chain is 46 800 taps: a vector PDF would not open
                label=str(kind) if instance == at["instance"].min() else None,
            )
            line.set_gid(chain_label(str(kind), int(instance)))
        if means is not None:
            m = means.loc[means["scene"] == scene]
            ax.add_collection(
                LineCollection(
                    [
                        [(a - 0.5, y), (b + 0.5, y)]
                        for a, b, y in m[["first", "last", "phi_mean"]].to_numpy(float)
                    ],
                    colors="black",
                    linewidths=1.2,
                    zorder=3,
                    gid=MEANS_GID,
                )
            )
        ax.set_title(scene, fontsize=9)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_xlabel("tap")
        ax.set_ylabel(r"$\phi$")
        ax.legend(fontsize=7, loc="lower right")
    for ax in axes.flat[len(scenes) :]:
        ax.set_visible(False)
    return fig


def draw(
    steps: pd.DataFrame | None = None,
    taps: pd.DataFrame | None = None,
    *,
    out: Path,
    taps_averaged: int,
    taps_table: Path | None = None,
    instances: int | None = None,
) -> list[Path]:
    """Draw the phi traces; write out.png and out.pdf and return their paths.

    The taps come from ``taps_table`` (only COLUMNS, and only the kept instances, are read) or
    from ``taps``; ``taps_averaged`` is the config's protocol.taps_averaged.
    """
    if taps_averaged < 1:
        raise ValueError(f"option taps_averaged={taps_averaged} must be >= 1")
    if taps_table is not None:
        filters = None if instances is None else [("instance", "<", instances)]
        taps = read_columns(taps_table, COLUMNS, filters)
    elif taps is None:
        raise ValueError("phi_trace needs the taps table (--option taps_table= or --taps)")
    fig = trace_figure(taps, steps, taps_averaged, instances)
    return save(fig, Path(out))
