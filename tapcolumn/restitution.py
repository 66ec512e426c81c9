"""The engine's restitution input for a target effective restitution, without running the engine.

`discrete_restitution` replays one normal impact with the engines' own arithmetic (LIGGGHTS'
Hertz normal force and damping, integrated by velocity Verlet, whose force sees the half-step
velocity). It reproduces the engine's e_eff to about 1e-6 (tests/test_engine_physics.py checks
it against engine runs of tapcolumn.calibration) and shows where the deviation from the input
comes from: the damping force lags half a step, so e_eff = e_in - kappa dt / t_c(v) + O(dt^2),
kappa ~ 0.16 at e = 0.058. The error depends on the preset only through dt_fraction and grows
with the impact speed (t_c ~ v^(-1/5)).

`centred_restitution_input` is the input that centres e_eff over a range of impact speeds, for
base and pair impacts; tapcolumn.scene gives it to every deck. One constant input cannot remove
the speed dependence, only centre it.
"""

from __future__ import annotations

import math

from scipy.optimize import brentq

from tapcolumn import contact
from tapcolumn.deck import RADIUS, DeckPhysics

KINDS = ("base", "pair")  # a disk onto the base; two disks head-on
APPROACH_STEPS = 20  # steps of free approach before the contact starts
CALIBRATION_SPEEDS = (0.1, 1.0, 10.0, 40.0)  # impact speeds (sqrt(sigma g)) the input is centred on


def impact_contact(physics: DeckPhysics, kind: str) -> contact.Contact:
    """The contact of a `kind` impact: disk-base (m*, R* = m, R) or disk-disk (m / 2, R / 2)."""
    if kind not in KINDS:
        raise ValueError(f"impact kind {kind!r} is not one of {', '.join(KINDS)}")
    wall_and_pair = contact.disk_contacts(physics.mass, RADIUS, physics.youngs, physics.poisson)
    return wall_and_pair[1] if kind == "base" else wall_and_pair[0]


def discrete_restitution(
    e_input: float, speed: float, pair: contact.Contact, dt: float, max_steps: int = 10_000_000
) -> float:
    """e_eff of one normal impact at `speed` as the engine integrates it, without the engine.

    LIGGGHTS 3.8 normal_model_hertz: F = k_n d + gamma_n d', k_n = 4/3 Y* sqrt(R* d),
    gamma_n = 2 sqrt(5/6) |beta| sqrt(2 Y* sqrt(R* d) m*), beta = ln e / sqrt(ln^2 e + pi^2),
    integrated by velocity Verlet in the relative coordinate d (overlap) with the force evaluated
    from the half-step velocity, as `fix nve` does; contact starts APPROACH_STEPS steps in.
    """
    log_e = math.log(e_input)
    damping = 2.0 * math.sqrt(5.0 / 6.0) * abs(log_e) / math.hypot(log_e, math.pi)
    m, r, y = pair.m_eff, pair.r_eff, pair.e_eff
    d = -APPROACH_STEPS * speed * dt
    rate, force, touched = speed, 0.0, False
    for _ in range(max_steps):
        rate += 0.5 * dt * force / m
        d += dt * rate
        if d > 0.0:
            touched = True
            root = math.sqrt(r * d)
            force = -(4.0 / 3.0 * y * root * d + damping * math.sqrt(2.0 * y * root * m) * rate)
        elif touched:
            return -rate / speed  # force is zero again: free flight after the contact
        else:
            force = 0.0
        rate += 0.5 * dt * force / m
    raise RuntimeError(f"impact at speed {speed} did not end within {max_steps} steps")


def restitution_spread(
    e_input: float, physics: DeckPhysics, speeds: tuple[float, ...] = CALIBRATION_SPEEDS
) -> list[float]:
    """Discrete e_eff of base and pair impacts at `speeds` for engine input `e_input`."""
    return [
        discrete_restitution(e_input, v, impact_contact(physics, kind), physics.dt)
        for v in speeds
        for kind in KINDS
    ]


def centred_restitution_input(
    target: float, physics: DeckPhysics, speeds: tuple[float, ...] = CALIBRATION_SPEEDS
) -> float:
    """Engine input whose discrete e_eff over `speeds` (base and pair impacts) is centred on target.

    ValueError when no input in [target, min(1, 2 target)] does it (a time step too coarse).
    """

    def offset(e_input: float) -> float:
        values = restitution_spread(e_input, physics, speeds)
        return 0.5 * (min(values) + max(values)) - target

    return float(brentq(offset, target, min(1.0, 2.0 * target), xtol=1e-8))
