"""Render engine decks from the Jinja2 templates (StrictUndefined: a missing number is an error)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import jinja2

from tapcolumn.config import REPO
from tapcolumn.scene import DeckParameters

TEMPLATES = REPO / "templates"
DECK_TEMPLATE = {"liggghts": "tap.in.j2", "lammps": "tap.in.j2"}


def environment(engine: str) -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES / engine),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )


def render_deck(params: DeckParameters | dict[str, Any], engine: str = "liggghts") -> str:
    values = params.as_dict() if isinstance(params, DeckParameters) else params
    text = environment(engine).get_template(DECK_TEMPLATE[engine]).render(p=values)
    # collapse the blank lines left by effects a scene does not call for
    lines: list[str] = []
    for line in text.splitlines():
        if line.strip() or (lines and lines[-1].strip()):
            lines.append(line.rstrip())
    return "\n".join(lines).strip() + "\n"


def write_deck(params: DeckParameters, path: Path, engine: str = "liggghts") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render_deck(params, engine))
    return path
