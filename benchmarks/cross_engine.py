"""Cross-engine check: LIGGGHTS and LAMMPS tapping the same scene under the same preset.

For each scene (H = 1.846 and 1.28, mu = 0.5 and 1e-5, N disks of unit mass) and each Gamma,
both engines pour the same columns (same seeds, same pour positions, same deck parameters: the
decks render from one DeckParameters) and tap them at that Gamma; the first `--transient` taps
of every pour are discarded. Per (scene, Gamma, engine): mean phi and
sigma_V^2 = var(V) (ddof = 1) of the kept taps, each with its standard error; per
(scene, Gamma): the difference LAMMPS - LIGGGHTS in units of its standard error.

Each (scene, Gamma, engine) is `--pours` independent pours (seeds 1, 1001, ..., the same for
both engines), each tapped `--transient` + `--taps` times. Standard errors are jackknife errors
over pours (leave one pour out): successive taps of one pour are correlated, and at small Gamma
a pour hardly leaves its first packing, so the spread between pours is the honest error.

A frictional column can stall the settle loop: a disk free under a jammed arch rolls along the
base without loss and never gets "at rest" (no rolling resistance in the model), so the engine
stops with `not settled`. Such a chain keeps the taps it finished and goes on from a new pour
(next seed); `stalls` counts these restarts. It treats both engines alike.

Where the engines differ (first run: H = 1.28, mu = 0.5, Gamma = 10, LAMMPS denser by ~0.003,
about 10 SE), the cause is the disk-wall tangential force: with frictionless walls (disk-disk
friction kept) the engines agree, which the ablation at the end of the run shows each time.
LIGGGHTS adds the tangential damping -gamma_t v_t without capping it at mu F_n when a contact's
spring is below the Coulomb limit, and each `run` command starts with a force evaluation that
does not update the contact history; so at the launch and at the landing of every tap, disks
sliding along a side wall get a spurious kick dt/2 gamma_t v_t / m (tests/test_lammps.py
measures it on one sliding disk). LAMMPS caps spring plus damping at mu F_n.

    .venv/bin/python benchmarks/cross_engine.py            # ~10 min on one core
    .venv/bin/python benchmarks/cross_engine.py --quick    # a 1-minute smoke of the script

Writes results/benchmarks/cross_engine.{csv,md,png}, cross_engine_chains.csv (one row per
engine) and cross_engine_ablation.csv (--quick: cross_engine_quick.*), and a copy of the table to
benchmarks/cross_engine.md (committed).
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import math
import re
import shutil
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from tapcolumn import config as cfg  # noqa: E402
from tapcolumn import engine, render, scene  # noqa: E402
from tapcolumn.errors import EngineError  # noqa: E402

OUT = REPO / "results" / "benchmarks"
STORED = REPO / "benchmarks" / "cross_engine.md"
ENGINES = ("liggghts", "lammps")
SCENES = [(1.846, 0.5), (1.846, 1e-5), (1.28, 0.5), (1.28, 1e-5)]
GAMMAS = (2.0, 5.0, 10.0)
N_DISKS = 12
STALL = "not settled"


def scene_params(
    h: float, mu: float, n: int, preset: str, gamma_max: float, seed: int = 1
) -> scene.DeckParameters:
    """Deck parameters of an (H, mu) scene of n disks of mass 1 (total mass n)."""
    study = copy.deepcopy(cfg.load(REPO / "config.yaml"))
    study["material"]["total_mass"] = float(n)
    sc = cfg.derive_scene({"H": h, "mu": mu, "N": n}, study)
    return scene.deck_parameters(sc, study, seed=seed, preset_name=preset, gamma_max=gamma_max)


def chain_taps(
    params: scene.DeckParameters,
    gamma: float,
    pours: int,
    taps: int,
    transient: int,
    engine_name: str,
    work: Path,
) -> tuple[pd.DataFrame, int]:
    """`pours` independent pours (seeds 1, 1001, ...) of `transient` + `taps` taps at gamma.

    Returns the kept taps (column `pour`) and the number of stalled pours; a stalled pour keeps
    the taps it finished and one more pour replaces it (at most `pours` replacements).
    """
    kept: list[pd.DataFrame] = []
    stalls = 0
    for k in range(2 * pours):
        if len(kept) - stalls >= pours:
            break
        seed = 1 + 1000 * k
        p = replace(params, pour_positions=scene.pour_positions(params.H, params.N, seed))
        out = work / f"{engine_name}-pour{k}"
        try:
            table = engine.run_segment(p, [gamma] * (transient + taps), out, engine=engine_name)
        except EngineError as exc:
            if STALL not in str(exc):
                raise
            stalls += 1
            table = salvage(p, out / "failed")
        kept.append(table.iloc[transient:].assign(pour=k, seed=seed))
        shutil.rmtree(out, ignore_errors=True)
    if len(kept) - stalls < pours:
        raise EngineError(f"{params.name}, Gamma {gamma}, {engine_name}: {stalls} stalled pours")
    return pd.concat(kept, ignore_index=True), stalls


def salvage(params: scene.DeckParameters, failed: Path) -> pd.DataFrame:
    """The taps a stalled engine run finished before the stall (from its failed/ directory)."""
    try:
        return engine.parse_run_dir(params, failed)
    except Exception:  # noqa: BLE001 - nothing finished, or the dump ends mid-frame
        return pd.DataFrame()


def jackknife_se(table: pd.DataFrame, stat) -> float:  # noqa: ANN001
    """Standard error of stat(table) by leaving out one pour at a time."""
    groups = sorted(table.pour.unique())
    k = len(groups)
    if k < 2:
        return math.nan
    loo = np.array([stat(table[table.pour != g]) for g in groups])
    return float(math.sqrt((k - 1) / k * ((loo - loo.mean()) ** 2).sum()))


def mean_phi(t: pd.DataFrame) -> float:
    return float(t.phi.mean())


def var_v(t: pd.DataFrame) -> float:
    return float(np.var(t.V.to_numpy(), ddof=1))


def summarise(table: pd.DataFrame) -> dict[str, float]:
    """Mean phi and sigma_V^2 over all kept taps, with jackknife (over pours) standard errors."""
    return {
        "n": len(table),
        "pours": int(table.pour.nunique()),
        "phi_mean": mean_phi(table),
        "phi_se": jackknife_se(table, mean_phi),
        "V_var": var_v(table),
        "V_var_se": jackknife_se(table, var_v),
        "n_distinct": int(table.V_rigid.round(3).nunique()),
    }


def compare(rows: pd.DataFrame) -> pd.DataFrame:
    """One row per (scene, Gamma): both engines side by side and their difference in SEs."""
    keys = ["H", "mu", "N", "gamma"]
    lig = rows[rows.engine == "liggghts"].set_index(keys)
    lmp = rows[rows.engine == "lammps"].set_index(keys)
    out = pd.DataFrame(index=lig.index)
    for col in ("phi_mean", "phi_se", "V_var", "V_var_se", "stalls", "cpu_per_tap"):
        out[f"{col}_liggghts"] = lig[col]
        out[f"{col}_lammps"] = lmp[col]
    out["dphi"] = lmp.phi_mean - lig.phi_mean
    out["dphi_se"] = np.hypot(lmp.phi_se, lig.phi_se)
    out["dphi_z"] = out.dphi / out.dphi_se
    out["dVvar"] = lmp.V_var - lig.V_var
    out["dVvar_z"] = out.dVvar / np.hypot(lmp.V_var_se, lig.V_var_se)
    return out.reset_index()


def plot(rows: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5), sharex=True)
    scenes = sorted({(h, mu) for h, mu in zip(rows.H, rows.mu, strict=True)}, reverse=True)
    markers = {"liggghts": "o", "lammps": "s"}
    offsets = {"liggghts": -0.08, "lammps": 0.08}
    for i, (h, mu) in enumerate(scenes):
        for eng in ENGINES:
            sel = rows[(rows.H == h) & (rows.mu == mu) & (rows.engine == eng)].sort_values("gamma")
            label = f"H={h:g}, mu={mu:g}, {eng}"
            kw = dict(
                color=f"C{i}",
                marker=markers[eng],
                capsize=2,
                lw=1,
                mfc="none" if eng == "lammps" else f"C{i}",
                label=label,
            )
            x = sel.gamma + offsets[eng] * sel.gamma / 5
            axes[0, 0 if h > 1.5 else 1].errorbar(x, sel.phi_mean, sel.phi_se, **kw)
            axes[1, 0 if h > 1.5 else 1].errorbar(x, sel.V_var, sel.V_var_se, **kw)
    for j, h in enumerate((1.846, 1.28)):
        axes[0, j].set_title(f"H = {h}")
        axes[0, j].set_ylabel(r"$\langle\phi\rangle$")
        axes[1, j].set_ylabel(r"$\sigma_V^2$")
        axes[1, j].set_xlabel(r"$\Gamma$")
        axes[1, j].set_xscale("log")
        axes[1, j].set_xticks(sorted(set(rows.gamma)), [f"{g:g}" for g in sorted(set(rows.gamma))])
        axes[1, j].minorticks_off()
        if axes[0, j].get_legend_handles_labels()[0]:
            axes[0, j].legend(fontsize=6)
    fig.suptitle("LIGGGHTS (filled) vs LAMMPS (open), same scene and preset; error bars 1 SE")
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)


ABLATION = (1.28, 0.5, 10.0)  # the cell where the engines differ most (see the module doc)


def without_wall_friction(engine_name: str, text: str) -> str:
    """A rendered tap deck with frictionless side walls and base (disk-disk friction kept)."""
    if engine_name == "liggghts":
        out = re.sub(r"(wall/gran model hertz) tangential history", r"\1 tangential off", text)
    else:
        out = re.sub(
            r"(wall/gran granular .*) tangential mindlin \S+ \S+ \S+",
            r"\1 tangential linear_nohistory 0.0 0.0",
            text,
        )
    if out.count("wall/gran") != 3 or out == text:
        raise RuntimeError(f"{engine_name}: wall contact lines not found in the deck")
    return out


@contextlib.contextmanager
def deck_edit(edit):  # noqa: ANN001
    """Run segments with `edit(engine, text)` applied to every rendered tap deck (ablations)."""
    original = engine.write_deck

    def write(params, path, engine_name="liggghts"):  # noqa: ANN001, ANN202
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(edit(engine_name, render.render_deck(params, engine_name)))
        return path

    engine.write_deck = write
    try:
        yield
    finally:
        engine.write_deck = original


def markdown(table: pd.DataFrame, meta: str) -> str:
    show = table[
        [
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
    ]
    return meta + "\n\n" + show.to_markdown(index=False, floatfmt=".4g") + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--pours", type=int, default=5, help="independent pours per chain")
    ap.add_argument("--taps", type=int, default=8, help="kept taps per pour")
    ap.add_argument("--transient", type=int, default=3, help="taps discarded after each pour")
    ap.add_argument("--preset", default="fast")
    ap.add_argument("--n", type=int, default=N_DISKS)
    args = ap.parse_args(argv)
    scenes, gammas, pours, taps = SCENES, GAMMAS, args.pours, args.taps
    if args.quick:
        scenes, gammas, pours, taps = SCENES[:2], (5.0,), 2, 3
    rows = []
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="cross-engine-") as tmp:
        for h, mu in scenes:
            params = scene_params(h, mu, args.n, args.preset, gamma_max=max(gammas))
            for gamma in gammas:
                for eng in ENGINES:
                    t0 = time.perf_counter()
                    table, stalls = chain_taps(
                        params, gamma, pours, taps, args.transient, eng, Path(tmp)
                    )
                    stats = summarise(table)
                    rows.append(
                        {
                            "H": h,
                            "mu": mu,
                            "N": args.n,
                            "gamma": gamma,
                            "engine": eng,
                            "preset": args.preset,
                            "dt": params.dt,
                            "restitution_input": params.restitution_input,
                            **stats,
                            "stalls": stalls,
                            "cpu_per_tap": float(table.cpu_seconds.mean()),
                            "wall_seconds": time.perf_counter() - t0,
                        }
                    )
                    print(
                        f"H={h} mu={mu} G={gamma} {eng}: phi {stats['phi_mean']:.4f} +- "
                        f"{stats['phi_se']:.4f}, var V {stats['V_var']:.4g}, stalls {stalls}, "
                        f"{rows[-1]['wall_seconds']:.1f} s",
                        flush=True,
                    )
        ablation = []
        if not args.quick:
            h, mu, gamma = ABLATION
            params = scene_params(h, mu, args.n, args.preset, gamma_max=max(gammas))
            with deck_edit(without_wall_friction):
                for eng in ENGINES:
                    table, stalls = chain_taps(
                        params, gamma, pours, taps, args.transient, eng, Path(tmp)
                    )
                    ablation.append({"engine": eng, **summarise(table), "stalls": stalls})
                    print(
                        f"ablation H={h} mu={mu} G={gamma} {eng}, walls frictionless: phi "
                        f"{ablation[-1]['phi_mean']:.4f} +- {ablation[-1]['phi_se']:.4f}",
                        flush=True,
                    )
    raw = pd.DataFrame(rows)
    table = compare(raw)
    OUT.mkdir(parents=True, exist_ok=True)
    stem = "cross_engine_quick" if args.quick else "cross_engine"
    raw.to_csv(OUT / f"{stem}_chains.csv", index=False)
    table.to_csv(OUT / f"{stem}.csv", index=False)
    meta = (
        f"# Cross-engine check\n\npreset {args.preset}, N = {args.n} (disk mass 1), "
        f"{pours} pours x {taps} kept taps after {args.transient} transient taps per pour, "
        f"dt = {raw.dt.iloc[0]:.4g} (set by Gamma_max = {max(gammas):g}); "
        f"total {time.perf_counter() - start:.0f} s wall. dphi = LAMMPS - LIGGGHTS, "
        "dphi_z = dphi / SE; dVvar_z likewise for sigma_V^2."
    )
    md = markdown(table, meta)
    if ablation:
        lig, lmp = ablation
        z = (lmp["phi_mean"] - lig["phi_mean"]) / math.hypot(lmp["phi_se"], lig["phi_se"])
        h, mu, gamma = ABLATION
        md += (
            f"\nAblation, H = {h}, mu = {mu}, Gamma = {gamma:g} with frictionless walls and "
            f"base (disk-disk friction kept): LIGGGHTS {lig['phi_mean']:.4f} +- "
            f"{lig['phi_se']:.4f}, LAMMPS {lmp['phi_mean']:.4f} +- {lmp['phi_se']:.4f} "
            f"(dphi_z = {z:.2f}).\n"
        )
        pd.DataFrame(ablation).to_csv(OUT / f"{stem}_ablation.csv", index=False)
    (OUT / f"{stem}.md").write_text(md)
    if not args.quick:
        STORED.write_text(md)  # committed copy: the engines' agreement as last measured
    plot(raw, OUT / f"{stem}.png")
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
