"""Process supervision of an engine run: its environment, its death with the runner, progress.

The engine is always one serial process started by the runner: it gets the runner's environment
minus a parallel launcher's, one OpenMP thread, SIGKILL when the runner dies (so no engine is
orphaned by a killed job), and its screen output goes to a file that is read incrementally to
report taps done on stderr (the rule's log).
"""

from __future__ import annotations

import ctypes
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

PROGRESS_SECONDS = 10.0
PR_SET_PDEATHSIG = 1  # linux/prctl.h
TAP_MARKER = b"TAPCOLUMN_TAP "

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


def _die_with_parent() -> None:
    """In the engine's process: get SIGKILL when the runner dies, so no engine is orphaned."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except OSError:  # not Linux: an orphan is possible, nothing else changes
        pass


def children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


class ScreenCounter:
    """Counts tap records in a growing screen file, reading only what was added since last time."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.offset = 0
        self.count = 0
        self.tail = b""  # an incomplete last line, kept for the next read

    def update(self) -> int:
        try:
            with open(self.path, "rb") as fh:
                fh.seek(self.offset)
                chunk = fh.read()
        except FileNotFoundError:
            return self.count
        self.offset += len(chunk)
        text = self.tail + chunk
        complete, _, self.tail = text.rpartition(b"\n")
        self.count += sum(1 for line in complete.split(b"\n") if line.startswith(TAP_MARKER))
        return self.count


def run_with_progress(cmd: list[str], cwd: Path, screen: Path, total: int, label: str) -> int:
    """Run the engine, reporting taps done / total on stderr (the rule's log) as they finish."""
    counter = ScreenCounter(screen)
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
                    done = counter.update()
                    if done != reported:
                        print(f"{label}: {done}/{total} taps", file=sys.stderr, flush=True)
                        reported = done
        except BaseException:
            proc.kill()
            proc.wait()
            raise
    return proc.returncode
