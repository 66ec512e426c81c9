"""Table files of a run: read and written whole or not at all, and the run's tables assembled.

`assemble` joins the per-segment tables of every chain of a study into the three tables every
figure reads: taps (one row per tap), steps (one row per chain x Gamma step, analysis.steps) and
timings (engine cost, kept apart so that taps.parquet is byte-identical on a rerun).
"""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from analysis import steps as step_stats
from tapcolumn import columns
from tapcolumn.errors import TapcolumnError

SORT_KEYS = ["protocol", "scene", "kind", "instance", "tap"]
TIMING_COLUMNS = ["scene", "kind", "instance", "tap", "gamma", "steps", "cpu_seconds"]


def read_table(path: Path) -> pd.DataFrame:
    """A parquet table; TapcolumnError naming the file when it is missing or unreadable."""
    try:
        return pd.read_parquet(path)
    except FileNotFoundError:
        raise TapcolumnError(f"{path}: no such table") from None
    except Exception as exc:  # pyarrow raises several types for a damaged file
        raise TapcolumnError(
            f"{path}: not a readable parquet table ({type(exc).__name__})"
        ) from None


def write_table_atomic(table: pd.DataFrame, path: Path, name: str | None = None) -> None:
    """Write a parquet table under a temporary name and rename: never a half-written table.

    With `name` (taps, steps, timings) every column carries its unit and description from the
    data dictionary (tapcolumn.columns) as parquet field metadata.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    arrow = pa.Table.from_pandas(table, preserve_index=False)
    if name is not None:
        arrow = columns.with_field_metadata(arrow, name)
    pq.write_table(arrow, tmp)
    os.replace(tmp, path)


def data_bytes(path: Path) -> bytes:
    """The table in `path` written again as `write_table_atomic` writes it without field metadata.

    Two tables with equal data_bytes hold the same rows, columns and types, byte for byte; only
    the data dictionary's units and descriptions may differ.
    """
    buf = io.BytesIO()
    pq.write_table(pa.Table.from_pandas(read_table(path), preserve_index=False), buf)
    return buf.getvalue()


def assemble(
    config: dict[str, Any], segment_tables: Sequence[Path]
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """(taps, steps, timings) of a study from the tables of all its segments.

    taps' phi and V are the rigid-limit or the measured ones (config analysis.volume); both stay
    as phi_rigid/V_rigid and phi_measured/V_measured.
    """
    parts = [read_table(p) for p in segment_tables]
    taps = pd.concat(parts, ignore_index=True).sort_values(SORT_KEYS, kind="stable")
    taps = taps.reset_index(drop=True)
    taps = taps.rename(columns={"phi": "phi_measured", "V": "V_measured"})
    source = "rigid" if config["analysis"]["volume"] == "rigid" else "measured"
    taps.insert(taps.columns.get_loc("phi_measured"), "phi", taps[f"phi_{source}"])
    taps.insert(taps.columns.get_loc("phi_measured"), "V", taps[f"V_{source}"])
    # engine time varies run to run; kept apart so taps.parquet is byte-identical on rerun
    timings = taps[TIMING_COLUMNS]
    taps = taps.drop(columns=["cpu_seconds"])
    steps = step_stats.aggregate_steps(taps, config["protocol"]["taps_averaged"])
    return taps, steps, timings
