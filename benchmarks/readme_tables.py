"""Rewrite the README's generated tables from the stored study data (data/studies/, after a study
has run and `python -m tapcolumn.studies store <study>` has copied its tables there).

    .venv/bin/python benchmarks/readme_tables.py

tests/test_presets.py regenerates the same tables and fails if the README's differ.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis import presets, studies
from analysis.canonical_fits import steady_chain_markdown
from analysis.law_change import law_change, law_change_table
from analysis.method_cost import method_cost_table, method_costs
from analysis.pour_canonical import lam_chi_table
from analysis.settle_creep import creep_summary, creep_table
from analysis.tap_memory import memory_summary, memory_table
from tapcolumn import config as cfg
from tapcolumn.studies import summarise

REPO = Path(__file__).resolve().parent.parent
DATA = REPO / "data" / "studies"
CHAIN_METHODS = {
    "histograms_box2d": "Box2D (paper's)",
    "histograms_liggghts": "LIGGGHTS `accurate`",
}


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
    for table in hard_vs_soft_paper_tables(builtin):
        text = replace_table(text, table)
    hard.write_text(text)
    return 0


def hard_vs_soft_paper_tables(builtin: dict) -> list[str]:
    """docs/hard_vs_soft.md's tables of the paper's own numbers and of accuracy against cost:
    the steady chains, lambda chi from every source, every method against the rigid limit."""
    chains = pd.read_csv(DATA / "histogram_chains.csv")
    hard_runs = pd.read_csv(DATA / "hard_vs_soft_runs.csv")
    soft_runs = pd.read_csv(DATA / "paired_pours_runs.csv")
    lam_chi = summarise.lam_chi_sources(hard_runs, soft_runs, chains)
    pours = pd.read_csv(DATA / "paired_pours.csv")
    costs = method_costs(
        pours,
        pd.read_csv(DATA / "hard_vs_soft.csv"),
        pd.read_csv(DATA / "hard_vs_soft_ablations.csv"),
    )
    labels = {k: f"`{v}`" for k, v in presets.setting_presets(pours, builtin).items()}
    labels[studies.HARD_PAPER] = "the paper's (25 iterations, dt = 0.0031)"
    return [
        steady_chain_markdown(chains, CHAIN_METHODS),
        lam_chi_table(lam_chi),
        method_cost_table(costs, labels),
    ]


if __name__ == "__main__":
    raise SystemExit(main())
