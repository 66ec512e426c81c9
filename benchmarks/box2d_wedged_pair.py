"""Why a Box2D frictional chain can never settle: a wedged pair that climbs the walls.

The Box2D ramp of config/reproduction.yaml at H = 1.78, mu = 0.5, instance 5 stops at its first
tap (Gamma = 20): "not settled after 200 time units (max disk KE 0.71)". This replays that tap
(the chain's own pour and seed) and follows the disks that still move during the settle budget:
the column below is at rest, and two disks wedged across the channel, one against each wall,
roll up and down the walls without slipping (omega r = |v|, counter-rotating) over about 9
sigma, their energy (kinetic, rotational, potential) rising by some 18 m g sigma on each climb
and falling back on each descent, with no decay over the budget. Rolling without slip on walls
that do not move, with a fixed relative position, no force but gravity does work on the pair:
its energy would be constant and it would roll down onto the column. The climbing comes from
the solver: Box2D keeps each contact's impulse from step to step (warm starting), and the
pair's three contacts hold a normal impulse about 1000 times its weight per step, locked in
the wedge, whose friction (a third of it) drives the rolling. A world built afresh from the
same state (as every tap of a chain starts) lets the pair fall and comes to rest within 5 time
units; switching warm starting off in the same world lets it fall too (the column it lands on
still moves 100 time units later).

    .venv/bin/python benchmarks/box2d_wedged_pair.py      # ~1 min

Writes results/benchmarks/box2d_wedged_pair.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from tapcolumn import box2d_engine
from tapcolumn.chain import segment
from tapcolumn.deck import DeckPhysics

REPO = Path(__file__).resolve().parent.parent
RADIUS = 0.5  # sigma = 1
OUT = REPO / "results" / "benchmarks"
CONFIG = REPO / "config" / "reproduction.yaml"
SCENE, KIND, INSTANCE = "H1.78_N22_mu0.5", "ramp", 5
GAMMA = 20.0  # the chain's first tap
MOVING_KE = 1e-5  # disk KE above which a disk counts as moving (the Box2D sleep threshold)
EVERY = 250  # settle checks between rows


def landed_column() -> tuple[box2d_engine.Column, DeckPhysics]:
    """The chain's pour and first tap, up to the start of its settling (gravity on)."""
    settings = box2d_engine.Box2DSettings()
    physics = segment(CONFIG, SCENE, KIND, INSTANCE, 0).physics
    p = box2d_engine.box2d_physics(physics, settings)
    column = box2d_engine.Column(p, settings, box2d_engine.ColumnState.poured(p))
    column.settle("pour", "wedged pair")
    column = box2d_engine.Column(p, settings, column.state())
    column.kick(GAMMA)
    column.gravity(True)
    return column, p


def follow(column: box2d_engine.Column, p: DeckPhysics, checks: int) -> pd.DataFrame:
    """Every EVERY settle checks: the moving disks (two at most: the column below at rest) and
    their energy; stops when nothing moves."""
    inertia = 0.5 * p.mass * RADIUS**2
    rows = []
    for check in range(1, checks + 1):
        column.run(p.settle_check_steps)
        if check % EVERY:
            continue
        s = column.state()
        vx, vy, y = np.asarray(s.vx), np.asarray(s.vy), np.asarray(s.y)
        ke = 0.5 * p.mass * (vx**2 + vy**2)
        moving = np.flatnonzero(ke > MOVING_KE)
        if len(moving) == 0:
            break
        if len(moving) > 2:
            continue  # the column still coming to rest: the pair alone is followed
        omega = np.asarray(s.omega)[moving]
        energy = ke[moving] + 0.5 * inertia * omega**2 + p.mass * p.gravity * y[moving]
        resting = np.setdiff1d(np.arange(p.N), moving)
        ratio = omega * RADIUS / vy[moving]
        rows.append(
            {
                "t (since the pour)": column.step * p.dt,
                "moving disks": " ".join(map(str, moving)),
                "x": " ".join(f"{s.x[i]:.3f}" for i in moving),
                "y lower": y[moving].min(),
                "vy": vy[moving].mean(),
                "omega r / vy": " ".join(f"{r:.3f}" for r in ratio),
                "rolling": bool(np.all(np.abs(np.abs(ratio) - 1) < 0.01)),
                "energy (m g sigma)": energy.sum() / (p.mass * p.gravity),
                "resting column top": y[resting].max(),
            }
        )
    return pd.DataFrame(rows)


def pair_impulses(column: box2d_engine.Column, pair: list[int]) -> pd.DataFrame:
    """The touching contacts of the pair: the normal and tangent impulses Box2D keeps for
    them from step to step (what warm starting applies first in the next step)."""

    def disk(body: object) -> int | str:  # pybox2d wraps a body anew at each access: compare
        return next((i for i, b in enumerate(column.bodies) if b == body), "wall")

    rows = []
    for contact in column.world.contacts:
        if not contact.touching:
            continue
        a, b = disk(contact.fixtureA.body), disk(contact.fixtureB.body)
        if a not in pair and b not in pair:
            continue
        for point in contact.manifold.points[: contact.manifold.pointCount]:
            rows.append(
                {
                    "contact": f"{a}-{b}",
                    "normal impulse per step": point.normalImpulse,
                    "tangent impulse per step": point.tangentImpulse,
                }
            )
    return pd.DataFrame(rows)


def main() -> None:
    column, p = landed_column()
    rows = follow(column, p, p.settle_max_checks)
    # from the first check at which the pair rolls without slipping on both walls
    rolling = rows[rows["rolling"].cummax()]
    energy = rolling["energy (m g sigma)"]
    start = rolling["t (since the pour)"].iloc[0]
    pair = [int(i) for i in rolling["moving disks"].iloc[0].split()]
    # the same world as the chain's, followed to its first rolling row again: its contacts, then
    # a control with warm starting switched off in that world, and one in a world built afresh
    # from that state (as every tap of a chain starts)
    column, p = landed_column()
    column.run(round(start / p.dt) - column.step)
    impulses = pair_impulses(column, pair)
    weight_impulse = p.mass * p.gravity * p.dt
    controls = []
    state = column.state()
    column.world.warmStarting = False
    for label, world in [
        ("same world, warm starting off", column),
        ("world built afresh from the state", box2d_engine.Column(p, column.settings, state)),
    ]:
        world.gravity(True)
        rest = np.nan
        for check in range(1, round(100.0 / (p.settle_check_steps * p.dt)) + 1):
            world.run(p.settle_check_steps)
            if world.ke_max() < p.settle_ke_abs:  # the settle criterion of the chains
                rest = check * p.settle_check_steps * p.dt
                break
        end = world.state()
        controls.append(
            {
                "control": label,
                "time to rest (settle criterion)": rest,
                "pair's lower disk y at the end": min(end.y[i] for i in pair),
                "max disk KE at the end": world.ke_max(),
            }
        )
    OUT.mkdir(parents=True, exist_ok=True)
    text = (
        f"# Box2D wedged pair ({SCENE}, {KIND} instance {INSTANCE}, first tap Gamma = {GAMMA})\n\n"
        f"The pair (disks {pair[0]}, {pair[1]}) rolling alone from t = "
        f"{start:.1f}: its energy {energy.min():.1f} to {energy.max():.1f} m g "
        f"sigma, lower disk between y = {rolling['y lower'].min():.2f} and "
        f"{rolling['y lower'].max():.2f} above a resting column topped at "
        f"{rows['resting column top'].iloc[-1]:.2f}.\n\n"
        + rows.to_markdown(index=False, floatfmt=".3f")
        + f"\n\nThe pair's contacts at t = {start:.1f} (its weight is "
        f"{weight_impulse:.4f} per disk and step):\n\n"
        + impulses.to_markdown(index=False, floatfmt=".4g")
        + "\n\nFrom that state (within 100 time units; NaN: not at rest):\n\n"
        + pd.DataFrame(controls).to_markdown(index=False, floatfmt=".3g")
        + "\n"
    )
    (OUT / "box2d_wedged_pair.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
