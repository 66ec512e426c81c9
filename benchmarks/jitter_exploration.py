"""Does tap-intensity jitter make deterministic taps explore? Gamma (1 + eps xi), xi ~ N(0, 1).

H = 1.846, N = 24, fast preset, Gamma = 5, both frictions, eps = 0 and 0.1, one pour,
`--taps` taps. Reported: distinct packings (overlap-free volume to 1e-3), lag-1 autocorrelation
of phi, mean and standard deviation of phi.

    .venv/bin/python benchmarks/jitter_exploration.py     # ~3 min on one core

Writes results/benchmarks/jitter_exploration.md.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from tapcolumn import config as cfg  # noqa: E402
from tapcolumn import engine, scene  # noqa: E402
from tapcolumn.commands import jittered  # noqa: E402

OUT = REPO / "results" / "benchmarks"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--taps", type=int, default=30)
    ap.add_argument("--gamma", type=float, default=5.0)
    args = ap.parse_args(argv)
    study = cfg.load(REPO / "config.yaml")
    rows = []
    for mu in (0.5, 1e-5):
        sc = cfg.derive_scene({"H": 1.846, "mu": mu}, study)
        params = scene.deck_parameters(sc, study, seed=3)
        for eps in (0.0, 0.1):
            gammas = jittered([args.gamma] * args.taps, eps, seed=17)
            with tempfile.TemporaryDirectory() as tmp:
                table = engine.run_segment(params, gammas, Path(tmp))
            phi = table.phi_rigid.to_numpy()[2:]  # two transient taps
            ac = np.corrcoef(phi[:-1], phi[1:])[0, 1] if phi.std() > 0 else float("nan")
            rows.append(
                {
                    "mu": mu,
                    "eps": eps,
                    "taps": len(phi),
                    "distinct_packings": int(table.V_rigid.iloc[2:].round(3).nunique()),
                    "phi_autocorr1": ac,
                    "phi_mean": phi.mean(),
                    "phi_std": phi.std(ddof=1),
                }
            )
            print(rows[-1], flush=True)
    md = pd.DataFrame(rows).to_markdown(index=False, floatfmt=".4g")
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "jitter_exploration.md").write_text(md + "\n")
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
