"""Store the steady chains of the paper's Fig. 5 measurement (config/histograms.yaml's runs).

    snakemake --configfile config/histograms.yaml --config engine=box2d run=histograms_box2d
    snakemake --configfile config/histograms.yaml config/histograms_soft.yaml \
        --config engine=liggghts run=histograms_liggghts
    .venv/bin/python benchmarks/histogram_chains.py histograms_box2d histograms_liggghts

writes, per run, scene and Gamma, the packings, phi range, densest share and canonical fit of
the steady taps (analysis.canonical_fits.steady_chain_table, the run's own transient dropped)
to data/studies/histogram_chains.csv, replacing that run's rows; benchmarks/readme_tables.py
draws docs/hard_vs_soft.md's tables from it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from analysis.canonical_fits import steady_chain_table
from tapcolumn import config as cfg
from tapcolumn import layout
from tapcolumn.tables import read_taps

REPO = Path(__file__).resolve().parent.parent
OUT = REPO / "data" / "studies" / "histogram_chains.csv"


def chains(run: str, results: Path) -> pd.DataFrame:
    root = layout.run_dir(run, results)
    transient = cfg.load(root / layout.CONFIG_FILE)["steady"]["transient"]
    taps = read_taps(layout.table(root, "taps"), rows={"protocol": "steady"})
    return steady_chain_table(taps, transient)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("runs", nargs="+", help="run names under --results")
    p.add_argument("--results", type=Path, default=layout.RESULTS)
    p.add_argument("--out", type=Path, default=OUT)
    args = p.parse_args()
    new = pd.concat([chains(run, args.results) for run in args.runs], ignore_index=True)
    old = pd.read_csv(args.out) if args.out.exists() else new.iloc[:0]
    table = pd.concat([old[~old.run.isin(args.runs)], new], ignore_index=True)
    table.sort_values(["run", "mu", "gamma"], kind="stable").to_csv(args.out, index=False)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
