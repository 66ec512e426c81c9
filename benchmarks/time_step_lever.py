"""The `time_step: segment` lever, measured (issue 17, faster taps: lever 1).

Today every deck segment steps at the dt chosen for the config's largest Gamma (20 on the ramp);
with `time_step: segment` a segment's dt is chosen for the largest Gamma it applies. Two tables,
H = 1.846, N = 24 (disk mass 1), mu = 0.5, preset `accurate`:

- `dt` (pure Python, no engine): per Gamma the deck physics of a segment of taps at that Gamma in
  each mode: dt, the impact speed and Hertz collision time it is chosen for, the engine's
  restitution input, the settle and sleep check counts.
- `engine`: per Gamma in --engine-gammas and mode, --pours workflow segments of --taps taps,
  each from a fresh pour (tapcolumn.chain.segment of a steady chain, as `tapcolumn segment` runs
  it; the same pours in both modes): steps per tap, the first flight's steps (the engine's own
  round(2 Gamma / dt): the dt the engine really used), engine CPU per tap (the rows'
  cpu_seconds; indicative on a loaded machine), settle time and phi_rigid.

    PYTHONPATH=$PWD nice -n 10 .venv/bin/python benchmarks/time_step_lever.py   # ~1 min

Writes data/benchmarks/time_step_lever.csv (one row per table, Gamma and mode).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import pandas as pd

from tapcolumn import config as cfg
from tapcolumn.chain import segment
from tapcolumn.engine_log import flight_steps
from tapcolumn.segment import run_segment

REPO = Path(__file__).resolve().parent.parent
OUT = REPO / "data" / "benchmarks" / "time_step_lever.csv"
MODES = ("ceiling", "segment")


def study_config(mode: str, gammas: list[float], taps: int, pours: int = 1) -> dict:
    """A config of one scene with a steady chain per Gamma of `taps` taps in one segment; the
    ramp's gamma_max (20) stays the Gamma ceiling."""
    raw = cfg.read_yaml(REPO / "config.yaml")
    raw.update(
        run="time_step_lever",
        preset="accurate",
        time_step=mode,
        scenes=[{"H": 1.846, "N": 24, "mu": 0.5}],
        steady={"widths": [1.846], "gammas": gammas, "taps": taps, "transient": 0},
    )
    raw["material"] = {**raw["material"], "total_mass": 24.0}
    raw["protocol"] = {**raw["protocol"], "taps_per_job": taps, "instances": pours}
    return raw


def write_config(raw: dict, directory: Path) -> Path:
    path = directory / f"{raw['time_step']}.yaml"
    path.write_text(cfg.dump(raw))
    return path


def dt_rows(gammas: list[float], work: Path) -> list[dict]:
    rows = []
    for mode in MODES:
        path = write_config(study_config(mode, gammas, 1), work)
        scene = cfg.load(path)["scenes"][0]["name"]
        for gamma in gammas:
            p = segment(path, scene, f"steady-G{gamma:g}", 0, 0).physics
            rows.append(
                {
                    "table": "dt",
                    "mode": mode,
                    "gamma": gamma,
                    "dt": p.dt,
                    "impact_speed": p.impact_speed,
                    "collision_time": p.collision_time,
                    "restitution_input": p.restitution_input,
                    "settle_max_checks": p.settle_max_checks,
                    "sleep_after_checks": p.sleep_after_checks,
                    "sleep_calm_checks": p.sleep_calm_checks,
                }
            )
    return rows


def engine_rows(gammas: list[float], taps: int, pours: int, work: Path) -> list[dict]:
    rows = []
    for mode in MODES:
        path = write_config(study_config(mode, gammas, taps, pours), work)
        scene = cfg.load(path)["scenes"][0]["name"]
        for gamma in gammas:
            for pour in range(pours):  # chain instance: the same pours in both modes
                rows.append(engine_row(path, scene, mode, gamma, pour, work))
                print(rows[-1], flush=True)
    return rows


def engine_row(path: Path, scene: str, mode: str, gamma: float, pour: int, work: Path) -> dict:
    """One steady segment from a fresh pour, as the workflow's `tapcolumn segment` runs it."""
    seg = segment(path, scene, f"steady-G{gamma:g}", pour, 0)
    out = work / f"{mode}-G{gamma:g}-{pour}"
    table = run_segment(seg.physics, seg.schedule.gamma_applied.tolist(), out, engine_log="keep")
    p = seg.physics
    return {
        "table": "engine",
        "mode": mode,
        "gamma": gamma,
        "pour": pour,
        "dt": p.dt,
        "taps": len(table),
        "steps_per_tap": float(table.steps.mean()),
        # the first tap's flight as the engine counted it, against the deck's dt
        "flight_steps": flight_steps(out / "log.liggghts")[0],
        "flight_steps_expected": round(2.0 * gamma / p.gravity / p.dt),
        "cpu_per_tap": float(table.cpu_seconds.mean()),
        "settle_time": float(table.settle_time.mean()),
        "phi_rigid_last": float(table.phi_rigid.iloc[-1]),
    }


def savings(table: pd.DataFrame) -> pd.DataFrame:
    """Per Gamma: segment / ceiling of dt, steps per tap and CPU per tap."""
    cols = ["dt", "steps_per_tap", "cpu_per_tap"]
    runs = table[table.table == "engine"].groupby(["gamma", "mode"])[cols].mean()
    out = []
    for gamma in sorted(set(runs.index.get_level_values(0))):
        ceil, seg = runs.loc[(gamma, "ceiling")], runs.loc[(gamma, "segment")]
        out.append(
            {
                "gamma": gamma,
                "dt_ratio": seg["dt"] / ceil["dt"],
                "steps_ratio": seg["steps_per_tap"] / ceil["steps_per_tap"],
                "cpu_ratio": seg["cpu_per_tap"] / ceil["cpu_per_tap"],
            }
        )
    return pd.DataFrame(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gammas", type=float, nargs="+", default=[1.0, 3.0, 5.0, 10.0, 20.0])
    ap.add_argument("--engine-gammas", type=float, nargs="*", default=[1.0, 5.0])
    ap.add_argument("--taps", type=int, default=3)
    ap.add_argument("--pours", type=int, default=1, help="fresh pours per Gamma and mode")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        rows = dt_rows(args.gammas, Path(tmp))
        if args.engine_gammas:
            rows += engine_rows(args.engine_gammas, args.taps, args.pours, Path(tmp))
    table = pd.DataFrame(rows)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out, index=False)
    dts = table[table.table == "dt"].pivot(index="gamma", columns="mode", values="dt")
    print(dts.assign(ratio=dts.segment / dts.ceiling).to_string())
    if args.engine_gammas:
        print(table[table.table == "engine"].drop(columns="table").dropna(axis=1).to_string())
        print(savings(table).to_string(index=False))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
