"""docs/reproduction.md's generated tables: what the stored copies hold and the claims they give.

Five tables of the reproduction's page are not written by hand: the stored scenes (instances,
taps, engine CPU of every stored copy), what is left to run of the ramps and of the pour studies
and the budget they add up to (tapcolumn.remaining), and the claims side by side (LIGGGHTS
`accurate` and the paper's method, with Fig. 5's stored steady states).
`tapcolumn docs-tables` (`make docs-tables`) writes them into the page after a piece is stored;
`--check` (and tests/test_stored.py) fails while the page shows numbers the stored data no
longer gives.
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from analysis import paper_claims
from tapcolumn import layout, remaining, stored
from tapcolumn.claims import stored_claims
from tapcolumn.errors import TapcolumnError

DOC = Path("docs/reproduction.md")
# the claims table's columns, each the stored copy it measures
COPIES = {
    "LIGGGHTS accurate": Path("data/reproduction"),
    "Box2D (paper's method)": Path("data/reproduction_box2d"),
}
STEADY = layout.STORED_STEADY  # Fig. 5's stored steady states


def claims_columns(
    copies: Mapping[str, Path] = COPIES, steady: Path | None = STEADY
) -> dict[str, pd.DataFrame]:
    """Each copy's claims as `make paper` writes them (through its claims.csv's format) and
    claims-side-by-side reads them back, so the page shows the digits the csv keeps."""
    columns = {}
    for name, copy in copies.items():
        csv = io.StringIO()
        stored_claims(copy, steady).to_csv(csv, index=False, float_format="%.10g")
        csv.seek(0)
        columns[name] = pd.read_csv(csv)
    return columns


def generated_tables(
    copies: Mapping[str, Path] = COPIES, steady: Path | None = STEADY
) -> list[str]:
    """The page's generated tables (markdown, each ending in a newline), in page order."""
    claims = claims_columns(copies, steady)
    return [
        stored.contents_markdown(copies.values()),
        *remaining.plan_markdown({copies[name]: table for name, table in claims.items()}),
        paper_claims.side_by_side_markdown(claims),
    ]


def _block(text: str, header: str, doc: Path) -> tuple[int, int]:
    """Where the table whose first line is `header` stands in `text`: up to its blank line."""
    start = text.find(header + "\n")
    if start < 0 or (start > 0 and text[start - 1] != "\n"):
        raise TapcolumnError(f"{doc}: no table starting with {header!r} to replace")
    if text.find("\n" + header + "\n", start + 1) >= 0:
        raise TapcolumnError(f"{doc}: two tables start with {header!r}")
    end = text.find("\n\n", start)
    return start, len(text) if end < 0 else end + 1


def replace_tables(text: str, tables: list[str], doc: Path = DOC) -> str:
    """`text` with each table (found by its first line) replaced by the new one."""
    for table in tables:
        start, end = _block(text, table.split("\n", 1)[0], doc)
        text = text[:start] + table + text[end:]
    return text


def stale_tables(text: str, tables: list[str]) -> list[str]:
    """The first lines of the tables that `text` does not show as they are."""
    return [t.split("\n", 1)[0] for t in tables if t not in text]
