"""Run one segment of a chain in an engine process and turn its output into per-tap rows.

A segment is a list of taps run by one engine process, from a fresh pour or from the restart
file of the previous segment. Outputs are written to a scratch directory and moved into place
only once the segment is complete and every invariant holds, so a crash, a kill or a violated
invariant never leaves a half-written result that looks finished.
"""

from __future__ import annotations

import ctypes
import hashlib
import math
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis import dumps, geometry
from tapcolumn import engines
from tapcolumn.errors import DumpError, EngineError, TapcolumnError
from tapcolumn.render import write_deck
from tapcolumn.scene import DeckParameters, check_segment_time_step

SETTLED_OVERLAP_BOUND = (
    0.1  # sigma: a settled disk deeper than this in a wall or neighbour is unphysical
)
PROGRESS_SECONDS = 10.0
PR_SET_PDEATHSIG = 1  # linux/prctl.h
LIGGGHTS_MIN_RESTITUTION = 0.05  # LIGGGHTS 3.8 refuses coefficientRestitution <= 0.05
OUTPUTS = ("taps.parquet", "final.restart", "settled.dump", "log.liggghts", "in.tap")
MOVIE_FILE = "movie.dump"  # written only when DeckParameters.movie_every > 0 (figures only)

_TAP_RE = re.compile(r"^TAPCOLUMN_TAP (\S+) (\S+) (\S+) (\S+) (\S+) (\S+) (\S+)\s*$")
_START_RE = re.compile(r"^TAPCOLUMN_START (\d+)")
_LOOP_RE = re.compile(r"^Loop time of (\S+) on")


def find_engine(engine: str = "liggghts") -> str:
    """Executable of `engine` (tapcolumn/engines.py knows where each engine lives)."""
    return engines.find(engine)


# Variables of a parallel launcher. Every Snakemake SLURM job runs its rule inside an srun
# step; an MPI-linked engine (Debian's LIGGGHTS uses Open MPI) that sees SLURM_STEP_* takes
# itself for a rank launched by srun and, without a PMI server for it (MpiDefault=none, or no
# PMIx), aborts in MPI_Init. The engine is always one serial process: run it as an MPI singleton.
LAUNCHER_ENV_PREFIXES = ("SLURM_", "PMI_", "PMIX_")


def engine_environment() -> dict[str, str]:
    """The environment of an engine process: ours, minus the launcher's, one OpenMP thread."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(LAUNCHER_ENV_PREFIXES)}
    env["OMP_NUM_THREADS"] = "1"
    return env


def _tail(path: Path, lines: int = 6) -> str:
    try:
        text = path.read_text(errors="replace").splitlines()
    except FileNotFoundError:
        return "(no output)"
    keep = [t.strip() for t in text if t.strip()][-lines:]
    return " | ".join(keep)


def _engine_failure(
    screen: Path, returncode: int, context: str, restart: Path | None = None
) -> TapcolumnError:
    text = screen.read_text(errors="replace") if screen.exists() else ""
    for line in text.splitlines():
        if line.startswith("TAPCOLUMN_ERROR"):
            return EngineError(f"{context}: {line.removeprefix('TAPCOLUMN_ERROR').strip()}")
    for line in text.splitlines():
        if line.startswith("ERROR"):
            if restart is not None and "read_restart" in line:
                # LIGGGHTS' messages for a damaged restart ("Smallint setting ... not
                # compatible", "Did not assign all atoms") do not say which file it was
                return DumpError(
                    f"{restart}: the engine cannot read this restart file (truncated or "
                    f"corrupted?): {line.strip()}"
                )
            return EngineError(f"{context}: engine error: {line.strip()}")
    how = f"killed by signal {-returncode}" if returncode < 0 else f"exit status {returncode}"
    log = screen.parent / "log.liggghts"  # the engine's own log also echoes the commands
    source = log if log.is_file() and log.stat().st_size > 0 else screen
    return EngineError(
        f"{context}: engine stopped ({how}); last lines of {source.name}: {_tail(source)}"
    )


RESTART_SIGNATURE = {"liggghts": b"Version LIGGGHTS"}  # in the first bytes of a restart file


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def restart_record(path: Path) -> Path:
    """Where the size and sha256 of restart file `path` are recorded: `<path>.check`."""
    return path.with_name(path.name + ".check")


def record_restart(path: Path) -> Path:
    """Record a restart file's size and sha256 as it is written, for `validate_restart`."""
    record = restart_record(path)
    record.write_text(f"{path.stat().st_size} {_sha256(path)}\n")
    return record


def validate_restart(path: Path, engine: str = "liggghts") -> Path:
    """The restart file `path` (resolved) if the engine can be given it; else DumpError naming it.

    LIGGGHTS 3.8 restarts have no footer: the engine reads a file with its last bytes cut off,
    or with bytes overwritten, without complaint, and stops with errors that do not name the
    file on heavier damage. So the runner records every restart's size and sha256 next to it
    (`<restart>.check`) and checks them here, before any engine starts. A restart without a
    record (written by hand or by an older runner) is only checked for the engine's header.
    """
    path = Path(path).resolve()
    if not path.is_file() or path.stat().st_size == 0:
        raise DumpError(f"{path}: restart file is missing or empty")
    size = path.stat().st_size
    record = restart_record(path)
    if record.is_file():
        try:
            text_size, want_sha = record.read_text().split()
            want_size = int(text_size)
        except ValueError:
            raise DumpError(
                f"{record}: malformed restart record (expected '<bytes> <sha256>')"
            ) from None
        if size < want_size:
            raise DumpError(
                f"{path}: restart file is truncated ({size} of the {want_size} bytes recorded in "
                f"{record.name} when it was written)"
            )
        if size != want_size or _sha256(path) != want_sha:
            raise DumpError(
                f"{path}: restart file is corrupted ({size} bytes; its sha256 differs from the one "
                f"recorded in {record.name} when it was written)"
            )
        return path
    signature = RESTART_SIGNATURE.get(engine)
    if signature is not None:
        with open(path, "rb") as fh:
            head = fh.read(256)
        if signature not in head:
            raise DumpError(
                f"{path}: not a {engine} restart file (no {signature.decode()!r} header)"
            )
    return path


def parse_log(log: Path) -> tuple[int, list[dict[str, float]]]:
    """Start step and the per-tap records of an engine log.

    cpu_seconds of a tap is its summed engine loop time (wall clock), converted to CPU seconds
    with the engine process's own CPU time (the TAPCOLUMN_CPU line the runner appends), so a
    loaded machine does not inflate it.
    """
    start_step = -1
    records: list[dict[str, float]] = []
    loop_time = total_loop = 0.0
    engine_cpu = math.nan
    with open(log, errors="replace") as fh:
        for line in fh:
            if m := _LOOP_RE.match(line):
                loop_time += float(m.group(1))
                total_loop += float(m.group(1))
            elif line.startswith("TAPCOLUMN_CPU "):
                engine_cpu = float(line.split()[1])
            elif m := _START_RE.match(line):
                start_step = int(m.group(1))
                loop_time = 0.0
            elif m := _TAP_RE.match(line):
                tap, gamma, step, checks, ke_max, y_max, sleeps = m.groups()
                records.append(
                    {
                        "tap": int(tap),
                        "gamma": float(gamma),
                        "step": int(step),
                        "settle_checks": int(checks),
                        "sleeps": int(float(sleeps)),
                        "ke_max": float(ke_max),
                        "y_max": float(y_max),
                        "cpu_seconds": loop_time,
                    }
                )
                loop_time = 0.0
    if start_step < 0:
        raise DumpError(f"{log}: no TAPCOLUMN_START line (engine log truncated?)")
    if math.isfinite(engine_cpu) and total_loop > 0:
        scale = min(1.0, engine_cpu / total_loop)  # start-up CPU is not any tap's
        for rec in records:
            rec["cpu_seconds"] *= scale
    return start_step, records


_LOOP_STEPS_RE = re.compile(r"^Loop time of \S+ on \d+ procs for (\d+) steps")


def flight_steps(log: Path) -> list[int]:
    """Steps of each tap's flight run: the first run after TAPCOLUMN_START or a tap record."""
    flights: list[int] = []
    waiting = False
    for line in Path(log).read_text().splitlines():
        if line.startswith(("TAPCOLUMN_START ", "TAPCOLUMN_TAP ")):
            waiting = True
        elif waiting and (m := _LOOP_STEPS_RE.match(line)):
            flights.append(int(m.group(1)))
            waiting = False
    return flights


def parse_overlaps(path: Path) -> dict[int, float]:
    """Largest overlap (pair or wall) per tap from the optional overlap monitor."""
    if not path.exists():
        return {}
    table = np.loadtxt(path, comments="#", ndmin=2)
    out: dict[int, float] = {}
    for tap, *depths in table:
        out[int(tap)] = max(out.get(int(tap), 0.0), *map(float, depths))
    return out


def tap_rows(
    params: DeckParameters,
    records: list[dict[str, float]],
    start_step: int,
    dump_path: Path,
    overlaps: dict[int, float],
) -> pd.DataFrame:
    """One row per tap: the record, the settled geometry, and the invariants checked."""
    frames = list(dumps.read_frames(dump_path, n_atoms=params.N))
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


def check_invariants(params: DeckParameters, table: pd.DataFrame) -> None:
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


def parse_run_dir(params: DeckParameters, run_dir: Path) -> pd.DataFrame:
    """Per-tap rows of a finished engine run directory (log + settled dump), invariants checked."""
    log = Path(run_dir) / "log.liggghts"
    if not log.is_file():
        raise DumpError(f"{log}: engine log is missing")
    start_step, records = parse_log(log)
    return tap_rows(
        params,
        records,
        start_step,
        Path(run_dir) / params.dump_file,
        parse_overlaps(Path(run_dir) / "overlaps.txt"),
    )


def _die_with_parent() -> None:
    """In the engine's process: get SIGKILL when the runner dies, so no engine is orphaned."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except OSError:  # not Linux: an orphan is possible, nothing else changes
        pass


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _run_with_progress(cmd: list[str], cwd: Path, screen: Path, total: int, label: str) -> int:
    """Run the engine, reporting taps done / total on stderr (the rule's log) as they finish."""
    with open(screen, "w") as out:
        proc = subprocess.Popen(
            cmd,
            preexec_fn=_die_with_parent,
            cwd=cwd,
            stdout=out,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env=engine_environment(),
        )
        reported = -1
        try:
            while True:
                try:
                    proc.wait(timeout=PROGRESS_SECONDS)
                    break
                except subprocess.TimeoutExpired:
                    done = screen.read_text(errors="replace").count("TAPCOLUMN_TAP ")
                    if done != reported:
                        print(f"{label}: {done}/{total} taps", file=sys.stderr, flush=True)
                        reported = done
        except BaseException:
            proc.kill()
            proc.wait()
            raise
    return proc.returncode


def run_segment(
    params: DeckParameters,
    gammas: Sequence[float],
    out_dir: Path,
    restart_in: Path | None = None,
    first_tap: int = 0,
    engine: str = "liggghts",
    progress_label: str = "",
) -> pd.DataFrame:
    """Run `gammas` taps in one engine process; on success out_dir holds the OUTPUTS."""
    if len(gammas) == 0:
        raise EngineError(f"scene {params.name}: a segment needs at least one tap")
    if any((not math.isfinite(g)) or g < 0 for g in gammas):
        raise EngineError(f"scene {params.name}: gamma must be finite and >= 0")
    check_segment_time_step(params, gammas)  # jittered taps may be harder than the deck's dt
    find_engine(engine)  # a missing engine fails here, before any scratch directory
    if engine == "liggghts" and params.restitution_input <= LIGGGHTS_MIN_RESTITUTION:
        raise EngineError(
            f"scene {params.name}: restitution = {params.restitution} needs engine input "
            f"{params.restitution_input:.4g}, but LIGGGHTS 3.8 accepts only "
            f"{LIGGGHTS_MIN_RESTITUTION} < e <= 1 (use engine: lammps for lower restitution)"
        )
    if restart_in is not None:
        restart_in = validate_restart(restart_in, engine)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=".segment-", dir=out_dir))
    try:
        seg = replace(
            params,
            restart_in=str(restart_in) if restart_in else "",
            first_tap=first_tap,
            overlap_file="overlaps.txt",
        )
        (scratch / seg.gamma_file).write_text("".join(f"{g:.10g}\n" for g in gammas))
        write_deck(seg, scratch / "in.tap", engine)
        screen = scratch / "screen.txt"
        context = f"scene {params.name}, taps {first_tap}-{first_tap + len(gammas) - 1}"
        cpu_before = _children_cpu()
        returncode = _run_with_progress(
            engines.command(engine, "in.tap", "log.liggghts"),
            scratch,
            screen,
            len(gammas),
            progress_label or context,
        )
        with open(scratch / "log.liggghts", "a") as log:
            # the engine's own CPU time; parse_log turns its loop (wall) times into CPU seconds
            log.write(f"TAPCOLUMN_CPU {_children_cpu() - cpu_before:.6f}\n")
        text = screen.read_text(errors="replace")
        if returncode != 0 or "TAPCOLUMN_ERROR" in text or "TAPCOLUMN_DONE" not in text:
            raise _engine_failure(screen, returncode, context, restart_in)
        table = parse_run_dir(seg, scratch)
        if len(table) != len(gammas):
            raise EngineError(f"{context}: engine recorded {len(table)} of {len(gammas)} taps")
        table.to_parquet(scratch / "taps.parquet", index=False)
        if seg.movie_every > 0:
            if not (scratch / MOVIE_FILE).is_file():
                raise EngineError(f"{context}: movie_every > 0 but the deck wrote no {MOVIE_FILE}")
            os.replace(scratch / MOVIE_FILE, out_dir / MOVIE_FILE)
        # an older finished segment here stops counting as finished before anything is replaced
        (out_dir / "taps.parquet").unlink(missing_ok=True)
        record = record_restart(scratch / "final.restart")
        os.replace(record, out_dir / record.name)
        # taps.parquet last: its presence marks the segment finished
        for name in OUTPUTS[::-1]:
            os.replace(scratch / name, out_dir / name)
        if (scratch / "overlaps.txt").exists():
            os.replace(scratch / "overlaps.txt", out_dir / "overlaps.txt")
        return table
    except BaseException:
        failed = out_dir / "failed"
        shutil.rmtree(failed, ignore_errors=True)
        os.replace(scratch, failed)  # keep the evidence, out of the way of finished outputs
        raise
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
