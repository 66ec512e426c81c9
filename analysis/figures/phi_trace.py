"""phi against tap number for every chain: the traces behind every step mean.

Reads the taps table (only the columns below, from its file: option ``taps_table``, or a taps
frame already in memory) and, for the step means, the steps table.  One panel per scene; one
line per chain (kind x instance) with a point per tap, coloured by kind.  The averaged window of
each ramp step (its last ``taps_averaged`` taps, ``analysis.steps.last_taps``) is shaded grey,
and the step's mean phi from the steps table is drawn across its window as a short black line,
so a step mean can be checked by eye against the taps it averages.  ``instances`` keeps the
lowest-numbered instances of each kind (the rows are filtered as they are read).

From its file the table is read one chain (row group) at a time (``read_chains``), each reduced
to its line and its averaged windows before the next is read: memory grows with the largest
chain and the drawn lines (~25 B per tap), not with the table's columns (~280 B per tap read
whole: 1.2 GB at 2.3 M taps, 0.73 GB now).  What remains is matplotlib's: the PDF keeps each
panel's rasterized lines' renderer until the file is written (~40 MB per panel).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pyarrow as pa  # noqa: E402
import pyarrow.compute as pc  # noqa: E402
import pyarrow.dataset as ds  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from analysis.figures.style import save, width_panels  # noqa: E402
from analysis.steps import STEP_KEYS, last_taps  # noqa: E402

STEADY_PREFIX = "steady-G"  # tapcolumn.protocol's steady kinds (analysis imports no tapcolumn)

COLUMNS: tuple[str, ...] = tuple(dict.fromkeys([*STEP_KEYS, "protocol", "kind", "tap", "phi"]))
"""The taps columns this figure reads: what ``last_taps`` groups by, and the trace itself."""
TAPS_COLUMNS = COLUMNS  # what `tapcolumn figure phi_trace --taps` reads (analysis.figures)
CHAIN_KEYS = ["scene", "kind", "instance"]  # one line of the figure
WINDOW_KEYS = ["scene", "instance", "step"]  # a ramp step within one run (steps are ramp only)
WINDOWS_GID = "averaged windows"
MEANS_GID = "step means"
OUTPUTS: tuple[str, ...] = (".png", ".pdf")
"""Every file ``draw`` writes: the stem ``out`` with these suffixes."""


def open_table(path: Path) -> ds.Dataset:
    """The parquet table (a file, or a dataset's directory) at path, not yet read."""
    if not Path(path).exists():
        raise ValueError(f"{path}: no such table")
    return ds.dataset(path, partitioning="hive")


def read_columns(
    path: Path, columns: Sequence[str], filters: list[tuple] | None = None
) -> pd.DataFrame:
    """These columns (and rows, with pyarrow ``filters``) of the parquet table or dataset at path.

    Text columns come back categorical: a scene or kind name is stored once, not once per tap.
    """
    path = Path(path)
    # read as dictionaries, never as one Python string per row (GBs at the paper's 7.6 M taps)
    text = [f.name for f in open_table(path).schema if _is_text(f.type)]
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


def read_chains(
    path: Path, columns: Sequence[str], instances: int | None = None
) -> Iterator[pd.DataFrame]:
    """The taps table (file or dataset) at path one chain (CHAIN_KEYS) at a time, in its order.

    Only ``columns``, and with ``instances`` only the rows of instances below it, are read,
    one row group at a time: a run's tables hold a chain per row group; a row group holding
    several chains (a file written whole) is split and a chain over several joined.  A chain
    whose rows are not together (never in a run's tables) is a ValueError naming the table.
    """
    path = Path(path)
    dataset = open_table(path)
    missing = [c for c in columns if c not in dataset.schema.names]
    if missing:
        raise ValueError(f"phi_trace: the taps table {path} has no column {missing[0]}")
    where = None if instances is None else pc.field("instance") < instances
    done: set[tuple[str, str, int]] = set()
    key: tuple[str, str, int] | None = None
    pending: list[pd.DataFrame] = []
    for part in _row_groups(dataset, list(columns), where):
        for (scene, kind, instance), rows in part.groupby(CHAIN_KEYS, sort=False, observed=True):
            at = (str(scene), str(kind), int(instance))
            if at == key:
                pending.append(rows)
                continue
            if pending:
                yield pd.concat(pending, ignore_index=True) if len(pending) > 1 else pending[0]
                done.add(key)
            if at in done:
                raise ValueError(
                    f"{path}: the rows of chain {chain_label(at[1], at[2])} of {at[0]} are not "
                    "together (phi_trace reads one chain at a time)"
                )
            key, pending = at, [rows]
    if pending:
        yield pd.concat(pending, ignore_index=True) if len(pending) > 1 else pending[0]


def _row_groups(
    dataset: ds.Dataset, columns: list[str], where: pc.Expression | None
) -> Iterator[pd.DataFrame]:
    # one row group at a time, serially: a scanner over the dataset reads whole files ahead
    # (a run's file holds every instance of a scene and kind)
    for fragment in dataset.get_fragments():
        for group in fragment.split_by_row_group(where):
            table = group.to_table(
                columns=columns, filter=where, schema=dataset.schema, use_threads=False
            )
            if table.num_rows:
                yield table.to_pandas()


def frame_chains(taps: pd.DataFrame) -> Iterator[pd.DataFrame]:
    """A taps frame's chains (CHAIN_KEYS), in order of first appearance."""
    for _, chain in taps.groupby(CHAIN_KEYS, sort=False, observed=True):
        yield chain


@dataclass(frozen=True)
class Trace:
    """One chain's line: its taps in order and their phi."""

    scene: str
    kind: str
    instance: int
    tap: np.ndarray
    phi: np.ndarray


def chain_trace(chain: pd.DataFrame, taps_averaged: int) -> tuple[Trace, pd.DataFrame]:
    """A chain's line and its averaged windows (``windows``); nothing else of it is kept."""
    ordered = chain.sort_values("tap", kind="stable")
    first = ordered.iloc[0]
    trace = Trace(
        str(first["scene"]),
        str(first["kind"]),
        int(first["instance"]),
        # copies: a column's array is a view of its dtype's block, the whole chain's columns
        ordered["tap"].to_numpy(copy=True),
        ordered["phi"].to_numpy(float, copy=True),
    )
    spans = windows(chain, taps_averaged)
    return trace, spans.astype({"scene": str})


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
    return chains_figure(frame_chains(taps), steps, taps_averaged)


def chains_figure(
    chains: Iterable[pd.DataFrame], steps: pd.DataFrame | None, taps_averaged: int
) -> plt.Figure:
    """``trace_figure`` of a taps table given chain by chain (``read_chains``, ``frame_chains``):
    each chain is reduced to its line and windows before the next is taken."""
    traces: list[Trace] = []
    parts: list[pd.DataFrame] = []
    for chain in chains:
        trace, spans = chain_trace(chain, taps_averaged)
        traces.append(trace)
        if len(spans) or not parts:  # a steady chain has no windows
            parts.append(spans)
    if not traces:
        raise ValueError("phi_trace needs a non-empty taps table (--option taps_table=)")
    spans = pd.concat(parts, ignore_index=True).sort_values(WINDOW_KEYS, ignore_index=True)
    means = None
    if steps is not None and not steps.empty:
        keys = [*WINDOW_KEYS, "phi_mean"]
        means = (
            steps[keys]
            .astype({"scene": str})
            .merge(spans, on=WINDOW_KEYS, how="inner", validate="one_to_one")
        )
    scenes = sorted({t.scene for t in traces})
    kinds = sorted(dict.fromkeys(t.kind for t in traces), key=_kind_order)
    colours = {k: f"C{i % 10}" for i, k in enumerate(kinds)}
    fig, axes = width_panels(scenes)
    for ax, scene in zip(axes.flat, scenes, strict=False):
        at = sorted((t for t in traces if t.scene == scene), key=lambda t: (t.kind, t.instance))
        lowest = min(t.instance for t in at)
        at_spans = spans.loc[spans["scene"] == scene]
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
        for trace in at:
            (line,) = ax.plot(
                trace.tap,
                trace.phi,
                lw=0.6,
                alpha=0.8,
                color=colours[trace.kind],
                rasterized=True,  # a paper-scale chain is 46 800 taps: a vector PDF would not open
                label=trace.kind if trace.instance == lowest else None,
            )
            line.set_gid(chain_label(trace.kind, trace.instance))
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

    The taps come from ``taps_table`` (only COLUMNS, and only the kept instances, are read, one
    chain at a time) or from ``taps``; ``taps_averaged`` is the config's protocol.taps_averaged.
    """
    if taps_averaged < 1:
        raise ValueError(f"option taps_averaged={taps_averaged} must be >= 1")
    if taps_table is not None:
        fig = chains_figure(read_chains(taps_table, COLUMNS, instances), steps, taps_averaged)
    elif taps is None:
        raise ValueError("phi_trace needs the taps table (--option taps_table= or --taps)")
    else:
        fig = trace_figure(taps, steps, taps_averaged, instances)
    return save(fig, Path(out))
