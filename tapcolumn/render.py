"""Render engine decks from the Jinja2 templates (StrictUndefined: a missing number is an error).

Each deck kind has one skeleton in templates/common/ (tap, impact, slide); the effects it calls
(`fx.contact`, `fx.walls_primitive`, `fx.settle_loop`, ...) come from the engine's own
templates/<engine>/effects.j2, found first by the loader. So the decks of the two engines differ
only where their commands do.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import jinja2

from tapcolumn import engines
from tapcolumn.config import REPO
from tapcolumn.deck import DeckFiles, DeckPhysics, template_values
from tapcolumn.errors import EngineError

TEMPLATES = REPO / "templates"
COMMON = "common"
TAP_DECK = "tap.in.j2"


def environment(engine: str) -> jinja2.Environment:
    """Templates of `engine`: its effect macros first, then the shared deck skeletons."""
    record = engines.spec(engine)
    if record.module:
        raise EngineError(
            f"engine = {engine!r} runs in this process ({record.module}) and has no deck to "
            "render (decks: liggghts, lammps)"
        )
    folder = record.templates
    return jinja2.Environment(
        loader=jinja2.ChoiceLoader(
            [
                jinja2.FileSystemLoader(TEMPLATES / folder),
                jinja2.FileSystemLoader(TEMPLATES / COMMON),
            ]
        ),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )


def render_template(template: str, engine: str, **context: Any) -> str:
    """`template` rendered for `engine`; blank lines of effects not called for are collapsed."""
    text = environment(engine).get_template(template).render(engine=engines.spec(engine), **context)
    lines: list[str] = []
    for line in text.splitlines():
        if line.strip() or (lines and lines[-1].strip()):
            lines.append(line.rstrip())
    return "\n".join(lines).strip() + "\n"


def render_deck(
    physics: DeckPhysics, files: DeckFiles | None = None, engine: str = "liggghts"
) -> str:
    """The tap deck of `physics` for one engine run with `files` (default: a fresh pour)."""
    return render_template(TAP_DECK, engine, p=template_values(physics, files))


def write_deck(
    physics: DeckPhysics, path: Path, files: DeckFiles | None = None, engine: str = "liggghts"
) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render_deck(physics, files, engine))
    return path
