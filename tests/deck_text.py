"""Reading rendered decks back in tests: their commands, split into words."""

from __future__ import annotations


def deck_commands(text: str) -> list[list[str]]:
    """The commands of a deck, comments and blank lines dropped, split into words."""
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            out.append(line.split())
    return out
