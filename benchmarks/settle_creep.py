"""Does the packing change while a column creeps after landing? (issue 16.3, the settling)

A frictionless soft column keeps creeping down the walls for tens of time units after it lands,
where a hard-body column stops within about 20. If its contact network (the gap code of the
overlap-free packing) still changed during that creep, the soft engines' longer settling would
select other packings than the hard-body solver's. This follows the gap code through the settle
of the kept tap of the many-pour protocol (a fresh pour, two taps at Gamma, the third filmed):
the time of the last change of the gap code against the landing time and the settle's end.

    .venv/bin/python benchmarks/settle_creep.py [--pours 8] [--out data/studies]

Writes settle_creep.csv (one row per engine, scene, Gamma and pour) and prints the summary.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from analysis import dumps, geometry, tap_timeline
from analysis.settle_creep import creep_summary, creep_table
from tapcolumn import config as cfg
from tapcolumn import scene
from tapcolumn.segment import MOVIE_FILE, run_segment

REPO = Path(__file__).resolve().parent.parent
ENGINES = {"liggghts": "accurate", "box2d": "accurate"}
FRAMES_PER_TIME = 4  # movie frames per time unit sqrt(sigma/g)


def nearest_code(gaps: np.ndarray, h: float) -> str:
    """Each gap named by the nearer model value (s: stacked, z: zigzag): the packing a moving
    column is heading for, defined in every frame (classify_gaps needs the settled gaps)."""
    z = geometry.zigzag_gap(h)
    return "".join(np.where(np.abs(gaps - 1.0) < np.abs(gaps - z), "s", "z").tolist())


def gap_codes(movie: Path, n: int, h: float) -> tuple[np.ndarray, list[str], np.ndarray]:
    """Steps, nearest-class gap codes and largest disk speed of every frame of a movie dump."""
    steps, codes, speeds = [], [], []
    for frame in dumps.read_frames(movie, n):
        order = np.argsort(frame.y)
        x, y = frame.x[order], frame.y[order]
        codes.append(nearest_code(geometry.rigid_gaps(x, y, h), h))
        steps.append(frame.timestep)
        speeds.append(float(np.hypot(frame.vx, frame.vy).max()))
    return np.asarray(steps), codes, np.asarray(speeds)


def one_pour(engine: str, sc: dict, config: dict, gamma: float, seed: int, work: Path) -> dict:
    physics = scene.deck_physics(sc, config, seed=seed)
    warm = work / "warm"
    run_segment(physics, [gamma, gamma], warm, engine=engine, progress_label="creep warm-up")
    # in steps of the soft decks' dt (box2d_engine converts it to its own steps)
    every = max(1, round(1.0 / FRAMES_PER_TIME / physics.dt))
    filmed = work / "filmed"
    table = run_segment(
        physics,
        [gamma],
        filmed,
        restart_in=warm / "final.restart",
        first_tap=3,
        engine=engine,
        progress_label="creep filmed tap",
        movie_every=every,
    )
    log = next(p for p in filmed.iterdir() if p.name.startswith("log."))
    facts = tap_timeline.log_facts(log.read_text())
    steps, codes, speeds = gap_codes(filmed / MOVIE_FILE, physics.N, physics.H)
    t = tap_timeline.frame_times(steps, facts["dt"], facts["start_step"])
    landing = tap_timeline.flight_time(gamma)
    final = codes[-1]
    changed = [i for i in range(1, len(codes)) if codes[i] != codes[i - 1] and t[i] > landing]
    t_last = float(t[changed[-1]]) if changed else landing

    def stacked_at(time: float) -> int:
        return codes[min(int(np.searchsorted(t, time)), len(codes) - 1)].count("s")

    return {
        "engine": engine,
        "H": physics.H,
        "mu": physics.mu,
        "gamma": gamma,
        "seed": seed,
        "landing": landing,
        "settle_end": float(t[-1]),
        "last_change": t_last,
        "changes_after_landing": len(changed),
        "changes_after_landing_plus_20": sum(t[i] > landing + 20 for i in changed),
        "speed_at_landing_plus_20": float(np.interp(landing + 20, t, speeds)),
        "stacked_landing_plus_5": stacked_at(landing + 5),
        "stacked_landing_plus_20": stacked_at(landing + 20),
        "stacked_final": final.count("s"),
        "final_is_rigid_code": final == table.gap_code.iloc[-1],
        "phi_rigid": float(table.phi_rigid.iloc[-1]),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pours", type=int, default=8)
    ap.add_argument("--out", type=Path, default=REPO / "data" / "studies")
    ap.add_argument("--engines", nargs="+", default=list(ENGINES))
    args = ap.parse_args()
    rows = []
    for engine in args.engines:
        preset = ENGINES[engine]
        config = cfg.load(REPO / "config.yaml")
        config["preset"], config["engine"] = preset, engine
        for mu in (1.0e-5, 0.5):
            sc = next(s for s in config["scenes"] if s["H"] == 1.846 and s["mu"] == mu)
            for gamma in (3.0, 10.0):
                for seed in range(1001, 1001 + args.pours):
                    with tempfile.TemporaryDirectory() as tmp:
                        rows.append(one_pour(engine, sc, config, gamma, seed, Path(tmp)))
                    print(rows[-1], flush=True)
    table = pd.DataFrame(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "settle_creep.csv", index=False)
    print(creep_table(creep_summary(table)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
