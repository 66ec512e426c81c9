"""Engine speed: CPU seconds and steps per tap for each accuracy preset (`make bench`).

For H = 1.846, N = 24 (disk mass 1), mu = 0.5 and 1e-5 and each preset (fast, standard,
accurate), one column is poured (one tap at Gamma = 1 to get a restart); then for each
Gamma = 1, 5, 20 a segment from that restart runs one warm-up tap and `--taps` measured taps.
The time step is the production one: set by the config's largest Gamma (20), as in the workflow.

Per (preset, mu, Gamma): steps per tap (flight + settle); CPU seconds per tap (the engine
process's user + system time from getrusage, shared out over the taps in proportion to LIGGGHTS'
"Loop time" per tap); the loop time itself (wall clock, taps.parquet's cpu_seconds); steps per
CPU second; settle time; and the process's CPU / wall ratio: near 1 means the engine had a core
to itself, well below 1 means another job competed (the CPU seconds stay meaningful, the loop
time is inflated).

    .venv/bin/python benchmarks/engine_speed.py               # ~10 min on one core
    .venv/bin/python benchmarks/engine_speed.py --taps 1 --presets fast   # a quick look

Writes results/benchmarks/engine_speed.csv and engine_speed.md and prints the table.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from tapcolumn import config as cfg  # noqa: E402
from tapcolumn import engine, scene  # noqa: E402

OUT = REPO / "results" / "benchmarks"
H, N = 1.846, 24
MUS = (0.5, 1e-5)
GAMMAS = (1.0, 5.0, 20.0)
PRESETS = ("fast", "standard", "accurate")
POUR_GAMMA = 1.0


def child_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def measure(
    params: scene.DeckParameters, gamma: float, taps: int, restart: Path, work: Path
) -> dict[str, float]:
    """One warm-up tap and `taps` measured taps at gamma from `restart`."""
    cpu0, wall0 = child_cpu(), time.perf_counter()
    table = engine.run_segment(params, [gamma] * (1 + taps), work, restart_in=restart)
    cpu, wall = child_cpu() - cpu0, time.perf_counter() - wall0
    rows = table.iloc[1:]
    # the process's CPU time, shared out in proportion to the engine's loop time per tap
    cpu_per_loop_second = cpu / table.cpu_seconds.sum()
    cpu_s = rows.cpu_seconds * cpu_per_loop_second
    return {
        "taps": len(rows),
        "steps_per_tap": float(rows.steps.mean()),
        "cpu_s_per_tap": float(cpu_s.mean()),
        "cpu_s_min": float(cpu_s.min()),
        "cpu_s_max": float(cpu_s.max()),
        "engine_s_per_tap": float(rows.cpu_seconds.mean()),
        "steps_per_cpu_s": float(rows.steps.sum() / cpu_s.sum()),
        "settle_time": float(rows.settle_time.mean()),
        "phi": float(rows.phi.mean()),
        "cpu_over_wall": cpu / wall,
    }


def run(config: dict, presets: list[str], gammas: list[float], mus: list[float], taps: int):
    records = []
    with tempfile.TemporaryDirectory(prefix="engine-speed-") as tmp:
        for preset in presets:
            for mu in mus:
                sc = cfg.derive_scene({"H": H, "mu": mu, "N": N}, config)
                params = scene.deck_parameters(sc, config, seed=1, preset_name=preset)
                pour = Path(tmp) / f"{preset}-{mu:g}" / "pour"
                engine.run_segment(params, [POUR_GAMMA], pour)
                for gamma in gammas:
                    work = pour.parent / f"G{gamma:g}"
                    stats = measure(params, gamma, taps, pour / "final.restart", work)
                    rec = {"preset": preset, "mu": mu, "gamma": gamma, "dt": params.dt, **stats}
                    records.append(rec)
                    print(
                        f"{preset:9s} mu={mu:<6g} Gamma={gamma:<4g} {stats['steps_per_tap']:>10.0f}"
                        f" steps/tap {stats['cpu_s_per_tap']:7.3f} CPU s/tap"
                        f" (cpu/wall {stats['cpu_over_wall']:.2f})",
                        file=sys.stderr,
                        flush=True,
                    )
    return pd.DataFrame(records)


def liggghts_version() -> str:
    try:
        out = subprocess.run(
            [engine.find_engine(), "-h"], capture_output=True, text=True, timeout=30
        ).stdout
    except Exception:  # noqa: BLE001 - version is informative only
        return "unknown"
    return next((line.strip() for line in out.splitlines() if "Version" in line), "unknown")


def markdown(table: pd.DataFrame, taps: int, started: str, load: tuple[float, ...]) -> str:
    lines = [
        "# Engine speed per tap",
        "",
        f"H = {H}, N = {N} (disk mass 1), {taps} measured taps after one warm-up tap from a "
        f"poured restart, per (preset, mu, Gamma). dt is the production one (set by Gamma = 20).",
        "CPU s/tap: the engine process's user + system time shared out over the taps by LIGGGHTS' "
        "loop time per tap; loop s/tap: that loop time (wall clock, taps.parquet's cpu_seconds); "
        "cpu/wall about 1 means the engine had a core to itself.",
        "",
        f"Run {started} on {platform.node()} ({os.cpu_count()} cores, load average at start "
        f"{', '.join(f'{x:.2f}' for x in load)}), {liggghts_version()}. The cores are shared "
        "with other developers' jobs, so timings may be inflated where cpu/wall < 1.",
        "",
        "| preset | mu | Gamma | dt | steps/tap | CPU s/tap (min-max) | loop s/tap | steps/CPU s "
        "| settle time | phi | cpu/wall |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table.itertuples():
        lines.append(
            f"| {r.preset} | {r.mu:g} | {r.gamma:g} | {r.dt:.4g} | {r.steps_per_tap:,.0f} "
            f"| {r.cpu_s_per_tap:.3f} ({r.cpu_s_min:.3f}-{r.cpu_s_max:.3f}) "
            f"| {r.engine_s_per_tap:.3f} | {r.steps_per_cpu_s:,.0f} | {r.settle_time:.2f} "
            f"| {r.phi:.4f} | {r.cpu_over_wall:.2f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=REPO / "config.yaml")
    ap.add_argument("--taps", type=int, default=4, help="measured taps per (preset, mu, Gamma)")
    ap.add_argument("--presets", nargs="+", default=list(PRESETS))
    ap.add_argument("--gammas", nargs="+", type=float, default=list(GAMMAS))
    ap.add_argument("--mus", nargs="+", type=float, default=list(MUS))
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    config = cfg.load(args.config)
    started = time.strftime("%Y-%m-%d %H:%M")
    load = os.getloadavg()
    table = run(config, args.presets, args.gammas, args.mus, args.taps)
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "engine_speed.csv", index=False)
    text = markdown(table, args.taps, started, load)
    (args.out / "engine_speed.md").write_text(text)
    print(text)
    print(f"wrote {args.out / 'engine_speed.csv'} and {args.out / 'engine_speed.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
