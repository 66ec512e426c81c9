"""The records an engine run leaves: TAPCOLUMN_* lines in its log, loop times, its screen errors.

The decks print the same records for every engine (templates/*/effects.j2, `record_tap`), so this
parses a LIGGGHTS and a LAMMPS log alike. A failed run is turned into one line: the deck's own
TAPCOLUMN_ERROR, else the engine's first ERROR, else how it stopped and the last lines it wrote.

The log holds the records and each flight's run; the settle checks' runs (hundreds per tap) go to
the screen only (a TAPCOLUMN_LOG line says so), so a tap's loop times are summed from the screen
file beside the log, which holds every line the log does and those runs.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from tapcolumn.errors import DumpError, EngineError, TapcolumnError

_TAP_RE = re.compile(r"^TAPCOLUMN_TAP (\S+) (\S+) (\S+) (\S+) (\S+) (\S+) (\S+)\s*$")
_START_RE = re.compile(r"^TAPCOLUMN_START (\d+)")
_LOOP_RE = re.compile(r"^Loop time of (\S+) on")
_LOOP_STEPS_RE = re.compile(r"^Loop time of \S+ on \d+ procs for (\d+) steps")
SCREEN_FILE = "screen.txt"  # the engine's screen output, beside its log (tapcolumn/segment.py)
QUIET_MARK = "TAPCOLUMN_LOG "  # the deck sends the settle checks' runs to the screen only


def _tail(path: Path, lines: int = 6) -> str:
    try:
        text = path.read_text(errors="replace").splitlines()
    except FileNotFoundError:
        return "(no output)"
    keep = [t.strip() for t in text if t.strip()][-lines:]
    return " | ".join(keep)


def engine_failure(
    screen: Path, returncode: int, context: str, log: Path, restart: Path | None = None
) -> TapcolumnError:
    """One line saying why an engine run failed, from its screen output and its log."""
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
    # the engine's own log also echoes the commands
    source = log if log.is_file() and log.stat().st_size > 0 else screen
    return EngineError(
        f"{context}: engine stopped ({how}); last lines of {source.name}: {_tail(source)}"
    )


def _loop_times(lines: Iterable[str]) -> tuple[dict[int, float], float]:
    """Summed loop time of each tap (from TAPCOLUMN_START or the previous tap record to its own),
    and of the whole run."""
    per_tap: dict[int, float] = {}
    loop_time = total = 0.0
    for line in lines:
        if m := _LOOP_RE.match(line):
            loop_time += float(m.group(1))
            total += float(m.group(1))
        elif _START_RE.match(line):
            loop_time = 0.0  # the pour's runs are no tap's
        elif m := _TAP_RE.match(line):
            per_tap[int(m.group(1))] = loop_time
            loop_time = 0.0
    return per_tap, total


def parse_log(log: Path) -> tuple[int, list[dict[str, float]]]:
    """Start step and the per-tap records of an engine log.

    cpu_seconds of a tap is its summed engine loop time (wall clock), converted to CPU seconds
    with the engine process's own CPU time (the TAPCOLUMN_CPU line the runner appends), so a
    loaded machine does not inflate it. The loop times are the screen file's when it is beside
    the log; a log whose settle runs went to the screen only, without it, times no tap (NaN).
    """
    start_step = -1
    records: list[dict[str, float]] = []
    engine_cpu = math.nan
    quiet = False
    with open(log, errors="replace") as fh:
        for line in fh:
            if line.startswith("TAPCOLUMN_CPU "):
                engine_cpu = float(line.split()[1])
            elif line.startswith(QUIET_MARK):
                quiet = True
            elif m := _START_RE.match(line):
                start_step = int(m.group(1))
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
                        "cpu_seconds": math.nan,
                    }
                )
    if start_step < 0:
        raise DumpError(f"{log}: no TAPCOLUMN_START line (engine log truncated?)")
    screen = Path(log).with_name(SCREEN_FILE)
    if screen.is_file():
        with open(screen, errors="replace") as fh:
            per_tap, total_loop = _loop_times(fh)
    elif quiet:
        per_tap, total_loop = {}, 0.0
    else:
        with open(log, errors="replace") as fh:
            per_tap, total_loop = _loop_times(fh)
    # start-up CPU is not any tap's
    scale = (
        min(1.0, engine_cpu / total_loop) if math.isfinite(engine_cpu) and total_loop > 0 else 1.0
    )
    for rec in records:
        rec["cpu_seconds"] = per_tap.get(int(rec["tap"]), math.nan) * scale
    return start_step, records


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
