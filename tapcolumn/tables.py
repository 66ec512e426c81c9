"""Table files of a run: read and written whole or not at all, and the run's tables assembled.

A run's tables (tapcolumn.layout): `taps.parquet` and `taps_lists.parquet` are parquet datasets,
directories of one file per partition `<protocol>/<scene>/<kind>/part-0.parquet` with one row
group per chain (instance), in the order of SORT_KEYS; `taps.parquet` holds the scalar columns,
`taps_lists.parquet` the chain keys and the list columns (heights, xs), so a reader of scalars
never decodes a list. `steps.parquet` (one row per chain x Gamma step, analysis.steps) and
`timings.parquet` (engine cost, kept apart so the taps data are byte-identical on a rerun) are
single files.

`write_run_tables` builds them out of core: it reads one chain's segment tables at a time
(at most tens of thousands of rows) and streams its rows into the datasets, so its memory does not
grow with the number of chains. `assemble` is the in-memory reference it must agree with.
"""

from __future__ import annotations

import hashlib
import io
import os
import shutil
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from analysis import steps as step_stats
from tapcolumn import columns, layout, protocol
from tapcolumn import config as tc_config
from tapcolumn.errors import TapcolumnError

SORT_KEYS = ["protocol", "scene", "kind", "instance", "tap"]
PARTITION_KEYS = ("protocol", "scene", "kind")  # one file each: <protocol>/<scene>/<kind>/
PART_FILE = "part-0.parquet"
TIMING_COLUMNS = ["scene", "kind", "instance", "tap", "gamma", "steps", "cpu_seconds"]


def is_list_type(kind: pa.DataType) -> bool:
    return (
        pa.types.is_list(kind) or pa.types.is_large_list(kind) or pa.types.is_fixed_size_list(kind)
    )


def table_files(path: Path) -> list[Path]:
    """The parquet files of a table: the file itself, or a dataset's files in SORT_KEYS order.

    A dataset's files sort by their path parts (protocol, scene, kind), which is the order of
    its rows: comparing parts, not whole paths, keeps `steady-G2` before `steady-G2.5`.
    """
    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise TapcolumnError(f"{path}: no such table")
    files = [p for p in path.rglob("*.parquet") if p.is_file()]
    if not files:
        raise TapcolumnError(f"{path}: a table directory without parquet files")
    return sorted(files, key=lambda p: p.relative_to(path).parts)


def _read_file(path: Path, columns: Sequence[str] | None = None, filters=None) -> pa.Table:
    try:
        return pq.read_table(path, columns=columns, filters=filters)
    except FileNotFoundError:
        raise TapcolumnError(f"{path}: no such table") from None
    except Exception as exc:  # pyarrow raises several types for a damaged file
        raise TapcolumnError(
            f"{path}: not a readable parquet table ({type(exc).__name__})"
        ) from None


def table_schema(path: Path) -> pa.Schema:
    """The schema of a table file, or of a dataset's first file (all its files share it)."""
    first = table_files(path)[0]
    try:
        return pq.read_schema(first)
    except Exception as exc:
        raise TapcolumnError(
            f"{first}: not a readable parquet table ({type(exc).__name__})"
        ) from None


def read_table(path: Path) -> pd.DataFrame:
    """A parquet table or dataset, whole; TapcolumnError naming the file when it is missing or
    unreadable. For small tables only: the figures read taps with `read_taps`."""
    parts = [_read_file(f) for f in table_files(path)]
    return pa.concat_tables(parts, promote_options="permissive").to_pandas()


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


def _bare(table: pa.Table) -> pa.Table:
    # the data without the dictionary's field metadata (schema metadata, pandas', is data layout)
    fields = [f.remove_metadata() for f in table.schema]
    return pa.Table.from_arrays(table.columns, schema=pa.schema(fields, table.schema.metadata))


def data_bytes(path: Path) -> bytes:
    """The table in `path` (a file or a dataset, concatenated) written again as
    `write_table_atomic` writes it without field metadata.

    Two tables with equal data_bytes hold the same rows, columns and types, byte for byte; only
    the data dictionary's units and descriptions may differ. Holds the whole table: for a run's
    taps at scale use `data_digest`.
    """
    buf = io.BytesIO()
    pq.write_table(pa.Table.from_pandas(read_table(path), preserve_index=False), buf)
    return buf.getvalue()


def data_digest(path: Path) -> str:
    """SHA-256 over a table's files in order, each row group written again without field
    metadata, and each file's path in the dataset: equal digests, same data and layout.

    Reads one row group at a time, so it runs in bounded memory at any scale.
    """
    path = Path(path)
    digest = hashlib.sha256()
    for f in table_files(path):
        digest.update(str(f.relative_to(path).as_posix() if path.is_dir() else "").encode())
        try:
            reader = pq.ParquetFile(f)
            groups = range(reader.num_row_groups)
            for i in groups:
                buf = io.BytesIO()
                pq.write_table(_bare(reader.read_row_group(i)), buf)
                digest.update(buf.getvalue())
        except Exception as exc:
            raise TapcolumnError(
                f"{f}: not a readable parquet table ({type(exc).__name__})"
            ) from None
    return digest.hexdigest()


def _with_phi_source(taps: pd.DataFrame, config: dict[str, Any]) -> pd.DataFrame:
    # phi and V are the rigid-limit or the measured ones; both stay under their own names
    taps = taps.rename(columns={"phi": "phi_measured", "V": "V_measured"})
    source = "rigid" if config["analysis"]["volume"] == "rigid" else "measured"
    taps.insert(taps.columns.get_loc("phi_measured"), "phi", taps[f"phi_{source}"])
    taps.insert(taps.columns.get_loc("phi_measured"), "V", taps[f"V_{source}"])
    return taps


def assemble(
    config: dict[str, Any], segment_tables: Sequence[Path]
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """(taps, steps, timings) of a study from the tables of all its segments, in memory.

    taps' phi and V are the rigid-limit or the measured ones (config analysis.volume); both stay
    as phi_rigid/V_rigid and phi_measured/V_measured. The reference of `write_run_tables`, for
    small studies and tests: it holds every tap.
    """
    parts = [read_table(p) for p in segment_tables]
    taps = pd.concat(parts, ignore_index=True).sort_values(SORT_KEYS, kind="stable")
    taps = _with_phi_source(taps.reset_index(drop=True), config)
    # engine time varies run to run; kept apart so taps.parquet is byte-identical on rerun
    timings = taps[TIMING_COLUMNS]
    taps = taps.drop(columns=["cpu_seconds"])
    steps = step_stats.aggregate_steps(taps, tc_config.step_taps(config))
    return taps, steps, timings


@dataclass(frozen=True)
class ChainTables:
    """One chain's segment tables: its partition (protocol, scene, kind) and instance."""

    protocol: str
    scene: str
    kind: str
    instance: int
    segments: tuple[Path, ...]


def chain_tables(config: dict[str, Any], results: Path) -> list[ChainTables]:
    """Every chain's segment tables, in the order of SORT_KEYS (the datasets' row order)."""
    out = []
    for c in layout.chains(config):
        proto = protocol.RAMP if c.kind == protocol.RAMP else "steady"
        segs = tuple(
            layout.segment_dir(results, c.scene, c.kind, c.instance, s) / layout.SEGMENT_TAPS
            for s in range(c.n_segments)
        )
        out.append(ChainTables(proto, c.scene, c.kind, c.instance, segs))
    return sorted(out, key=lambda c: (c.protocol, c.scene, c.kind, c.instance))


def read_chain(chain: ChainTables, config: dict[str, Any]) -> pd.DataFrame:
    """One chain's taps from its segment tables (tap order; phi and V as `assemble` gives them);
    a segment whose rows belong to another chain is a TapcolumnError naming its file."""
    parts = []
    for path in chain.segments:
        part = read_table(path)
        want = {"protocol": chain.protocol, "scene": chain.scene, "kind": chain.kind}
        want["instance"] = chain.instance
        for col, value in want.items():
            if col not in part.columns:
                raise TapcolumnError(f"{path}: no column {col!r}")
            if len(part) and not (part[col] == value).all():
                raise TapcolumnError(f"{path}: rows with {col} other than {value!r}")
        parts.append(part)
    taps = pd.concat(parts, ignore_index=True).sort_values("tap", kind="stable")
    return _with_phi_source(taps.reset_index(drop=True), config)


class DatasetWriter:
    """Streams tables into one file per partition (<protocol>/<scene>/<kind>/part-0.parquet),
    one row group per call; partitions must come in order, each once."""

    def __init__(self, root: Path, name: str):
        self.root, self.name = root, name
        self.key: tuple[str, ...] | None = None
        self.done: set[tuple[str, ...]] = set()
        self.writer: pq.ParquetWriter | None = None
        self.schema: pa.Schema | None = None

    def write(self, key: tuple[str, ...], table: pa.Table) -> None:
        if key != self.key:
            self.close()
            if key in self.done:
                raise ValueError(f"partition {key} written twice")
            path = self.root.joinpath(*key) / PART_FILE
            path.parent.mkdir(parents=True, exist_ok=True)
            if self.schema is None:
                self.schema = columns.with_field_metadata(table, self.name).schema
            self.writer = pq.ParquetWriter(path, self.schema)
            self.key = key
        # one schema for every chain and partition: a chain's types are the first chain's
        self.writer.write_table(table.cast(self.schema), row_group_size=max(len(table), 1))

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            self.done.add(self.key)
        self.writer, self.key = None, None


def replace_path(tmp: Path, path: Path) -> None:
    # a directory cannot be os.replace'd over a non-empty one: move the old one aside first
    old = path.with_name(f".{path.name}.old")
    if old.exists():
        shutil.rmtree(old) if old.is_dir() else old.unlink()
    if path.exists():
        os.replace(path, old)
    os.replace(tmp, path)
    if old.exists():
        shutil.rmtree(old) if old.is_dir() else old.unlink()


def _fresh(path: Path) -> Path:
    tmp = path.with_name(f".{path.name}.tmp")
    if tmp.exists():
        shutil.rmtree(tmp) if tmp.is_dir() else tmp.unlink()
    tmp.parent.mkdir(parents=True, exist_ok=True)
    return tmp


@dataclass(frozen=True)
class Written:
    taps: int
    steps: int
    chains: int


def write_run_tables(
    config: dict[str, Any],
    chains: Sequence[ChainTables],
    *,
    taps: Path,
    lists: Path,
    steps: Path,
    timings: Path,
) -> Written:
    """Build a study's tables out of core, one chain at a time (see the module docstring).

    Equal to `assemble` (tests/test_tables.py): the taps datasets hold its taps table split into
    scalar and list columns, steps.parquet its steps, timings.parquet its timings. Every output
    is written under a temporary name and renamed: never half a table.
    """
    tmp = {name: _fresh(Path(p)) for name, p in (("taps", taps), ("lists", lists))}
    tmp_timings = _fresh(Path(timings))
    scalars, listed = DatasetWriter(tmp["taps"], "taps"), DatasetWriter(tmp["lists"], "taps")
    timing_writer: pq.ParquetWriter | None = None
    per_chain, template, n_taps = [], None, 0
    taps_averaged = tc_config.step_taps(config)
    try:
        for chain in chains:
            frame = read_chain(chain, config)
            n_taps += len(frame)
            arrow = pa.Table.from_pandas(frame, preserve_index=False)
            timing = columns.with_field_metadata(arrow.select(TIMING_COLUMNS), "timings")
            if timing_writer is None:
                timing_writer = pq.ParquetWriter(tmp_timings, timing.schema)
            timing_writer.write_table(timing.cast(timing_writer.schema), max(len(timing), 1))
            arrow = arrow.drop_columns(["cpu_seconds"])
            is_list = [is_list_type(f.type) for f in arrow.schema]
            key = (chain.protocol, chain.scene, chain.kind)
            names = arrow.column_names
            scalars.write(
                key, arrow.select([n for n, lst in zip(names, is_list, strict=True) if not lst])
            )
            keep = SORT_KEYS + [n for n, lst in zip(names, is_list, strict=True) if lst]
            listed.write(key, arrow.select(keep))
            chain_steps = step_stats.aggregate_steps(frame, taps_averaged)
            if template is None:
                template = chain_steps
            if len(chain_steps):
                per_chain.append(chain_steps)
        scalars.close()
        listed.close()
        if timing_writer is None:
            raise TapcolumnError("the study has no chains: no tables to write")
        timing_writer.close()
    except BaseException:
        for path in (*tmp.values(), tmp_timings):
            if path.is_dir():
                shutil.rmtree(path)
            elif path.exists():
                path.unlink()
        raise
    table = pd.concat(per_chain, ignore_index=True) if per_chain else template
    table = table.sort_values(list(step_stats.STEP_KEYS), kind="stable").reset_index(drop=True)
    write_table_atomic(table, steps, "steps")
    replace_path(tmp_timings, Path(timings))
    replace_path(tmp["lists"], Path(lists))
    replace_path(tmp["taps"], Path(taps))  # last: the rule's first output marks the tables done
    return Written(n_taps, len(table), len(chains))


# -- readers ----------------------------------------------------------------------------------

Reduce = Callable[[pd.DataFrame], pd.DataFrame]


def _partition_of(path: Path, f: Path) -> dict[str, str]:
    parts = f.relative_to(path).parts[:-1] if path.is_dir() else ()
    return (
        dict(zip(PARTITION_KEYS, parts, strict=True)) if len(parts) == len(PARTITION_KEYS) else {}
    )


def _filters(rows: Mapping[str, object]) -> list[tuple[str, str, object]] | None:
    return [(k, "==", v) for k, v in rows.items()] or None


def read_taps(
    path: Path,
    columns: Sequence[str] | None = None,
    rows: Mapping[str, object] | None = None,
    reduce: Reduce | None = None,
    lists: Path | None = None,
) -> pd.DataFrame:
    """The taps a reader needs, one file (partition) at a time, in table order.

    `columns`: the columns to read (None: every scalar column, and the list columns if `lists`
    is given); a list column absent from `path` comes from the `lists` dataset, joined on
    SORT_KEYS. `rows`: column == value conditions (a dataset's partitions that cannot match are
    not opened). `reduce`: applied to each file's rows and again to their concatenation, so
    it must give the same rows either way (e.g. the extreme taps of analysis.selection).
    A column the table lacks is a TapcolumnError naming it and the table.
    """
    path, rows = Path(path), dict(rows or {})
    every = table_files(path)

    def may_match(f: Path) -> bool:
        part = _partition_of(path, f)
        return not any(k in part and str(v) != part[k] for k, v in rows.items())

    files = [f for f in every if may_match(f)]
    available = table_schema(files[0] if files else every[0]).names
    if columns is None:
        want = list(available)
        if lists is not None:
            want += [n for n in table_schema(lists).names if n not in available]
    else:
        want = list(dict.fromkeys(columns))
    from_lists = [c for c in want if c not in available]
    if from_lists:
        if lists is None:
            raise TapcolumnError(f"{path}: no column {from_lists[0]!r} (and no lists table given)")
        lacking = [c for c in from_lists if c not in table_schema(lists).names]
        if lacking:
            raise TapcolumnError(f"{path}: no column {lacking[0]!r} (nor in {lists})")
    for k in rows:
        if k not in available:
            raise TapcolumnError(f"{path}: no column {k!r} to select rows by")
    scalar = [c for c in want if c in available]
    read = list(dict.fromkeys(scalar + (SORT_KEYS if from_lists else [])))
    frames = []
    for f in files:
        if reduce is None:
            frames.append(_read_file(f, columns=read, filters=_filters(rows)).to_pandas())
            continue
        # a reducer sees one row group (one chain) at a time: bounded by the largest chain
        for group in _row_groups(f, read, rows):
            if len(group):
                frames.append(reduce(group))
    if not frames:
        empty = _read_file(every[0], columns=read).schema.empty_table().to_pandas()
        frames = [empty]
    taps = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    if reduce is not None and len(frames) > 1:
        taps = reduce(taps).reset_index(drop=True)
    if from_lists:
        taps = join_lists(taps, Path(lists), from_lists)
    return taps[[c for c in want if c in taps.columns] + [c for c in taps.columns if c not in want]]


def _row_groups(
    path: Path, columns: list[str], rows: Mapping[str, object]
) -> Iterator[pd.DataFrame]:
    import pyarrow.compute as pc

    try:
        reader = pq.ParquetFile(path)
        for i in range(reader.num_row_groups):
            extra = [k for k in rows if k not in columns]
            table = reader.read_row_group(i, columns=[*columns, *extra])
            for k, v in rows.items():
                table = table.filter(pc.field(k) == v)
            yield table.select(columns).to_pandas()
    except TapcolumnError:
        raise
    except Exception as exc:  # pyarrow raises several types for a damaged file
        raise TapcolumnError(
            f"{path}: not a readable parquet table ({type(exc).__name__})"
        ) from None


def join_lists(taps: pd.DataFrame, lists: Path, names: list[str]) -> pd.DataFrame:
    # the list columns of these rows only: each partition's file, filtered to their instances/taps
    found = []
    by_file = (
        {f.relative_to(lists).parts[:-1]: f for f in table_files(lists)} if lists.is_dir() else {}
    )
    for key, group in taps.groupby(list(PARTITION_KEYS), sort=False):
        f = by_file.get(tuple(str(k) for k in key), lists if lists.is_file() else None)
        if f is None:
            raise TapcolumnError(f"{lists}: no partition {'/'.join(map(str, key))}")
        # one (instance, tap) conjunction per row: the chosen taps' lists, no others decoded
        pairs = sorted(set(zip(group["instance"].tolist(), group["tap"].tolist(), strict=True)))
        filters = [[("instance", "==", i), ("tap", "==", t)] for i, t in pairs]
        found.append(_read_file(f, columns=SORT_KEYS + names, filters=filters).to_pandas())
    if not found:
        return taps.assign(**{n: pd.Series([], dtype=object) for n in names})
    table = pd.concat(found, ignore_index=True)
    joined = taps.merge(table, on=SORT_KEYS, how="left", validate="one_to_one", sort=False)
    if joined[names[0]].isna().any():
        raise TapcolumnError(f"{lists}: lacks the list columns of some taps of the taps table")
    return joined


def iter_chains(path: Path, columns: Sequence[str] | None = None) -> Iterator[pd.DataFrame]:
    """A taps dataset (or file) one row group, i.e. one chain, at a time, in table order."""
    for f in table_files(path):
        reader = pq.ParquetFile(f)
        for i in range(reader.num_row_groups):
            yield reader.read_row_group(i, columns=columns).to_pandas()
