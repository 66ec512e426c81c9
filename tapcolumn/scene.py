"""The engine-agnostic scene model: every number a deck needs, derived once from the config.

`deck_physics` turns a validated scene and preset into a frozen `tapcolumn.deck.DeckPhysics`:
the time step from the Hertz collision time at the hardest impact, the engine's restitution
input (tapcolumn.restitution), the settling and sleeping thresholds in engine units, the pour.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from tapcolumn import config as cfg
from tapcolumn import contact
from tapcolumn.deck import POUR_SPACING, RADIUS, DeckPhysics
from tapcolumn.errors import TapcolumnError
from tapcolumn.restitution import CALIBRATION_SPEEDS, centred_restitution_input


def engine_restitution(params: DeckPhysics) -> float:
    """Restitution coefficient handed to the engine for the target effective restitution.

    The Hertz law with this damping gives exactly e in continuous time, but velocity-Verlet
    evaluates the damping with half-step velocities, which lowers e_eff by about
    0.16 dt / t_c(v) - more at faster impacts (measured: 0.0515-0.0556 for input 0.058 at the
    fast preset). The input is the one whose discrete e_eff over impact speeds 0.1-40, for base
    and pair impacts, is centred on the target (tapcolumn/restitution.py replays the engine's
    arithmetic; tests/test_engine_physics.py checks the engine against it).
    """
    # the impacts the deck's time step was chosen for: 0.1 up to its largest impact speed
    speeds = tuple(v for v in CALIBRATION_SPEEDS if v < params.impact_speed)
    speeds += (params.impact_speed,)
    try:
        return round(centred_restitution_input(params.restitution, params, speeds), 6)
    except ValueError:
        raise TapcolumnError(
            f"preset {params.preset}: no engine restitution gives e = {params.restitution} at "
            f"dt = {params.dt:.3g} (dt_fraction {params.dt_fraction}); use a smaller dt_fraction"
        ) from None


def gamma_ceiling(config: dict[str, Any]) -> float:
    """Largest Gamma any run of this config uses (sets the time step for every scene)."""
    proto = config["protocol"]
    steady = config["steady"]["gammas"] if config["steady"]["widths"] else []
    return max([proto["gamma_max"], *steady])


def time_step_gamma(config: dict[str, Any], gammas: Sequence[float]) -> float:
    """The Gamma a segment applying `gammas` chooses its time step for (config `time_step`).

    `ceiling`: the config's largest Gamma, so every segment of a scene has one dt; `segment`:
    the largest of `gammas` (jittered values), so a gentle segment is not stepped at the
    collision time of the hardest impact of the study.
    """
    if config.get("time_step", "ceiling") == "ceiling":
        return gamma_ceiling(config)
    if len(gammas) == 0:
        raise TapcolumnError("time_step = segment: the segment has no taps to choose dt for")
    return max(float(g) for g in gammas)


def pour_positions(h: float, n: int, seed: int) -> tuple[tuple[float, float], ...]:
    """Loose initial stack: disk i at height 0.5 + 1.1 i with x uniform in the channel.

    The seeded x offsets make independent instances start from different pours.
    """
    rng = np.random.default_rng(seed)
    xs = rng.uniform(RADIUS, h - RADIUS, size=n)
    ys = RADIUS + 0.05 + POUR_SPACING * np.arange(n)
    return tuple((float(x), float(y)) for x, y in zip(xs, ys, strict=True))


def _round_down(x: float, digits: int = 6) -> float:
    """x to `digits` significant digits, rounded towards zero (x > 0)."""
    out = float(f"{x:.{digits}g}")
    if out > x:
        out = float(f"{out - 10.0 ** (math.floor(math.log10(out)) - digits + 1):.{digits}g}")
    return out


def deck_time_step(dt: float, bound: float) -> float:
    """dt as the deck writes it (6 significant digits), never rounded up past the bound."""
    out = float(f"{dt:.6g}")
    return _round_down(dt) if out > bound else out


def check_time_step(
    dt: float, t_c: float, *, where: str, mass: float, speed: float, gamma: float, note: str = ""
) -> None:
    """Refuse a time step above STABILITY_FRACTION x the Hertz collision time, printing the bound.

    t_c is contact.shortest_collision_time for the disk mass and the largest impact speed; the
    bound is printed rounded down, so a time step copied from the message is accepted.
    """
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
        raise TapcolumnError(f"{where}: dt = {dt!r} is out of range: must be a number > 0")
    bound = contact.STABILITY_FRACTION * t_c
    if dt > bound:
        raise TapcolumnError(
            f"{where}: dt = {dt:.6g} exceeds the stability bound {_round_down(bound):.6g} "
            f"(0.2 x Hertz collision time {t_c:.4g} for disk mass {mass:.4g} at impact speed "
            f"{speed:.4g}, Gamma = {gamma:g}{note})"
        )


def check_segment_time_step(params: DeckPhysics, gammas: Sequence[float]) -> None:
    """Refuse taps harder than the ones the deck's time step was chosen for (e.g. jittered Gamma).

    params.dt was checked at params.impact_speed; a Gamma whose impact speed is larger has a
    shorter collision time, and the same dt may then exceed 0.2 of it.
    """
    gamma = max(gammas)
    speed = contact.largest_impact_speed(gamma, params.gravity)
    if speed <= params.impact_speed:
        return
    t_c = contact.shortest_collision_time(params.mass, params.youngs, params.poisson, speed)
    check_time_step(
        params.dt,
        t_c,
        where=f"scene {params.name}",
        mass=params.mass,
        speed=speed,
        gamma=gamma,
        note=f"; the time step was chosen for impact speeds up to {params.impact_speed:.4g}",
    )


def deck_physics(
    scene: dict[str, Any],
    config: dict[str, Any],
    seed: int = 1,
    preset_name: str | None = None,
    gamma_max: float | None = None,
    dt: float | None = None,
) -> DeckPhysics:
    """All deck numbers of one scene under one accuracy preset.

    The time step is the preset's dt_fraction x the Hertz collision time at the largest impact
    speed, or `dt` when the user gives one; either is refused above the stability bound.
    """
    preset_name = preset_name or config["preset"]
    try:
        # presets built in code (benchmarks, tests) get the schema's defaults of optional keys
        preset = {**cfg.preset_defaults(), **config["presets"][preset_name]}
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
    if dt is None:
        fraction = preset["dt_fraction"]
        dt = fraction * t_c
        where = f"scene {scene['name']}, preset {preset_name} (dt_fraction {fraction:g})"
        check_time_step(dt, t_c, where=where, mass=mass, speed=speed, gamma=gmax)
    else:  # a time step the user gave: the same bound applies
        check_time_step(dt, t_c, where=f"scene {scene['name']}", mass=mass, speed=speed, gamma=gmax)
        fraction = float(f"{dt / t_c:.6g}")
    check_steps = preset["settle_check_steps"]
    max_checks = max(1, math.ceil(preset["settle_budget"] / (check_steps * dt)))
    n = scene["N"]
    params = DeckPhysics(
        name=scene["name"],
        preset=preset_name,
        H=scene["H"],
        N=n,
        mu=scene["mu"],
        frictional=scene["frictional"],
        restitution=scene["restitution"],
        restitution_input=scene["restitution"],  # replaced by the calibrated input below
        youngs=preset["youngs_modulus"],
        poisson=material["poisson_ratio"],
        density=scene["density"],
        mass=mass,
        gravity=material["gravity"],
        dt=deck_time_step(dt, contact.STABILITY_FRACTION * t_c),
        dt_fraction=fraction,
        collision_time=t_c,
        impact_speed=speed,
        settle_ke=preset["settle_ke"],
        settle_ke_abs=float(f"{preset['settle_ke'] * mass * material['gravity']:.6g}"),
        settle_check_steps=check_steps,
        settle_budget=preset["settle_budget"],
        settle_max_checks=max_checks,
        sleep_ke_abs=float(f"{preset['sleep_ke'] * mass * material['gravity']:.6g}"),
        sleep_after_checks=math.ceil(preset["sleep_after"] / (check_steps * dt)),
        sleep_calm_checks=math.ceil(preset["sleep_time"] / (check_steps * dt)),
        tap=scene.get("tap", "kick"),
        sine_frequency=scene.get("sine_frequency", 1.0),
        wall_mu=scene.get("wall_mu", scene["mu"]),
        box_xhi=round(scene["H"] + 0.25, 6),
        box_yhi=round(RADIUS + 0.05 + POUR_SPACING * n + 1.0, 6),
        pour_positions=pour_positions(scene["H"], n, seed),
        engine_driver=config.get("engine_driver", "process"),
        driver_levers=tuple(config.get("driver_levers", ())),
    )
    return replace(params, restitution_input=engine_restitution(params))
