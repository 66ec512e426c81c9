"""Cost per tap vs column size N: does it grow linearly?

H = 1.846, fast preset, mu = 0.5 and 1e-5, Gamma = 5, N = 12, 24, 48, 96 with unit disk mass:
a pour, then `--taps` measured taps; CPU seconds per tap are the engine's own CPU time
(tapcolumn/engine.py scales LIGGGHTS' loop time by the process's getrusage). A heavy
frictionless column may not settle within the preset's budget (issue 7); such a case is
reported as "not settled", not timed.

    .venv/bin/python benchmarks/cost_vs_n.py      # ~5 min on one core

Writes results/benchmarks/cost_vs_n.{csv,md} and prints the table.
"""

from __future__ import annotations

import argparse
import copy
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from tapcolumn import config as cfg  # noqa: E402
from tapcolumn import engine, scene  # noqa: E402
from tapcolumn.errors import EngineError  # noqa: E402

OUT = REPO / "results" / "benchmarks"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[12, 24, 48, 96])
    ap.add_argument("--taps", type=int, default=3)
    ap.add_argument("--gamma", type=float, default=5.0)
    args = ap.parse_args(argv)
    base = cfg.load(REPO / "config.yaml")
    rows = []
    for mu in (0.5, 1e-5):
        for n in args.sizes:
            study = copy.deepcopy(base)
            study["material"]["total_mass"] = float(n)  # unit disk mass at every N
            sc = cfg.derive_scene({"H": 1.846, "mu": mu, "N": n}, study)
            params = scene.deck_parameters(sc, study, seed=5)
            with tempfile.TemporaryDirectory() as tmp:
                try:
                    table = engine.run_segment(params, [args.gamma] * args.taps, Path(tmp))
                except EngineError as exc:
                    rows.append({"mu": mu, "N": n, "status": str(exc).split(": ")[-1][:60]})
                    print(f"mu={mu} N={n}: {rows[-1]['status']}", flush=True)
                    continue
            cpu = float(table.cpu_seconds.mean())
            rows.append(
                {
                    "mu": mu,
                    "N": n,
                    "status": "ok",
                    "cpu_s_per_tap": cpu,
                    "steps_per_tap": float(table.steps.mean()),
                    "us_per_disk_step": 1e6 * cpu / (table.steps.mean() * n),
                }
            )
            print(f"mu={mu} N={n}: {cpu:.3f} s/tap", flush=True)
    out = pd.DataFrame(rows)
    for mu, grp in out[out.status == "ok"].groupby("mu"):
        if len(grp) >= 2:
            slope = np.polyfit(np.log(grp.N), np.log(grp.cpu_s_per_tap), 1)[0]
            print(f"mu={mu}: cost ~ N^{slope:.2f}")
    OUT.mkdir(parents=True, exist_ok=True)
    out.to_csv(OUT / "cost_vs_n.csv", index=False)
    md = out.to_markdown(index=False, floatfmt=".4g")
    (OUT / "cost_vs_n.md").write_text(md + "\n")
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
