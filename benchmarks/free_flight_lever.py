"""The library driver's skip_free_flight lever, measured (issue 17, build 2/3).

H = 1.846, N = 24, both mu, preset `accurate` (time step for Gamma_max = 20, as every study
runs it), Gamma = 3, 10 and 20: per pour, one segment of `--taps` taps at constant Gamma from
a fresh pour, run by the library driver with every lever off (the `liggghts -in` taps to the
byte) and with skip_free_flight. Reported per (mu, Gamma), summed over pours: flight steps and
the share advanced analytically, steps integrated in the taps (the pour excluded; the settling
after a different flight differs, so this one is noisy), CPU per tap (the rows' cpu_seconds:
engine loop time scaled to the process's CPU, which leaves out the driver's Python work between
runs) and the process CPU saved per tap (TAPCOLUMN_CPU, the driver's Python included; the pour
is the same in both modes), both indicative on a loaded machine, and
how far the lever's taps are from the lever-off taps: largest |d phi_rigid|, the share of taps
with the same gap code, and the mean difference of phi_rigid paired by pour with its standard
error over pours.

    nice -n 10 .venv/bin/python benchmarks/free_flight_lever.py   # ~10 min of CPU

Writes results/benchmarks/free_flight_lever.md (and .csv, one row per pour and mode).
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from tapcolumn.engine_log import flight_steps
from tapcolumn.segment import run_segment
from tapcolumn.studies import run, spec

REPO = Path(__file__).resolve().parent.parent
OUT = REPO / "results" / "benchmarks"
MODES = {"off": (), "skip_free_flight": ("skip_free_flight",)}
_FLIGHT_RE = re.compile(r"^TAPCOLUMN_FLIGHT (\d+) stepped (\d+) skipped (\d+)", re.M)
_STEPS_RE = re.compile(r"^Loop time of \S+ on \d+ procs for (\d+) steps", re.M)
_CPU_RE = re.compile(r"^TAPCOLUMN_CPU (\S+)", re.M)


def one_run(params, gamma: float, taps: int, work: Path, levers: tuple[str, ...]) -> dict:
    physics = dataclasses.replace(params, engine_driver="library", driver_levers=levers)
    table = run_segment(physics, [gamma] * taps, work, engine_log="keep")
    log = (work / "log.liggghts").read_text()
    taps_log = log[log.index("TAPCOLUMN_START") :]  # the pour is the same in both modes
    flights = [tuple(map(int, m)) for m in _FLIGHT_RE.findall(log)]
    return {
        "steps_run": sum(int(n) for n in _STEPS_RE.findall(taps_log)),
        # with the lever the flight is several runs: its own record counts them
        "flight_steps": sum(f[0] for f in flights)
        if flights
        else sum(flight_steps(work / "log.liggghts")),
        "flight_skipped": sum(f[2] for f in flights),
        "cpu": float(_CPU_RE.search(log).group(1)),
        # the rows' own CPU (loop times scaled to the process's CPU): taps only, no pour
        "tap_cpu": float(table.cpu_seconds.sum()),
        "phi_rigid": table.phi_rigid.tolist(),
        "gap_code": table.gap_code.tolist(),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gammas", type=float, nargs="+", default=[3.0, 10.0, 20.0])
    ap.add_argument("--mus", type=float, nargs="+", default=[0.5, 1e-5])
    ap.add_argument("--taps", type=int, default=3)
    ap.add_argument("--pours", type=int, default=2)
    ap.add_argument("--preset", default="accurate")
    ap.add_argument("--name", default="free_flight_lever", help="output file name (no suffix)")
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for mu in args.mus:
            for gamma in args.gammas:
                knobs = {"preset": args.preset, "H": 1.846, "mu": mu, "gamma": gamma}
                cell = spec.single_cell(knobs, taps=args.taps)
                for seed in range(1, args.pours + 1):
                    params = run.deck_parameters(cell, seed=seed)
                    for mode, levers in MODES.items():
                        work = Path(tmp) / f"{mu}_{gamma}_{seed}_{mode}"
                        res = one_run(params, gamma, args.taps, work, levers)
                        rows.append({"mu": mu, "gamma": gamma, "pour": seed, "mode": mode, **res})
                        print(mu, gamma, seed, mode, {k: res[k] for k in list(res)[:4]}, flush=True)
    raw = pd.DataFrame(rows)
    OUT.mkdir(parents=True, exist_ok=True)
    raw.to_csv(OUT / f"{args.name}.csv", index=False)
    summary = []
    for (mu, gamma), cell in raw.groupby(["mu", "gamma"], sort=False):
        off = cell[cell["mode"] == "off"].set_index("pour")
        on = cell[cell["mode"] == "skip_free_flight"].set_index("pour")
        dphi = [
            abs(a - b)
            for p in off.index
            for a, b in zip(off.phi_rigid[p], on.phi_rigid[p], strict=True)
        ]
        same = [
            a == b for p in off.index for a, b in zip(off.gap_code[p], on.gap_code[p], strict=True)
        ]
        # paired by pour: the pours are independent, the taps of one chain are not
        paired = np.array([np.mean(on.phi_rigid[p]) - np.mean(off.phi_rigid[p]) for p in off.index])
        se = paired.std(ddof=1) / np.sqrt(len(paired)) if len(paired) > 1 else np.nan
        summary.append(
            {
                "mu": mu,
                "Gamma": gamma,
                "taps": len(dphi),
                "flight share of steps": off.flight_steps.sum() / off.steps_run.sum(),
                "flight steps skipped": on.flight_skipped.sum() / on.flight_steps.sum(),
                "flight steps saved /tap": on.flight_skipped.sum() / len(dphi),
                "steps run /tap, off": off.steps_run.sum() / len(dphi),
                "steps run /tap, lever": on.steps_run.sum() / len(dphi),
                "step saving": off.steps_run.sum() / on.steps_run.sum(),
                "tap CPU s/tap, off": off.tap_cpu.sum() / len(dphi),
                "tap CPU s/tap, lever": on.tap_cpu.sum() / len(dphi),
                "process CPU saved s/tap": (off.cpu.sum() - on.cpu.sum()) / len(dphi),
                "max |d phi_rigid|": max(dphi),
                "mean d phi_rigid (lever - off)": paired.mean(),
                "its s.e. (pours)": se,
                "same gap code": sum(same) / len(same),
            }
        )
    table = pd.DataFrame(summary)
    text = (
        f"# skip_free_flight lever: H = 1.846, N = 24, preset {args.preset}, {args.taps} taps x "
        f"{args.pours} pours per cell\n\n{table.to_markdown(index=False, floatfmt='.4g')}\n"
    )
    (OUT / f"{args.name}.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
