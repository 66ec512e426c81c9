"""Calibration runs of the engine: the effective restitution of one binary impact.

`effective_restitution` renders templates/common/impact.in.j2 (the tap deck's own domain,
contact and integration macros, no gravity) for one impact at a given normal speed and runs it
in a temporary directory:

* kind "base": one disk moving down at `speed` onto the base; e = v_after / speed;
* kind "pair": two disks head-on at relative speed `speed` (each at speed / 2, no wall within
  reach); e = relative separation speed / speed.

The run lasts the approach plus several elastic Hertz collision times, and the deck reports the
positions too, so a contact that has not ended is an error rather than a wrong number. The same
impact replayed without the engine is tapcolumn.restitution, which sets every deck's input.
"""

from __future__ import annotations

import math
import re
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tapcolumn import contact, engines
from tapcolumn.deck import RADIUS, DeckPhysics, template_values
from tapcolumn.errors import EngineError
from tapcolumn.render import render_template
from tapcolumn.restitution import APPROACH_STEPS, KINDS, impact_contact

IMPACT_TEMPLATE = "impact.in.j2"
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


def impact_setup(params: DeckPhysics, speed: float, kind: str) -> Impact:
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


def render_impact(params: DeckPhysics, impact: Impact, engine: str = "liggghts") -> str:
    """The calibration deck's text (blank lines of effects a scene does not call for collapsed)."""
    return render_template(IMPACT_TEMPLATE, engine, p=template_values(params), i=impact.__dict__)


def run_impact(
    params: DeckPhysics, speed: float, kind: str, engine: str = "liggghts"
) -> dict[str, Any]:
    """Run one calibration impact; returns the setup, final y and vy of each disk, and e."""
    impact = impact_setup(params, speed, kind)
    cmd = engines.command(engine, "in.impact", engines.spec(engine).log_name)
    with tempfile.TemporaryDirectory(prefix="tapcolumn-impact-") as tmp:
        work = Path(tmp)
        (work / "in.impact").write_text(render_impact(params, impact, engine))
        proc = subprocess.run(
            cmd,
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
    params: DeckPhysics, speed: float, kind: str, engine: str = "liggghts"
) -> float:
    """Post- over pre-impact normal relative speed of one impact run by the engine."""
    return float(run_impact(params, speed, kind, engine)["restitution"])
