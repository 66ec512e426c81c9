"""Where a tap's time goes: flight, settling (and its checks), dumps, engine start-up.

H = 1.846, N = 24, mu = 0.5 and 1e-5, Gamma = 1, 5, 20, at the fast and accurate presets: one
segment of `--taps` taps from a fresh pour (seed 7), run through the studies' runner seam
(tapcolumn.studies.run). From the engine log: the flight run's loop time, the settle runs' loop
time and their count (one settle check per run), the pour; the rest of the engine process's CPU
time is start-up, deck parsing, dumps and between-run setup. A one-off measurement, kept as a
script: the phase split reads the engine log's run structure, which the runner's own log parser
(tapcolumn.engine_log.parse_log) does not report.

The project's decks send the settle checks' runs to the screen only (`log none` around the
settle loop), and the runner does not keep the screen, so the decks run here are rendered with
`full_log=True` (templates/common/tap.in.j2): the same physics (tests/test_engine_logs.py), every
run in the log. Writing those runs to the log adds to the start-up/dumps/setup column only.

    .venv/bin/python benchmarks/profile_tap.py     # ~5 min on one core
    .venv/bin/python benchmarks/profile_tap.py --presets fast --mus 0.5 --gammas 1 --taps 1 \
        --N 12 --out /tmp/profile_tap.md           # a few seconds: does it still work?

Writes results/benchmarks/profile_tap.md (or --out).
"""

from __future__ import annotations

import argparse
import re
import tempfile
from pathlib import Path
from unittest import mock

import pandas as pd

from tapcolumn import render, segment
from tapcolumn.deck import DeckFiles, DeckPhysics
from tapcolumn.engine_log import QUIET_MARK
from tapcolumn.studies import run, spec

REPO = Path(__file__).resolve().parent.parent
OUT = REPO / "results" / "benchmarks"
LOOP = re.compile(r"^Loop time of (\S+) on \d+ procs for (\d+) steps")


def write_full_log_deck(
    physics: DeckPhysics, path: Path, files: DeckFiles | None = None, engine: str = "liggghts"
) -> Path:
    """The runner's deck (tapcolumn.render.write_deck) with every settle check's run in the log."""
    values = render.template_values(physics, files)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render.render_template(render.TAP_DECK, engine, p=values, full_log=True))
    return path


def split_log(log: Path) -> dict[str, float]:
    """Loop seconds and steps of the pour, the flights and the settle runs of a segment log
    whose deck kept every run in the log (write_full_log_deck)."""
    out = {
        "pour_s": 0.0,
        "flight_s": 0.0,
        "flight_steps": 0,
        "settle_s": 0.0,
        "settle_runs": 0,
        "settle_steps": 0,
        "loop_s": 0.0,
        "engine_cpu_s": 0.0,
    }
    phase = "pour"
    for line in log.read_text().splitlines():
        if line.startswith(QUIET_MARK):
            # its settle runs are not in it: they would read as no settling at all
            raise SystemExit(f"{log}: the settle checks' runs went to the screen only")
        if line.startswith(("TAPCOLUMN_START", "TAPCOLUMN_TAP")):
            phase = "flight"
        elif line.startswith("TAPCOLUMN_CPU "):
            out["engine_cpu_s"] = float(line.split()[1])
        elif m := LOOP.match(line):
            sec, steps = float(m.group(1)), int(m.group(2))
            out["loop_s"] += sec
            if phase == "pour":
                out["pour_s"] += sec
            elif phase == "flight":
                out["flight_s"] += sec
                out["flight_steps"] += steps
                phase = "settle"
            else:
                out["settle_s"] += sec
                out["settle_runs"] += 1
                out["settle_steps"] += steps
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--taps", type=int, default=3)
    ap.add_argument("--presets", nargs="+", default=["fast", "accurate"])
    ap.add_argument("--mus", nargs="+", type=float, default=[0.5, 1e-5])
    ap.add_argument("--gammas", nargs="+", type=float, default=[1.0, 5.0, 20.0])
    ap.add_argument("--N", type=int, default=24, help="disks in the column")
    ap.add_argument("--out", type=Path, default=OUT / "profile_tap.md")
    args = ap.parse_args(argv)
    rows = []
    for preset in args.presets:
        for mu in args.mus:
            for gamma in args.gammas:
                knobs = {"preset": preset, "H": 1.846, "N": args.N, "mu": mu, "gamma": gamma}
                cell = spec.single_cell(knobs, taps=args.taps, base_config=REPO / "config.yaml")
                with (
                    tempfile.TemporaryDirectory() as tmp,
                    mock.patch.object(segment, "write_deck", write_full_log_deck),
                ):
                    result = run.run_pour(cell, 7, Path(tmp), keep=Path(tmp) / "pour")
                    if result.failure:
                        raise SystemExit(result.failure)
                    parts = split_log(Path(tmp) / "pour" / "log.liggghts")
                n = args.taps
                other = max(parts["engine_cpu_s"] - parts["loop_s"], 0.0)
                rows.append(
                    {
                        "preset": preset,
                        "N": args.N,
                        "mu": mu,
                        "gamma": gamma,
                        "flight_s_per_tap": parts["flight_s"] / n,
                        "settle_s_per_tap": parts["settle_s"] / n,
                        "settle_checks_per_tap": parts["settle_runs"] / n,
                        "flight_share": parts["flight_s"] / (parts["flight_s"] + parts["settle_s"]),
                        "pour_s": parts["pour_s"],
                        "startup_dumps_setup_s": other,
                        "us_per_step": 1e6
                        * (parts["flight_s"] + parts["settle_s"])
                        / (parts["flight_steps"] + parts["settle_steps"]),
                    }
                )
                print(rows[-1], flush=True)
    md = pd.DataFrame(rows).to_markdown(index=False, floatfmt=".3g")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(md + "\n")
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
