"""What the reproduction has left to run, from its config and its stored copies.

Per stored copy and configured scene: the instances config/reproduction.yaml asks for, those
stored, the instances the stored ramp's own spread needs for the target s.e. (the claims' "the
design" row, analysis.instance_sizing.instances_for_se), the engine CPU of the missing ones at
the stored cost per instance, and the `make reproduction-piece` commands that run them. It is
one of docs/reproduction.md's generated tables, so the page's plan follows the stored data.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path

import pandas as pd

from analysis.instance_sizing import instances_for_se
from tapcolumn import config as tc_config
from tapcolumn import layout, stored, tables

REPRODUCTION_CONFIG = Path("config/reproduction.yaml")
GROUP = 2
"""Instances a piece runs and stores at a time (`make reproduction-piece ... GROUP=2`)."""


def instance_ranges(ids: Iterable[int]) -> list[tuple[int, int]]:
    """Sorted ids as inclusive runs of consecutive ids: [0, 1, 2, 5] -> [(0, 2), (5, 5)]."""
    runs: list[tuple[int, int]] = []
    for i in sorted(set(ids)):
        if runs and i == runs[-1][1] + 1:
            runs[-1] = (runs[-1][0], i)
        else:
            runs.append((i, i))
    return runs


def piece_command(h: float, mu: float, first: int, last: int, engine: str) -> str:
    """The make command that runs and stores instances first..last of one scene."""
    group = f" GROUP={GROUP}" if last > first else ""
    box2d = " ENGINE=box2d" if engine == "box2d" else ""
    return f"make reproduction-piece WIDTH={h:g} MU={mu:g} INSTANCES={first}-{last}{group}{box2d}"


def _stored_chains(copy: Path) -> tuple[dict[str, set[int]], dict[str, float]]:
    """Per stored scene: its instances and its engine CPU (core-hours), from one read of the
    copy's timings (the table `stored.contents` sums too)."""
    timings = tables.read_table(layout.table(copy, "timings"))
    groups = timings.groupby("scene")
    instances = {str(s): set(g.instance.astype(int)) for s, g in groups}
    hours = {str(s): float(h) / 3600.0 for s, h in groups.cpu_seconds.sum().items()}
    return instances, hours


def left_table(
    claims: Mapping[Path, pd.DataFrame], config: Path = REPRODUCTION_CONFIG
) -> pd.DataFrame:
    """One row per (stored copy, configured scene); ``claims`` maps each copy to its claims
    table (tapcolumn.claims.stored_claims), whose "the design" rows give the ramp's need."""
    scenes = tc_config.load(config)["scenes"]
    rows = []
    for copy, table in claims.items():
        have, hours = _stored_chains(copy)
        engine = str(stored.read_origin(copy)["engine"])
        design = table[table["claim"] == "point_precision"].set_index("scene")
        for scene in scenes:
            name, wanted = scene["name"], int(scene["instances"])
            done = have.get(name, set())
            missing = sorted(set(range(wanted)) - done)
            need = math.nan
            if name in design.index and done and math.isfinite(design.at[name, "value"]):
                row = design.loc[name]
                need = instances_for_se(len(done), float(row.value), float(row.reference))
            per_instance = hours[name] / len(done) if name in hours else math.nan
            rows.append(
                {
                    "copy": str(copy),
                    "engine": engine,
                    "scene": name,
                    "configured": wanted,
                    "stored": len(done & set(range(wanted))),
                    "needed": need,
                    "core_hours_per_instance": per_instance,
                    "core_hours_left": per_instance * len(missing),
                    "commands": [
                        piece_command(scene["H"], scene["mu"], a, b, engine)
                        for a, b in instance_ranges(missing)
                    ],
                }
            )
    return pd.DataFrame(rows)


def _hours(x: float) -> str:
    return "–" if math.isnan(x) else f"{x:.2f}"


def left_markdown(table: pd.DataFrame) -> str:
    """The table as markdown, a total per copy; commands for what is left, "done" otherwise."""
    lines = [
        "| stored copy | scene | configured | stored | needed at the stored spread | "
        "core-h per instance | core-h left | to run |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for copy, rows in table.groupby("copy", sort=False):
        for r in rows.itertuples():
            needed = "–" if math.isnan(r.needed) else str(int(r.needed))
            todo = "<br>".join(f"`{c}`" for c in r.commands) or "done"
            lines.append(
                f"| `{copy}` | {r.scene} | {r.configured} | {r.stored} | {needed} | "
                f"{_hours(r.core_hours_per_instance)} | {_hours(r.core_hours_left)} | {todo} |"
            )
        known = rows.core_hours_left.dropna()
        unknown = int(rows.core_hours_left.isna().sum())
        note = f" + {unknown} scene{'s' if unknown > 1 else ''} not costed yet" if unknown else ""
        lines.append(f"| `{copy}` total | | | | | | {known.sum():.2f}{note} | |")
    return "\n".join(lines) + "\n"
