"""Progress of a run from its files alone: taps done, rate and ETA per chain and for the run.

Nothing here talks to Snakemake or SLURM, so it works while either runs, on a laptop or on a
cluster's login node, and after a crash. What it reads, for each segment of results/<run>/:

- a finished segment (its taps.parquet): its taps, and its wall time from the last line of its
  job's log (layout.segment_log; Snakemake touches a job's outputs when it ends, so their mtimes
  do not date its start); a segment run without that log counts its taps but no time;
- a running segment (a `.segment-*` scratch directory, tapcolumn/segment.py): the taps its screen
  file records (one TAPCOLUMN_TAP line each), read incrementally between calls, and the time since
  its deck was written;
- a failed one (`failed/` and no taps.parquet).

Taps differ in cost by a factor of 10 along a ramp (Gamma 20 -> 1/3), so an ETA is not remaining
taps / rate: it is the remaining taps' predicted cost (tapcolumn/resources.py) times the measured
ratio of wall time to predicted cost, the chain's own once it has one, else the run's.
"""

from __future__ import annotations

import re
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tapcolumn import config as cfg
from tapcolumn import layout
from tapcolumn.errors import TapcolumnError
from tapcolumn.resources import SegmentCosts
from tapcolumn.segment import DECK_FILE, TAPS_FILE
from tapcolumn.supervise import ScreenCounter

SCRATCH_GLOB = ".segment-*"
SCREEN_FILE = "screen.txt"
# a scratch directory whose screen file is older than this is a killed job's, not a running one
# (the engine writes its screen at least at every settle check, i.e. well under a second)
STALLED_SECONDS = 900.0
# the last line `tapcolumn segment` writes to its job's log (tapcolumn/commands.py)
SEGMENT_DONE_RE = re.compile(rb": (\d+) taps done in ([0-9.]+) s")
LOG_TAIL_BYTES = 4096


@dataclass
class ChainProgress:
    chain: layout.Chain
    total: int
    done: int = 0
    timed: int = 0  # taps of `done` whose wall time is known
    wall: float = 0.0  # seconds spent on the counted taps (finished and running segments)
    predicted_done: float = 0.0  # predicted engine seconds of the counted taps
    predicted_left: float = 0.0
    running: list[tuple[int, int, int]] = field(default_factory=list)  # segment, done, of
    failed: list[int] = field(default_factory=list)
    stalled: list[int] = field(default_factory=list)
    speed: float | None = None  # wall / predicted used for the ETA (own, else the run's)

    @property
    def name(self) -> str:
        c = self.chain
        return f"{c.scene} {c.kind} i{c.instance}"

    @property
    def rate(self) -> float | None:
        """Taps per hour of this chain's own segments while they ran."""
        return 3600.0 * self.timed / self.wall if self.wall > 0 and self.timed > 0 else None

    @property
    def eta(self) -> float | None:
        """Seconds until the chain is done at its speed, if it ran without waiting."""
        if self.done >= self.total:
            return 0.0
        return None if self.speed is None else self.predicted_left * self.speed

    @property
    def state(self) -> str:
        if self.running:
            seg, k, n = self.running[0]
            # every tap run, its rows not yet moved into place
            return f"finishing seg{seg}" if k >= n else f"running seg{seg} ({k}/{n})"
        if self.done >= self.total:
            return "done"
        if self.failed:
            return f"failed seg{self.failed[0]}"
        if self.stalled:
            return f"stalled seg{self.stalled[0]}"
        return "waiting" if self.done == 0 else "queued"


@dataclass
class RunProgress:
    run: str
    chains: list[ChainProgress]
    now: float

    @property
    def total(self) -> int:
        return sum(c.total for c in self.chains)

    @property
    def done(self) -> int:
        return sum(c.done for c in self.chains)

    @property
    def running(self) -> int:
        return sum(len(c.running) for c in self.chains)

    @property
    def failed(self) -> int:
        return sum(len(c.failed) for c in self.chains)

    @property
    def speed(self) -> float | None:
        wall = sum(c.wall for c in self.chains)
        predicted = sum(c.predicted_done for c in self.chains)
        return wall / predicted if wall > 0 and predicted > 0 else None

    @property
    def rate(self) -> float | None:
        """Taps per hour now: the sum of the running chains' rates; with none running, the rate
        of one job (every timed tap over the wall time of every timed segment)."""
        active = [c.rate for c in self.chains if c.running and c.rate is not None]
        if active:
            return sum(active)
        wall = sum(c.wall for c in self.chains)
        return 3600.0 * sum(c.timed for c in self.chains) / wall if wall > 0 else None

    @property
    def eta(self) -> float | None:
        """Seconds left: the remaining work spread over the jobs running now, and no less than
        the slowest chain (a chain's segments run one after another)."""
        if self.done >= self.total:
            return 0.0
        etas = [c.eta for c in self.chains]
        if any(e is None for e in etas):
            return None
        spread = sum(etas) / max(1, self.running)  # type: ignore[arg-type]
        return max(spread, max(etas))  # type: ignore[type-var]


def logged_wall(log: Path) -> float | None:
    """Wall seconds of a finished segment from the end of its job's log, None if not there."""
    try:
        with open(log, "rb") as fh:
            fh.seek(0, 2)
            fh.seek(max(0, fh.tell() - LOG_TAIL_BYTES))
            tail = fh.read()
    except FileNotFoundError:
        return None
    found = SEGMENT_DONE_RE.findall(tail)
    return float(found[-1][1]) if found else None


def _mtime(path: Path) -> float | None:
    try:
        return path.stat().st_mtime
    except FileNotFoundError:
        return None


class Reader:
    """Reads a run's progress; keeps the screen files' read offsets between calls (--watch)."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        config_file = layout.run_config(self.root)
        if not config_file.is_file():
            raise TapcolumnError(f"{config_file}: no such file (is {self.root} a started run?)")
        self.config: dict[str, Any] = cfg.load(config_file)
        self.costs = SegmentCosts(self.config)
        self.counters: dict[Path, ScreenCounter] = {}

    def _running(self, seg_dir: Path, now: float) -> tuple[int, float, bool] | None:
        """Taps done, seconds elapsed and whether alive, of the newest scratch of a segment."""
        newest: tuple[float, Path] | None = None
        for scratch in seg_dir.glob(SCRATCH_GLOB):
            start = _mtime(scratch / DECK_FILE) or _mtime(scratch)
            if start is not None and (newest is None or start > newest[0]):
                newest = (start, scratch)
        if newest is None:
            return None
        start, scratch = newest
        screen = scratch / SCREEN_FILE
        counter = self.counters.setdefault(screen, ScreenCounter(screen))
        done = counter.update()
        last = _mtime(screen) or start
        return done, max(0.0, min(now, last) - start), now - last < STALLED_SECONDS

    def chain(self, c: layout.Chain, now: float) -> ChainProgress:
        cum = self.costs.cumulative(c.scene, c.kind)
        progress = ChainProgress(c, total=len(cum) - 1)
        for s in range(c.n_segments):
            seg_dir = layout.segment_dir(self.root, c.scene, c.kind, c.instance, s)
            n = self.costs.n_taps(c.scene, c.kind, s)
            first = s * self.costs.per_job
            if (seg_dir / TAPS_FILE).is_file():
                progress.done += n
                wall = logged_wall(layout.segment_log(self.root, c.scene, c.kind, c.instance, s))
                if wall is not None:
                    # only timed taps enter the speed, so untimed ones do not make it look fast
                    progress.timed += n
                    progress.wall += wall
                    progress.predicted_done += cum[first + n] - cum[first]
                continue
            running = self._running(seg_dir, now) if seg_dir.is_dir() else None
            if running is not None and running[2]:
                k, elapsed = min(running[0], n), running[1]
                progress.running.append((s, k, n))
                progress.done += k
                progress.timed += k
                progress.wall += elapsed
                progress.predicted_done += cum[first + k] - cum[first]
            elif running is not None:
                progress.stalled.append(s)
            elif (seg_dir / "failed").is_dir():
                progress.failed.append(s)
        progress.predicted_left = float(cum[-1] - cum[min(progress.done, len(cum) - 1)])
        if progress.predicted_done > 0 and progress.wall > 0:
            progress.speed = progress.wall / progress.predicted_done
        return progress

    def read(self, now: float | None = None) -> RunProgress:
        now = time.time() if now is None else now
        chains = [self.chain(c, now) for c in layout.chains(self.config)]
        run = RunProgress(self.config["run"], chains, now)
        fallback = run.speed
        for c in chains:
            if c.speed is None:
                c.speed = fallback
        return run


def duration(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    s = int(round(seconds))
    d, s = divmod(s, 86400)
    h, s = divmod(s, 3600)
    m, s = divmod(s, 60)
    return f"{d}d{h:02d}h{m:02d}m" if d else f"{h}:{m:02d}:{s:02d}"


def rate_text(rate: float | None) -> str:
    return "?" if rate is None else f"{rate:.0f}/h" if rate >= 10 else f"{rate:.2g}/h"


def report(run: RunProgress, all_chains: bool = True) -> Iterator[str]:
    """The lines `tapcolumn status` prints: the run's summary, then one line per chain."""
    pct = 100.0 * run.done / run.total if run.total else 100.0
    eta = duration(run.eta)
    when = (
        time.strftime(" (%Y-%m-%d %H:%M)", time.localtime(run.now + run.eta))
        if run.eta is not None and run.eta > 0
        else ""
    )
    yield (
        f"run {run.run}: {run.done}/{run.total} taps ({pct:.1f} %), {run.running} segments "
        f"running, {run.failed} failed; rate {rate_text(run.rate)}"
        f"{'' if run.running else ' per job'}; ETA {eta}{when}"
    )
    width = max((len(c.name) for c in run.chains), default=5)
    yield f"{'chain':<{width}}  {'taps':>13}  {'rate':>8}  {'ETA':>10}  state"
    for c in run.chains:
        if not all_chains and c.state in ("done", "waiting"):
            continue
        taps, rate, eta = f"{c.done}/{c.total}", rate_text(c.rate), duration(c.eta)
        yield f"{c.name:<{width}}  {taps:>13}  {rate:>8}  {eta:>10}  {c.state}"
