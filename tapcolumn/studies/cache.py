"""The studies' cache: one CSV row per (study, setting, cell, pour), appended as each pour ends.

Each (setting, cell) has its own file, results/studies/<study>/cache/<setting>/<cell>.csv,
written by that cell's job only (no two writers share a file, on one machine or a cluster's
shared file system). A row is appended in one write and flushed to disk before the next pour
starts, so a kill loses at most the pour that was running; a last line cut short by a kill is
dropped by `repair` before anything is appended. Every row carries the fingerprint of the physics
that made it (CellSpec.fingerprint): a cache made under other knobs is refused, not mixed in.
Floats are written with repr (shortest round trip), so a row reads back bit for bit.

A cache written before a column was added (ADDED) is read with that column empty, and is
rewritten with today's header, its rows unchanged, before the next row is appended (`upgrade`):
a study stopped under the old columns resumes without rerunning a pour.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from analysis.pour_stats import MOMENTS, TAP_VOLUMES
from tapcolumn import config as cfg
from tapcolumn.studies.spec import CellSpec, StudyError, name_of

KEYS = ["study", "setting", "cell", "seed", "fingerprint"]
# the run's knobs, resolved (preset knobs from the preset, N and restitution from the deck)
KNOBS = [
    "engine",
    "preset",
    "youngs_modulus",
    "dt_fraction",
    "settle_ke",
    "settle_check_steps",
    "settle_budget",
    "sleep_after",
    "sleep_time",
    "sleep_ke",
    "H",
    "N",
    "mu",
    "wall_mu",
    "restitution",
    "tap",
    "sine_frequency",
    "gamma",
    "gamma_jitter",
    "disk_mass",
]
FACTS = ["scene", "dt", "restitution_input", "e_eff_min", "e_eff_max", "taps", "transient"]
MEASURED = [
    "kept",
    *(f"{c}_{s}" for c in MOMENTS for s in ("mean", "m2")),
    "phi_autocorr1",
    "phi_rigid_autocorr1",
    "overlap_bias",
    "max_settled_overlap",
    "n_distinct",
    "packings",
    TAP_VOLUMES,
    "phi_last",
    "phi_rigid_last",
    "gap_code_last",
    "cpu_per_tap",
    "steps_per_tap",
    "cpu_per_tap_kept",
    "cpu_kept_min",
    "cpu_kept_max",
    "steps_per_tap_kept",
    "settle_time_kept",
    "sleeps",
]
TIMING = ["wall_seconds", "engine_cpu_seconds", "host", "load_start"]
COLUMNS = [*KEYS, *KNOBS, *FACTS, "failure", *MEASURED, *TIMING]
# columns added since the first version of the cache, newest last: a cache whose header is
# COLUMNS without the last k of them is an older version, read and upgraded, not refused
ADDED = [TAP_VOLUMES]
TEXT = {
    "study",
    "setting",
    "cell",
    "fingerprint",
    "engine",
    "preset",
    "tap",
    "scene",
    "failure",
    "packings",
    TAP_VOLUMES,
    "gap_code_last",
    "host",
}


def _cell(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    return " ".join(str(value).split()) if isinstance(value, str) else str(value)


def _header(columns: list[str] = COLUMNS) -> str:
    return ",".join(columns) + "\n"


def _older_headers() -> list[str]:
    """The headers of the cache's earlier versions (COLUMNS without the newest added ones)."""
    return [
        _header([c for c in COLUMNS if c not in ADDED[k:]]) for k in range(len(ADDED) - 1, -1, -1)
    ]


def _known_header(path: Path) -> str:
    """The file's header line if it is this version's or an earlier one's, else StudyError."""
    with path.open() as fh:
        header = fh.readline()
    if header != _header() and header not in _older_headers():
        raise StudyError(
            f"{path}: cache columns differ from this version's (move the file away to start over)"
        )
    return header


def upgrade(path: Path) -> bool:
    """Rewrite a cache of an earlier version with today's header, every row's cells unchanged
    (the added columns empty); True if it was rewritten. Atomic: a kill leaves the old file."""
    if not path.is_file() or path.stat().st_size == 0 or _known_header(path) == _header():
        return False
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, restval="", lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    scratch = path.with_name(path.name + ".upgrade")
    with open(scratch, "w") as fh:
        fh.write(buf.getvalue())
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(scratch, path)
    return True


def repair(path: Path) -> int:
    """Cut a last line left unfinished by a kill; the number of bytes cut (0: file sound)."""
    if not path.is_file():
        return 0
    data = path.read_bytes()
    if not data or data.endswith(b"\n"):
        return 0
    keep = data.rfind(b"\n") + 1
    with open(path, "r+b") as fh:
        fh.truncate(keep)
    return len(data) - keep


def append_row(path: Path, row: Mapping[str, Any]) -> None:
    """Append one row (unknown keys refused, missing ones empty), flushed to disk."""
    extra = sorted(set(row) - set(COLUMNS))
    if extra:
        raise StudyError(f"{path}: row has keys the cache does not know: {', '.join(extra)}")
    path.parent.mkdir(parents=True, exist_ok=True)
    upgrade(path)
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([_cell(row.get(c)) for c in COLUMNS])
    fresh = not path.exists() or path.stat().st_size == 0
    with open(path, "a") as fh:
        fh.write((_header() if fresh else "") + buf.getvalue())
        fh.flush()
        os.fsync(fh.fileno())


def read_stored_runs(path: Path) -> pd.DataFrame:
    """A stored runs table (data/studies/) as `seed` takes it; StudyError naming the file when
    it cannot be read or lacks the cache's keys."""
    try:
        runs = read_table(path)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise StudyError(f"{path}: not a readable runs table ({type(exc).__name__})") from None
    missing = sorted(set(KEYS) - set(runs.columns))
    if missing:
        raise StudyError(f"{path}: not a runs table (no column {', '.join(missing)})")
    return runs


def seed(path: Path, spec: CellSpec, runs: pd.DataFrame) -> tuple[int, int]:
    """Start the cache of spec's (setting, cell) at `path` from a stored runs table
    (read_stored_runs), so a study run on a fresh clone runs only the pours the stored table
    lacks: the cell's rows made with its physics (fingerprint), in seed order, every value as
    stored (pandas 3 reads a float's shortest repr back exactly). A cell that has a cache keeps
    it (its pours are the stored ones or more). Returns the rows written and the cell's stored
    rows left out for another fingerprint."""
    if path.is_file() and path.stat().st_size > 0:
        return 0, 0
    mine = runs[(runs.setting == spec.setting) & (runs.cell == spec.cell)]
    own = mine[mine.fingerprint == spec.fingerprint()].sort_values("seed", kind="stable")
    if own.empty:
        return 0, len(mine)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    for row in own.reindex(columns=COLUMNS).to_dict("records"):
        writer.writerow([_cell(_plain(row[c])) for c in COLUMNS])
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".seeding")
    with open(tmp, "w") as fh:
        fh.write(_header() + buf.getvalue())
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return len(own), len(mine) - len(own)


def _plain(value: Any) -> Any:
    """A table cell as the cache writes it: numpy scalars as Python's (repr, not numpy's)."""
    return value.item() if hasattr(value, "item") else value


def read_table(path: Path) -> pd.DataFrame:
    """A cache or runs CSV as a table (text columns as text, empty failures as "")."""
    table = pd.read_csv(path, dtype={c: str for c in TEXT}, keep_default_na=False, na_values=[""])
    for col in TEXT & set(table.columns):
        table[col] = table[col].fillna("")
    return table


def read_rows(path: Path, spec: CellSpec) -> pd.DataFrame:
    """The cached rows of spec's (setting, cell), in today's columns (an earlier version's file:
    the columns added since empty); StudyError when they were made by other physics or by an
    unknown version of the cache, naming the file and what differs."""
    if not path.is_file() or path.stat().st_size == 0:
        return pd.DataFrame(columns=COLUMNS)
    _known_header(path)
    rows = read_table(path)
    for col in ADDED:
        if col not in rows:
            rows[col] = "" if col in TEXT else math.nan
    rows = rows[COLUMNS]
    rows = rows[rows.setting.astype(str) == spec.setting]
    stale = rows[rows.fingerprint != spec.fingerprint()]
    if len(stale):
        first = stale.iloc[0]
        differ = [
            k
            for k in KNOBS
            if k in spec.knobs and _cell(spec.knobs[k]) != _cell(first[k]) and k != "preset"
        ]
        what = f" ({', '.join(differ)} changed)" if differ else ""
        raise StudyError(
            f"{path}: {len(stale)} cached pours were made with other knobs, taps or base "
            f"config{what}; rename the setting or move the cache away"
        )
    return rows.reset_index(drop=True)


def collect(paths: Iterable[Path]) -> pd.DataFrame:
    """The rows of every cell (its job's parquet output), one table in the order given."""
    frames = [pd.read_parquet(p) for p in paths]
    if not frames:
        return pd.DataFrame(columns=COLUMNS)
    return pd.concat(frames, ignore_index=True).reindex(columns=COLUMNS)


def write_rows(rows: pd.DataFrame, path: Path) -> None:
    """A cell's selected rows as its job's output (parquet, all columns, typed)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    table = rows.reindex(columns=COLUMNS)
    for col in TEXT:
        table[col] = table[col].fillna("").astype(str)
    table.to_parquet(path, index=False)


LEGACY = {"phi_rigid": "phi_rigid_mean", "phi": "phi_mean", "gap_code": "gap_code_last"}


def from_legacy(runs: pd.DataFrame, study: str = "paired_pours") -> pd.DataFrame:
    """The run table of the former paired_pours script (one row per pour: the last of its taps'
    phi_rigid, phi and gap code) in the cache's columns: one kept tap per pour, so its mean is
    that tap's value and its M2 is 0. Columns the old table did not have stay empty."""
    out = runs.rename(columns=LEGACY).copy()
    out["study"] = study
    out["cell"] = [
        name_of({"H": h, "mu": mu, "gamma": g})
        for h, mu, g in zip(out.H, out.mu, out.gamma, strict=True)
    ]
    out["kept"] = 1
    out["phi_rigid_last"] = out.phi_rigid_mean
    out["phi_last"] = out.phi_mean
    out["phi_rigid_m2"] = 0.0
    out["phi_m2"] = 0.0
    out["failure"] = ["" if pd.isna(f) else str(f) for f in out.failure]
    return fill_legacy_scene(out.reindex(columns=COLUMNS))


def fill_legacy_scene(runs: pd.DataFrame) -> pd.DataFrame:
    """Runs imported from the former script carry no N and engine: they were LIGGGHTS runs of
    the equal-height columns (config.equal_height_n), which is what is filled in."""
    out = runs.copy()
    missing = out.N.isna() if "N" in out else pd.Series(True, index=out.index)
    if missing.any():
        out.loc[missing, "N"] = [cfg.equal_height_n(h) for h in out.loc[missing, "H"]]
    if "engine" in out:
        out["engine"] = out.engine.astype(object)
        out.loc[missing & out.engine.isna(), "engine"] = "liggghts"
    # one kept tap per pour: its V from its phi (V = N pi / 4 / phi), M2 0, cost of every tap
    for v, phi in (("V_rigid", "phi_rigid"), ("V", "phi")):
        if f"{v}_mean" in out and f"{phi}_mean" in out:
            gap = out[f"{v}_mean"].isna() & out[f"{phi}_mean"].notna()
            if not gap.any():
                continue
            out.loc[gap, f"{v}_mean"] = out.N[gap] * math.pi / 4.0 / out[f"{phi}_mean"][gap]
            out.loc[gap, f"{v}_m2"] = 0.0
    if "cpu_per_tap_kept" in out and "cpu_per_tap" in out:
        out["cpu_per_tap_kept"] = out.cpu_per_tap_kept.fillna(out.cpu_per_tap)
    return out


def read_runs(path: Path, study: str = "paired_pours") -> pd.DataFrame:
    """A runs table as stored in data/studies/: this cache's columns, or the old script's
    (converted by from_legacy)."""
    table = read_table(path)
    return table if "phi_rigid_mean" in table else from_legacy(table, study)
