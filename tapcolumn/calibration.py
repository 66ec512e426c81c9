"""Calibration runs of the engine: the effective restitution of one binary impact.

`effective_restitution` renders templates/liggghts/impact.in.j2 (the tap deck's own domain,
material, contact and integration macros, no gravity) for one impact at a given normal speed and
runs it in a temporary directory:

* kind "base": one disk moving down at `speed` onto the base; e = v_after / speed;
* kind "pair": two disks head-on at relative speed `speed` (each at speed / 2, no wall within
  reach); e = relative separation speed / speed.

The run lasts the approach plus several elastic Hertz collision times, and the deck reports the
positions too, so a contact that has not ended is an error rather than a wrong number.

`discrete_restitution` replays one such impact in Python with the engine's own arithmetic
(LIGGGHTS' Hertz normal force and damping, LAMMPS' velocity Verlet, whose force sees the
half-step velocity). It reproduces the engine's e_eff to about 1e-6 and shows where the
deviation from the input comes from: the damping force lags half a step, so
e_eff = e_in - kappa dt / t_c(v) + O(dt^2), kappa ~ 0.16 at e = 0.058. The error depends on the
preset only through dt_fraction and grows with the impact speed (t_c ~ v^(-1/5)).
`centred_restitution_input` is the input that would centre e_eff over a range of impact speeds;
it is a proposal and is not used by tapcolumn.scene.
"""

from __future__ import annotations

import math
import re
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from scipy.optimize import brentq

from tapcolumn import contact
from tapcolumn.engine import find_engine
from tapcolumn.errors import EngineError
from tapcolumn.render import environment
from tapcolumn.scene import RADIUS, DeckParameters

IMPACT_TEMPLATE = "impact.in.j2"
KINDS = ("base", "pair")
APPROACH_STEPS = 20  # steps of free approach before the contact starts
CONTACT_TIMES = 6.0  # the run covers this many elastic collision times after first contact
_IMPACT_RE = re.compile(r"^TAPCOLUMN_IMPACT (\S+) (\S+) (\d+) (.*)$")


@dataclass(frozen=True)
class Impact:
    """Geometry and length of one calibration run (what impact.in.j2 renders from)."""

    kind: str
    speed: float
    gap: float
    positions: list[tuple[float, float]]
    velocities: list[float]
    steps: int
    run_time: float
    collision_time: float


def impact_setup(params: DeckParameters, speed: float, kind: str) -> Impact:
    """Initial state and run length of a `kind` impact at normal speed `speed`."""
    if kind not in KINDS:
        raise ValueError(f"impact kind {kind!r} is not one of {', '.join(KINDS)}")
    if not (speed > 0 and math.isfinite(speed)):
        raise ValueError(f"impact speed {speed} must be finite and > 0")
    t_c = contact.collision_time(impact_contact(params, kind), speed)
    gap = float(f"{APPROACH_STEPS * speed * params.dt:.6g}")
    x = params.H / 2.0
    if kind == "base":
        positions = [(x, RADIUS + gap)]
        velocities = [-speed]
    else:
        # centred in the box, far from the base (no walls are defined for a pair)
        y0 = max(params.box_yhi / 2.0, 2.0)
        positions = [(x, y0 - 0.5 - gap / 2.0), (x, y0 + 0.5 + gap / 2.0)]
        velocities = [speed / 2.0, -speed / 2.0]
    run_time = gap / speed + CONTACT_TIMES * t_c
    return Impact(
        kind=kind,
        speed=float(speed),
        gap=gap,
        positions=positions,
        velocities=velocities,
        steps=math.ceil(run_time / params.dt),
        run_time=run_time,
        collision_time=t_c,
    )


def render_impact(params: DeckParameters, impact: Impact, engine: str = "liggghts") -> str:
    """The calibration deck's text (blank lines of effects a scene does not call for collapsed)."""
    text = (
        environment(engine)
        .get_template(IMPACT_TEMPLATE)
        .render(p=params.as_dict(), i=impact.__dict__)
    )
    lines: list[str] = []
    for line in text.splitlines():
        if line.strip() or (lines and lines[-1].strip()):
            lines.append(line.rstrip())
    return "\n".join(lines).strip() + "\n"


def run_impact(
    params: DeckParameters, speed: float, kind: str, engine: str = "liggghts"
) -> dict[str, Any]:
    """Run one calibration impact; returns the setup, final y and vy of each disk, and e."""
    impact = impact_setup(params, speed, kind)
    binary = find_engine(engine)
    with tempfile.TemporaryDirectory(prefix="tapcolumn-impact-") as tmp:
        work = Path(tmp)
        (work / "in.impact").write_text(render_impact(params, impact, engine))
        proc = subprocess.run(
            ["stdbuf", "-o0", binary, "-in", "in.impact", "-log", "log.liggghts"],
            cwd=work,
            capture_output=True,
            text=True,
            stdin=subprocess.DEVNULL,
            check=False,
        )
        out = proc.stdout
    context = f"impact {kind} at speed {speed} (scene {params.name}, preset {params.preset})"
    record = next((m for line in out.splitlines() if (m := _IMPACT_RE.match(line))), None)
    if proc.returncode != 0 or record is None:
        errors = [line for line in out.splitlines() if line.startswith("ERROR")]
        why = errors[0] if errors else f"exit status {proc.returncode}, no TAPCOLUMN_IMPACT line"
        raise EngineError(f"{context}: {why}")
    values = [float(v) for v in record.group(4).split()]
    ys, vys = values[0::2], values[1::2]
    if kind == "base":
        e = vys[0] / speed
        apart = ys[0] - RADIUS
    else:
        e = (vys[1] - vys[0]) / speed
        apart = ys[1] - ys[0] - 2.0 * RADIUS
    if not apart > 0:
        raise EngineError(f"{context}: contact has not ended after {impact.steps} steps")
    return {"impact": impact, "y": ys, "vy": vys, "restitution": e, "steps": int(record.group(3))}


def effective_restitution(
    params: DeckParameters, speed: float, kind: str, engine: str = "liggghts"
) -> float:
    """Post- over pre-impact normal relative speed of one impact run by the engine."""
    return float(run_impact(params, speed, kind, engine)["restitution"])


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


def impact_contact(params: DeckParameters, kind: str) -> contact.Contact:
    """The contact of a `kind` impact: disk-base (m*, R* = m, R) or disk-disk (m / 2, R / 2)."""
    wall_and_pair = contact.disk_contacts(params.mass, RADIUS, params.youngs, params.poisson)
    return wall_and_pair[1] if kind == "base" else wall_and_pair[0]


def restitution_spread(
    e_input: float, params: DeckParameters, speeds: tuple[float, ...] = (0.1, 1.0, 10.0, 40.0)
) -> list[float]:
    """Discrete e_eff of base and pair impacts at `speeds` for engine input `e_input`."""
    return [
        discrete_restitution(e_input, v, impact_contact(params, kind), params.dt)
        for v in speeds
        for kind in KINDS
    ]


def centred_restitution_input(
    target: float, params: DeckParameters, speeds: tuple[float, ...] = (0.1, 1.0, 10.0, 40.0)
) -> float:
    """Engine input whose discrete e_eff over `speeds` (base and pair impacts) is centred on target.

    A proposal for tapcolumn.scene.engine_restitution; one constant input cannot remove the
    speed dependence, only centre it.
    """

    def offset(e_input: float) -> float:
        values = restitution_spread(e_input, params, speeds)
        return 0.5 * (min(values) + max(values)) - target

    return float(brentq(offset, target, min(1.0, 2.0 * target), xtol=1e-8))
