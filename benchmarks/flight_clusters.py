"""What a column does in flight: clusters moving uniformly, and whether they roll on the walls.

Why it matters for speed (issue 6): an event-driven flight can only take long exact steps over
stretches in which every disk moves uniformly. A frictionless column flies apart into free
disks. A frictional one breaks into clusters of disks jammed between the walls that keep their
contacts all through the flight, so no frame is contact-free; this measures whether those
clusters still move uniformly (all disks of a cluster at one velocity, rolling on the walls
without slipping, omega r = |v|, neighbours counter-rotating like gears).

H = 1.846, N = 24, `accurate`, one pour (seed 7) and one tap per Gamma; the state is taken at
the last step of the flight.

    .venv/bin/python benchmarks/flight_clusters.py      # ~15 s

Writes results/benchmarks/flight_clusters.md.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
from free_flight_probe import run_liggghts  # this script's sibling (benchmarks/)

from tapcolumn.deck import DeckFiles
from tapcolumn.render import render_deck
from tapcolumn.studies import run, spec

REPO = Path(__file__).resolve().parent.parent

OUT = REPO / "results" / "benchmarks"
SAME_VELOCITY = 1e-3  # |delta vy| below which touching disks move as one cluster
AT_REST = 1e-3  # |vy| below which a disk sits on the base
ROLLING = 0.01  # relative mismatch of omega r and |vy| still counted as rolling without slip


def flight_end_state(mu: float, gamma: float, work: Path) -> pd.DataFrame:
    """Disks (id, x, y, vx, vy, omegaz) at the last step of the first flight from a pour."""
    knobs = {"preset": "accurate", "H": 1.846, "mu": mu, "gamma": gamma}
    params = run.deck_parameters(spec.single_cell(knobs, taps=1), seed=7)
    (work / "gammas.txt").write_text(f"{gamma}\n")
    (work / "in.tap").write_text(render_deck(params, DeckFiles(flight_end_dump="flight_end.dump")))
    stdout, _ = run_liggghts(work)
    if not (work / "flight_end.dump").exists():
        raise SystemExit(f"liggghts stopped before the flight ended: {stdout[-500:]}")
    names = ["id", "x", "y", "vx", "vy", "omegaz"]
    return pd.DataFrame(np.loadtxt(work / "flight_end.dump", skiprows=9), columns=names)


def clusters(state: pd.DataFrame) -> list[pd.DataFrame]:
    """Groups of disks, in height order, that touch their neighbour and share its velocity."""
    disks = state.sort_values("y").reset_index(drop=True)
    groups, current = [], [0]
    for i in range(1, len(disks)):
        a, b = disks.iloc[i - 1], disks.iloc[i]
        touching = np.hypot(a.x - b.x, a.y - b.y) < 1.0 + 1e-3
        if touching and abs(a.vy - b.vy) < SAME_VELOCITY:
            current.append(i)
        else:
            groups.append(disks.iloc[current])
            current = [i]
    groups.append(disks.iloc[current])
    return groups


def describe(mu: float, gamma: float, state: pd.DataFrame) -> dict:
    groups = clusters(state)
    moving = [g for g in groups if (g.vy.abs() >= AT_REST).all()]
    in_moving = pd.concat(moving) if moving else state.iloc[:0]
    rolling = (in_moving.omegaz.abs() * 0.5 - in_moving.vy.abs()).abs() <= ROLLING * (
        in_moving.vy.abs()
    )
    return {
        "mu": mu,
        "gamma": gamma,
        "clusters": len(groups),
        "largest": max(len(g) for g in groups),
        "disks_at_rest": int((state.vy.abs() < AT_REST).sum()),
        "moving_in_clusters_of_2_plus": int(sum(len(g) for g in moving if len(g) > 1)),
        "moving_rolling_without_slip": int(rolling.sum()),
        "moving_disks": len(in_moving),
    }


def main() -> int:
    rows = []
    for mu in (0.5, 1e-5):
        for gamma in (5.0, 10.0, 20.0):
            with tempfile.TemporaryDirectory() as tmp:
                rows.append(describe(mu, gamma, flight_end_state(mu, gamma, Path(tmp))))
    table = pd.DataFrame(rows)
    OUT.mkdir(parents=True, exist_ok=True)
    md = table.to_markdown(index=False)
    (OUT / "flight_clusters.md").write_text(md + "\n")
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
