"""The engine-agnostic scene model: every number a deck needs, derived once from the config.

Both engines' templates render from the same `DeckParameters`, so a LIGGGHTS and a LAMMPS deck
of one scene encode the same physics by construction.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from tapcolumn import contact
from tapcolumn.errors import TapcolumnError

RADIUS = 0.5  # sigma = 1
POUR_SPACING = 1.1  # initial vertical spacing of the loose stack (sigma)
SKIN = 0.1  # neighbour skin (sigma): disks never move more than this between rebuilds here


@dataclass
class DeckParameters:
    name: str
    preset: str
    H: float
    N: int
    mu: float
    frictional: bool
    restitution: float
    restitution_input: float
    youngs: float
    poisson: float
    density: float
    mass: float
    gravity: float
    dt: float
    dt_fraction: float
    collision_time: float
    impact_speed: float
    settle_ke: float
    settle_ke_abs: float
    settle_check_steps: int
    settle_budget: float
    settle_max_checks: int
    tap: str
    sine_frequency: float
    skin: float = SKIN
    box_xlo: float = -0.25
    box_xhi: float = 0.0
    box_yhi: float = 0.0
    pour_positions: list[tuple[float, float]] = field(default_factory=list)
    # segment-specific (filled by with_segment)
    restart_in: str = ""
    restart_out: str = "final.restart"
    gamma_file: str = "gammas.txt"
    dump_file: str = "settled.dump"
    overlap_file: str = "overlaps.txt"
    monitor_overlap_every: int = 0
    first_tap: int = 0

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def engine_restitution(target: float) -> float:
    """Restitution coefficient handed to the engine for a target effective restitution.

    The Hertz model with LIGGGHTS' damping law gives exactly e for continuous time (checked by
    integrating the contact ODE); the time-discretised value is measured by the calibration
    tests (tests/test_engine_calibration.py), so no correction is applied here.
    """
    return target


def gamma_ceiling(config: dict[str, Any]) -> float:
    """Largest Gamma any run of this config uses (sets the time step for every scene)."""
    proto = config["protocol"]
    steady = config["steady"]["gammas"] if config["steady"]["widths"] else []
    return max([proto["gamma_max"], *steady])


def pour_positions(h: float, n: int, seed: int) -> list[tuple[float, float]]:
    """Loose initial stack: disk i at height 0.5 + 1.1 i with x uniform in the channel.

    The seeded x offsets make independent instances start from different pours.
    """
    rng = np.random.default_rng(seed)
    xs = rng.uniform(RADIUS, h - RADIUS, size=n)
    ys = RADIUS + 0.05 + POUR_SPACING * np.arange(n)
    return [(float(x), float(y)) for x, y in zip(xs, ys, strict=True)]


def deck_parameters(
    scene: dict[str, Any],
    config: dict[str, Any],
    seed: int = 1,
    preset_name: str | None = None,
    gamma_max: float | None = None,
) -> DeckParameters:
    """All deck numbers of one scene under one accuracy preset."""
    preset_name = preset_name or config["preset"]
    try:
        preset = config["presets"][preset_name]
    except KeyError:
        known = ", ".join(sorted(config["presets"]))
        raise TapcolumnError(f"preset = {preset_name!r} is not defined (known: {known})") from None
    material = config["material"]
    mass = scene["density"] * math.pi * RADIUS**2
    gmax = gamma_ceiling(config) if gamma_max is None else gamma_max
    speed = contact.largest_impact_speed(gmax, material["gravity"])
    t_c = contact.shortest_collision_time(
        mass, preset["youngs_modulus"], material["poisson_ratio"], speed
    )
    dt = preset["dt_fraction"] * t_c
    if dt > contact.STABILITY_FRACTION * t_c:
        raise TapcolumnError(
            f"preset {preset_name}: dt = {dt:.3g} exceeds the stability bound "
            f"{contact.STABILITY_FRACTION * t_c:.3g} (0.2 x Hertz collision time at v = {speed:.3g})"
        )
    check_steps = preset["settle_check_steps"]
    max_checks = max(1, math.ceil(preset["settle_budget"] / (check_steps * dt)))
    n = scene["N"]
    return DeckParameters(
        name=scene["name"],
        preset=preset_name,
        H=scene["H"],
        N=n,
        mu=scene["mu"],
        frictional=scene["frictional"],
        restitution=scene["restitution"],
        restitution_input=engine_restitution(scene["restitution"]),
        youngs=preset["youngs_modulus"],
        poisson=material["poisson_ratio"],
        density=scene["density"],
        mass=mass,
        gravity=material["gravity"],
        dt=float(f"{dt:.6g}"),
        dt_fraction=preset["dt_fraction"],
        collision_time=t_c,
        impact_speed=speed,
        settle_ke=preset["settle_ke"],
        settle_ke_abs=float(f"{preset['settle_ke'] * mass * material['gravity']:.6g}"),
        settle_check_steps=check_steps,
        settle_budget=preset["settle_budget"],
        settle_max_checks=max_checks,
        tap=scene.get("tap", "kick"),
        sine_frequency=scene.get("sine_frequency", 1.0),
        box_xhi=round(scene["H"] + 0.25, 6),
        box_yhi=round(RADIUS + 0.05 + POUR_SPACING * n + 1.0, 6),
        pour_positions=pour_positions(scene["H"], n, seed),
    )
