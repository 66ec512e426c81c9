"""Many independent pours, the same pours at every accuracy setting: errors resolved to 0.002.

Deterministic, very inelastic taps lock a chain into one packing, so a mean phi at one Gamma is
a mean over independent pours (issue 6). At H = 1.846 the pour-to-pour spread of phi is
0.02-0.04, so a standard error of 0.002 in mean phi takes 100-400 pours per cell. What a
setting gets wrong, though, is a *difference* from the rigid limit, and that is measured far more
cheaply on paired samples: pour p (seed p) is tapped at every setting, so the per-pour
difference is zero wherever the setting does not change the packing.

Per pour and setting: a fresh pour, `--taps` taps at Gamma, the last `--record` of them kept
(mean phi_rigid, the last tap's gap sequence). Per setting and cell (mu, Gamma):
- mean phi_rigid and its s.e. over pours (the unpaired error bar);
- the paired difference from the stiffest setting, mean and s.e.;
- its error against the rigid limit: the paired differences are fitted linearly in E^(-2/5)
  (Hertz overlap scaling) over the stiffness sweep at the base time step, the intercept is the
  rigid limit, and the error bar comes from a bootstrap over pours;
- how often the last gap sequence differs from the stiffest setting's (same pour);
- engine CPU seconds per tap.

    .venv/bin/python benchmarks/paired_pours.py --pours 60      # ~1 h on one core
    .venv/bin/python benchmarks/paired_pours.py --quick         # 2-minute smoke of the script

Runs are cached one row per (setting, cell, pour) in results/benchmarks/paired_pours_runs.csv, so
a stopped study resumes where it stopped and `--pours` can be raised later. Writes
results/benchmarks/paired_pours.{csv,md} and copies both tables to benchmarks/ (committed: the
README and tests/test_presets.py read them).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from tapcolumn import config as cfg  # noqa: E402
from tapcolumn import engine, scene  # noqa: E402

OUT = REPO / "results" / "benchmarks"
CACHE = OUT / "paired_pours_runs.csv"
STORED = REPO / "benchmarks" / "paired_pours_runs.csv"

BASE = {"dt_fraction": 0.05, "settle_ke": 1e-8, "settle_check_steps": 1000, "settle_budget": 200.0}
SETTINGS = [
    {**BASE, "youngs_modulus": 1e7},
    {**BASE, "youngs_modulus": 1e8},
    {**BASE, "youngs_modulus": 4e8},
    {**BASE, "youngs_modulus": 4e8, "dt_fraction": 0.1},
]
REFERENCE = "E4e+08_dt0.05"  # the stiffest setting: paired differences are taken against it
H = 1.846
MUS = (0.5, 1e-5)
FIRST_SEED = 1001


def setting_name(s: dict[str, float]) -> str:
    return f"E{s['youngs_modulus']:.0e}_dt{s['dt_fraction']:g}"


def run_one(job: tuple[dict, float, float, int, int, int]) -> dict:
    setting, mu, gamma, seed, n_taps, record = job
    study = cfg.load(REPO / "config.yaml")
    study["presets"]["study"] = dict(setting)
    sc = cfg.derive_scene({"H": H, "mu": mu}, study)
    params = scene.deck_parameters(sc, study, seed=seed, preset_name="study", gamma_max=20.0)
    with tempfile.TemporaryDirectory() as tmp:
        table = engine.run_segment(params, [gamma] * n_taps, Path(tmp))
    kept = table.iloc[-record:]
    return {
        "setting": setting_name(setting),
        "youngs_modulus": setting["youngs_modulus"],
        "dt_fraction": setting["dt_fraction"],
        "mu": mu,
        "gamma": gamma,
        "seed": seed,
        "phi_rigid": float(kept.phi_rigid.mean()),
        "phi": float(kept.phi.mean()),
        "gap_code": str(table.gap_code.iloc[-1]),
        "cpu_per_tap": float(table.cpu_seconds.mean()),
        "steps_per_tap": float(table.steps.mean()),
    }


def paired_summary(runs: pd.DataFrame, n_boot: int = 2000, rng_seed: int = 7) -> pd.DataFrame:
    """Per (setting, mu, gamma): unpaired and paired statistics over the pours all settings ran."""
    rows = []
    rng = np.random.default_rng(rng_seed)
    for (mu, gamma), cell in runs.groupby(["mu", "gamma"]):
        wide = cell.pivot_table(index="seed", columns="setting", values="phi_rigid")
        codes = cell.pivot(index="seed", columns="setting", values="gap_code")
        wide = wide.dropna()  # pours every setting has finished
        codes = codes.loc[wide.index]
        p = len(wide)
        if p < 2 or REFERENCE not in wide:
            continue
        diff = wide.sub(wide[REFERENCE], axis=0)
        meta = cell.drop_duplicates("setting").set_index("setting")
        sweep = [s for s in wide.columns if meta.loc[s, "dt_fraction"] == BASE["dt_fraction"]]
        x = meta.loc[sweep, "youngs_modulus"].to_numpy() ** -0.4

        def limit(d: pd.DataFrame) -> float:
            return float(np.polyfit(x, d[sweep].mean().to_numpy(), 1)[1])

        d_inf = limit(diff)
        # bootstrap over pours: the rigid limit and each setting's error against it
        boot_limit = np.empty(n_boot)
        boot_error = np.empty((n_boot, len(wide.columns)))
        for b in range(n_boot):
            sample = diff.iloc[rng.integers(0, p, p)]
            boot_limit[b] = limit(sample)
            boot_error[b] = sample.mean().to_numpy() - boot_limit[b]
        error_sem = dict(zip(wide.columns, boot_error.std(axis=0, ddof=1), strict=True))
        cpu = cell.groupby("setting").cpu_per_tap.mean()
        for s in wide.columns:
            rows.append(
                {
                    "setting": s,
                    "youngs_modulus": meta.loc[s, "youngs_modulus"],
                    "dt_fraction": meta.loc[s, "dt_fraction"],
                    "H": H,
                    "mu": mu,
                    "gamma": gamma,
                    "pours": p,
                    "phi_rigid_mean": float(wide[s].mean()),
                    "phi_rigid_sem": float(wide[s].std(ddof=1) / math.sqrt(p)),
                    "paired_diff": float(diff[s].mean()),
                    "paired_diff_sem": float(diff[s].std(ddof=1) / math.sqrt(p)),
                    "rigid_limit_diff": d_inf,
                    "rigid_limit_sem": float(boot_limit.std(ddof=1)),
                    "error_rigid": float(diff[s].mean() - d_inf),
                    "error_rigid_sem": float(error_sem[s]),
                    "gap_sequence_differs": float((codes[s] != codes[REFERENCE]).mean()),
                    "cpu_per_tap": float(cpu[s]),
                }
            )
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pours", type=int, default=60, help="independent pours per cell")
    ap.add_argument("--gammas", type=float, nargs="+", default=[3.0, 10.0])
    ap.add_argument("--taps", type=int, default=3, help="taps per pour, the recorded ones included")
    ap.add_argument("--record", type=int, default=1, help="last taps of a pour that are kept")
    ap.add_argument("--workers", type=int, default=1, help="engine processes at once")
    ap.add_argument("--quick", action="store_true", help="3 pours, Gamma = 3, fast settings")
    ap.add_argument("--summary-only", action="store_true", help="summarise the cached runs")
    args = ap.parse_args(argv)
    settings = SETTINGS
    if args.quick:
        args.pours, args.gammas = 3, [3.0]
        settings = [{**BASE, "youngs_modulus": e} for e in (1e7, 4e8)]
    OUT.mkdir(parents=True, exist_ok=True)
    cache = CACHE.with_name("paired_pours_quick.csv") if args.quick else CACHE
    done = pd.read_csv(cache) if cache.exists() else pd.DataFrame()
    have = set()
    if len(done):
        have = set(zip(done.setting, done.mu, done.gamma, done.seed, strict=True))
    # pour by pour, so a stopped study leaves whole paired sets behind
    jobs = [
        (s, mu, gamma, FIRST_SEED + k, args.taps, args.record)
        for k in range(args.pours)
        for gamma in args.gammas
        for mu in MUS
        for s in settings
        if (setting_name(s), mu, gamma, FIRST_SEED + k) not in have
    ]
    if not args.summary_only and jobs:
        print(f"{len(jobs)} runs to do ({len(have)} cached in {cache})", flush=True)
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            for i, row in enumerate(pool.map(run_one, jobs), 1):
                pd.DataFrame([row]).to_csv(cache, mode="a", header=not cache.exists(), index=False)
                if i % 10 == 0 or i == len(jobs):
                    print(f"{i}/{len(jobs)} runs: last {row['setting']} mu={row['mu']} "
                          f"G={row['gamma']} seed {row['seed']}", flush=True)
    runs = pd.read_csv(cache)
    summary = paired_summary(runs)
    summary.to_csv(OUT / "paired_pours.csv", index=False)
    md = summary.to_markdown(index=False, floatfmt=".4g")
    (OUT / "paired_pours.md").write_text(md + "\n")
    if not args.quick:
        runs.to_csv(STORED, index=False)
        summary.to_csv(STORED.with_name("paired_pours.csv"), index=False)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
