"""What the reproduction has left to run, from its config and its stored copies.

Per stored copy and configured scene: the instances config/reproduction.yaml asks for, those
stored, the instances the stored ramp's own spread needs for the target s.e. (the claims' "the
design" row, analysis.instance_sizing.instances_for_se), the engine CPU of the missing ones at
the stored cost per instance, and the `make reproduction-piece` commands that run them. It is
one of docs/reproduction.md's generated tables, so the page's plan follows the stored data.

The design's pour studies (config/studies.yaml: the spreads that sized the instances, Fig. 5's
steady states) are planned the same way, per (setting, cell): the pours their plan asks for,
those stored with the cell's physics, and the engine CPU of the missing ones at the stored cost
per pour. The budget sums both: engine CPU spent on what is stored, and what is left.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path

import pandas as pd

from analysis.instance_sizing import instances_for_se
from tapcolumn import config as tc_config
from tapcolumn import layout, protocol, stored, tables
from tapcolumn.studies import cache, spec, summarise

REPRODUCTION_CONFIG = Path("config/reproduction.yaml")
STUDIES_CONFIG = Path("config/studies.yaml")
STUDIES_DATA = Path("data/studies")
DESIGN_STUDIES = ("reproduction_spreads", "fig5_pours")
"""The reproduction's pour studies, in the order they ran (docs/reproduction.md)."""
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
    study = tc_config.load(config)
    rows = []
    for copy, table in claims.items():
        have, hours = _stored_chains(copy)
        engine = str(stored.read_origin(copy)["engine"])
        design = table[table["claim"] == "point_precision"].set_index("scene")
        for scene in study["scenes"]:
            name = scene["name"]
            wanted = protocol.instances({**study, "engine": engine}, scene)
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
                    "core_hours_spent": hours.get(name, 0.0),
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


def study_command(study: str) -> str:
    """The make command that runs a pour study's missing pours and stores its tables."""
    return f"make study-piece STUDY={study}"


def _stored_runs(study: str, data: Path) -> pd.DataFrame:
    path = data / summarise.STORED[study]["runs.csv"]
    if not path.is_file():
        return pd.DataFrame(
            columns=["setting", "cell", "fingerprint", "failure", "engine_cpu_seconds"]
        )
    return cache.read_runs(path, study)


def study_left(
    study: str, studies_config: Path = STUDIES_CONFIG, data: Path = STUDIES_DATA
) -> pd.DataFrame:
    """One row per (setting, cell) of a pour study: the pours its plan asks for (NaN for an
    adaptive plan), those stored with the cell's physics (its fingerprint) and no failure, the
    engine CPU spent on the cell's stored rows (failed pours included: they are its cost), that
    per stored pour, and the core-hours of the missing pours at it."""
    plan = spec.load(studies_config)[study]
    runs = _stored_runs(study, data)
    rows = []
    for cell in plan.cells:
        mine = runs[(runs.setting == cell.setting) & (runs.cell == cell.cell)]
        good = int(((mine.fingerprint == cell.fingerprint()) & (mine.failure == "")).sum())
        wanted = math.nan if cell.pours.count is None else int(cell.pours.count)
        spent = float(mine.engine_cpu_seconds.sum()) / 3600.0
        per_pour = spent / good if good else math.nan
        missing = wanted - good  # NaN for an adaptive plan: not costed
        rows.append(
            {
                "study": study,
                "setting": cell.setting,
                "engine": str(cell.knobs.get("engine", "liggghts")),
                "cell": cell.cell,
                "configured": wanted,
                "stored": good,
                "core_hours_spent": spent,
                "core_hours_per_pour": per_pour,
                "core_hours_left": 0.0 if missing <= 0 else missing * per_pour,
            }
        )
    return pd.DataFrame(rows)


def _seconds(hours: float) -> str:
    return "–" if math.isnan(hours) else f"{hours * 3600.0:.1f}"


def _count(values: pd.Series) -> str:
    low, high = values.min(), values.max()
    return "–" if math.isnan(low) else f"{low:g}" if low == high else f"{low:g}–{high:g}"


def study_markdown(table: pd.DataFrame) -> str:
    """Per (study, setting): its cells, pours configured and stored per cell, core-h spent, per
    pour and left, and the command for what is left ("done" otherwise)."""
    lines = [
        "| study | setting | cells | pours per cell | stored per cell | core-h spent | "
        "engine s per pour | core-h left | to run |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for (study, setting), rows in table.groupby(["study", "setting"], sort=False):
        left = float(rows.core_hours_left.sum(min_count=1))
        per_pour = float(rows.core_hours_per_pour.mean())
        todo = f"`{study_command(str(study))}`" if left > 0 or math.isnan(left) else "done"
        lines.append(
            f"| `{study}` | {setting} ({rows.engine.iloc[0]}) | {len(rows)} | "
            f"{_count(rows.configured)} | {_count(rows.stored)} | "
            f"{rows.core_hours_spent.sum():.2f} | {_seconds(per_pour)} | {_hours(left)} | {todo} |"
        )
    return "\n".join(lines) + "\n"


def budget_table(ramps: pd.DataFrame, studies: pd.DataFrame) -> pd.DataFrame:
    """Engine CPU spent on what is stored and left to run, per stored ramp copy (``ramps``:
    left_table, its configured scenes) and per (study, setting) (``studies``: study_left), in
    core-hours."""
    rows = []
    for copy, group in ramps.groupby("copy", sort=False):
        rows.append(
            {
                "part": f"ramps, `{copy}` ({group.engine.iloc[0]})",
                "spent": float(group.core_hours_spent.sum()),
                "left": float(group.core_hours_left.sum()),
                "uncosted": int(group.core_hours_left.isna().sum()),
            }
        )
    for (study, setting), group in studies.groupby(["study", "setting"], sort=False):
        rows.append(
            {
                "part": f"`{study}`, {setting} ({group.engine.iloc[0]})",
                "spent": float(group.core_hours_spent.sum()),
                "left": float(group.core_hours_left.sum()),
                "uncosted": int(group.core_hours_left.isna().sum()),
            }
        )
    return pd.DataFrame(rows)


def budget_markdown(budget: pd.DataFrame, cores: int = 2) -> str:
    """The budget as markdown with its total, and the wall hours left on ``cores`` cores."""
    lines = [
        "| part of the reproduction | engine CPU spent (core-h) | left (core-h) |",
        "| --- | --- | --- |",
    ]
    for r in budget.itertuples():
        note = f" + {r.uncosted} not costed yet" if r.uncosted else ""
        lines.append(f"| {r.part} | {r.spent:.2f} | {r.left:.2f}{note} |")
    spent, left = budget.spent.sum(), budget.left.sum()
    lines.append(
        f"| total | {spent:.2f} | {left:.2f} (about {left / cores:.1f} h on {cores} cores); "
        f"in all {spent + left:.1f} |"
    )
    return "\n".join(lines) + "\n"


def plan_markdown(
    claims: Mapping[Path, pd.DataFrame],
    config: Path = REPRODUCTION_CONFIG,
    studies_config: Path = STUDIES_CONFIG,
    data: Path = STUDIES_DATA,
) -> list[str]:
    """What is left of the ramps (per stored copy, ``claims`` as left_table takes them), of the
    design's pour studies, and the budget of both: three markdown tables."""
    ramps = left_table(claims, config)
    studies = pd.concat([study_left(s, studies_config, data) for s in DESIGN_STUDIES])
    return [
        left_markdown(ramps),
        study_markdown(studies),
        budget_markdown(budget_table(ramps, studies)),
    ]
