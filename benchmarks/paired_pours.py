"""Mean phi to a standard error of 0.002: independent pours until it is reached (issue 6).

Deterministic, very inelastic taps lock a chain into one packing, and the tap map is chaotic
(a round-off difference in one flight gives another packing at the landing), so one pour gives
one sample of phi at a Gamma and its spread over pours is the ensemble's width: 0.02-0.035 at
H = 1.846, N = 24. A standard error of 0.002 takes (spread / 0.002)^2 = 100-300 pours per
setting and cell there; far fewer at H = 1.28, where the packings differ less in volume.

Per pour and setting: a fresh pour (seed p), `--taps` taps at Gamma, the last one's overlap-free
phi_rigid and gap sequence kept. Pours are added in rounds of `--round` to every (setting, H,
mu, Gamma) whose standard error is still above `--target-sem`, up to `--max-pours`. Pour p is
the same pour at every setting, so the table also has the paired comparison with the stiffest
setting of the cell (difference, and how often the gap sequence differs), and each setting's
error against the rigid limit: the weighted linear fit of mean phi_rigid in E^(-2/5) (Hertz
overlap scaling) over the stiffest three settings at the base time step, error bars by a
bootstrap over pours that keeps the pairing.

    .venv/bin/python benchmarks/paired_pours.py --workers 2          # all settings, H = 1.846
    .venv/bin/python benchmarks/paired_pours.py --settings E1.6e+09_dt0.05  # one setting
    .venv/bin/python benchmarks/paired_pours.py --H 1.28 --settings E1e+07_dt0.05 ...
    .venv/bin/python benchmarks/paired_pours.py --quick                     # 1-minute smoke
    .venv/bin/python benchmarks/paired_pours.py --summary-only              # table from the cache

Runs are cached one row per (setting, H, mu, Gamma, pour) in results/benchmarks/
paired_pours_runs.csv, so a stopped study resumes where it stopped. Writes
results/benchmarks/paired_pours.{csv,md}, the per-setting worst error and cost with the Pareto
front (paired_pours_settings.csv, paired_pours.png), and copies the runs and tables to benchmarks/
(committed: the README reports them). On a cluster node: --workers $SLURM_CPUS_PER_TASK.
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

from analysis.figures.error_vs_cost import error_vs_cost  # noqa: E402
from analysis.pareto import pareto_front  # noqa: E402
from analysis.rigid_limit import FIT_POINTS, paired_bootstrap_means, rigid_limit  # noqa: E402
from tapcolumn import config as cfg  # noqa: E402
from tapcolumn import engine, scene  # noqa: E402
from tapcolumn.errors import EngineError  # noqa: E402

OUT = REPO / "results" / "benchmarks"
CACHE = OUT / "paired_pours_runs.csv"
STORED = REPO / "benchmarks" / "paired_pours_runs.csv"

BASE = {"dt_fraction": 0.05, "settle_ke": 1e-8, "settle_check_steps": 1000, "settle_budget": 200.0}
SETTINGS = [
    {**BASE, "youngs_modulus": 1e7},
    {**BASE, "youngs_modulus": 1e8},
    {**BASE, "youngs_modulus": 4e8},
    {**BASE, "youngs_modulus": 4e8, "dt_fraction": 0.1},
    {**BASE, "youngs_modulus": 1.6e9},  # 4x accurate: anchors the rigid-limit fit
    {**BASE, "youngs_modulus": 4e8, "settle_ke": 1e-6},  # the settling threshold as a cost lever
]
H_DEFAULT = 1.846
MUS = (0.5, 1e-5)
FIRST_SEED = 1001
COLUMNS = [  # of the run cache, in this order (a failed run leaves the measured ones empty)
    "setting",
    "youngs_modulus",
    "dt_fraction",
    "settle_ke",
    "H",
    "mu",
    "gamma",
    "seed",
    "failure",
    "phi_rigid",
    "phi",
    "gap_code",
    "cpu_per_tap",
    "steps_per_tap",
]


def setting_name(s: dict[str, float]) -> str:
    name = f"E{s['youngs_modulus']:.2g}_dt{s['dt_fraction']:g}"
    return name if s["settle_ke"] == BASE["settle_ke"] else f"{name}_ke{s['settle_ke']:.0e}"


def run_one(job: tuple[dict, float, float, float, int, int]) -> dict:
    setting, H, mu, gamma, seed, n_taps = job
    study = cfg.load(REPO / "config.yaml")
    study["presets"]["study"] = dict(setting)
    sc = cfg.derive_scene({"H": H, "mu": mu}, study)
    params = scene.deck_parameters(sc, study, seed=seed, preset_name="study", gamma_max=20.0)
    key = {
        "setting": setting_name(setting),
        "youngs_modulus": setting["youngs_modulus"],
        "dt_fraction": setting["dt_fraction"],
        "settle_ke": setting["settle_ke"],
        "H": H,
        "mu": mu,
        "gamma": gamma,
        "seed": seed,
    }
    with tempfile.TemporaryDirectory() as tmp:
        try:
            table = engine.run_segment(params, [gamma] * n_taps, Path(tmp))
        except EngineError as exc:  # e.g. a disk that never settles: a failed pour, kept as one
            return {**key, "phi_rigid": math.nan, "failure": str(exc)}
    return {
        **key,
        "failure": "",
        "phi_rigid": float(table.phi_rigid.iloc[-1]),
        "phi": float(table.phi.iloc[-1]),
        "gap_code": str(table.gap_code.iloc[-1]),
        "cpu_per_tap": float(table.cpu_seconds.mean()),
        "steps_per_tap": float(table.steps.mean()),
    }


def sem(values: pd.Series | np.ndarray) -> float:
    v = np.asarray(values, dtype=float)
    return float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else math.inf


def cell_summary(cell: pd.DataFrame, rng: np.random.Generator, n_boot: int) -> list[dict]:
    """Rows of one (H, mu, Gamma): each setting's mean over its pours, the paired comparison with
    the stiffest setting, and each setting's error against the rigid limit."""
    by = {s: g.set_index("seed") for s, g in cell.groupby("setting")}
    meta = cell.drop_duplicates("setting").set_index("setting")
    sweep = [  # the stiffness sweep: every other knob at its base value
        s
        for s in by
        if meta.loc[s, "dt_fraction"] == BASE["dt_fraction"]
        and meta.loc[s, "settle_ke"] == BASE["settle_ke"]
    ]
    youngs = meta.loc[sweep, "youngs_modulus"].to_numpy(dtype=float)
    reference = sweep[int(np.argmax(youngs))]  # paired differences are taken against it
    means = np.array([by[s].phi_rigid.mean() for s in sweep])
    sems = np.array([sem(by[s].phi_rigid) for s in sweep])
    phi_inf = rigid_limit(means, sems, youngs, FIT_POINTS)
    boot_mean = paired_bootstrap_means({s: g.phi_rigid for s, g in by.items()}, rng, n_boot)
    boot_inf = np.array(
        [
            rigid_limit(np.array([boot_mean[s][b] for s in sweep]), sems, youngs, FIT_POINTS)
            for b in range(n_boot)
        ]
    )
    rows = []
    ref = by[reference]
    for s, g in by.items():
        row = {
            "setting": s,
            "youngs_modulus": meta.loc[s, "youngs_modulus"],
            "dt_fraction": meta.loc[s, "dt_fraction"],
            "settle_ke": meta.loc[s, "settle_ke"],
            "H": cell.H.iloc[0],
            "mu": cell.mu.iloc[0],
            "gamma": cell.gamma.iloc[0],
            "pours": len(g),
            "phi_rigid_mean": float(g.phi_rigid.mean()),
            "phi_rigid_std": float(g.phi_rigid.std(ddof=1)),
            "phi_rigid_sem": sem(g.phi_rigid),
            "phi_inf": phi_inf,
            "phi_inf_sem": float(boot_inf.std(ddof=1)),
            "error_rigid": float(g.phi_rigid.mean() - phi_inf),
            "error_rigid_sem": float((boot_mean[s] - boot_inf).std(ddof=1)),
            "cpu_per_tap": float(g.cpu_per_tap.mean()),
        }
        common = g.index.intersection(ref.index)
        diff = g.phi_rigid[common] - ref.phi_rigid[common]
        row["reference"] = reference
        row["paired_pours"] = len(common)
        row["paired_diff"] = float(diff.mean())
        row["paired_diff_sem"] = sem(diff) if s != reference else 0.0
        row["gap_sequence_differs"] = float((g.gap_code[common] != ref.gap_code[common]).mean())
        rows.append(row)
    return rows


def summarise(runs: pd.DataFrame, n_boot: int = 1000, rng_seed: int = 7) -> pd.DataFrame:
    """cell_summary of every (H, mu, Gamma) over the pours that ran; failed ones are counted."""
    rng = np.random.default_rng(rng_seed)
    rows = []
    failed = runs.phi_rigid.isna()
    cells = ["H", "mu", "gamma"]
    for _, cell in runs[~failed].groupby(cells):
        rows += cell_summary(cell, rng, n_boot)
    table = pd.DataFrame(rows)
    counts = runs[failed].groupby(["setting", *cells]).size().rename("failed_pours")
    table = table.merge(counts.reset_index(), on=["setting", *cells], how="left")
    table["failed_pours"] = table.failed_pours.fillna(0).astype(int)
    return table


def settings_table(summary: pd.DataFrame) -> pd.DataFrame:
    """One row per setting: its worst |error against the rigid limit| over the cells of the
    study (with that cell's error bar), its CPU per tap averaged over the cells every setting
    ran (so that the costs compare), and whether it is on the Pareto front."""
    worst = summary.loc[summary.error_rigid.abs().groupby(summary.setting).idxmax()]
    cells = ["H", "mu", "gamma"]
    ran = summary.groupby(cells).setting.nunique() == summary.setting.nunique()
    common = summary.set_index(cells).loc[ran[ran].index].reset_index()
    cost = common.groupby("setting").cpu_per_tap.mean()
    table = pd.DataFrame(
        {
            "setting": worst.setting.to_numpy(),
            "youngs_modulus": worst.youngs_modulus.to_numpy(),
            "dt_fraction": worst.dt_fraction.to_numpy(),
            "worst_abs_error": worst.error_rigid.abs().to_numpy(),
            "worst_error_sem": worst.error_rigid_sem.to_numpy(),
            "worst_cell": [f"H={r.H:g} mu={r.mu:g} G={r.gamma:g}" for r in worst.itertuples()],
            "cpu_per_tap": cost[worst.setting].to_numpy(),
        }
    )
    table["pareto"] = pareto_front(table.cpu_per_tap, table.worst_abs_error)
    return table.sort_values("cpu_per_tap").reset_index(drop=True)


def plot(table: pd.DataFrame, path: Path) -> None:
    error_vs_cost(
        table.cpu_per_tap,
        table.worst_abs_error,
        table.pareto,
        table.setting,
        path,
        xlabel="engine seconds per tap (mean over cells)",
        ylabel=r"worst $|\phi_\mathrm{rigid} - \phi_\infty|$ over $H$, $\mu$, $\Gamma$",
        error_bars=table.worst_error_sem.tolist(),
    )


def next_round(
    runs: pd.DataFrame, settings: list[dict], gammas: list[float], args: argparse.Namespace
) -> list[tuple]:
    """Jobs of the next round: `--round` more pours for every cell above the target s.e."""
    jobs = []
    for s in settings:
        for H in args.H:
            for gamma in gammas:
                for mu in MUS:
                    done = runs[
                        (runs.setting == setting_name(s))
                        & (runs.H == H)
                        & (runs.mu == mu)
                        & (runs.gamma == gamma)
                    ]
                    ok = done.phi_rigid.dropna()
                    if len(done) >= args.max_pours:
                        continue
                    if len(ok) >= args.min_pours and sem(ok) <= args.target_sem:
                        continue
                    have = set(done.seed)
                    seeds = range(FIRST_SEED, FIRST_SEED + args.max_pours)
                    todo = [seed for seed in seeds if seed not in have][: args.round]
                    jobs += [(s, H, mu, gamma, seed, args.taps) for seed in todo]
    return sorted(jobs, key=lambda j: j[4])  # pour by pour: whole paired sets first


def read_runs(cache: Path) -> pd.DataFrame:
    """The run cache; one written before the H or settle_ke column existed was all at
    H = 1.846 and the base settling threshold, and is rewritten with them, so that rows
    appended now line up."""
    if not cache.exists():
        return pd.DataFrame(columns=COLUMNS)
    runs = pd.read_csv(cache)
    missing = {"H": H_DEFAULT, "settle_ke": BASE["settle_ke"]}
    if any(column not in runs for column in missing):
        for column, value in missing.items():
            if column not in runs:
                runs[column] = value
        runs = runs.reindex(columns=COLUMNS)
        runs.to_csv(cache, index=False)
    return runs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target-sem", type=float, default=0.002, help="s.e. of mean phi sought")
    ap.add_argument("--min-pours", type=int, default=20)
    ap.add_argument("--max-pours", type=int, default=1000)
    ap.add_argument("--round", type=int, default=20, help="pours added per cell and round")
    ap.add_argument("--gammas", type=float, nargs="+", default=[3.0, 10.0])
    ap.add_argument("--taps", type=int, default=3, help="taps per pour; the last one is kept")
    ap.add_argument("--settings", nargs="+", help="names of the settings to extend (all)")
    ap.add_argument("--H", type=float, nargs="+", default=[H_DEFAULT], help="channel widths")
    ap.add_argument("--workers", type=int, default=1, help="engine processes at once")
    ap.add_argument("--quick", action="store_true", help="3 pours, Gamma = 3, two settings")
    ap.add_argument("--summary-only", action="store_true", help="summarise the cached runs")
    args = ap.parse_args(argv)
    settings = SETTINGS
    if args.settings:
        settings = [s for s in SETTINGS if setting_name(s) in args.settings]
        if len(settings) != len(args.settings):
            known = ", ".join(setting_name(s) for s in SETTINGS)
            raise SystemExit(f"--settings: unknown name among {args.settings} (known: {known})")
    for H in args.H:
        if not 1.0 < H < 1.0 + math.sqrt(0.75):
            raise SystemExit(f"--H: {H} is outside the open interval (1, 1 + sqrt(3/4))")
    cache = CACHE
    if args.quick:
        args.gammas, args.min_pours, args.max_pours, args.round = [3.0], 3, 3, 3
        base = [s for s in SETTINGS if s["dt_fraction"] == 0.05 and s["settle_ke"] == 1e-8]
        settings = base[::2]
        cache = CACHE.with_name("paired_pours_quick.csv")
    OUT.mkdir(parents=True, exist_ok=True)
    while not args.summary_only:
        runs = read_runs(cache)
        jobs = next_round(runs, settings, args.gammas, args)
        if not jobs:
            break
        print(f"round: {len(jobs)} runs ({len(runs)} cached in {cache})", flush=True)
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            for i, row in enumerate(pool.map(run_one, jobs), 1):
                frame = pd.DataFrame([row]).reindex(columns=COLUMNS)
                frame.to_csv(cache, mode="a", header=not cache.exists(), index=False)
                if i % 20 == 0 or i == len(jobs):
                    print(
                        f"  {i}/{len(jobs)}: {row['setting']} mu={row['mu']} "
                        f"G={row['gamma']} seed {row['seed']}",
                        flush=True,
                    )
    runs = read_runs(cache)
    summary = summarise(runs)
    # a smoke run writes beside the study's outputs, not over them (its run cache is *_quick.csv)
    stem = "paired_pours_quick" if args.quick else "paired_pours"
    table_name = f"{stem}_summary.csv" if args.quick else f"{stem}.csv"
    summary.to_csv(OUT / table_name, index=False)
    md = summary.to_markdown(index=False, floatfmt=".4g")
    (OUT / f"{stem}.md").write_text(md + "\n")
    front = settings_table(summary)
    front.to_csv(OUT / f"{stem}_settings.csv", index=False)
    plot(front, OUT / f"{stem}.png")
    if not args.quick:
        runs.to_csv(STORED, index=False)
        summary.to_csv(STORED.with_name("paired_pours.csv"), index=False)
        front.to_csv(STORED.with_name("paired_pours_settings.csv"), index=False)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
