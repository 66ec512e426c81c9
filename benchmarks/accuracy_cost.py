"""What accuracy costs in time: stiffness, time step and settling threshold vs error in phi and CPU.

For each setting (Young's modulus E, dt as a fraction of the Hertz collision time at the largest
impact speed, settling threshold) and each scene (H = 1.846 and 1.28, both frictions) and Gamma,
`--chains` independent pours are tapped (`--transient` taps discarded, `--taps` recorded each):
deterministic taps lock a chain into one packing or a 2-cycle, so the standard error of mean phi
comes from the spread of the chain means, not from taps within a chain. Recorded per row: mean phi
and its standard error, mean rigid-limit phi (overlaps removed geometrically) and its standard
error, the overlap bias phi - phi_rigid (exact per tap), largest settled overlap, distinct
packings and lag-1 autocorrelation within chains, engine seconds and steps per tap.

The reference is the rigid limit: for each (scene, Gamma) mean phi is fitted linearly in
E^(-2/5) over the stiffness sweep (Hertz: overlap ~ (m v^2 / E)^(2/5)), and the intercept is
phi_inf; each setting's error is its mean phi minus phi_inf.

    .venv/bin/python benchmarks/accuracy_cost.py            # the study (~20 min on one core)
    .venv/bin/python benchmarks/accuracy_cost.py --quick    # a 2-minute smoke of the script
    .venv/bin/python benchmarks/accuracy_cost.py --resummarise  # summary from the stored table

Writes results/benchmarks/accuracy_cost.{parquet,csv,md,png} and a copy of the table to
benchmarks/accuracy_cost.csv (committed: tests check the presets against it).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from analysis.figures.error_vs_cost import error_vs_cost  # noqa: E402
from analysis.pareto import pareto_front  # noqa: E402
from tapcolumn import config as cfg  # noqa: E402
from tapcolumn import engine, scene  # noqa: E402

OUT = REPO / "results" / "benchmarks"
STORED = REPO / "benchmarks" / "accuracy_cost.csv"

BASE = {"dt_fraction": 0.05, "settle_ke": 1e-8, "settle_check_steps": 1000, "settle_budget": 200.0}
STIFFNESS = [3e6, 1e7, 3e7, 1e8, 4e8]
EXTRA = [
    {"youngs_modulus": 1e8, "dt_fraction": 0.02},
    {"youngs_modulus": 1e8, "dt_fraction": 0.1},
    {"youngs_modulus": 1e8, "settle_ke": 1e-6},
    {"youngs_modulus": 1e8, "settle_ke": 1e-10},
]
SCENES = [(1.846, 0.5), (1.846, 1e-5), (1.28, 0.5), (1.28, 1e-5)]


def settings(quick: bool) -> list[dict[str, float]]:
    grid = [{**BASE, "youngs_modulus": e} for e in STIFFNESS]
    grid += [{**BASE, **extra} for extra in EXTRA]
    if quick:
        grid = [{**BASE, "youngs_modulus": e} for e in (1e7, 1e8)]
    return grid


def setting_name(s: dict[str, float]) -> str:
    return f"E{s['youngs_modulus']:.0e}_dt{s['dt_fraction']:g}_ke{s['settle_ke']:.0e}"


def study_params(h: float, mu: float, setting: dict, seed: int = 1) -> scene.DeckParameters:
    """Deck parameters of one study setting (the Gamma = 20 time step, as the ramp's)."""
    study = cfg.load(REPO / "config.yaml")
    study["presets"]["study"] = {**BASE, **setting}
    sc = cfg.derive_scene({"H": h, "mu": mu}, study)
    return scene.deck_parameters(sc, study, seed=seed, preset_name="study", gamma_max=20.0)


def restitution_range(h: float, mu: float, setting: dict) -> tuple[float, float]:
    """Smallest and largest effective restitution of the setting's deck over impact speeds
    0.1-40, base and pair impacts (calibration replay of the engine's arithmetic, which
    tests/test_engine_physics.py checks against the engine to 1e-6)."""
    from tapcolumn.calibration import restitution_spread

    params = study_params(h, mu, setting)
    values = restitution_spread(params.restitution_input, params)
    return min(values), max(values)


def run_chain(h: float, mu: float, gamma: float, setting: dict, n_taps: int, seed: int) -> dict:
    params = study_params(h, mu, setting, seed)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.process_time()
        table = engine.run_segment(params, [gamma] * n_taps, Path(tmp))
        wall_cpu = time.process_time() - t0
    return {"table": table, "params": params, "python_cpu": wall_cpu}


def _lag1(phi: np.ndarray) -> float:
    if len(phi) < 3 or phi.std() == 0:
        return math.nan
    return float(np.corrcoef(phi[:-1], phi[1:])[0, 1])


def summarise(tables: list[pd.DataFrame], transient: int) -> dict[str, float]:
    """Statistics over independent chains: s.e.m. from the spread of the chain means."""
    kept = [t.iloc[transient:] for t in tables]
    allk = pd.concat(kept)
    k = len(kept)

    def sem(col: str) -> float:
        means = np.array([t[col].mean() for t in kept])
        return float(means.std(ddof=1) / math.sqrt(k)) if k > 1 else math.nan

    every = pd.concat(tables)
    return {
        "chains": k,
        "n": len(allk),
        "phi_mean": float(allk.phi.mean()),
        "phi_sem": sem("phi"),
        "phi_rigid_mean": float(allk.phi_rigid.mean()),
        "phi_rigid_sem": sem("phi_rigid"),
        "overlap_bias": float((allk.phi - allk.phi_rigid).mean()),
        "max_settled_overlap": float(np.maximum(allk.pair_overlap, allk.wall_overlap).max()),
        "n_distinct": float(np.mean([t.V_rigid.round(3).nunique() for t in kept])),
        "phi_autocorr1": float(np.nanmean([_lag1(t.phi.to_numpy()) for t in kept] + [np.nan])),
        "cpu_per_tap": float(every.cpu_seconds.mean()),
        "steps_per_tap": float(every.steps.mean()),
    }


def rigid_limit(rows: pd.DataFrame, column: str) -> pd.DataFrame:
    """phi_inf per (H, mu, gamma): linear fit of `column` in E^(-2/5) over the stiffness sweep."""
    sweep = rows[(rows.dt_fraction == BASE["dt_fraction"]) & (rows.settle_ke == BASE["settle_ke"])]
    out = []
    for key, grp in sweep.groupby(["H", "mu", "gamma"]):
        x = grp.youngs_modulus.to_numpy() ** -0.4
        y = grp[column].to_numpy()
        if len(grp) >= 2:
            slope, intercept = np.polyfit(x, y, 1)
        else:
            slope, intercept = math.nan, float(y[0])
        out.append(
            {
                "H": key[0],
                "mu": key[1],
                "gamma": key[2],
                f"{column}_inf": intercept,
                f"{column}_slope": slope,
            }
        )
    return pd.DataFrame(out)


def plot(summary: pd.DataFrame, path: Path) -> None:
    error_vs_cost(
        summary.cpu_per_tap,
        summary.abs_error,
        summary.pareto,
        summary.setting,
        path,
        xlabel="engine seconds per tap",
        ylabel=r"mean $|\phi - \phi_\infty|$ over scenes and $\Gamma$",
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--gammas", type=float, nargs="+", default=[3.0, 10.0])
    ap.add_argument("--chains", type=int, default=3, help="independent pours per cell")
    ap.add_argument("--taps", type=int, default=4, help="taps per chain, transient included")
    ap.add_argument("--transient", type=int, default=1)
    ap.add_argument(
        "--resummarise", action="store_true", help="rebuild the summary from the stored table"
    )
    args = ap.parse_args(argv)
    if args.resummarise:
        write(pd.read_csv(STORED))
        return 0
    scenes = SCENES[:2] if args.quick else SCENES
    chains = 2 if args.quick else args.chains
    rows = []
    for setting in settings(args.quick):
        for h, mu in scenes:
            for gamma in args.gammas:
                runs = [
                    run_chain(h, mu, gamma, setting, args.taps, seed=101 + c) for c in range(chains)
                ]
                stats = summarise([r["table"] for r in runs], args.transient)
                rows.append(
                    {
                        "setting": setting_name(setting),
                        **setting,
                        "H": h,
                        "mu": mu,
                        "gamma": gamma,
                        "dt": runs[0]["params"].dt,
                        **stats,
                    }
                )
                print(
                    f"{rows[-1]['setting']} H={h} mu={mu} G={gamma}: phi {stats['phi_mean']:.4f}"
                    f" rigid {stats['phi_rigid_mean']:.4f} {stats['cpu_per_tap']:.2f} s/tap",
                    flush=True,
                )
    table = pd.DataFrame(rows)
    for col in ("phi_mean", "phi_rigid_mean"):
        table = table.merge(rigid_limit(table, col), on=["H", "mu", "gamma"], how="left")
    table["error"] = table.phi_mean - table.phi_rigid_mean_inf
    table["error_rigid"] = table.phi_rigid_mean - table.phi_rigid_mean_inf
    write(table, quick=args.quick)
    return 0


def with_restitution(table: pd.DataFrame) -> pd.DataFrame:
    """The table with each row's effective restitution range (e_eff_min, e_eff_max)."""
    keys = ["youngs_modulus", "dt_fraction", "settle_ke", "H", "mu"]
    ranges = {}
    for key in table[keys].drop_duplicates().itertuples(index=False):
        setting = {"youngs_modulus": key[0], "dt_fraction": key[1], "settle_ke": key[2]}
        ranges[tuple(key)] = restitution_range(key[3], key[4], setting)
    table = table.copy()
    lookup = [ranges[tuple(k)] for k in table[keys].itertuples(index=False)]
    table["e_eff_min"] = [r[0] for r in lookup]
    table["e_eff_max"] = [r[1] for r in lookup]
    return table


def write(table: pd.DataFrame, quick: bool = False) -> None:
    """Summary per setting, plot and tables (stored copies too unless `quick`)."""
    if "e_eff_min" not in table:
        table = with_restitution(table)
    summary = (
        table.assign(abs_error=table.error.abs(), abs_error_rigid=table.error_rigid.abs())
        .groupby(["setting", "youngs_modulus", "dt_fraction", "settle_ke"], as_index=False)
        .agg(
            abs_error=("abs_error", "mean"),
            abs_error_rigid=("abs_error_rigid", "mean"),
            max_abs_error=("abs_error", "max"),
            overlap_bias=("overlap_bias", "mean"),
            phi_sem=("phi_rigid_sem", "mean"),
            cpu_per_tap=("cpu_per_tap", "mean"),
            max_settled_overlap=("max_settled_overlap", "max"),
            e_eff_min=("e_eff_min", "min"),
            e_eff_max=("e_eff_max", "max"),
        )
    )
    summary["pareto"] = pareto_front(summary.cpu_per_tap, summary.abs_error)
    OUT.mkdir(parents=True, exist_ok=True)
    table.to_parquet(OUT / "accuracy_cost.parquet", index=False)
    table.to_csv(OUT / "accuracy_cost.csv", index=False)
    summary.to_csv(OUT / "accuracy_cost_summary.csv", index=False)
    if not quick:
        table.to_csv(STORED, index=False)
        summary.to_csv(STORED.with_name("accuracy_cost_summary.csv"), index=False)
    md = summary.sort_values("cpu_per_tap").to_markdown(index=False, floatfmt=".4g")
    (OUT / "accuracy_cost.md").write_text(md + "\n")
    plot(summary, OUT / "accuracy_cost.png")
    print(md)


if __name__ == "__main__":
    raise SystemExit(main())
