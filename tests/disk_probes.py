"""One-disk check decks of the engine tests: rendered, run, and their records and dumps read back.

The decks are templates/common/slide.in.j2 (a disk set sliding on the base, or left on a tilted
base) and the test-only skeletons in tests/templates/ (a disk wedged between the walls and
tapped, an oblique impact on the base), each with the engine's own effect macros, so they run
exactly the contact, wall and tap commands of the tap decks. Units: sigma = 1, g = 1.
"""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path

import jinja2
import numpy as np

from tapcolumn import contact, engines, render
from tapcolumn.deck import RADIUS, DeckPhysics, template_values

TEMPLATES = Path(__file__).resolve().parent / "templates"
_SLIDE_RE = re.compile(r"^TAPCOLUMN_SLIDE (\d+) (\S+) (\S+) (\S+)")
_MARK_RE = re.compile(r"^CHECK_(\w+) (\d+)")


def render_check(template: str, eng: str, params: DeckPhysics, state: dict) -> str:
    """`template` (templates/common or tests/templates) with the effects of `eng`."""
    env = render.environment(eng)
    env.loader = jinja2.ChoiceLoader([env.loader, jinja2.FileSystemLoader(TEMPLATES)])
    text = env.get_template(template).render(
        engine=engines.spec(eng), p=template_values(params), s=state
    )
    return text


def run_check(deck: str, eng: str, work: Path, name: str) -> subprocess.CompletedProcess:
    """Run `deck` (written to work/name) with `eng`; the engine's output is returned."""
    work.mkdir(parents=True, exist_ok=True)
    (work / name).write_text(deck)
    return subprocess.run(
        engines.command(eng, name, f"log.{name.removeprefix('in.')}"),
        cwd=work,
        capture_output=True,
        text=True,
        stdin=subprocess.DEVNULL,
        check=False,
    )


def resting_height(params: DeckPhysics, load: float) -> float:
    """Centre height of a disk pressed into the base by `load` (its static Hertz overlap)."""
    wall = contact.disk_contacts(params.mass, RADIUS, params.youngs, params.poisson)[1]
    return RADIUS - contact.static_overlap(wall, load)


def slide(
    params: DeckPhysics,
    v0: float,
    steps: int,
    eng: str,
    work: Path,
    settle: bool = False,
    tilt: float = 0.0,
    x: float | None = None,
) -> subprocess.CompletedProcess:
    """Run slide.in.j2: a disk on the base (at x, default the channel axis) set sliding at v0
    for `steps` steps, then (with `settle`) the tap deck's settle loop. `tilt` (radians) turns
    gravity towards +x: the base is then an incline of that angle."""
    load = params.mass * params.gravity * math.cos(tilt)
    direction = "0 -1" if tilt == 0.0 else f"{math.sin(tilt):.17g} {-math.cos(tilt):.17g}"
    state = {
        "x": params.H / 2 if x is None else x,
        "y": resting_height(params, load),
        "vx": v0,
        "steps": steps,
        "settle": settle,
        "gravity_direction": direction,
    }
    return run_check(render_check("slide.in.j2", eng, params, state), eng, work, "in.slide")


def run_slide(params: DeckPhysics, v0: float, steps: int, eng: str, work: Path, **kw) -> dict:
    """Velocity and position of a slide.in.j2 disk `steps` steps after the start of its run."""
    proc = slide(params, v0, steps, eng, work, **kw)
    found = [m for line in proc.stdout.splitlines() if (m := _SLIDE_RE.match(line))]
    assert proc.returncode == 0 and found, proc.stdout[-2000:]
    step, vx, x, y = found[0].groups()
    return {"step": int(step), "vx": float(vx), "x": float(x), "y": float(y)}


def run_dumped(
    template: str, params: DeckPhysics, state: dict, eng: str, work: Path
) -> tuple[dict[str, np.ndarray], dict[str, int]]:
    """Run a tests/templates deck; its every-step dump (one disk) and its CHECK_ step marks."""
    proc = run_check(render_check(template, eng, params, state), eng, work, "in.check")
    marks = {
        m.group(1): int(m.group(2))
        for line in proc.stdout.splitlines()
        if (m := _MARK_RE.match(line))
    }
    assert proc.returncode == 0 and "END" in marks, proc.stdout[-2000:]
    dump = read_dump(work / "check.dump")
    (work / "check.dump").unlink()  # tens of MB over a session; the arrays are kept
    return dump, marks


def read_dump(path: Path) -> dict[str, np.ndarray]:
    """A one-atom dump: each column per dumped step, and `step`."""
    lines = path.read_text().splitlines()
    steps, rows, columns = [], [], []
    i = 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            steps.append(int(lines[i + 1]))
            j = i + 2
            while not lines[j].startswith("ITEM: ATOMS"):
                j += 1
            columns = lines[j].split()[2:]
            rows.append([float(v) for v in lines[j + 1].split()])
            i = j + 2
        else:
            i += 1
    table = np.array(rows)
    out = {c: table[:, k] for k, c in enumerate(columns)}
    out["step"] = np.array(steps)
    return out
