"""Rewrite the README's generated tables from the stored study data (data/studies/, after a study
has run and `python -m tapcolumn.studies store <study>` has copied its tables there).

    .venv/bin/python benchmarks/readme_tables.py

tests/test_presets.py regenerates the same tables and fails if the README's differ.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis import presets, studies
from analysis.law_change import law_change, law_change_table
from analysis.settle_creep import creep_summary, creep_table
from analysis.tap_memory import memory_summary, memory_table
from tapcolumn import config as cfg
from tapcolumn.studies import summarise

REPO = Path(__file__).resolve().parent.parent
DATA = REPO / "data" / "studies"


def replace_table(text: str, table: str) -> str:
    """`text` with the markdown table that has `table`'s header line replaced by `table`."""
    lines = text.split("\n")
    header = table.split("\n")[0]
    start = lines.index(header)  # ValueError if the README lost the table
    end = start
    while end < len(lines) and lines[end].startswith("|"):
        end += 1
    return "\n".join(lines[:start] + table.split("\n") + lines[end:])


def main() -> int:
    builtin = cfg.load_schema()["properties"]["presets"]["default"]
    readme = REPO / "docs" / "accuracy.md"
    text = readme.read_text()
    summary = pd.read_csv(DATA / "accuracy_cost_summary.csv")
    text = replace_table(text, presets.preset_table(summary, builtin))
    pours = pd.read_csv(DATA / "paired_pours.csv")
    text = replace_table(text, presets.pour_table(pours, builtin))
    damped = pd.read_csv(DATA / "paired_pours_damped.csv")
    text = replace_table(text, law_change_table(law_change(damped, pours), builtin))
    readme.write_text(text)
    cross = REPO / "docs" / "cross_engine.md"
    comparison = pd.read_csv(DATA / "cross_engine.csv")
    cross.write_text(replace_table(cross.read_text(), studies.engine_doc_table(comparison)))
    hard = REPO / "docs" / "hard_vs_soft.md"
    creep = creep_summary(pd.read_csv(DATA / "settle_creep.csv"))
    text = replace_table(hard.read_text(), creep_table(creep))
    memory = memory_summary(pd.read_csv(DATA / "tap_memory.csv"))
    text = replace_table(text, memory_table(memory))
    text = replace_table(text, summarise.hard_table(pd.read_csv(DATA / "hard_vs_soft.csv")))
    ablations = pd.read_csv(DATA / "hard_vs_soft_ablations.csv")
    text = replace_table(text, summarise.ablation_table(ablations))
    for table in summarise.paper_number_tables(DATA, builtin):
        text = replace_table(text, table)
    hard.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
