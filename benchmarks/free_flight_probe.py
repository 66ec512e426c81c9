"""Event-driven flight, measured: contact-free stretches of the flight in one exact step.

Issue 6 lever "simulate only what happens". The tap deck of H = 1.846, N = 24, frictionless,
`accurate`, is run as rendered and as a probe variant in which the flight is run in probes:
after each, the deck writes the disks' state, asks benchmarks/free_flight_helper.py (LIGGGHTS
`shell`, one process per probe) for the time to the next contact, and advances a contact-free
stretch in a single step of that length (exact for force-free motion); a probe that finds
contacts doubles the next one. Reported per variant: engine CPU seconds of the whole process
(its helpers included), steps, probes, the per-tap phi_rigid, and after a one-tap flight the
largest distance between the disks of the two variants.

    .venv/bin/python benchmarks/free_flight_probe.py      # ~1 min on one core

Writes results/benchmarks/free_flight_probe.md.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from tapcolumn import engines, observables
from tapcolumn.deck import DeckFiles, DeckPhysics
from tapcolumn.render import render_deck
from tapcolumn.studies import run, spec

REPO = Path(__file__).resolve().parent.parent

OUT = REPO / "results" / "benchmarks"
HELPER = Path(__file__).with_name("free_flight_helper.py")
FLIGHT = "run             ${flight_steps} post no\n"
PROBE_STEPS = 2000


def probe_flight(params: DeckPhysics) -> str:
    """The deck lines that replace the flight run."""
    return f"""variable        left equal ${{flight_steps}}
variable        probe equal {PROBE_STEPS}
label           flight_loop
if "${{left}} <= ${{probe}}" then "jump SELF flight_last"
run             ${{probe}} post no
variable        left equal ${{left}}-${{probe}}
write_dump      all custom free_flight.dump id x y vx vy radius modify sort id format "%d %.17g %.17g %.17g %.17g %.17g"
shell           {sys.executable} -S {HELPER} free_flight.dump free_flight.in --H {params.H} --dt {params.dt} --max-steps ${{left}}
include         free_flight.in
print           "TAPCOLUMN_PROBE ${{skip}}"
if "${{skip}} > 0" then "timestep $(v_skip*{params.dt})" "run 1 post no" "timestep {params.dt}" "variable left equal ${{left}}-${{skip}}" "variable probe equal {PROBE_STEPS}" else "variable probe equal ${{probe}}*2"
jump            SELF flight_loop
label           flight_last
run             ${{left}} post no
"""  # noqa: E501


def run_liggghts(work: Path) -> tuple[str, float]:
    """Run work/in.tap; its screen output and the CPU seconds it took."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run(
        engines.command("liggghts", "in.tap", "log.liggghts"),
        cwd=work,
        capture_output=True,
        text=True,
        check=False,
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return proc.stdout, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)


def run_deck(
    params: DeckPhysics,
    gammas: list[float],
    work: Path,
    probe: bool,
    stop_after_flight: bool = False,
) -> dict:
    work.mkdir(parents=True)
    (work / "gammas.txt").write_text("".join(f"{g}\n" for g in gammas))
    files = DeckFiles(flight_end_dump="flight_end.dump" if stop_after_flight else "")
    deck = render_deck(params, files)
    assert deck.count(FLIGHT) == 1, "the tap deck's flight run changed"
    if probe:
        # the prototype itself: the flight run replaced by probes (not a deck feature, issue 17)
        deck = deck.replace(FLIGHT, probe_flight(params))
    (work / "in.tap").write_text(deck)
    stdout, cpu = run_liggghts(work)
    if stop_after_flight:
        return {"state": np.loadtxt(work / "flight_end.dump", skiprows=9)}
    assert "TAPCOLUMN_DONE" in stdout, stdout[-2000:]
    table = observables.parse_run_dir(params, work)
    probes = sum(1 for line in stdout.splitlines() if line.startswith("TAPCOLUMN_PROBE"))
    return {
        "cpu": cpu,
        "steps": int(table.steps.sum()),
        "probes": probes,
        "phi_rigid": table.phi_rigid.round(4).tolist(),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--taps", type=int, default=3)
    ap.add_argument("--gamma", type=float, default=20.0)
    args = ap.parse_args(argv)
    knobs = {"preset": "accurate", "H": 1.846, "mu": 1e-5, "gamma": args.gamma}
    params = run.deck_parameters(spec.single_cell(knobs, taps=args.taps), seed=7)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        states = {}
        for probe in (False, True):
            name = "probe" if probe else "plain"
            res = run_deck(params, [args.gamma] * args.taps, Path(tmp) / name, probe)
            states[name] = run_deck(
                params, [args.gamma], Path(tmp) / f"{name}_flight", probe, stop_after_flight=True
            )["state"]
            rows.append({"variant": name, **res})
            print(rows[-1], flush=True)
    diff = np.abs(states["plain"][:, 1:3] - states["probe"][:, 1:3]).max()
    table = pd.DataFrame(rows)
    md = table.to_markdown(index=False, floatfmt=".4g")
    md += f"\n\nLargest position difference after one flight: {diff:.2g} sigma\n"
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "free_flight_probe.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
