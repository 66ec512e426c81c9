"""The paper's claims measured on a run's tables or on a stored copy (`tapcolumn claims`,
`make paper`, and the test that docs/reproduction.md's claims table is the stored data's)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis import paper_claims
from tapcolumn import layout, tables
from tapcolumn.errors import TapcolumnError
from tapcolumn.stored import read_origin


def steady_setting(origin: dict[str, str]) -> str:
    """The setting of fig5_pours' steady-state table that a copy's engine and preset are."""
    return "box2d" if origin["engine"] == "box2d" else origin["preset"]


def claims_of_tables(
    steps: Path, taps: Path, steady: Path | None = None, setting: str | None = None
) -> pd.DataFrame:
    """The paper's claims measured on a ramp run's steps and taps tables, with Fig. 5's claims
    of one setting of a steady-state table of pours when one is given (`tapcolumn claims`)."""
    if steady is not None and (not Path(steady).is_file() or setting is None):
        raise TapcolumnError(f"claims: --steady {steady} needs an existing file and --setting")
    columns = ["scene", "H", "N", "mu", "frictional", "protocol", "V_rigid", "on_model"]
    ramp_taps = tables.read_taps(Path(taps), columns, rows={"protocol": "ramp"})
    table = paper_claims.claims_table(tables.read_table(Path(steps)), ramp_taps)
    if steady is None:
        return table
    fig5 = paper_claims.steady_claims(pd.read_csv(steady), setting)
    return pd.concat([table, fig5], ignore_index=True)


def stored_claims(dest: Path, steady: Path | None = None) -> pd.DataFrame:
    """The claims of the stored copy `dest` as `make paper` measures them: its ramps, and the
    steady states of its engine's setting when a steady-state table is given."""
    dest = Path(dest)
    setting = steady_setting(read_origin(dest))
    return claims_of_tables(
        layout.table(dest, "steps"), layout.table(dest, "taps"), steady, setting
    )
