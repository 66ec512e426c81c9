"""Each study target's tables, text and plot, written from its runs table (no engine).

The numbers come from analysis.studies (pure functions of the runs); this module only reads
the runs, writes the files a target promises (OUTPUTS, which workflow/rules/studies.smk also
reads) and formats the markdown. `store` copies a finished study's tables to data/studies/, the
repository's one folder of stored study data (what the docs' tables and tests read).
"""

from __future__ import annotations

import math
import os
import platform
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis import instance_sizing, pour_canonical, presets
from analysis import studies as stats
from analysis.canonical_fits import steady_chain_markdown
from analysis.method_cost import method_cost_table, method_costs
from tapcolumn.config import read_yaml
from tapcolumn.studies.cache import fill_legacy_scene
from tapcolumn.studies.spec import REPO, STUDIES_DIR

DATA_DIR = REPO / "data" / "studies"

OUTPUTS = {
    "accuracy_cost": [
        "accuracy_cost.csv",
        "accuracy_cost_summary.csv",
        "accuracy_cost.md",
        "accuracy_cost.png",
    ],
    "paired_pours": [
        "paired_pours.csv",
        "paired_pours_settings.csv",
        "paired_pours.md",
        "paired_pours.png",
    ],
    "cross_engine": [
        "cross_engine.csv",
        "cross_engine_chains.csv",
        "cross_engine_ablation.csv",
        "cross_engine.md",
        "cross_engine.png",
    ],
    "jitter_exploration": ["jitter_exploration.csv", "jitter_exploration.md"],
    "cost_vs_n": ["cost_vs_n.csv", "cost_vs_n.md"],
    "engine_speed": ["engine_speed.csv", "engine_speed.md"],
    "hard_vs_soft": ["hard_vs_soft.csv", "hard_vs_soft_ablations.csv", "hard_vs_soft.md"],
    "own_time_step": ["own_time_step.csv", "own_time_step.md"],
    "reproduction_spreads": ["reproduction_spreads.csv", "reproduction_spreads.md"],
    "fig5_pours": [
        "fig5_pours.csv",
        "fig5_pours_histograms.csv",
        "fig5_pours.md",
        "fig5_pours.png",
        "fig5_pours.pdf",
    ],
}
# the studies whose runs each target summarises (cross_engine: the check and its ablation)
STUDIES = {name: [name] for name in OUTPUTS}
STUDIES["cross_engine"] = ["cross_engine", "cross_engine_walls"]
# what `store` copies to data/studies/ (results file -> stored name)
STORED = {
    "accuracy_cost": {"accuracy_cost.csv": "accuracy_cost.csv", "accuracy_cost_summary.csv": None},
    "paired_pours": {
        "runs.csv": "paired_pours_runs.csv",
        "paired_pours.csv": None,
        "paired_pours_settings.csv": None,
    },
    "cross_engine": {
        "cross_engine.md": None,
        "cross_engine.csv": None,
        "cross_engine_chains.csv": None,
        "runs.csv": "cross_engine_runs.csv",
    },
    "jitter_exploration": {"jitter_exploration.csv": None},
    "hard_vs_soft": {
        "hard_vs_soft.csv": None,
        "hard_vs_soft_ablations.csv": None,
        "hard_vs_soft.md": None,
        "runs.csv": "hard_vs_soft_runs.csv",
    },
    "own_time_step": {"own_time_step.csv": None, "runs.csv": "own_time_step_runs.csv"},
    "engine_speed": {
        "engine_speed.csv": None,
        "engine_speed.md": None,
        "runs.csv": "engine_speed_runs.csv",
    },
    "reproduction_spreads": {
        "reproduction_spreads.csv": None,
        "reproduction_spreads.md": None,
        "runs.csv": "reproduction_spreads_runs.csv",
    },
    "fig5_pours": {
        "fig5_pours.csv": None,
        "fig5_pours_histograms.csv": None,
        "fig5_pours.md": None,
        "runs.csv": "fig5_pours_runs.csv",
    },
}
# hard_vs_soft compares with paired_pours' runs without depending on them (the soft runs take
# hours): its own results if there, else the stored table
SOFT_STUDY = "paired_pours"
SOFT_RUNS = (Path(STUDIES_DIR) / SOFT_STUDY / "runs.csv", DATA_DIR / "paired_pours_runs.csv")


def _md(table: pd.DataFrame, floatfmt: str = ".4g") -> str:
    return table.to_markdown(index=False, floatfmt=floatfmt) + "\n"


def accuracy_cost(runs: pd.DataFrame, record: Mapping[str, Any], out: Path) -> None:
    """Per (setting, cell) the error against the rigid limit; per setting its mean over cells."""
    from analysis.figures.error_vs_cost import error_vs_cost

    table = stats.pour_summary(runs, record["base_preset"])
    summary = stats.accuracy_settings(table)
    table.to_csv(out / "accuracy_cost.csv", index=False)
    summary.to_csv(out / "accuracy_cost_summary.csv", index=False)
    (out / "accuracy_cost.md").write_text(_md(summary.sort_values("cpu_per_tap")))
    error_vs_cost(
        summary.cpu_per_tap,
        summary.abs_error,
        summary.pareto,
        summary.setting,
        out / "accuracy_cost.png",
        xlabel="engine seconds per tap",
        ylabel=r"mean $|\phi - \phi_\infty|$ over scenes and $\Gamma$",
    )


def paired_pours(runs: pd.DataFrame, record: Mapping[str, Any], out: Path) -> None:
    """Per (setting, cell) the many-pour mean, paired differences and error; per setting the
    worst error against cost with the Pareto front."""
    from analysis.figures.error_vs_cost import error_vs_cost

    summary = stats.pour_summary(runs, record["base_preset"])
    front = stats.settings_table(summary)
    summary.to_csv(out / "paired_pours.csv", index=False)
    front.to_csv(out / "paired_pours_settings.csv", index=False)
    (out / "paired_pours.md").write_text(_md(summary))
    error_vs_cost(
        front.cpu_per_tap,
        front.worst_abs_error,
        front.pareto,
        front.setting,
        out / "paired_pours.png",
        xlabel="engine seconds per tap (mean over cells)",
        ylabel=r"worst $|\phi_\mathrm{rigid} - \phi_\infty|$ over $H$, $\mu$, $\Gamma$",
        error_bars=front.worst_error_sem.tolist(),
    )


COMPARED = [
    "H",
    "mu",
    "N",
    "gamma",
    "phi_mean_liggghts",
    "phi_se_liggghts",
    "phi_mean_lammps",
    "phi_se_lammps",
    "dphi",
    "dphi_z",
    "V_var_liggghts",
    "V_var_se_liggghts",
    "V_var_lammps",
    "V_var_se_lammps",
    "dVvar_z",
    "stalls_liggghts",
    "stalls_lammps",
    "cpu_per_tap_liggghts",
    "cpu_per_tap_lammps",
]


def _first_cell(record: Mapping[str, Any]) -> Mapping[str, Any]:
    return record["cells"][0]


def cross_engine(
    runs: pd.DataFrame,
    record: Mapping[str, Any],
    out: Path,
    walls: pd.DataFrame | None = None,
    walls_record: Mapping[str, Any] | None = None,
) -> None:
    """Both engines per cell side by side (difference in s.e.), and the ablation with
    frictionless walls and base (study cross_engine_walls)."""
    from analysis.figures.cross_engine import cross_engine as plot

    volume = record.get("volume", "measured")
    rows = stats.engine_cells(runs, volume)
    table = stats.engine_comparison(rows)
    rows.to_csv(out / "cross_engine_chains.csv", index=False)
    table.to_csv(out / "cross_engine.csv", index=False)
    cell = _first_cell(record)
    kept = cell["taps"] - cell["transient"]
    pours = cell["pours"]["count"] if cell["pours"]["count"] else "adaptive"
    mass = runs.disk_mass.iloc[0]
    md = (
        f"# Cross-engine check\n\npreset {cell['knobs']['preset']}, N = {int(rows.N.iloc[0])} "
        f"(disk mass {mass:g}), {pours} pours x {kept} kept taps after {cell['transient']} "
        f"transient taps per pour, dt = {rows.dt.iloc[0]:.4g} (set by Gamma_max = "
        f"{cell['gamma_max']:g}); total {runs.wall_seconds.sum():.0f} s of engine runs (wall). "
        f"phi and sigma_V^2 of the {volume} volume. "
        "dphi = LAMMPS - LIGGGHTS, dphi_z = dphi / SE; dVvar_z likewise for sigma_V^2.\n\n"
    )
    md += table[COMPARED].to_markdown(index=False, floatfmt=".4g") + "\n"
    ablation = stats.engine_cells(walls) if walls is not None and len(walls) else pd.DataFrame()
    ablation.to_csv(out / "cross_engine_ablation.csv", index=False)
    if len(ablation):
        for (h, mu, gamma), g in ablation.groupby(["H", "mu", "gamma"]):
            by = g.set_index("engine")
            if not {"liggghts", "lammps"} <= set(by.index):
                continue
            lig, lmp = by.loc["liggghts"], by.loc["lammps"]
            z = (lmp.phi_mean - lig.phi_mean) / math.hypot(lmp.phi_se, lig.phi_se)
            md += (
                f"\nAblation, H = {h:g}, mu = {mu:g}, Gamma = {gamma:g} with frictionless walls "
                f"and base (disk-disk friction kept): LIGGGHTS {lig.phi_mean:.4f} +- "
                f"{lig.phi_se:.4f}, LAMMPS {lmp.phi_mean:.4f} +- {lmp.phi_se:.4f} "
                f"(dphi_z = {z:.2f}).\n"
            )
    (out / "cross_engine.md").write_text(md)
    plot(rows, out / "cross_engine.png")


def jitter_exploration(runs: pd.DataFrame, record: Mapping[str, Any], out: Path) -> None:
    table = stats.jitter_table(runs)
    table.to_csv(out / "jitter_exploration.csv", index=False)
    (out / "jitter_exploration.md").write_text(_md(table))


def cost_vs_n(runs: pd.DataFrame, record: Mapping[str, Any], out: Path) -> None:
    table = stats.cost_table(runs)
    table.to_csv(out / "cost_vs_n.csv", index=False)
    slopes = stats.cost_exponents(table)
    lines = "".join(f"\nmu = {mu:g}: cost ~ N^{a:.2f}" for mu, a in slopes.items())
    (out / "cost_vs_n.md").write_text(_md(table) + (lines + "\n" if lines else ""))


def _num(value: float, fmt: str) -> str:
    return format(value, fmt) if np.isfinite(value) else "-"


def engine_speed(runs: pd.DataFrame, record: Mapping[str, Any], out: Path) -> None:
    from tapcolumn.studies.run import engine_version

    table = stats.speed_table(runs)
    table.to_csv(out / "engine_speed.csv", index=False)
    cell = _first_cell(record)
    knobs = cell["knobs"]
    kept = cell["taps"] - cell["transient"]
    hosts = ", ".join(sorted(set(runs.host.astype(str))))
    load = runs.load_start.astype(float)
    versions = ", ".join(engine_version(e) for e in dict.fromkeys(runs.engine.astype(str)))
    lines = [
        "# Engine speed per tap",
        "",
        f"H = {knobs['H']}, N = {int(runs.N.iloc[0])} (disk mass {runs.disk_mass.iloc[0]:g}), "
        f"{kept} measured taps after {cell['transient']} warm-up tap(s) from a fresh pour, per "
        f"(preset, mu, Gamma). dt is the production one (set by Gamma = {cell['gamma_max']:g}); "
        f"{stats.SPEED_REFERENCE} (Box2D, the paper's method) steps at its own fixed dt.",
        "CPU s/tap: the engine's CPU time per tap as the runner records it (taps.parquet's "
        "cpu_seconds: the engine process's, Box2D's in the runner's own process); cpu/wall "
        "about 1 means the engine had a core to itself.",
        f"ratio to {stats.SPEED_REFERENCE}: the row's CPU s/tap over the {stats.SPEED_REFERENCE} "
        "row's at the same (mu, Gamma), both measured in this run (- without that row).",
        "",
        f"Run on {hosts} ({os.cpu_count()} cores here, load average at the start of the runs "
        f"{load.min():.2f}-{load.max():.2f}), {versions}; Python "
        f"{platform.python_version()}. The cores may be shared with other jobs, so timings may "
        "be inflated where cpu/wall < 1.",
        "",
        "| preset | mu | Gamma | dt | steps/tap | CPU s/tap (min-max) "
        f"| ratio to {stats.SPEED_REFERENCE} | steps/CPU s | settle time | phi | cpu/wall |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table.itertuples():
        lines.append(
            f"| {r.preset} | {r.mu:g} | {r.gamma:g} | {r.dt:.4g} | {r.steps_per_tap:,.0f} "
            f"| {r.cpu_s_per_tap:.3f} ({r.cpu_s_min:.3f}-{r.cpu_s_max:.3f}) "
            f"| {_num(r.ratio_to_box2d, '.3g')} "
            f"| {r.steps_per_cpu_s:,.0f} | {r.settle_time:.2f} | {r.phi:.4f} "
            f"| {_num(r.cpu_over_wall, '.2f')} |"
        )
    (out / "engine_speed.md").write_text("\n".join(lines) + "\n")


def soft_runs_path(candidates: tuple[Path, ...] = SOFT_RUNS) -> Path | None:
    """The first soft runs table that exists (relative paths: from the working directory)."""
    return next((p for p in candidates if Path(p).is_file()), None)


def _pm(mean: float, se: float, digits: int = 4) -> str:
    if not np.isfinite(mean):
        return "-"
    return f"{mean:.{digits}f} ± {se:.{digits}f}" if np.isfinite(se) else f"{mean:.{digits}f}"


def hard_table(table: pd.DataFrame) -> str:
    """Markdown table of Box2D (the paper's settings) against LIGGGHTS accurate, per cell."""
    lines = [
        "| setting | H | μ | Γ | pours | φ_rigid box2d | φ_rigid LIGGGHTS acc. | Δφ (z) "
        "| φ_inf | Δφ_inf (z) | stacked box2d | stacked LIGGGHTS | σ_V² box2d | σ_V² LIGGGHTS "
        "| CPU s/tap box2d / LIGGGHTS |",
        "|---|---:|---:|---:|---:|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table[table.setting == stats.HARD_PAPER].itertuples():
        lines.append(
            f"| {r.setting} | {r.H:g} | {r.mu:g} | {r.gamma:g} | {r.pours}/{r.soft_pours:.0f} "
            f"| {_pm(r.phi_rigid_mean, r.phi_rigid_se)} "
            f"| {_pm(r.soft_phi_rigid_mean, r.soft_phi_rigid_se)} "
            f"| {_pm(r.dphi_soft, r.dphi_soft_se)} ({r.dphi_soft_z:+.2f}) "
            f"| {_pm(r.phi_inf, r.phi_inf_se)} | {_pm(r.dphi_inf, r.dphi_inf_se)} "
            f"({r.dphi_inf_z:+.2f}) | {_pm(r.stacked_mean, r.stacked_se, 2)} "
            f"| {_pm(r.soft_stacked_mean, r.soft_stacked_se, 2)} "
            f"| {_pm(r.V_var, r.V_var_se)} | {_pm(r.soft_V_var, r.soft_V_var_se)} "
            f"| {r.cpu_per_tap:.3g} / {r.soft_cpu_per_tap:.3g} |"
        )
    return "\n".join(lines)


def ablation_table(ablations: pd.DataFrame) -> str:
    """Markdown table of each Box2D choice changed alone against the paper's."""
    lines = [
        "| setting | against | H | μ | Γ | pours (paired) | φ_rigid | Δφ (z) | Δ stacked (z) "
        "| Δσ_V² (z) | settle time (reference's) | failed pours | CPU s/tap |",
        "|---|---|---:|---:|---:|---:|---|---|---|---|---|---:|---:|",
    ]
    for r in ablations.itertuples():
        against = "Box2D, paper's" if r.reference == stats.HARD_PAPER else "LIGGGHTS accurate"
        lines.append(
            f"| {r.setting} | {against} | {r.H:g} | {r.mu:g} | {r.gamma:g} "
            f"| {r.pours} ({r.paired_pours}) "
            f"| {_pm(r.phi_rigid_mean, r.phi_rigid_se)} | {_pm(r.dphi, r.dphi_se)} "
            f"({r.dphi_z:+.2f}) | {_pm(r.dstacked, r.dstacked_se, 2)} ({r.dstacked_z:+.2f}) "
            f"| {_pm(r.dVvar, r.dVvar_se)} ({r.dVvar_z:+.2f}) "
            f"| {r.settle_time:.3g} ({r.settle_time_reference:.3g}) | {r.failed_pours} "
            f"| {r.cpu_per_tap:.3g} |"
        )
    return "\n".join(lines)


def hard_vs_soft(
    runs: pd.DataFrame,
    record: Mapping[str, Any],
    out: Path,
    soft: pd.DataFrame | None = None,
    soft_source: str = "",
) -> None:
    """Box2D (the paper's method) per cell against paired_pours' LIGGGHTS accurate and rigid
    limit on the same pours, and each Box2D ablation against the paper's choices."""
    if soft is not None:  # runs imported from the former script have no N (cache.from_legacy)
        soft = fill_legacy_scene(soft)
    table = stats.hard_vs_soft(runs, soft, record["base_preset"])
    table["soft_runs"] = soft_source
    ablations = stats.hard_ablations(runs, soft)
    table.to_csv(out / "hard_vs_soft.csv", index=False)
    ablations.to_csv(out / "hard_vs_soft_ablations.csv", index=False)
    cell = _first_cell(record)
    kept = cell["taps"] - cell["transient"]
    source = (
        f"the soft runs are {soft_source} (study {SOFT_STUDY}, setting {stats.SOFT_ACCURATE} "
        "for LIGGGHTS accurate, its stiffness sweep for phi_inf), restricted to the seeds "
        "Box2D ran"
        if soft is not None
        else f"no soft runs table found ({', '.join(map(str, SOFT_RUNS))}): soft columns empty"
    )
    lines = [
        "# Hard disks (Box2D, the paper's method) against soft contacts",
        "",
        f"A fresh pour, {cell['transient']} transient taps and {kept} kept per pour; phi of "
        "the rigid volume (soft overlaps removed); stacked gaps per column of the last tap; "
        "sigma_V^2 of V_rigid over the pours (jackknife s.e.); differences hard - soft over "
        f"the same pours (paired s.e.). {source}. Total "
        f"{runs.wall_seconds.sum():.0f} s of engine runs (wall).",
        "",
    ]
    lines += hard_table(table).split("\n")
    lines += [
        "",
        f"## Box2D choices, one at a time, against the paper's ({stats.HARD_PAPER})",
        "",
    ]
    lines += ablation_table(ablations).split("\n")
    (out / "hard_vs_soft.md").write_text("\n".join(lines) + "\n")


def _opt(value: float, fmt: str) -> str:
    return format(value, fmt) if np.isfinite(value) else "-"


def steady_table(table: pd.DataFrame) -> str:
    """Markdown table of the fig5_pours summary, one line per (setting, mu, Gamma)."""
    lines = [
        "| setting | engine | μ | Γ | pours (failed) | taps | states | densest share "
        "| λχ ± s.e. jackknife (Fisher) | G-test p: every tap / one per pour | paper λχ "
        "| CPU s/tap |",
        "|---|---|---:|---:|---:|---:|---:|---|---|---|---:|---:|",
    ]
    for r in table.itertuples():
        lam = (
            f"{r.lam_chi:.3f} ± {_opt(r.lam_chi_se, '.3f')} ({_opt(r.lam_chi_se_fisher, '.3f')})"
            if np.isfinite(r.lam_chi)
            else "-"
        )
        p = (
            f"{_opt(r.p, '.2g')} / {_opt(r.p_one_per_pour, '.2g')}"
            if np.isfinite(r.lam_chi)
            else "-"
        )
        lines.append(
            f"| {r.setting} | {r.engine} | {r.mu:g} | {r.gamma:g} | {r.pours} ({r.failed_pours}) "
            f"| {r.taps} | {_opt(r.states, '.0f')} | {_pm(r.densest_share, r.densest_share_se, 3)} "
            f"| {lam} | {p} | {_opt(r.paper_lam_chi, '.2f')} | {_opt(r.cpu_per_tap, '.3g')} |"
        )
    return "\n".join(lines)


def fig5_pours(runs: pd.DataFrame, record: Mapping[str, Any], out: Path) -> None:
    """Fig. 5 from independent pours: per (setting, mu, Gamma) the kept taps' V_rigid histogram
    on the model's lattice, the canonical lam_chi fit (jackknife s.e. over pours) with its
    G-test, and the share of taps in the densest state; the table, the histograms, the figure."""
    from analysis.figures.fig5_pours import fig5_pours as plot

    taps, _ = pour_canonical.kept_taps(runs)
    table = pour_canonical.steady_state_table(runs)
    hist = pour_canonical.steady_histograms(taps, table)
    table.to_csv(out / "fig5_pours.csv", index=False)
    hist.to_csv(out / "fig5_pours_histograms.csv", index=False)
    cell = _first_cell(record)
    kept = cell["taps"] - cell["transient"]
    skipped = int(table.pours_without_taps.sum())
    lines = [
        "# Fig. 5 from independent pours",
        "",
        f"A fresh pour, {cell['transient']} transient taps and {kept} kept per pour; the "
        "histogram of the kept taps' rigid volume V_rigid (bins a quarter of the lattice spacing, "
        "an allowed V_M at the centre of every fourth). λχ: maximum likelihood over every kept "
        "tap of the frictionless pours; its s.e. by jackknife over pours (the taps of one pour "
        "are correlated), the Fisher s.e. (every tap counted as independent) in brackets. G-test "
        "of the taps' states against the fitted canonical pmf on every tap (as the paper's, taps "
        "not independent) and on the last kept tap of each pour (independent, λχ refitted). "
        "Densest share: taps whose nearest lattice state is the all-zigzag column (M = 0), "
        "jackknife s.e.; states: distinct nearest lattice states. Total "
        f"{runs.wall_seconds.sum():.0f} s of engine runs (wall).",
        "",
    ]
    if skipped:
        lines += [
            f"{skipped} pours were recorded before the pour record kept each tap's volume "
            "(V_rigid_taps) and kept more than one tap: their taps are not recoverable and they "
            "are left out (column pours_without_taps).",
            "",
        ]
    lines += steady_table(table).split("\n")
    (out / "fig5_pours.md").write_text("\n".join(lines) + "\n")
    plot(hist, table, out / "fig5_pours")


# the paper's Fig. 5 measurement: H = 1.846, N = 24, frictionless
LAM_CHI_H = 1.846
# config/histograms.yaml's runs (`--config engine=... run=...`): the paper's own measurement
LAM_CHI_CHAINS = {
    "histograms_box2d": "Box2D, the paper's settings: one chain of 1000 steady taps",
    "histograms_liggghts": "LIGGGHTS `accurate`: one chain of 200 steady taps",
}
LAM_CHI_SOURCES = {
    ("box2d", stats.HARD_PAPER): "Box2D, the paper's settings: independent pours",
    ("liggghts", stats.SOFT_ACCURATE): "LIGGGHTS `accurate`: independent pours",
    ("liggghts", "E1.6e+09_dt0.05"): "LIGGGHTS E = 1.6e9 (stiffest): independent pours",
}


def lam_chi_sources(
    hard_runs: pd.DataFrame, soft_runs: pd.DataFrame, chain_fits: pd.DataFrame
) -> pd.DataFrame:
    """lam_chi at the paper's Fig. 5 scene from every source tapcolumn has: the 1000-tap steady
    chains of both methods (``chain_fits``, analysis.canonical_fits.fit_table of the runs of
    config/histograms.yaml named in LAM_CHI_CHAINS) and the canonical fits of independent
    pours' rigid volumes (hard_vs_soft's Box2D, paired_pours' LIGGGHTS settings of
    LAM_CHI_SOURCES). Columns: source, gamma, n, lam_chi,
    lam_chi_err, p (analysis.pour_canonical.lam_chi_table draws them beside the paper)."""
    runs = pd.concat([hard_runs, fill_legacy_scene(soft_runs)], ignore_index=True)
    runs = runs[np.isclose(runs.H, LAM_CHI_H)]
    fits = pour_canonical.pour_fits(runs, keys=("engine", "setting", "H", "N", "gamma"))
    pairs = zip(fits.engine, fits.setting, strict=True)
    fits["source"] = [LAM_CHI_SOURCES.get(pair) for pair in pairs]
    fits = fits.dropna(subset=["source"])
    fitted = chain_fits.lam_chi.notna() & chain_fits.run.isin(LAM_CHI_CHAINS)
    chains = chain_fits[np.isclose(chain_fits.H, LAM_CHI_H) & fitted]
    chains = chains.assign(source=chains.run.map(LAM_CHI_CHAINS))
    sources = [*LAM_CHI_CHAINS.values(), *LAM_CHI_SOURCES.values()]
    order = {s: i for i, s in enumerate(sources)}
    cols = ["source", "gamma", "n", "lam_chi", "lam_chi_err", "p"]
    table = pd.concat([chains[cols], fits[cols]], ignore_index=True)
    table["order"] = table.source.map(order)
    return table.sort_values(["gamma", "order"]).drop(columns="order").reset_index(drop=True)


CHAIN_METHODS = {
    "histograms_box2d": "Box2D (paper's)",
    "histograms_liggghts": "LIGGGHTS `accurate`",
}


def paper_number_tables(data: Path, presets_: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """docs/hard_vs_soft.md's tables of the paper's own numbers and of accuracy against cost,
    from the stored tables in ``data``: the steady chains, lambda chi from every source, every
    method against the rigid limit (soft settings named by the preset they are)."""
    chains = pd.read_csv(data / "histogram_chains.csv")
    runs = [pd.read_csv(data / f) for f in ("hard_vs_soft_runs.csv", "paired_pours_runs.csv")]
    pours = pd.read_csv(data / "paired_pours.csv")
    hard = [pd.read_csv(data / f) for f in ("hard_vs_soft.csv", "hard_vs_soft_ablations.csv")]
    labels = {k: f"`{v}`" for k, v in presets.setting_presets(pours, presets_).items()}
    labels[stats.HARD_PAPER] = "the paper's (25 iterations, dt = 0.0031)"
    return [
        steady_chain_markdown(chains, CHAIN_METHODS),
        pour_canonical.lam_chi_table(lam_chi_sources(*runs, chains)),
        method_cost_table(method_costs(pours, *hard), labels),
    ]


OWN_DT_SETTING = "E4e+08_dt0.05_own"  # study own_time_step: accurate, dt from the cell's Gamma


def own_time_step(
    runs: pd.DataFrame,
    record: Mapping[str, Any],
    out: Path,
    soft: pd.DataFrame | None = None,
    soft_source: str = "",
) -> None:
    """The accurate preset with dt from each cell's own Gamma (time_step: segment) against
    paired_pours on the same pours: its error against that study's rigid limit (paired
    bootstrap, as the presets' errors), the paired difference from accurate at the ceiling dt
    (SOFT_ACCURATE) and the CPU per tap of both."""
    columns = ["setting", "H", "mu", "N", "gamma", "pours", "phi_rigid_mean", "phi_rigid_sem"]
    columns += ["phi_inf", "error_rigid", "error_rigid_sem", "cpu_per_tap", "steps_per_tap"]
    columns += ["vs_ceiling", "vs_ceiling_se", "paired_pours"]
    soft = fill_legacy_scene(soft) if soft is not None else pd.DataFrame(columns=stats.MATCH)
    rows = []
    for (cell, n), own in runs.groupby(stats.MATCH):
        same = soft[(soft.cell == cell) & (soft.N == n)]
        if stats.SOFT_ACCURATE not in set(same.setting):
            continue  # no soft cell to compare with (e.g. another column size)
        both = pd.concat([own, same], ignore_index=True)
        summary = stats.pour_summary(both, record["base_preset"], outside_sweep={OWN_DT_SETTING})
        pair = summary[summary.setting.isin([stats.SOFT_ACCURATE, OWN_DT_SETTING])]
        ok = stats.succeeded(both)
        by = {s: g.set_index("seed").phi_rigid_mean for s, g in ok.groupby("setting")}
        d = stats.paired_difference(by[OWN_DT_SETTING], by[stats.SOFT_ACCURATE])
        steps = ok.groupby("setting").steps_per_tap.mean()  # every tap of a pour, as cpu_per_tap
        for r in pair.assign(N=n).to_dict("records"):
            own_row = r["setting"] == OWN_DT_SETTING
            r["steps_per_tap"] = float(steps.get(r["setting"], np.nan))
            r["vs_ceiling"], r["vs_ceiling_se"] = (d["mean"], d["se"]) if own_row else (0.0, 0.0)
            r["paired_pours"] = d["n"]
            rows.append({c: r.get(c) for c in columns})
    table = pd.DataFrame(rows, columns=columns).sort_values(["H", "mu", "gamma", "setting"])
    table.to_csv(out / "own_time_step.csv", index=False)
    lines = [
        "# The accurate preset with dt from each cell's own Gamma",
        "",
        f"Against paired_pours (soft runs: {soft_source or 'none found'}) on the same pours.",
        "",
        _md(table).rstrip(),
    ]
    (out / "own_time_step.md").write_text("\n".join(lines) + "\n")


# the reproduction's ramp: its samples per instance are 2 branches per cycle
REPRODUCTION_CONFIG = REPO / "config" / "reproduction.yaml"


def reproduction_spreads(runs: pd.DataFrame, record: Mapping[str, Any], out: Path) -> None:
    """The reproduction's first piece: the spread of phi_rigid over pours per (setting, H, mu,
    Gamma), and the ramp instances per scene it asks for (analysis.instance_sizing)."""
    cycles = int(read_yaml(REPRODUCTION_CONFIG)["protocol"]["cycles"])
    spreads = instance_sizing.pour_spreads(stats.pour_cells(runs))
    sizes = instance_sizing.scene_instances(spreads, instance_sizing.TARGET_SE, 2 * cycles)
    spreads.to_csv(out / "reproduction_spreads.csv", index=False)
    cell = _first_cell(record)
    lines = [
        "# The reproduction's first piece: spreads over pours",
        "",
        f"A fresh pour, {cell['transient']} transient taps, the next kept; phi_rigid's standard "
        "deviation over pours (sd) and the instances a ramp scene needs for its target s.e. "
        f"with {2 * cycles} samples per instance ({cycles} cycles x 2 branches, "
        f"{REPRODUCTION_CONFIG.name}); the largest sd over the Gamma values sets it. Total "
        f"{runs.wall_seconds.sum():.0f} s of engine runs (wall).",
        "",
        _md(spreads).rstrip(),
        "",
        _md(sizes).rstrip(),
    ]
    (out / "reproduction_spreads.md").write_text("\n".join(lines) + "\n")


SUMMARIES = {
    "accuracy_cost": accuracy_cost,
    "paired_pours": paired_pours,
    "cross_engine": cross_engine,
    "jitter_exploration": jitter_exploration,
    "cost_vs_n": cost_vs_n,
    "engine_speed": engine_speed,
    "hard_vs_soft": hard_vs_soft,
    "own_time_step": own_time_step,
    "fig5_pours": fig5_pours,
    "reproduction_spreads": reproduction_spreads,
}


def store(target: str, results: Path = Path(STUDIES_DIR), data: Path = DATA_DIR) -> list[Path]:
    """Copy a finished target's stored tables to data/studies/ (the same names as before)."""
    if target not in STORED:
        raise KeyError(f"study {target!r} stores no tables (stored: {', '.join(STORED)})")
    data.mkdir(parents=True, exist_ok=True)
    written = []
    for name, stored in STORED[target].items():
        source = results / target / name
        if not source.is_file():
            raise FileNotFoundError(f"{source}: missing; run `snakemake {target}` first")
        dest = data / (stored or name)
        shutil.copyfile(source, dest)
        written.append(dest)
    return written
