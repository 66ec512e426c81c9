"""How far a contact-free stretch of a tap can be advanced in one exact step (prototype).

Used by benchmarks/free_flight_probe.py only: the measured lever of issue 6 that is not built
into the decks (a process per probe costs more than the steps it saves).

The probe deck calls this between flight runs (`shell`): it writes the disks' state, this
module computes the time to the next contact of any disk with another disk, a side wall or the
base, and answers with a LIGGGHTS `variable skip equal K`: the number of time steps until
then, less a margin, or 0 when something touches or the next contact is too close to be worth a
skip. With no contact every disk moves on a straight line (the container's frame has no
gravity in flight; with gravity g every disk falls alike, so pairs still approach on straight
lines and only the base sees a parabola), and velocity-Verlet with a constant force is exact
for any step length, so one step of K dt lands where K steps would (up to round-off).

Standard library only: it runs once per probe of every flight, and its start-up is the cost.

    python -S benchmarks/free_flight_helper.py STATE.dump OUT.in --H 1.846 --dt 1e-5 \
        --max-steps 1000
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path

Disk = tuple[float, float, float, float, float]  # x, y, vx, vy, radius


def read_dump(path: Path) -> list[Disk]:
    """Disks of a one-frame LAMMPS dump with columns id x y vx vy radius (any order)."""
    lines = path.read_text().splitlines()
    try:
        start = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    except StopIteration:
        raise ValueError(f"{path}: no ITEM: ATOMS section") from None
    cols = lines[start].split()[2:]
    n = int(lines[lines.index("ITEM: NUMBER OF ATOMS") + 1])
    idx = [cols.index(c) for c in ("x", "y", "vx", "vy", "radius")]
    rows = [lines[start + 1 + k].split() for k in range(n)]
    return [tuple(float(r[i]) for i in idx) for r in rows]  # type: ignore[misc]


def pair_contact_time(a: Disk, b: Disk) -> float:
    """Time until disks a and b touch on straight relative motion (0 if touching, inf if never)."""
    rx, ry = b[0] - a[0], b[1] - a[1]
    ux, uy = b[2] - a[2], b[3] - a[3]
    reach = a[4] + b[4]
    c = rx * rx + ry * ry - reach * reach
    if c <= 0.0:
        return 0.0
    closing = rx * ux + ry * uy
    if closing >= 0.0:
        return math.inf
    speed2 = ux * ux + uy * uy
    disc = closing * closing - speed2 * c
    if disc < 0.0:
        return math.inf
    # the smaller root, written to avoid cancellation: c / (-b + sqrt(b^2 - a c))
    return c / (-closing + math.sqrt(disc))


def wall_contact_time(d: Disk, width: float, gravity: float) -> float:
    """Time until disk d touches a side wall (x = 0, x = width) or the base (y = 0)."""
    x, y, vx, vy, r = d
    gaps = (x - r, width - r - x, y - r)
    if min(gaps) <= 0.0:
        return 0.0
    t = math.inf
    if vx < 0.0:
        t = min(t, gaps[0] / -vx)
    elif vx > 0.0:
        t = min(t, gaps[1] / vx)
    # base: y - r + vy t - g t^2 / 2 = 0
    if gravity > 0.0:
        t = min(t, (vy + math.sqrt(vy * vy + 2.0 * gravity * gaps[2])) / gravity)
    elif vy < 0.0:
        t = min(t, gaps[2] / -vy)
    return t


def next_contact_time(disks: Sequence[Disk], width: float, gravity: float = 0.0) -> float:
    """Earliest contact of any disk with any other disk, a side wall or the base."""
    t = min((wall_contact_time(d, width, gravity) for d in disks), default=math.inf)
    for i, a in enumerate(disks):
        for b in disks[i + 1 :]:
            if t == 0.0:
                return 0.0
            t = min(t, pair_contact_time(a, b))
    return t


def skip_steps(t_contact: float, dt: float, max_steps: int, margin: int, min_skip: int) -> int:
    """Whole time steps that are surely contact-free, or 0 when fewer than `min_skip`."""
    if math.isinf(t_contact):
        k = max_steps
    else:
        k = min(max_steps, math.floor(t_contact / dt) - margin)
    return k if k >= min_skip else 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("state", type=Path, help="dump with id x y vx vy radius")
    ap.add_argument("out", type=Path, help="LIGGGHTS input to write (variable skip equal K)")
    ap.add_argument("--H", type=float, required=True, help="channel width")
    ap.add_argument("--dt", type=float, required=True, help="the deck's time step")
    ap.add_argument("--max-steps", type=int, required=True, help="steps left in the stretch")
    ap.add_argument("--gravity", type=float, default=0.0, help="gravity in the frame (0: flight)")
    ap.add_argument("--margin", type=int, default=10, help="steps kept before the next contact")
    ap.add_argument("--min-skip", type=int, default=1000, help="shorter skips are not worth it")
    args = ap.parse_args(argv)
    t = next_contact_time(read_dump(args.state), args.H, args.gravity)
    k = skip_steps(t, args.dt, args.max_steps, args.margin, args.min_skip)
    args.out.write_text(f"variable        skip equal {k}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
