"""Stored tables: a run's tables made compact for the data folder, merged piece by piece.

A long study (the reproduction, config/reproduction.yaml) runs in pieces, one width's scenes at
a time; each piece's tables are merged into one stored copy (data/reproduction/) that
`make paper` draws every figure from with no engine. The copy holds, for every scene stored so
far: the scalar taps (phi, V, gap code, every scalar column of the taps dataset), the steps and
the timings; and the list columns (settled heights and xs, 2 N floats a tap) only for the taps
Fig. 1 would draw from each scene alone (a superset of the ones it draws). A piece replaces the
stored rows of its own chains (scene, kind, instance) and keeps every other chain's, so storing
a piece again is idempotent and a scene may be stored in pieces of its instances
(`--config only_instances=...`, one machine's session each). The copy keeps each scene's share
of the config (`scenes/<scene>.yaml`): a piece whose scene's share differs from the stored
one's (or that the copy does not know) replaces that whole scene, so no stored scene mixes
chains of two configs.

Beside the tables the copy may keep restarts (`restarts/<scene>/<kind>/i<k>/seg<s>.restart`, a
segment's final state): re-running segment s + 1 from one with the study's config must give the
stored rows (tests/test_stored.py).

The copy records what made it (`origin.yaml`: the engine and preset of the run's config), so
that a rebuild from it (`make paper`) reads the settings of that engine and a piece of another
engine cannot be merged into it. Its steps are a function of its taps (how many of a step's
last taps they average is their column `n`): `restep` rebuilds them for another averaging, and
a piece whose steps average another number of taps is refused.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import yaml

from analysis.figures import fig1_columns
from analysis.steps import STEP_KEYS, aggregate_steps
from tapcolumn import layout, tables
from tapcolumn.errors import TapcolumnError

LIST_COLUMNS = ["heights", "xs"]
TIMING_ORDER = ["scene", "kind", "instance", "tap"]
RESTARTS = "restarts"
SCENE_SHARES = "scenes"
ORIGIN = "origin.yaml"
ORIGIN_KEYS = ("engine", "preset")


@dataclass(frozen=True)
class Stored:
    scenes: list[str]  # every scene of the stored copy
    taps: int
    listed_taps: int
    bytes: int
    engine_hours: float  # engine CPU of every stored tap (timings' cpu_seconds), core-hours


def run_origin(run: Path) -> dict[str, str]:
    """The engine and preset of results/<run>'s config snapshot."""
    snapshot = layout.run_config(Path(run))
    if not snapshot.is_file():
        raise TapcolumnError(f"{snapshot}: no config snapshot (run the workflow's tables first)")
    config = yaml.safe_load(snapshot.read_text()) or {}
    missing = [k for k in ORIGIN_KEYS if k not in config]
    if missing:
        raise TapcolumnError(f"{snapshot}: no {', '.join(missing)} in the config snapshot")
    return {k: str(config[k]) for k in ORIGIN_KEYS}


def read_origin(dest: Path) -> dict[str, str]:
    """What made the stored copy `dest` (``ORIGIN_KEYS``), from its origin.yaml."""
    path = Path(dest) / ORIGIN
    if not path.is_file():
        raise TapcolumnError(f"{path}: no such file (store the copy with `tapcolumn store-tables`)")
    origin = yaml.safe_load(path.read_text()) or {}
    if sorted(origin) != sorted(ORIGIN_KEYS):
        raise TapcolumnError(f"{path}: expected the keys {', '.join(ORIGIN_KEYS)}")
    return {k: str(origin[k]) for k in ORIGIN_KEYS}


def _scene_of(dataset: Path, f: Path) -> str:
    return f.relative_to(dataset).parts[1]  # <protocol>/<scene>/<kind>/part-0.parquet


def _partitions(dataset: Path) -> dict[Path, str]:
    """A dataset's files (relative paths) and their scenes; none when it does not exist."""
    if not dataset.exists():
        return {}
    return {f.relative_to(dataset): _scene_of(dataset, f) for f in tables.table_files(dataset)}


Chains = set[tuple[str, int]]  # (scene, instance): a chain of every kind of that instance


def _chains_of(dataset: Path) -> Chains:
    frame = tables.read_taps(dataset, columns=["scene", "instance"])
    return set(zip(frame.scene.astype(str), frame.instance.astype(int), strict=True))


def _rows_in(frame: pd.DataFrame, columns: list[str], keys: set[tuple]) -> pd.Series:
    """Which rows of `frame` have their `columns` (as text) among `keys`."""
    rows = map(tuple, frame[columns].astype(str).to_numpy().tolist())
    return pd.Series([r in keys for r in rows], index=frame.index, dtype=bool)


def _of_chains(frame: pd.DataFrame, chains: Chains) -> pd.Series:
    """Which rows of a table (scene and instance columns) belong to one of `chains`."""
    return _rows_in(frame, ["scene", "instance"], {(s, str(i)) for s, i in chains})


def _kept(frame: pd.DataFrame, scenes: set[str], chains: Chains) -> pd.DataFrame:
    """The stored rows a piece keeps: not of a scene it replaces, nor of one of its chains."""
    return frame[~(frame.scene.isin(scenes) | _of_chains(frame, chains))]


def _merged_frame(
    old: Path, new: Path, scenes: set[str], chains: Chains, order: list[str]
) -> pd.DataFrame:
    frames = [_kept(tables.read_table(old), scenes, chains)] if old.exists() else []
    frames.append(tables.read_table(new))
    merged = pd.concat(frames, ignore_index=True)
    return merged.sort_values(order, kind="stable").reset_index(drop=True)


def _averaged(steps: Path) -> int | None:
    """How many taps a steps table's steps average (the largest ``n``; None when it is empty)."""
    frame = tables.read_table(steps)
    return int(frame["n"].max()) if "n" in frame and len(frame) else None


def _check_averaging(dest: Path, run: Path) -> None:
    stored_steps, run_steps = layout.table(dest, "steps"), layout.table(run, "steps")
    if not stored_steps.exists():
        return
    mine, theirs = _averaged(stored_steps), _averaged(run_steps)
    if None not in (mine, theirs) and mine != theirs:
        raise TapcolumnError(
            f"{run_steps}: its steps average {theirs} taps, {stored_steps}'s {mine}: rebuild one "
            f"(`tapcolumn restep {dest} --taps-averaged {theirs}`, or the run's tables)"
        )


def restep(dest: Path, taps_averaged: int) -> int:
    """Rebuild the stored copy's steps from its taps, each step's last ``taps_averaged`` taps
    averaged (analysis.steps.aggregate_steps, as the tables rule does); the rows written."""
    if taps_averaged < 1:
        raise TapcolumnError(f"taps_averaged = {taps_averaged}: must be >= 1")
    dest = Path(dest)
    taps = tables.read_table(layout.table(dest, "taps"))
    steps = aggregate_steps(taps, taps_averaged)
    steps = steps.sort_values(list(STEP_KEYS), kind="stable").reset_index(drop=True)
    tables.write_table_atomic(steps, layout.table(dest, "steps"), "steps")
    return len(steps)


def _merge_chain_files(old: Path, new: Path, out: Path, chains: Chains) -> None:
    """One partition file of chains (a row group each) from the stored file's chains that are
    not the piece's and the piece's file, in instance order; the piece's schema."""
    new_file = pq.ParquetFile(new)
    schema = new_file.schema_arrow
    groups: list[tuple[int, pa.Table]] = []
    for source, is_new in ((pq.ParquetFile(old), False), (new_file, True)):
        for i in range(source.num_row_groups):
            group = source.read_row_group(i)
            scene = str(group.column("scene")[0])
            instance = int(group.column("instance")[0].as_py())
            if is_new or (scene, instance) not in chains:
                try:
                    groups.append((instance, group.select(schema.names).cast(schema)))
                except (KeyError, pa.ArrowInvalid) as exc:
                    raise TapcolumnError(
                        f"{old}: its chains' columns are not {new}'s ({exc}): store the whole "
                        "scene again"
                    ) from None
    out.parent.mkdir(parents=True, exist_ok=True)
    with pq.ParquetWriter(out, schema) as writer:
        for _, group in sorted(groups, key=lambda g: g[0]):
            writer.write_table(group, row_group_size=max(len(group), 1))


def _stored_share(dest: Path, scene: str) -> Path:
    return Path(dest) / SCENE_SHARES / f"{scene}.yaml"


def _text(path: Path) -> str | None:
    return path.read_text() if path.is_file() else None


def restart_path(dest: Path, scene: str, kind: str, instance: int, segment: int) -> Path:
    return Path(dest) / RESTARTS / scene / kind / f"i{instance}" / f"seg{segment}.restart"


def store_tables(
    run: Path, dest: Path, restarts: Iterable[tuple[str, str, int, int]] = ()
) -> Stored:
    """Merge results/<run>'s tables into the stored copy `dest` (see the module docstring).

    `restarts`: (scene, kind, instance, segment) whose final.restart is kept as well. The new
    copy is built beside `dest` and swapped in whole: a failure leaves the old copy as it was.
    """
    run, dest = Path(run), Path(dest)
    run_taps = layout.table(run, "taps")
    if not run_taps.is_dir():
        raise TapcolumnError(f"{run_taps}: no taps dataset (run the workflow's tables first)")
    origin = run_origin(run)
    if (dest / ORIGIN).exists() and read_origin(dest) != origin:
        raise TapcolumnError(
            f"{dest / ORIGIN}: the stored tables are {read_origin(dest)}, {run}'s are {origin}: "
            "one stored copy per engine and preset"
        )
    _check_averaging(dest, run)
    new_parts = _partitions(run_taps)
    shares = {s: _text(layout.scene_config(run, s)) for s in set(new_parts.values())}
    missing = sorted(s for s, text in shares.items() if text is None)
    if missing:
        raise TapcolumnError(
            f"{layout.scene_config(run, missing[0])}: no such scene config (run the workflow)"
        )
    old_taps = layout.table(dest, "taps")
    # a scene the copy holds without its share (stored before shares were kept) cannot be told
    # same or different: replacing it would drop its stored chains, so it is refused
    held = set(_partitions(old_taps).values())
    unknown = sorted(s for s in shares if s in held and _text(_stored_share(dest, s)) is None)
    if unknown:
        raise TapcolumnError(
            f"{_stored_share(dest, unknown[0])}: {unknown[0]} is stored without its share of the "
            "config: write the share its chains were run with (`tapcolumn snapshot --scene`) "
            "before storing a piece of it"
        )
    # scenes the piece replaces whole (new to the copy, or stored with another share of the
    # config); of the others it replaces its own chains only
    replaced = {s for s, text in shares.items() if _text(_stored_share(dest, s)) != text}
    chains = _chains_of(run_taps)
    old_parts = {p: s for p, s in _partitions(old_taps).items() if s not in replaced}
    tmp = dest.with_name(f".{dest.name}.tmp")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    try:
        taps = layout.table(tmp, "taps")
        for part in sorted(set(old_parts) | set(new_parts)):
            (taps / part).parent.mkdir(parents=True, exist_ok=True)
            if part in old_parts and part in new_parts:
                _merge_chain_files(old_taps / part, run_taps / part, taps / part, chains)
            else:
                shutil.copy2((old_taps if part in old_parts else run_taps) / part, taps / part)
        for name, order in (("steps", list(STEP_KEYS)), ("timings", TIMING_ORDER)):
            merged = _merged_frame(
                layout.table(dest, name), layout.table(run, name), replaced, chains, order
            )
            tables.write_table_atomic(merged, layout.table(tmp, name), name)
        listed = _store_figure_lists(taps, run, dest, tmp, chains)
        (tmp / ORIGIN).write_text(yaml.safe_dump(origin, sort_keys=False))
        if (dest / SCENE_SHARES).is_dir():
            shutil.copytree(dest / SCENE_SHARES, tmp / SCENE_SHARES)
        (tmp / SCENE_SHARES).mkdir(exist_ok=True)
        for scene, text in shares.items():
            _stored_share(tmp, scene).write_text(text)
        if (dest / RESTARTS).is_dir():
            shutil.copytree(dest / RESTARTS, tmp / RESTARTS)
        for scene, kind, instance, segment in restarts:
            final = layout.segment_dir(run, scene, kind, instance, segment) / "final.restart"
            if not final.is_file():
                raise TapcolumnError(f"{final}: no such restart to store")
            target = restart_path(tmp, scene, kind, instance, segment)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(final, target)
    except BaseException:
        shutil.rmtree(tmp)
        raise
    tables.replace_path(tmp, dest)
    n_taps = sum(len(f) for f in tables.iter_chains(layout.table(dest, "taps"), ["tap"]))
    size = sum(f.stat().st_size for f in dest.rglob("*") if f.is_file())
    cpu = tables.read_table(layout.table(dest, "timings"))["cpu_seconds"].sum() / 3600.0
    return Stored(
        sorted(set(_partitions(layout.table(dest, "taps")).values())),
        n_taps,
        listed,
        size,
        float(cpu),
    )


def _among(frame: pd.DataFrame, keys: pd.DataFrame) -> pd.Series:
    """Whether each row of `frame` is one of the rows `keys` (SORT_KEYS) names."""
    names = set(map(tuple, keys[tables.SORT_KEYS].astype(str).to_numpy().tolist()))
    return _rows_in(frame, tables.SORT_KEYS, names)


def _each_scene(reduce: tables.Reduce) -> tables.Reduce:
    """`reduce` applied to every scene's taps apart."""

    def per_scene(taps: pd.DataFrame) -> pd.DataFrame:
        return pd.concat([reduce(g) for _, g in taps.groupby("scene", sort=True)])

    return per_scene


def _store_figure_lists(taps: Path, run: Path, dest: Path, tmp: Path, chains: Chains) -> int:
    """The list columns of the taps Fig. 1 may draw, from the run for its chains and from the
    old copy for the others: Fig. 1's choice made in every scene apart. The figure chooses
    among all scenes of a width, so its taps are among these; and a piece that replaces one
    scene changes no other scene's choice, whose lists the copy then keeps."""
    scalar = [c for c in fig1_columns.TAPS_COLUMNS if c not in LIST_COLUMNS]
    chosen = tables.read_taps(
        taps, columns=scalar + tables.SORT_KEYS, reduce=_each_scene(fig1_columns.TAPS_REDUCE)
    )
    from_run = _of_chains(chosen, chains)
    old_lists = layout.table(dest, "taps_lists")
    # a copy stored before every scene's extremes were kept holds only the figure's own taps
    kept = tables.read_taps(old_lists, columns=tables.SORT_KEYS) if old_lists.exists() else None
    if kept is not None:
        drawn = fig1_columns.TAPS_REDUCE(chosen)[tables.SORT_KEYS]
        keep = from_run | _among(chosen, kept) | _among(chosen, drawn)
        chosen, from_run = chosen[keep], from_run[keep]
    frames = []
    for own, rows in chosen.groupby(from_run):
        source = layout.table(run if own else dest, "taps_lists")
        frames.append(tables.join_lists(rows, source, LIST_COLUMNS))
    lists = pd.concat(frames, ignore_index=True).drop_duplicates(tables.SORT_KEYS)
    lists = lists.sort_values(tables.SORT_KEYS, kind="stable")[tables.SORT_KEYS + LIST_COLUMNS]
    writer = tables.DatasetWriter(layout.table(tmp, "taps_lists"), "taps")
    for key, part in lists.groupby(list(tables.PARTITION_KEYS), sort=True):
        writer.write(tuple(map(str, key)), pa.Table.from_pandas(part, preserve_index=False))
    writer.close()
    return len(lists)


def contents(dest: Path) -> pd.DataFrame:
    """Per stored scene of the copy `dest`: its engine and preset, chains (instances), taps and
    engine CPU (core-hours, the timings' cpu_seconds)."""
    dest = Path(dest)
    origin = read_origin(dest)
    timings = tables.read_table(layout.table(dest, "timings"))
    per_scene = timings.groupby("scene", sort=True).agg(
        instances=("instance", "nunique"), taps=("tap", "size"), cpu=("cpu_seconds", "sum")
    )
    per_scene["core_hours"] = per_scene.pop("cpu") / 3600.0
    return per_scene.reset_index().assign(copy=str(dest), **origin)


def _thousands(n: int) -> str:
    return f"{int(n):,}".replace(",", " ")


def contents_markdown(dests: Iterable[Path]) -> str:
    """The stored copies' scenes, taps and engine CPU as a markdown table, a total per copy."""
    lines = [
        "| stored copy | engine | scene | instances | taps | engine CPU (core-h) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for dest in dests:
        table = contents(dest)
        engine = (
            table.engine.iloc[0]
            if table.engine.iloc[0] == "box2d"
            else (f"{table.engine.iloc[0]} `{table.preset.iloc[0]}`")
        )
        for r in table.itertuples():
            lines.append(
                f"| `{dest}` | {engine} | {r.scene} | {r.instances} | {_thousands(r.taps)} | "
                f"{r.core_hours:.2f} |"
            )
        size = sum(f.stat().st_size for f in Path(dest).rglob("*") if f.is_file())
        lines.append(
            f"| `{dest}` total, {size / 1e6:.2f} MB | | | | {_thousands(table.taps.sum())} | "
            f"{table.core_hours.sum():.2f} |"
        )
    return "\n".join(lines) + "\n"
