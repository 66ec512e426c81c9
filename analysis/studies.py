"""Summaries of the studies (tapcolumn.studies): tidy tables in, tidy tables out, no I/O.

Every function reads a study's runs table: one row per (setting, cell, pour) as the studies'
cache holds them (analysis.pour_stats.pour_record plus the run's knobs; a failed pour has a
non-empty `failure` and no measurements). Cells are ordered by their knobs (H, N, mu, Gamma),
settings by name, so a summary does not depend on the order the pours ran in.

* pour_summary: per (setting, cell), mean phi_rigid over pours with its standard error, the
  rigid limit phi_inf of the stiffness sweep (analysis.rigid_limit: the one fit of both accuracy
  studies) with paired-bootstrap error bars, each setting's error against it, and the paired
  comparison with the stiffest setting on the same pours;
* accuracy_settings / settings_table: per setting, its error against cost, with the Pareto front;
* engine_cells / engine_comparison: the cross-engine check (jackknife errors over pours);
* jitter_table, cost_table, speed_table: the exploration, cost-vs-N and engine-speed tables;
* pour_cells / hard_vs_soft / hard_ablations: hard disks (box2d) per cell against the soft
  contacts of paired_pours on the same pours (LIGGGHTS accurate and the rigid limit), and each
  Box2D choice changed alone against the paper's.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping

import numpy as np
import pandas as pd

from analysis import geometry, pour_stats
from analysis.pareto import pareto_front
from analysis.pour_stats import sem
from analysis.rigid_limit import FIT_POINTS, paired_bootstrap_means, rigid_limit, stiffness_sweep

CELL_ORDER = ("H", "N", "mu", "gamma")  # cells sort by these knobs, then by name
N_BOOT = 1000  # bootstrap replicates of the rigid limit's error bars
BOOT_SEED = 7


def ran_through(runs: pd.DataFrame) -> pd.Series:
    """True for the pours that ran to the end (no failure recorded)."""
    if "failure" not in runs:
        return pd.Series(True, index=runs.index)
    return runs.failure.fillna("").astype(str) == ""


def succeeded(runs: pd.DataFrame) -> pd.DataFrame:
    return runs[ran_through(runs)]


def failed(runs: pd.DataFrame) -> pd.DataFrame:
    return runs[~ran_through(runs)]


def cell_groups(runs: pd.DataFrame) -> list[tuple[str, pd.DataFrame]]:
    """(cell, rows) in the order of the cells' knobs."""
    keys = [k for k in CELL_ORDER if k in runs and runs[k].notna().all()]

    def order(item: tuple[str, pd.DataFrame]) -> tuple:
        first = item[1].iloc[0]
        return (*(float(first[k]) for k in keys), item[0])

    return sorted(runs.groupby("cell", sort=False), key=order)


def _cell_knobs(cell: pd.DataFrame) -> dict:
    first = cell.iloc[0]
    return {
        "cell": first.cell,
        **{k: first[k] for k in CELL_ORDER if k in cell and cell[k].notna().all()},
    }


def _pour_extras(g: pd.DataFrame) -> dict:
    """The chain statistics of a (setting, cell)'s pours (absent from legacy run tables)."""
    if "overlap_bias" not in g or g.overlap_bias.isna().all():
        return {}
    return {
        "phi_mean": float(g.phi_mean.mean()),
        "phi_sem": sem(g.phi_mean),
        "overlap_bias": float(np.average(g.overlap_bias, weights=g.kept)),
        "max_settled_overlap": float(g.max_settled_overlap.max()),
        "n_distinct": float(g.n_distinct.mean()),
        "phi_autocorr1": float(np.nanmean([*g.phi_autocorr1, np.nan])),
        "steps_per_tap": float(g.steps_per_tap.mean()),
        "dt": float(g.dt.iloc[0]),
        "e_eff_min": float(g.e_eff_min.min()),
        "e_eff_max": float(g.e_eff_max.max()),
    }


def cell_summary(
    cell: pd.DataFrame,
    base: Mapping[str, float],
    rng: np.random.Generator,
    n_boot: int = N_BOOT,
    value: str = "phi_rigid_mean",
    outside_sweep: Collection[str] = (),
) -> list[dict]:
    """Rows of one cell: each setting's mean of `value` over its pours, the paired comparison
    with the stiffest setting of the sweep (the settings at the base preset's other knobs, less
    `outside_sweep`: settings that share a sweep setting's knobs but change something else),
    and each setting's error against the rigid limit fitted over the sweep."""
    by = {s: g.set_index("seed") for s, g in cell.groupby("setting")}
    meta = cell.drop_duplicates("setting").set_index("setting")
    sweep = [s for s in stiffness_sweep(meta.loc[list(by)], base) if s not in outside_sweep]
    if not sweep:
        raise ValueError(f"cell {cell.cell.iloc[0]}: no setting at the base preset's knobs")
    youngs = meta.loc[sweep, "youngs_modulus"].to_numpy(dtype=float)
    reference = sweep[int(np.argmax(youngs))]  # paired differences are taken against it
    means = np.array([by[s][value].mean() for s in sweep])
    sems = np.array([sem(by[s][value]) for s in sweep])
    phi_inf = rigid_limit(means, sems, youngs, FIT_POINTS)
    boot_mean = paired_bootstrap_means({s: g[value] for s, g in by.items()}, rng, n_boot)
    boot_inf = np.array(
        [
            rigid_limit(np.array([boot_mean[s][b] for s in sweep]), sems, youngs, FIT_POINTS)
            for b in range(n_boot)
        ]
    )
    rows = []
    ref = by[reference]
    knobs = _cell_knobs(cell)
    for s, g in by.items():
        row = {
            "setting": s,
            "youngs_modulus": meta.loc[s, "youngs_modulus"],
            "dt_fraction": meta.loc[s, "dt_fraction"],
            "settle_ke": meta.loc[s, "settle_ke"],
            **knobs,
            "pours": len(g),
            "phi_rigid_mean": float(g[value].mean()),
            "phi_rigid_std": float(g[value].std(ddof=1)),
            "phi_rigid_sem": sem(g[value]),
            "phi_inf": phi_inf,
            "phi_inf_sem": float(boot_inf.std(ddof=1)),
            "error_rigid": float(g[value].mean() - phi_inf),
            "error_rigid_sem": float((boot_mean[s] - boot_inf).std(ddof=1)),
            "cpu_per_tap": float(g.cpu_per_tap.mean()),
        }
        common = g.index.intersection(ref.index)
        diff = g[value][common] - ref[value][common]
        row["reference"] = reference
        row["paired_pours"] = len(common)
        row["paired_diff"] = float(diff.mean())
        row["paired_diff_sem"] = sem(diff) if s != reference else 0.0
        gaps = "gap_code_last" if "gap_code_last" in g else "gap_code"
        row["gap_sequence_differs"] = float((g[gaps][common] != ref[gaps][common]).mean())
        extras = _pour_extras(g)
        if extras:
            extras["error"] = extras["phi_mean"] - phi_inf
        rows.append(row | extras)
    return rows


def pour_summary(
    runs: pd.DataFrame,
    base: Mapping[str, float],
    n_boot: int = N_BOOT,
    rng_seed: int = BOOT_SEED,
    value: str = "phi_rigid_mean",
    outside_sweep: Collection[str] = (),
) -> pd.DataFrame:
    """cell_summary of every cell over the pours that ran; failed pours are counted per row."""
    rng = np.random.default_rng(rng_seed)
    rows = []
    for _, cell in cell_groups(succeeded(runs)):
        rows += cell_summary(cell, base, rng, n_boot, value, outside_sweep)
    table = pd.DataFrame(rows)
    counts = failed(runs).groupby(["setting", "cell"]).size().rename("failed_pours")
    table = table.merge(counts.reset_index(), on=["setting", "cell"], how="left")
    table["failed_pours"] = table.failed_pours.fillna(0).astype(int)
    return table


def accuracy_settings(table: pd.DataFrame) -> pd.DataFrame:
    """One row per setting of the accuracy-cost grid: mean |error| over its cells against the
    rigid limit (measured phi and phi_rigid), the worst one, the overlap bias, the mean s.e.,
    the cost, the largest settled overlap, the effective restitution range, the Pareto front."""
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
    return summary


def settings_table(summary: pd.DataFrame) -> pd.DataFrame:
    """One row per setting of the many-pour study: its worst |error against the rigid limit| over
    the cells (with that cell's error bar), its CPU per tap averaged over the cells every setting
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


def engine_cells(runs: pd.DataFrame, volume: str = "measured") -> pd.DataFrame:
    """Per (setting, cell): mean phi and sigma_V^2 = var(V) (ddof 1) over every kept tap of its
    pours, each with its jackknife standard error over pours (leave one pour out), distinct
    packings, failed (stalled) pours and CPU seconds per kept tap. `volume` "rigid" takes
    phi_rigid and V_rigid (the soft-contact overlaps removed), "measured" phi and V."""
    if volume not in ("measured", "rigid"):
        raise ValueError(f"volume = {volume!r}: expected 'measured' or 'rigid'")
    phi, v = ("phi_rigid", "V_rigid") if volume == "rigid" else ("phi", "V")
    rows = []
    pairs = [(s, g) for _, cell in cell_groups(runs) for s, g in cell.groupby("setting")]
    for setting, g in pairs:
        ok = succeeded(g).reset_index(drop=True)
        first = g.iloc[0]
        rows.append(
            {
                "setting": setting,
                **_cell_knobs(g),
                "engine": first.engine,
                "preset": first.preset,
                "dt": first["dt"],
                "restitution_input": first["restitution_input"],
                "n": int(ok.kept.sum()),
                "pours": len(ok),
                "volume": volume,
                "phi_mean": pour_stats.pooled_mean(ok, phi),
                "phi_se": pour_stats.jackknife_se(ok, lambda t: pour_stats.pooled_mean(t, phi)),
                "V_var": pour_stats.pooled_var(ok, v),
                "V_var_se": pour_stats.jackknife_se(ok, lambda t: pour_stats.pooled_var(t, v)),
                "n_distinct": pour_stats.distinct_packings(ok),
                "stalls": len(g) - len(ok),
                "cpu_per_tap": float(np.average(ok.cpu_per_tap_kept, weights=ok.kept)),
                "wall_seconds": float(g.wall_seconds.sum()),
            }
        )
    return pd.DataFrame(rows)


def engine_comparison(rows: pd.DataFrame, a: str = "liggghts", b: str = "lammps") -> pd.DataFrame:
    """One row per cell: engines a and b side by side and their difference b - a in s.e."""
    keys = ["H", "mu", "N", "gamma"]
    first = rows[rows.engine == a].set_index(keys)
    second = rows[rows.engine == b].set_index(keys)
    out = pd.DataFrame(index=first.index)
    for col in ("pours", "phi_mean", "phi_se", "V_var", "V_var_se", "stalls", "cpu_per_tap"):
        out[f"{col}_{a}"] = first[col]
        out[f"{col}_{b}"] = second[col]
    out["dphi"] = second.phi_mean - first.phi_mean
    out["dphi_se"] = np.hypot(second.phi_se, first.phi_se)
    out["dphi_z"] = out.dphi / out.dphi_se
    out["dVvar"] = second.V_var - first.V_var
    out["dVvar_z"] = out.dVvar / np.hypot(second.V_var_se, first.V_var_se)
    return out.reset_index()


def jitter_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (friction, jitter eps): whether jittered taps make a chain explore by itself —
    distinct packings per chain, lag-1 autocorrelation of phi_rigid within chains, the share
    of phi_rigid's variance within chains, and the mean over pours with its s.e."""
    rows = []
    ok = succeeded(runs)
    for (mu, eps), g in ok.groupby(["mu", "gamma_jitter"]):
        rows.append(
            {
                "mu": mu,
                "eps": eps,
                "pours": len(g),
                "taps_per_pour": int(g.kept.iloc[0]),
                "distinct_packings": float(g.n_distinct.mean()),
                "phi_autocorr1": float(np.nanmean([*g.phi_rigid_autocorr1, np.nan])),
                "within_chain_share": pour_stats.within_share(g, "phi_rigid"),
                "phi_mean": pour_stats.pooled_mean(g, "phi_rigid"),
                "phi_sem_pours": sem(g.phi_rigid_mean),
            }
        )
    return pd.DataFrame(rows).sort_values(["mu", "eps"], ascending=[False, True], ignore_index=True)


def cost_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (friction, N): CPU seconds and steps per tap and microseconds per disk-step; a pour
    that failed (e.g. did not settle within the budget) is reported by its failure, not timed."""
    rows = []
    for r in runs.sort_values(["mu", "N"], ascending=[False, True]).itertuples():
        failure = "" if pd.isna(r.failure) else str(r.failure)
        if failure:
            rows.append({"mu": r.mu, "N": int(r.N), "status": failure.split(": ")[-1][:60]})
            continue
        rows.append(
            {
                "mu": r.mu,
                "N": int(r.N),
                "status": "ok",
                "cpu_s_per_tap": r.cpu_per_tap,
                "steps_per_tap": r.steps_per_tap,
                "us_per_disk_step": 1e6 * r.cpu_per_tap / (r.steps_per_tap * r.N),
            }
        )
    return pd.DataFrame(rows)


def cost_exponents(table: pd.DataFrame) -> dict[float, float]:
    """Per friction: the exponent a of cost ~ N^a, a log-log fit over the timed sizes."""
    out = {}
    ok = table[table.status == "ok"]
    for mu, grp in ok.groupby("mu"):
        if len(grp) >= 2:
            out[float(mu)] = float(np.polyfit(np.log(grp.N), np.log(grp.cpu_s_per_tap), 1)[0])
    return out


SPEED_REFERENCE = "box2d"  # engine_speed's setting that is the paper's method (Box2D)


def speed_table(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (preset, friction, Gamma), over the measured taps (the warm-up tap dropped): steps per
    tap, engine CPU seconds per tap (mean, min, max), steps per CPU second, settling time, phi,
    the engine's CPU over wall time (about 1: it had a core to itself; NaN where the runs
    recorded no engine CPU), and ratio_to_box2d: the row's CPU per tap over the SPEED_REFERENCE
    setting's at the same (mu, Gamma), measured in the same run (NaN without such a row)."""
    rows = []
    ok = succeeded(runs)
    presets = list(dict.fromkeys(ok.setting))  # in the study's order, not alphabetical
    for (setting, mu, gamma), g in ok.groupby(["setting", "mu", "gamma"]):
        rows.append(
            {
                "preset": setting,
                "mu": mu,
                "gamma": gamma,
                "dt": float(g.dt.iloc[0]),
                "taps": int(g.kept.sum()),
                "steps_per_tap": float(np.average(g.steps_per_tap_kept, weights=g.kept)),
                "cpu_s_per_tap": float(np.average(g.cpu_per_tap_kept, weights=g.kept)),
                "cpu_s_min": float(g.cpu_kept_min.min()),
                "cpu_s_max": float(g.cpu_kept_max.max()),
                "steps_per_cpu_s": float(
                    (g.steps_per_tap_kept * g.kept).sum() / (g.cpu_per_tap_kept * g.kept).sum()
                ),
                "settle_time": float(np.average(g.settle_time_kept, weights=g.kept)),
                "phi": pour_stats.pooled_mean(g, "phi"),
                # runs of an in-process engine made before the runner timed it recorded 0
                "cpu_over_wall": float(g.engine_cpu_seconds.sum() / g.wall_seconds.sum())
                if g.engine_cpu_seconds.sum() > 0
                else np.nan,
            }
        )
    table = pd.DataFrame(rows)
    if table.empty:
        return table
    ref = table[table.preset == SPEED_REFERENCE].set_index(["mu", "gamma"]).cpu_s_per_tap
    keys = pd.MultiIndex.from_frame(table[["mu", "gamma"]])
    table["ratio_to_box2d"] = table.cpu_s_per_tap.to_numpy() / ref.reindex(keys).to_numpy()
    rank = table.preset.map({p: i for i, p in enumerate(presets)})
    order = np.lexsort((table.gamma, -table.mu, rank))
    return table.iloc[order].reset_index(drop=True)


def engine_doc_table(table: pd.DataFrame, a: str = "liggghts", b: str = "lammps") -> str:
    """The cross-engine comparison (engine_comparison's table) as the docs' markdown table.

    One row per (H, mu, N, Gamma): pours, mean phi +- s.e. of each engine, their difference and
    its z, sigma_V^2 +- s.e. of each and the z of that difference.
    """

    def pm(mean: float, se: float, digits: int) -> str:
        return f"{mean:.{digits}f} ± {se:.{digits}f}"

    header = (
        f"| H | μ | N | Γ | pours | φ {a} | φ {b} | Δφ ({b} − {a}) | z "
        f"| σ_V² {a} | σ_V² {b} | z(σ_V²) |\n"
        "|---:|---:|---:|---:|---:|---|---|---|---:|---|---|---:|"
    )
    lines = [header]
    for r in table.sort_values(["H", "mu", "gamma"], ascending=[False, False, True]).itertuples():
        row = r._asdict()
        pours = f"{int(row[f'pours_{a}'])}/{int(row[f'pours_{b}'])}"
        lines.append(
            f"| {r.H:g} | {r.mu:g} | {int(r.N)} | {r.gamma:g} | {pours} "
            f"| {pm(row[f'phi_mean_{a}'], row[f'phi_se_{a}'], 4)} "
            f"| {pm(row[f'phi_mean_{b}'], row[f'phi_se_{b}'], 4)} "
            f"| {pm(r.dphi, r.dphi_se, 4)} | {r.dphi_z:+.2f} "
            f"| {pm(row[f'V_var_{a}'], row[f'V_var_se_{a}'], 4)} "
            f"| {pm(row[f'V_var_{b}'], row[f'V_var_se_{b}'], 4)} | {r.dVvar_z:+.2f} |"
        )
    return "\n".join(lines)


# --- hard disks against soft contacts (study hard_vs_soft) ---------------------------------------

HARD_PAPER = "box2d"  # the hard_vs_soft setting that is the paper's method
SOFT_ACCURATE = "E4e+08_dt0.05"  # paired_pours' setting at the accurate preset (LIGGGHTS)
SOFT_ENGINES = ("liggghts", "lammps")
MATCH = ["cell", "N"]  # a hard and a soft cell are the same cell: same knobs, same column


def stacked_gaps(pours: pd.DataFrame) -> pd.Series:
    """Stacked gaps per column of each pour's last tap (gap code character geometry.STACKED)."""
    return pours.gap_code_last.fillna("").astype(str).str.count(geometry.STACKED)


def _mean_se(values: pd.Series) -> tuple[float, float]:
    v = np.asarray(values, dtype=float)
    return (float(v.mean()), sem(v)) if len(v) else (np.nan, np.nan)


def pour_cells(runs: pd.DataFrame) -> pd.DataFrame:
    """Per (setting, cell) over its pours that ran: mean phi and phi_rigid (pooled over kept
    taps) with jackknife s.e. over pours, stacked gaps per column (last tap) with s.e.,
    sigma_V^2 of V_rigid (var over every kept tap, ddof 1) with jackknife s.e., CPU s per kept
    tap, mean settling time (time units), and the pours that failed (e.g. never came to rest)."""
    rows = []
    for _, cell in cell_groups(runs):
        for setting, g in cell.groupby("setting", sort=True):
            ok = succeeded(g).reset_index(drop=True)
            row = {"setting": setting, **_cell_knobs(g), "N": int(g.N.iloc[0]), "pours": len(ok)}
            for col in ("phi", "phi_rigid"):
                row[f"{col}_mean"] = pour_stats.pooled_mean(ok, col) if len(ok) else np.nan
                row[f"{col}_se"] = pour_stats.jackknife_se(
                    ok, lambda t, c=col: pour_stats.pooled_mean(t, c)
                )
            row["stacked_mean"], row["stacked_se"] = _mean_se(stacked_gaps(ok))
            row["V_var"] = pour_stats.pooled_var(ok, "V_rigid") if len(ok) else np.nan
            row["V_var_se"] = pour_stats.jackknife_se(
                ok, lambda t: pour_stats.pooled_var(t, "V_rigid")
            )
            weights = ok.kept.to_numpy(dtype=float)
            row["cpu_per_tap"] = (
                float(np.average(ok.cpu_per_tap_kept, weights=weights)) if len(ok) else np.nan
            )
            row["settle_time"] = (
                float(np.average(ok.settle_time_kept, weights=weights)) if len(ok) else np.nan
            )
            row["failed_pours"] = len(g) - len(ok)
            rows.append(row)
    return pd.DataFrame(rows)


def paired_difference(a: pd.Series, b: pd.Series) -> dict[str, float]:
    """a - b over the pours (index: seed) both have: n, mean, its s.e. and z = mean / s.e."""
    common = a.index.intersection(b.index)
    d = (a[common] - b[common]).to_numpy(dtype=float)
    mean = float(d.mean()) if len(d) else np.nan
    se = sem(d) if len(d) > 1 else np.nan
    return {"n": len(d), "mean": mean, "se": se, "z": mean / se if se > 0 else np.nan}


def _by_seed(g: pd.DataFrame, values: pd.Series) -> pd.Series:
    return pd.Series(np.asarray(values, dtype=float), index=g.seed.to_numpy())


def hard_vs_soft(
    hard: pd.DataFrame,
    soft: pd.DataFrame | None,
    base: Mapping[str, float],
    n_boot: int = N_BOOT,
    rng_seed: int = BOOT_SEED,
) -> pd.DataFrame:
    """pour_cells of the hard runs, each row against the soft study (paired_pours) on the same
    cell (MATCH) and the same pours (seeds both ran): LIGGGHTS accurate (SOFT_ACCURATE), its
    own pour_cells numbers and the paired differences hard - soft of phi_rigid and of stacked
    gaps with s.e. and z; the soft rigid limit phi_inf (pour_summary, fitted over those pours,
    paired-bootstrap s.e.) and dphi_inf = phi_rigid - phi_inf with s.e. (quadrature) and z.
    The soft columns are NaN where the soft study has no such cell (or no soft table is given)."""
    table = pour_cells(hard)
    soft_cols = [
        "soft_pours",
        "soft_phi_rigid_mean",
        "soft_phi_rigid_se",
        "soft_stacked_mean",
        "soft_stacked_se",
        "soft_V_var",
        "soft_V_var_se",
        "soft_cpu_per_tap",
        "dphi_soft",
        "dphi_soft_se",
        "dphi_soft_z",
        "dstacked_soft",
        "dstacked_soft_se",
        "dVvar_soft",
        "dVvar_soft_z",
        "phi_inf",
        "phi_inf_se",
        "dphi_inf",
        "dphi_inf_se",
        "dphi_inf_z",
    ]
    for col in soft_cols:
        table[col] = np.nan
    if soft is None or soft.empty or table.empty:
        return table
    ok_hard, ok_soft = succeeded(hard), succeeded(soft)
    for i, row in table.iterrows():
        h = ok_hard[(ok_hard.setting == row.setting) & (ok_hard.cell == row.cell)]
        same = (ok_soft.cell == row.cell) & (ok_soft.N == row.N) & ok_soft.seed.isin(h.seed)
        s_cell = ok_soft[same]
        acc = s_cell[s_cell.setting == SOFT_ACCURATE]
        if len(acc):
            ref = pour_cells(acc).iloc[0]
            for col in ("pours", "phi_rigid_mean", "phi_rigid_se", "stacked_mean", "stacked_se"):
                table.loc[i, f"soft_{col}"] = ref[col]
            for col in ("V_var", "V_var_se", "cpu_per_tap"):
                table.loc[i, f"soft_{col}"] = ref[col]
            d = paired_difference(_by_seed(h, h.phi_rigid_mean), _by_seed(acc, acc.phi_rigid_mean))
            table.loc[i, ["dphi_soft", "dphi_soft_se", "dphi_soft_z"]] = d["mean"], d["se"], d["z"]
            d = paired_difference(_by_seed(h, stacked_gaps(h)), _by_seed(acc, stacked_gaps(acc)))
            table.loc[i, ["dstacked_soft", "dstacked_soft_se"]] = d["mean"], d["se"]
            dv = row.V_var - ref.V_var
            table.loc[i, "dVvar_soft"] = dv
            table.loc[i, "dVvar_soft_z"] = dv / np.hypot(row.V_var_se, ref.V_var_se)
        try:
            fit = pour_summary(s_cell, base, n_boot, rng_seed) if len(s_cell) else None
        except ValueError:  # no stiffness sweep among the soft settings of this cell
            fit = None
        if fit is not None and len(fit):
            phi_inf, phi_inf_se = float(fit.phi_inf.iloc[0]), float(fit.phi_inf_sem.iloc[0])
            se = float(np.hypot(row.phi_rigid_se, phi_inf_se))
            table.loc[i, ["phi_inf", "phi_inf_se"]] = phi_inf, phi_inf_se
            table.loc[i, ["dphi_inf", "dphi_inf_se"]] = row.phi_rigid_mean - phi_inf, se
            table.loc[i, "dphi_inf_z"] = (row.phi_rigid_mean - phi_inf) / se if se > 0 else np.nan
    return table


def hard_ablations(
    hard: pd.DataFrame, soft: pd.DataFrame | None = None, reference: str = HARD_PAPER
) -> pd.DataFrame:
    """Per (ablation setting, cell): the setting against its reference on the same pours -
    paired differences of phi_rigid and of stacked gaps with s.e. and z, the difference of
    sigma_V^2 with s.e. in quadrature of the jackknife errors, both settings' settling times and
    failed pours (a variant that never comes to rest fails its pours). A Box2D setting's
    reference is `reference` (the paper's Box2D choices); a soft-engine setting's is the soft
    study's LIGGGHTS accurate runs (SOFT_ACCURATE of `soft`, the same cell and column): an
    ablation of the soft side changes one choice of the accurate preset."""
    pool = hard
    soft_ref = f"{SOFT_ACCURATE} (soft)"
    if soft is not None and not soft.empty and "engine" in hard:
        acc = soft[soft.setting == SOFT_ACCURATE].assign(setting=soft_ref)
        pool = pd.concat([hard, acc[acc.cell.isin(hard.cell)]], ignore_index=True)
    cells = pour_cells(pool)
    engines = hard.groupby("setting").engine.first() if "engine" in hard else pd.Series()
    ok = succeeded(pool)
    rows = []
    for r in cells[~cells.setting.isin([reference, soft_ref])].itertuples(index=False):
        own = soft_ref if engines.get(r.setting) in SOFT_ENGINES else reference
        ref = cells[(cells.setting == own) & (cells.cell == r.cell) & (cells.N == r.N)]
        if ref.empty:
            continue
        ref = ref.iloc[0]
        a = ok[(ok.setting == r.setting) & (ok.cell == r.cell)]
        b = ok[(ok.setting == own) & (ok.cell == r.cell) & (ok.N == r.N)]
        dphi = paired_difference(_by_seed(a, a.phi_rigid_mean), _by_seed(b, b.phi_rigid_mean))
        dgap = paired_difference(_by_seed(a, stacked_gaps(a)), _by_seed(b, stacked_gaps(b)))
        dv_se = float(np.hypot(r.V_var_se, ref.V_var_se))
        rows.append(
            {
                "setting": r.setting,
                "reference": own,
                **{k: getattr(r, k) for k in ("cell", "H", "mu", "N", "gamma")},
                "pours": r.pours,
                "paired_pours": dphi["n"],
                "phi_rigid_mean": r.phi_rigid_mean,
                "phi_rigid_se": r.phi_rigid_se,
                "dphi": dphi["mean"],
                "dphi_se": dphi["se"],
                "dphi_z": dphi["z"],
                "stacked_mean": r.stacked_mean,
                "dstacked": dgap["mean"],
                "dstacked_se": dgap["se"],
                "dstacked_z": dgap["z"],
                "V_var": r.V_var,
                "dVvar": r.V_var - ref.V_var,
                "dVvar_se": dv_se,
                "dVvar_z": (r.V_var - ref.V_var) / dv_se if dv_se > 0 else np.nan,
                "settle_time": r.settle_time,
                "settle_time_reference": ref.settle_time,
                "failed_pours": r.failed_pours,
                "cpu_per_tap": r.cpu_per_tap,
            }
        )
    return pd.DataFrame(rows)
