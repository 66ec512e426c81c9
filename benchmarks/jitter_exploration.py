"""Does tap-intensity jitter make deterministic taps explore? Gamma (1 + eps xi), xi ~ N(0, 1).

H = 1.846, N = 24, fast preset, Gamma = 5, both frictions, eps = 0, 0.1 and 0.3, `--pours`
independent pours (the same pours for every eps), `--taps` taps each (two transient ones
dropped). Per (mu, eps), over the pours: distinct packings in a chain (overlap-free volume to
1e-3), lag-1 autocorrelation of phi within a chain, and the share of the variance of phi that
lies within chains. A chain that explores the ensemble by itself has a within-chain share near
1; chains locked into their pour's packing have a share near 0, and then only independent pours
give error bars.

    .venv/bin/python benchmarks/jitter_exploration.py     # ~10 min on one core

Writes results/benchmarks/jitter_exploration.md and benchmarks/jitter_exploration.csv.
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
STORED = REPO / "benchmarks" / "jitter_exploration.csv"
TRANSIENT = 2


def lag1(phi: np.ndarray) -> float:
    if len(phi) < 3 or phi.std() == 0:
        return float("nan")
    return float(np.corrcoef(phi[:-1], phi[1:])[0, 1])


def within_share(chains: list[np.ndarray]) -> float:
    """Share of the total variance of phi that lies within chains (1: ergodic, 0: locked)."""
    every = np.concatenate(chains)
    total = every.var()
    return float(np.mean([c.var() for c in chains]) / total) if total > 0 else float("nan")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--taps", type=int, default=20)
    ap.add_argument("--pours", type=int, default=8)
    ap.add_argument("--gamma", type=float, default=5.0)
    ap.add_argument("--eps", type=float, nargs="+", default=[0.0, 0.1, 0.3])
    args = ap.parse_args(argv)
    study = cfg.load(REPO / "config.yaml")
    rows = []
    for mu in (0.5, 1e-5):
        sc = cfg.derive_scene({"H": 1.846, "mu": mu}, study)
        for eps in args.eps:
            chains, distinct, ac = [], [], []
            for pour in range(args.pours):
                params = scene.deck_parameters(sc, study, seed=3 + pour, gamma_max=20.0)
                gammas = jittered([args.gamma] * args.taps, eps, seed=17 + pour)
                with tempfile.TemporaryDirectory() as tmp:
                    table = engine.run_segment(params, gammas, Path(tmp))
                kept = table.iloc[TRANSIENT:]
                chains.append(kept.phi_rigid.to_numpy())
                distinct.append(kept.V_rigid.round(3).nunique())
                ac.append(lag1(chains[-1]))
            every = np.concatenate(chains)
            rows.append(
                {
                    "mu": mu,
                    "eps": eps,
                    "pours": args.pours,
                    "taps_per_pour": len(chains[0]),
                    "distinct_packings": float(np.mean(distinct)),
                    "phi_autocorr1": float(np.nanmean(ac)) if np.isfinite(ac).any() else np.nan,
                    "within_chain_share": within_share(chains),
                    "phi_mean": float(every.mean()),
                    "phi_sem_pours": float(
                        np.std([c.mean() for c in chains], ddof=1) / np.sqrt(len(chains))
                    ),
                }
            )
            print(rows[-1], flush=True)
    table = pd.DataFrame(rows)
    md = table.to_markdown(index=False, floatfmt=".4g")
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "jitter_exploration.md").write_text(md + "\n")
    table.to_csv(STORED, index=False)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
