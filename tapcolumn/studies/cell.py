"""The job of one (setting, cell): run the pours its plan still needs, then write its rows.

Adaptive rounds live here, inside the job, rather than in the workflow's graph: the number of
pours a cell needs is known only after its pours have run, so a graph could hold them only as a
checkpoint per round (a dry run would show the first round alone, and every round would
re-evaluate the whole graph). A cell's job instead loops: read its cache, let sweep.walk say
which seeds come next, run them one by one (each appended to the cache as it ends), repeat until
the plan is complete. A killed or timed-out job rerun by the workflow resumes at its last
finished pour; a finished cell's job runs no engine at all.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from analysis.pour_stats import pour_record
from tapcolumn.studies import cache, run, sweep
from tapcolumn.studies.spec import CellSpec


def _say(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def pour_row(spec: CellSpec, seed: int, work: Path, failed_dir: Path | None) -> dict[str, Any]:
    """The cache row of pour `seed` of spec: keys, resolved knobs, deck facts, measurements."""
    keep = None if failed_dir is None or not spec.keep_failed else failed_dir / f"seed{seed}"
    result = run.run_pour(spec, seed, work, keep_failed=keep)
    row: dict[str, Any] = {
        "study": spec.study,
        "setting": spec.setting,
        "cell": spec.cell,
        "seed": seed,
        "fingerprint": spec.fingerprint(),
        **{k: v for k, v in spec.preset.items() if k in cache.KNOBS},
        **{k: v for k, v in spec.knobs.items() if k in cache.KNOBS},
        "gamma_jitter": float(spec.knobs.get("gamma_jitter", 0.0)),
        **{k: v for k, v in result.facts.items() if v is not None},
        "taps": spec.taps,
        "transient": spec.transient,
        "failure": result.failure,
    }
    if result.taps is not None:
        row |= pour_record(result.taps, spec.transient)
    return row


def run_cell(
    spec: CellSpec,
    cache_path: Path,
    out: Path,
    failed_dir: Path | None = None,
    say: Callable[[str], None] = _say,
) -> pd.DataFrame:
    """Run spec's missing pours (resuming from cache_path) and write its rows to `out`."""
    cut = cache.repair(cache_path)
    if cut:
        say(f"{cache_path}: dropped an unfinished last line ({cut} bytes)")
    work = cache_path.parent / f".work-{spec.cell}"
    ran = 0
    while True:
        rows = cache.read_rows(cache_path, spec)
        plan = sweep.walk(spec, rows)
        if plan.complete:
            break
        if ran == 0:
            run.check_engine(spec.knobs["engine"])  # fail before a round, not per pour
        say(f"{spec.label()}: {len(plan.pending)} pours to run ({len(rows)} cached)")
        for seed in plan.pending:
            row = pour_row(spec, seed, work, failed_dir)
            cache.append_row(cache_path, row)
            ran += 1
            outcome = row["failure"] or f"phi_rigid {row['phi_rigid_mean']:.4f}"
            say(f"  seed {seed}: {outcome} ({row['wall_seconds']:.1f} s)")
    say(f"{spec.label()}: complete, {len(plan.selected)} pours ({ran} run now)")
    if work.is_dir() and not any(work.iterdir()):
        work.rmdir()
    cache.write_rows(plan.selected, out)
    return plan.selected
