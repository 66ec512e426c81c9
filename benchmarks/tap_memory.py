"""Do taps change the packing at all? (issue 16.3) For fresh pours at H = 1.846, N = 24: the
pour's settled packing (a tap at Gamma = 0) and the packing after each of three taps at Gamma,
in each engine; per pour whether the gap code after the taps is still the pour's.

    .venv/bin/python benchmarks/tap_memory.py [--pours 30] [--soft-pours 8]

Writes data/studies/tap_memory.csv (one row per engine, mu, Gamma and pour).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import pandas as pd

from analysis.tap_memory import memory_summary, memory_table
from tapcolumn import config as cfg
from tapcolumn import scene
from tapcolumn.segment import run_segment

REPO = Path(__file__).resolve().parent.parent


def one_pour(engine: str, sc: dict, config: dict, gamma: float, seed: int) -> dict:
    physics = scene.deck_physics(sc, config, seed=seed)
    with tempfile.TemporaryDirectory() as tmp:
        t = run_segment(physics, [0.0, gamma, gamma, gamma], Path(tmp), engine=engine)
    codes = list(t.gap_code)
    return {
        "engine": engine,
        "mu": physics.mu,
        "gamma": gamma,
        "seed": seed,
        "phi_rigid_pour": float(t.phi_rigid.iloc[0]),
        "phi_rigid_last": float(t.phi_rigid.iloc[-1]),
        "stacked_pour": codes[0].count("s"),
        "stacked_last": codes[-1].count("s"),
        "taps_changing_packing": sum(a != b for a, b in zip(codes, codes[1:], strict=False)),
        "last_is_pour": codes[-1] == codes[0],
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pours", type=int, default=30)
    ap.add_argument("--soft-pours", type=int, default=8)
    ap.add_argument("--out", type=Path, default=REPO / "data" / "studies" / "tap_memory.csv")
    args = ap.parse_args()
    rows = []
    for engine, pours, gammas in (
        ("box2d", args.pours, (3.0, 10.0)),
        ("liggghts", args.soft_pours, (10.0,)),
    ):
        config = cfg.load(REPO / "config.yaml")
        config["preset"], config["engine"] = "accurate", engine
        for mu in (1.0e-5, 0.5):
            sc = next(s for s in config["scenes"] if s["H"] == 1.846 and s["mu"] == mu)
            for gamma in gammas:
                for seed in range(1001, 1001 + pours):
                    rows.append(one_pour(engine, sc, config, gamma, seed))
                    print(rows[-1], flush=True)
    table = pd.DataFrame(rows)
    table.to_csv(args.out, index=False)
    print(memory_table(memory_summary(table)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
