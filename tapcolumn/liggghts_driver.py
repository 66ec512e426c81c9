"""Run a rendered LIGGGHTS deck in this process through libliggghts, one command at a time.

    python -m tapcolumn.liggghts_driver DECK LOG [--lever skip_free_flight]

The engine mode `engine_driver: library` (tapcolumn.engines): tapcolumn.supervise starts this as
the engine's process, exactly like `liggghts -in DECK -log LOG`, with the same working directory,
screen and files. With no lever it runs the deck as `-in` does, so the log, dumps and restart are
those of the executable (the per-tap table is byte-identical, tests/test_liggghts_driver.py).

Each deck line goes to lammps_command. The deck's loops (`label`, `jump SELF`, `if ... then "jump
SELF ..."`, `next`) stay LIGGGHTS' own: the instance is opened with `-in DECK` (never read through)
so that `jump SELF` has a file to rewind, and a jump leaves it scanning for the label, skipping
every command but `label` (lammps_command then returns NULL). The driver feeds the lines in file
order and, at the end of the file while the engine is still scanning, starts again from the top:
with unique labels that is the rewind. Running the lines one by one is what lets a lever replace
a phase of the tap cycle; lammps_file runs the same deck to the same bytes but gives no such hook.

Levers (each off unless named):
* skip_free_flight: in a kick tap's flight (`run ${flight_steps}`: gravity off, container frame,
  no force but contacts), whenever no disk touches another disk or a wall, the disks move on
  straight lines, so the driver advances them analytically, x += v k dt, up to a few steps before
  the first contact those lines reach (or the end of the flight), and moves the step counter on
  by k. Positions then differ from stepping only by rounding (k additions of v dt against one).
"""

from __future__ import annotations

import argparse
import enum
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tapcolumn.errors import TapcolumnError
from tapcolumn.liggghts_library import Liggghts

LEVERS = ("skip_free_flight",)
# the kick tap's flight run as templates/liggghts/effects.j2 (tap_kick) writes it
FLIGHT_RUN = re.compile(r"^run\s+\$\{flight_steps\}\s+post\s+no\s*$")
WALL = re.compile(
    r"^fix\s+(\S+)\s+\S+\s+wall/gran\s.*\bprimitive\s+type\s+\d+\s+([xyz])plane\s+(\S+)"
)
# an index variable is defined once and ignored after: a command with no effect that the engine
# skips while it scans for a label, so its result says whether it is scanning
PROBE = "variable tapcolumn_driver_probe index 0"
# fixes that exert no force on a disk out of contact: a flight with only these is free flight.
# `print` (the overlap monitor) and any dump want every step, so they keep the flight stepped.
FORCE_FREE_FIXES = {"property/global", "wall/gran", "nve", "nve/sphere", "enforce2d"}
# steps run between contact checks while disks touch, doubled at each check that still finds a
# contact: a wedged frictional column stays in contact all flight, and every extra run boundary
# re-evaluates the contact damping once with full-step velocities (a perturbation of the path)
CHUNK_STEPS = 200
MARGIN_STEPS = 2  # an analytic advance stops this many steps before the first contact
MIN_SKIP_STEPS = 2 * CHUNK_STEPS  # a shorter contact-free stretch is stepped


class Scan(enum.Enum):
    RUNNING = "running"  # the engine runs the next command
    SCANNING = "scanning"  # the engine skips commands until its label
    UNKNOWN = "unknown"  # after a label, a jump or an if: ask with PROBE when it matters


@dataclass
class FlightStats:
    flights: int = 0
    stepped: int = 0
    skipped: int = 0


@dataclass
class Walls:
    """The deck's primitive granular walls: (axis 0/1/2, coordinate) of each plane."""

    planes: list[tuple[int, float]] = field(default_factory=list)


def deck_lines(deck: Path) -> list[str]:
    """The deck's lines; TapcolumnError for what the driver cannot replay as `-in` would."""
    lines = deck.read_text().splitlines()
    labels: dict[str, int] = {}
    for number, line in enumerate(lines, 1):
        words = line.split("#", 1)[0].split()
        if words and words[-1].endswith("&"):
            raise TapcolumnError(f"{deck}:{number}: continued lines (&) are not supported")
        if words[:1] == ["label"] and len(words) == 2:
            if words[1] in labels:
                raise TapcolumnError(
                    f"{deck}:{number}: label {words[1]} also on line {labels[words[1]]}: the "
                    "driver replays jumps only to unique labels"
                )
            labels[words[1]] = number
    return lines


def deck_walls(lines: list[str]) -> Walls:
    walls = Walls()
    for line in lines:
        if m := WALL.match(line.strip()):
            walls.planes.append(("xyz".index(m.group(2)), float(m.group(3))))
        elif "wall/gran" in line.split("#", 1)[0]:
            raise TapcolumnError(
                f"skip_free_flight: cannot see this wall's contacts: {line.strip()}"
            )
    return walls


def first_contact(x: np.ndarray, v: np.ndarray, r: np.ndarray, walls: Walls) -> float:
    """Time until the first disk-disk or disk-wall contact along straight lines (0: one now)."""
    t = math.inf
    for axis, c in walls.planes:
        dist = np.abs(x[:, axis] - c) - r
        if (dist <= 0).any():
            return 0.0
        closing = v[:, axis] * (c - x[:, axis]) > 0
        if closing.any():
            t = min(t, float((dist[closing] / np.abs(v[closing, axis])).min()))
    i, j = np.triu_indices(len(x), 1)
    d = x[j, :2] - x[i, :2]
    w = v[j, :2] - v[i, :2]
    reach = r[i] + r[j]
    c = (d * d).sum(1) - reach * reach
    if (c <= 0).any():
        return 0.0
    b = (d * w).sum(1)
    a = (w * w).sum(1)
    disc = b * b - a * c
    hit = (b < 0) & (disc > 0)  # closing, and the lines come within reach
    if hit.any():
        t = min(t, float(((-b[hit] - np.sqrt(disc[hit])) / a[hit]).min()))
    return t


class Driver:
    def __init__(self, deck: Path, log: Path, levers: tuple[str, ...] = ()) -> None:
        unknown = sorted(set(levers) - set(LEVERS))
        if unknown:
            raise TapcolumnError(f"driver lever {unknown[0]!r} is not one of {', '.join(LEVERS)}")
        self.lines = deck_lines(deck)
        self.levers = set(levers)
        self.walls = deck_walls(self.lines) if "skip_free_flight" in self.levers else Walls()
        self.engine = Liggghts(["-in", str(deck), "-log", str(log)])
        self.fixes: dict[str, str] = {}  # active fixes, id -> style (top-level commands)
        self.dumps: set[str] = set()
        self.stats = FlightStats()

    def run(self) -> None:
        state = Scan.RUNNING
        skipped = 0  # lines skipped in a row: more than the deck means the label is missing
        i = 0
        while True:
            if i == len(self.lines):
                if state is Scan.UNKNOWN:
                    state = self._probe()
                if state is Scan.RUNNING:
                    return
                i = 0  # still scanning: the jump rewound the file
            line = self.lines[i]
            i += 1
            words = line.split("#", 1)[0].split()
            if not words:
                self.engine.command(line)
                continue
            if self.levers and FLIGHT_RUN.match(line.strip()):
                if state is Scan.UNKNOWN:
                    state = self._probe()
                if state is Scan.RUNNING and self._free_flight_possible():
                    self._flight()
                    continue
            name = self.engine.command(line)
            if name is None or (words[0] == "label" and state is Scan.SCANNING):
                skipped += 1
                if skipped > len(self.lines):
                    raise TapcolumnError("ERROR: Label wasn't found in input script")
                state = Scan.UNKNOWN if words[0] == "label" else Scan.SCANNING
                continue
            skipped = 0
            self._track(words)
            state = Scan.UNKNOWN if words[0] in ("jump", "if", "include") else Scan.RUNNING

    def _probe(self) -> Scan:
        return Scan.SCANNING if self.engine.command(PROBE) is None else Scan.RUNNING

    def _track(self, words: list[str]) -> None:
        if words[0] == "fix" and len(words) >= 4:
            self.fixes[words[1]] = words[3]
        elif words[0] == "unfix" and len(words) >= 2:
            self.fixes.pop(words[1], None)
        elif words[0] == "dump" and len(words) >= 2:
            self.dumps.add(words[1])
        elif words[0] == "undump" and len(words) >= 2:
            self.dumps.discard(words[1])

    def _free_flight_possible(self) -> bool:
        return not self.dumps and set(self.fixes.values()) <= FORCE_FREE_FIXES

    def _flight(self) -> None:
        """The flight run, its contact-free stretches advanced analytically."""
        eng = self.engine
        total = int(round(eng.variable("flight_steps")))
        dt = eng.dt
        r = eng.gather("radius", 1)[:, 0]
        done = stepped = skipped = 0
        chunk = CHUNK_STEPS
        while done < total:
            remaining = total - done
            x = eng.gather("x", 3)
            v = eng.gather("v", 3)
            t = first_contact(x, v, r, self.walls)
            free = remaining if t == math.inf else min(remaining, math.floor(t / dt) - MARGIN_STEPS)
            if free >= min(MIN_SKIP_STEPS, remaining):
                eng.scatter("x", x + v * (free * dt))
                eng.step = eng.step + free
                done += free
                skipped += free
                chunk = CHUNK_STEPS
                continue
            n = min(chunk, remaining)
            eng.command(f"run {n} post no")
            done += n
            stepped += n
            chunk = chunk * 2 if t == 0.0 else CHUNK_STEPS
        self.stats.flights += 1
        self.stats.stepped += stepped
        self.stats.skipped += skipped
        eng.command(f'print "TAPCOLUMN_FLIGHT {total} stepped {stepped} skipped {skipped}"')

    def close(self) -> None:
        self.engine.close()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tapcolumn.liggghts_driver", description=__doc__)
    p.add_argument("deck", type=Path)
    p.add_argument("log", type=Path)
    p.add_argument("--lever", action="append", default=[], choices=LEVERS)
    args = p.parse_args(argv)
    try:
        driver = Driver(args.deck, args.log, tuple(args.lever))
        driver.run()
        driver.close()
    except TapcolumnError as exc:
        # the engine's own failures print `ERROR: ...` on the screen: engine_log reads this alike
        message = str(exc)
        print(message if message.startswith("ERROR") else f"ERROR: {message}", flush=True)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
