"""Why a Box2D frictional chain can never settle: a wedged pair that climbs the walls.

The Box2D ramp of config/reproduction.yaml at H = 1.78, mu = 0.5, instance 5 stops at its first
tap (Gamma = 20): "not settled after 200 time units (max disk KE 0.71)". This replays that tap
(the chain's own pour and seed) and follows the disks that still move during the settle budget:
the column below is at rest, and two disks wedged across the channel, one against each wall,
roll up and down the walls without slipping (omega r = |v|, counter-rotating) over about 9
sigma, their energy (kinetic, rotational, potential) rising by some 18 m g sigma on each climb
and falling back on each descent, with no decay over the budget. Rolling without slip at walls
that do not move, with a fixed relative position, no force but gravity does work on the pair:
its energy would be constant and it would roll down onto the column. The climbing force is the
hard-body solver's (its contact and position corrections), not the physics'.

    .venv/bin/python benchmarks/box2d_wedged_pair.py      # ~1 min

Writes results/benchmarks/box2d_wedged_pair.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from tapcolumn import box2d_engine
from tapcolumn.chain import segment

REPO = Path(__file__).resolve().parent.parent
RADIUS = 0.5  # sigma = 1
OUT = REPO / "results" / "benchmarks"
CONFIG = REPO / "config" / "reproduction.yaml"
SCENE, KIND, INSTANCE = "H1.78_N22_mu0.5", "ramp", 5
GAMMA = 20.0  # the chain's first tap
MOVING_KE = 1e-5  # disk KE above which a disk counts as moving (the Box2D sleep threshold)
EVERY = 250  # settle checks between rows


def wedged_pair_rows() -> pd.DataFrame:
    """Every EVERY settle checks after the first tap: the moving disks and their energy."""
    settings = box2d_engine.Box2DSettings()
    physics = segment(CONFIG, SCENE, KIND, INSTANCE, 0).physics
    p = box2d_engine.box2d_physics(physics, settings)
    column = box2d_engine.Column(p, settings, box2d_engine.ColumnState.poured(p))
    column.settle("pour", "wedged pair")
    column = box2d_engine.Column(p, settings, column.state())
    column.kick(GAMMA)
    column.gravity(True)
    inertia = 0.5 * p.mass * RADIUS**2
    rows = []
    for check in range(1, p.settle_max_checks + 1):
        column.run(p.settle_check_steps)
        if check % EVERY:
            continue
        s = column.state()
        vx, vy, y = np.asarray(s.vx), np.asarray(s.vy), np.asarray(s.y)
        ke = 0.5 * p.mass * (vx**2 + vy**2)
        moving = np.flatnonzero(ke > MOVING_KE)
        omega = np.array([column.bodies[i].angularVelocity for i in moving])
        energy = ke[moving] + 0.5 * inertia * omega**2 + p.mass * p.gravity * y[moving]
        if len(moving) > 2:
            continue  # the column still coming to rest: the pair alone is followed
        resting = np.setdiff1d(np.arange(p.N), moving)
        rows.append(
            {
                "time": check * p.settle_check_steps * p.dt,
                "moving disks": " ".join(map(str, moving)),
                "x": " ".join(f"{s.x[i]:.3f}" for i in moving),
                "y lower": y[moving].min(),
                "vy": vy[moving].mean(),
                "omega r / vy": " ".join(
                    f"{w * RADIUS / v:.3f}" for w, v in zip(omega, vy[moving], strict=True)
                ),
                "rolling": bool(np.all(np.abs(np.abs(omega * RADIUS / vy[moving]) - 1) < 0.01)),
                "energy (m g sigma)": energy.sum() / (p.mass * p.gravity),
                "resting column top": y[resting].max(),
            }
        )
    return pd.DataFrame(rows)


def main() -> None:
    rows = wedged_pair_rows()
    # from the first check at which the pair rolls without slipping on both walls
    rolling = rows[rows["rolling"].cummax()]
    OUT.mkdir(parents=True, exist_ok=True)
    energy = rolling["energy (m g sigma)"]
    text = (
        f"# Box2D wedged pair ({SCENE}, {KIND} instance {INSTANCE}, first tap Gamma = {GAMMA})\n\n"
        f"The pair rolling alone from t = {rolling.time.iloc[0]:.1f}: its energy "
        f"{energy.min():.1f} to "
        f"{energy.max():.1f} m g sigma, lower disk between y = {rolling['y lower'].min():.2f} "
        f"and {rolling['y lower'].max():.2f} above a resting column topped at "
        f"{rows['resting column top'].iloc[-1]:.2f}.\n\n"
        + rows.to_markdown(index=False, floatfmt=".3f")
        + "\n"
    )
    (OUT / "box2d_wedged_pair.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
