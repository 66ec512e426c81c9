"""The segment transaction: run taps in one engine process and keep its outputs only if complete.

A segment is a list of taps run by one engine process, from a fresh pour or from the restart
file of the previous segment. Outputs are written to a scratch directory and moved into place
only once the segment is complete and every invariant holds, so a crash, a kill or a violated
invariant never leaves a half-written result that looks finished; the scratch directory of a
failed run is kept as `failed/` beside them, as evidence.
"""

from __future__ import annotations

import gzip
import importlib
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from tapcolumn import engines
from tapcolumn.deck import DeckFiles, DeckPhysics
from tapcolumn.engine_log import engine_failure
from tapcolumn.errors import EngineError
from tapcolumn.observables import parse_run_dir, tap_rows
from tapcolumn.render import write_deck
from tapcolumn.restarts import record_restart, validate_restart
from tapcolumn.scene import check_segment_time_step
from tapcolumn.supervise import children_cpu, run_with_progress

TAPS_FILE = "taps.parquet"  # its presence marks a finished segment: moved into place last
DECK_FILE = "in.tap"
MOVIE_FILE = "movie.dump"  # written only when movie_every > 0 (figures only)


ENGINE_LOGS = ("keep", "compress", "failed_only")  # config outputs.engine_logs


def kept_log(engine: str = "liggghts", engine_log: str = "keep") -> tuple[str, ...]:
    """The engine log a finished segment keeps: as written, gzipped, or none (a failed one's
    scratch directory keeps it as written, in failed/)."""
    if engine_log not in ENGINE_LOGS:
        raise EngineError(f"outputs.engine_logs = {engine_log!r}: not one of {ENGINE_LOGS}")
    name = engines.spec(engine).log_name
    return {"keep": (name,), "compress": (f"{name}.gz",), "failed_only": ()}[engine_log]


def outputs(
    engine: str = "liggghts", keep_dump: bool = True, engine_log: str = "keep"
) -> tuple[str, ...]:
    """Files a finished segment leaves, in the order they are moved into place (taps last)."""
    files = DeckFiles()
    dump = (files.dump_file,) if keep_dump else ()
    return (
        DECK_FILE,
        *kept_log(engine, engine_log),
        *dump,
        files.restart_out,
        TAPS_FILE,
    )


def run_segment(
    params: DeckPhysics,
    gammas: Sequence[float],
    out_dir: Path,
    restart_in: Path | None = None,
    first_tap: int = 0,
    engine: str = "liggghts",
    progress_label: str = "",
    *,
    monitor_overlap_every: int = 0,
    movie_every: int = 0,
    keep_dump: bool = True,
    engine_log: str = "keep",
    annotate: Callable[[pd.DataFrame], pd.DataFrame] | None = None,
    engine_settings: Mapping[str, Any] | None = None,
) -> pd.DataFrame:
    """Run `gammas` taps in one engine process; on success out_dir holds `outputs(engine)`.

    `annotate` adds columns to the per-tap rows before they are written (the workflow's chain
    columns), so a segment's table is computed once, by the job that ran it. `engine_settings`
    is an in-process engine's config section (engines.config_settings: box2d's solver choices;
    None: its defaults); the deck engines take none.
    """
    if len(gammas) == 0:
        raise EngineError(f"scene {params.name}: a segment needs at least one tap")
    if any((not math.isfinite(g)) or g < 0 for g in gammas):
        raise EngineError(f"scene {params.name}: gamma must be finite and >= 0")
    record = engines.spec(engine)
    if not record.module:  # box2d has its own fixed time step
        check_segment_time_step(params, gammas)  # jittered taps may be harder than the deck's dt
    kept_log(engine, engine_log)  # a bad setting fails before the engine runs
    engines.find(engine)  # a missing engine fails here, before any scratch directory
    if not record.module:
        engines.check_driver(engine, params.engine_driver, params.driver_levers)
    if params.restitution_input <= record.min_restitution:
        raise EngineError(
            f"scene {params.name}: restitution = {params.restitution} needs engine input "
            f"{params.restitution_input:.4g}, but {record.title} accepts only "
            f"{record.min_restitution} < e <= 1 (use engine: lammps for lower restitution)"
        )
    if restart_in is not None:
        restart_in = validate_restart(restart_in, engine)
    module = importlib.import_module(record.module) if record.module else None
    # a bad solver choice fails here, before any scratch directory
    solver = module.box2d_settings(engine_settings) if module is not None else None
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=".segment-", dir=out_dir))
    files = DeckFiles(
        restart_in=str(restart_in) if restart_in else "",
        first_tap=first_tap,
        monitor_overlap_every=monitor_overlap_every,
        movie_every=movie_every,
    )
    try:
        (scratch / files.gamma_file).write_text("".join(f"{g:.10g}\n" for g in gammas))
        context = f"scene {params.name}, taps {first_tap}-{first_tap + len(gammas) - 1}"
        log = scratch / record.log_name
        if module is not None:
            # in this process (box2d): the same files as a deck run, DECK_FILE its description
            physics, start_step, records = module.run_chain(params, gammas, scratch, files, solver)
            table = tap_rows(physics, records, start_step, scratch / files.dump_file, {})
        else:
            write_deck(params, scratch / DECK_FILE, files, engine)
            screen = scratch / "screen.txt"
            cpu_before = children_cpu()
            returncode = run_with_progress(
                engines.command(
                    engine, DECK_FILE, record.log_name, params.engine_driver, params.driver_levers
                ),
                scratch,
                screen,
                len(gammas),
                progress_label or context,
            )
            with open(log, "a") as fh:
                # the engine's own CPU time; parse_log turns its loop (wall) times into CPU seconds
                fh.write(f"TAPCOLUMN_CPU {children_cpu() - cpu_before:.6f}\n")
            text = screen.read_text(errors="replace")
            if returncode != 0 or "TAPCOLUMN_ERROR" in text or "TAPCOLUMN_DONE" not in text:
                raise engine_failure(screen, returncode, context, log, restart_in)
            table = parse_run_dir(
                params, scratch, record.log_name, files.dump_file, files.overlap_file
            )
        if len(table) != len(gammas):
            raise EngineError(f"{context}: engine recorded {len(table)} of {len(gammas)} taps")
        if annotate is not None:
            table = annotate(table)
        table.to_parquet(scratch / TAPS_FILE, index=False)
        if engine_log == "compress":  # its rows are parsed: nothing reads it again but a person
            with open(log, "rb") as src, gzip.open(f"{log}.gz", "wb", compresslevel=6) as dst:
                shutil.copyfileobj(src, dst)
        if movie_every > 0:
            if not (scratch / MOVIE_FILE).is_file():
                raise EngineError(f"{context}: movie_every > 0 but the deck wrote no {MOVIE_FILE}")
            os.replace(scratch / MOVIE_FILE, out_dir / MOVIE_FILE)
        # an older finished segment here stops counting as finished before anything is replaced
        (out_dir / TAPS_FILE).unlink(missing_ok=True)
        restart_check = record_restart(scratch / files.restart_out)
        os.replace(restart_check, out_dir / restart_check.name)
        # taps.parquet last: its presence marks the segment finished
        for name in outputs(engine, keep_dump, engine_log):
            os.replace(scratch / name, out_dir / name)
        if (scratch / files.overlap_file).exists():
            os.replace(scratch / files.overlap_file, out_dir / files.overlap_file)
        return table
    except BaseException:
        failed = out_dir / "failed"
        shutil.rmtree(failed, ignore_errors=True)
        os.replace(scratch, failed)  # keep the evidence, out of the way of finished outputs
        raise
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
