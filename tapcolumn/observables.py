"""Per-tap observables of a settled column and the invariants every tap must hold.

One row per tap from the engine's tap record and its settled frame: V and phi as measured, the
rigid-limit V and phi with the soft-contact overlaps removed (analysis.geometry), the gap code,
overlaps, settle time, sleeps, steps, cost. `check_invariants` stops a chain at the first tap
that is not finite, overlaps more than SETTLED_OVERLAP_BOUND, has swapped disks (tunnelling) or
is not at rest.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis import dumps, geometry
from analysis.errors import DumpError as AnalysisDumpError
from tapcolumn.deck import DeckPhysics
from tapcolumn.engine_log import parse_log, parse_overlaps
from tapcolumn.errors import DumpError, EngineError

SETTLED_OVERLAP_BOUND = (
    0.1  # sigma: a settled disk deeper than this in a wall or neighbour is unphysical
)


def read_settled_frames(dump_path: Path, n_atoms: int) -> list[dumps.Frame]:
    """The settled frames of a run; a malformed dump is tapcolumn's one-line DumpError."""
    try:
        return list(dumps.read_frames(dump_path, n_atoms=n_atoms))
    except AnalysisDumpError as exc:
        raise DumpError(str(exc)) from None


def tap_rows(
    params: DeckPhysics,
    records: list[dict[str, float]],
    start_step: int,
    dump_path: Path,
    overlaps: dict[int, float],
) -> pd.DataFrame:
    """One row per tap: the record, the settled geometry, and the invariants checked."""
    frames = read_settled_frames(dump_path, params.N)
    if len(frames) != len(records):
        raise DumpError(f"{dump_path}: {len(frames)} settled frames for {len(records)} taps")
    rows: list[dict[str, Any]] = []
    prev_step = start_step
    for rec, frame in zip(records, frames, strict=True):
        order = np.argsort(frame.y, kind="stable")
        y, x = frame.y[order], frame.x[order]
        volume = geometry.column_volume(y, params.H)
        # classify the contact network, not the soft-contact overlaps: gaps with overlaps removed
        gaps = geometry.rigid_gaps(x, y, params.H)
        v_rigid = geometry.rigid_volume(x, y, params.H)
        code = geometry.classify_gaps(gaps, params.H)
        rows.append(
            {
                "scene": params.name,
                "H": params.H,
                "N": params.N,
                "mu": params.mu,
                "preset": params.preset,
                "tap": int(rec["tap"]),
                "gamma": rec["gamma"],
                "phi": geometry.packing_fraction(params.N, volume),
                "V": volume,
                "phi_rigid": geometry.packing_fraction(params.N, v_rigid),
                "V_rigid": v_rigid,
                "n_stacked": geometry.nearest_class_counts(gaps, params.H),
                # > 1 sigma: a void under disks jammed between the walls by friction
                "max_gap": float(gaps.max(initial=0.0)),
                "gap_code": code,
                "on_model": geometry.OTHER not in code,
                "settle_time": rec["settle_checks"] * params.settle_check_steps * params.dt,
                # times the column was put to rest (sleep_after / sleep_ke of the preset)
                "sleeps": rec["sleeps"],
                "steps": int(rec["step"] - prev_step),
                "pair_overlap": geometry.pair_overlap(x, y),
                "wall_overlap": geometry.wall_overlap(x, y, params.H),
                "max_overlap": overlaps.get(int(rec["tap"]), math.nan),
                "ke_max": rec["ke_max"],
                "cpu_seconds": rec["cpu_seconds"],
                "order_ok": geometry.order_preserved(frame.ids, frame.y),
                "heights": y.tolist(),
                "xs": x.tolist(),
            }
        )
        prev_step = int(rec["step"])
    table = pd.DataFrame(rows)
    check_invariants(params, table)
    return table


def any_pair_overlap(x: Sequence[float], y: Sequence[float]) -> float:
    """Largest overlap 1 - |r_i - r_j| over all pairs of disks (sigma), 0 when none touch."""
    pos = np.column_stack([np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)])
    if len(pos) < 2:
        return 0.0
    dist = np.hypot(*(pos[:, None, :] - pos[None, :, :]).transpose(2, 0, 1))
    upper = dist[np.triu_indices(len(pos), k=1)]
    return float(max((1.0 - upper).max(), 0.0))


def check_invariants(params: DeckPhysics, table: pd.DataFrame) -> None:
    """Stop with one line naming scene, tap, invariant and value at the first violation."""
    for row in table.itertuples():
        where = f"scene {params.name}, tap {row.tap}"
        values = np.concatenate([row.heights, row.xs, [row.V, row.ke_max]])
        if not np.isfinite(values).all():
            raise EngineError(
                f"{where}: invariant 'finite' violated (non-finite position or energy)"
            )
        # any two disks, not only vertical neighbours: near H = 1 + sqrt(3/4) compressed zigzags
        # bring next-nearest neighbours into contact
        worst = max(row.pair_overlap, row.wall_overlap, any_pair_overlap(row.xs, row.heights))
        if worst > SETTLED_OVERLAP_BOUND:
            raise EngineError(
                f"{where}: invariant 'overlap < {SETTLED_OVERLAP_BOUND}' violated "
                f"(settled overlap {worst:.4g} sigma)"
            )
        if not row.order_ok:
            raise EngineError(
                f"{where}: invariant 'vertical order' violated (disks swapped: tunnelling)"
            )
        if not row.ke_max < params.settle_ke_abs:
            raise EngineError(
                f"{where}: invariant 'at rest' violated (max disk KE {row.ke_max:.3g} >= "
                f"{params.settle_ke_abs:.3g})"
            )


def parse_run_dir(
    params: DeckPhysics,
    run_dir: Path,
    log_name: str = "log.liggghts",
    dump_file: str = "settled.dump",
    overlap_file: str = "overlaps.txt",
) -> pd.DataFrame:
    """Per-tap rows of a finished engine run directory (log + settled dump), invariants checked."""
    log = Path(run_dir) / log_name
    if not log.is_file():
        raise DumpError(f"{log}: engine log is missing")
    start_step, records = parse_log(log)
    return tap_rows(
        params,
        records,
        start_step,
        Path(run_dir) / dump_file,
        parse_overlaps(Path(run_dir) / overlap_file),
    )
