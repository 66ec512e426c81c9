"""The subcommands of `tapcolumn`: each one a setup of its arguments and a handler.

`COMMANDS` maps a name to (setup, handler); tapcolumn.cli builds the parser from it, and each
handler's docstring is its help line. Handlers only parse arguments and call the modules that
do the work; every failure a user can cause raises TapcolumnError (or an analysis error) with
one line naming the field or file. What only some commands need (figures, claims, stored
copies: matplotlib, scipy.stats) is imported in their handlers, so an engine job (`tapcolumn
segment`, one per segment) starts without it.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from analysis import bowles_ashwin
from tapcolumn import config as cfg
from tapcolumn import engines, layout, progress, render, scene, tables
from tapcolumn.chain import segment
from tapcolumn.errors import TapcolumnError
from tapcolumn.segment import MOVIE_FILE, TAPS_FILE, run_segment

Handler = Callable[[argparse.Namespace], int]
Setup = Callable[[argparse.ArgumentParser], None]
COMMANDS: dict[str, tuple[Setup, Handler]] = {}

DEFAULT_CONFIG = cfg.REPO / "config.yaml"
DECKS = cfg.REPO / "decks"
DEMO_GAMMAS = (20.0, 10.0, 5.0, 1.0, 5.0)  # the committed decks' gammas.txt: a short demo ramp


def command(name: str, setup: Setup) -> Callable[[Handler], Handler]:
    def register(handler: Handler) -> Handler:
        COMMANDS[name] = (setup, handler)
        return handler

    return register


def _setup_check(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", type=Path, help="YAML config file to validate")


@command("check-config", _setup_check)
def _check_config(args: argparse.Namespace) -> int:
    """Validate a config file against the schema and the physics checks; list its scenes."""
    study = cfg.load(args.config)
    names = ", ".join(s["name"] for s in study["scenes"])
    print(
        f"{args.config}: valid ({len(study['scenes'])} scenes: {names}; preset {study['preset']})"
    )
    return 0


def _setup_analytic(p: argparse.ArgumentParser) -> None:
    p.add_argument("--H", type=float, required=True, help="channel width, 1 < H < 1.866")
    p.add_argument("--N", type=int, required=True, help="number of disks, N >= 2")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")


@command("analytic", _setup_analytic)
def _analytic(args: argparse.Namespace) -> int:
    """Print the exact Bowles-Ashwin model of one column: volumes, limits, entropy, compactivity."""

    try:
        info = bowles_ashwin.summary(args.H, args.N)
    except ValueError as exc:  # out-of-range H or N: the model states which
        raise TapcolumnError(str(exc)) from None
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        for key, val in info.items():
            if isinstance(val, list):
                val = f"[{len(val)} values]"
            print(f"{key:>16}: {val}")
    return 0


def _setup_figure(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", help="figure module in analysis.figures (e.g. fig3_phi_gamma)")
    p.add_argument("--steps", type=Path, help="steps.parquet")
    p.add_argument("--taps", type=Path, help="taps.parquet (a run's dataset, or one file)")
    p.add_argument(
        "--lists",
        type=Path,
        help="taps_lists.parquet (default: beside a --taps dataset, when there)",
    )
    p.add_argument("--out", type=Path, required=True, help="output stem (writes .png and .pdf)")
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE")


@command("figure", _setup_figure)
def _figure(args: argparse.Namespace) -> int:
    """Draw one figure of analysis.figures from the stored tables (no engine runs)."""
    from analysis.figures import draw_figure, figure_reads

    options: dict[str, str] = {}
    for option in args.option:
        key, sep, value = option.partition("=")
        if not sep:
            raise TapcolumnError(f"figure {args.name}: --option {option!r}: expected KEY=VALUE")
        options[key] = value
    try:
        reads = figure_reads(args.name, options)
    except ValueError as exc:
        raise TapcolumnError(str(exc)) from None
    read: dict[str, Any] = {}
    if args.steps is not None and "steps" in reads.tables:
        read["steps"] = tables.read_table(args.steps)
    if args.taps is not None and "taps" in reads.tables:
        lists = args.lists
        beside = args.taps.with_name(layout.table(Path(), "taps_lists").name)
        if lists is None and args.taps.is_dir() and beside.exists():
            lists = beside
        # only the columns and rows the figure declares: a run's taps never load whole
        read["taps"] = tables.read_taps(
            args.taps, reads.columns, reads.rows, reads.reduce, lists=lists
        )
    try:
        written = draw_figure(args.name, **read, out=args.out, options=options)
    except ValueError as exc:  # one line, already "figure <name>: ..."
        raise TapcolumnError(str(exc)) from None
    for path in written:
        print(path)
    return 0


def scene_from_flags(args: argparse.Namespace, config: dict[str, Any]) -> dict[str, Any]:
    """A scene given on the command line, validated by the same schema as a config file."""
    raw: dict[str, Any] = {"H": args.H, "mu": args.mu}
    if args.N is not None:
        raw["N"] = args.N
    if getattr(args, "restitution", None) is not None:
        raw["restitution"] = args.restitution
    trial = {**{k: v for k, v in config.items() if k not in ("scenes", "presets")}, "scenes": [raw]}
    trial["presets"] = config["presets"]
    trial["steady"] = {**config["steady"], "widths": []}
    return cfg.validate(trial, source="command line")["scenes"][0]


def _setup_tap(p: argparse.ArgumentParser) -> None:
    p.add_argument("--H", type=float, required=True, help="channel width, 1 < H < 1.866")
    p.add_argument("--N", type=int, help="number of disks (default: equal column height)")
    p.add_argument("--mu", type=float, required=True, help="friction coefficient")
    p.add_argument("--restitution", type=float, help="override material.restitution")
    p.add_argument("--gamma", type=float, required=True, help="tap intensity v0/sqrt(sigma g) >= 0")
    p.add_argument("--taps", type=int, default=10, help="number of taps")
    p.add_argument("--seed", type=int, default=1, help="seed of the initial pour")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--restart", type=Path, help="continue from this restart file")
    p.add_argument("--preset", help="accuracy preset (default: the config's)")
    p.add_argument(
        "--dt",
        type=float,
        help="time step (default: the preset's dt_fraction x the "
        "Hertz collision time); refused above 0.2 x the collision time",
    )
    p.add_argument("--config", type=Path, default=DEFAULT_CONFIG, help="material and presets")
    p.add_argument(
        "--monitor-overlap",
        type=int,
        default=0,
        metavar="STEPS",
        help="record the largest overlap every STEPS steps (costly; 0 = off)",
    )
    p.add_argument(
        "--engine", default=None, help="liggghts, lammps or box2d (default: the config's)"
    )


@command("tap", _setup_tap)
def _tap(args: argparse.Namespace) -> int:
    """Run taps at one Gamma and write DIR/taps.parquet, DIR/final.restart, DIR/settled.dump."""

    if not (args.gamma >= 0 and math.isfinite(args.gamma)):
        raise TapcolumnError(f"--gamma = {args.gamma} is out of range: must be >= 0")
    if args.taps < 1:
        raise TapcolumnError(f"--taps = {args.taps} is out of range: must be >= 1")
    config = cfg.load(args.config)
    sc = scene_from_flags(args, config)
    physics = scene.deck_physics(
        sc,
        config,
        seed=args.seed,
        preset_name=args.preset,
        # the time step of the config's workflow runs, so a `tap` reproduces them (its
        # ceiling, or with time_step segment a segment of taps at this Gamma)
        gamma_max=max(scene.time_step_gamma(config, [args.gamma]), args.gamma),
        dt=args.dt,
    )
    engine = args.engine or config["engine"]
    table = run_segment(
        physics,
        [args.gamma] * args.taps,
        args.out,
        restart_in=args.restart,
        engine=engine,
        monitor_overlap_every=args.monitor_overlap,
        engine_settings=engines.config_settings(engine, config),
    )
    print(
        f"{args.out}/{TAPS_FILE}: {len(table)} taps, mean phi {table.phi.mean():.4f}, "
        f"{table.cpu_seconds.sum():.2f} s engine time"
    )
    return 0


def _setup_render(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, default=DEFAULT_CONFIG)
    p.add_argument("--out", type=Path, default=DECKS, help="directory of the rendered decks")
    p.add_argument("--check", action="store_true", help="only report decks that are stale")


def render_all(config: dict[str, Any], out: Path) -> dict[Path, str]:
    """The committed decks: one directory per scene with in.tap (fresh pour) and gammas.txt."""

    files: dict[Path, str] = {}
    for sc in config["scenes"]:
        physics = scene.deck_physics(
            sc,
            config,
            seed=config["protocol"]["seed"],
            gamma_max=scene.time_step_gamma(config, DEMO_GAMMAS),
        )
        files[out / sc["name"] / "in.tap"] = render.render_deck(physics, engine=config["engine"])
        files[out / sc["name"] / "gammas.txt"] = "".join(f"{g:g}\n" for g in DEMO_GAMMAS)
    return files


@command("render", _setup_render)
def _render(args: argparse.Namespace) -> int:
    """Render the decks of every scene of a config into decks/ (or check they are current)."""
    config = cfg.load(args.config)
    files = render_all(config, args.out)
    stale = [p for p, text in files.items() if not p.exists() or p.read_text() != text]
    if args.check:
        if stale:
            raise TapcolumnError(
                f"{stale[0]}: stale deck ({len(stale)} of {len(files)}); run `tapcolumn render`"
            )
        print(f"{len(files)} deck files current")
        return 0
    for path, text in files.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    print(f"wrote {len(files)} files under {args.out}")
    return 0


def _setup_snapshot(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", type=Path, help="the study's config file")
    p.add_argument("--scene", help="write only this scene's share (what its segments depend on)")
    p.add_argument("--out", type=Path, required=True, help="config.yaml to write")


@command("snapshot", _setup_snapshot)
def _snapshot(args: argparse.Namespace) -> int:
    """Write a study's config as its jobs read it: defaults filled, or one scene's share of it."""
    raw = cfg.read_yaml(args.config)
    filled = cfg.snapshot(raw, source=str(args.config))
    text = cfg.dump(cfg.scene_share(filled, args.scene) if args.scene else filled)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    return 0


def _setup_segment(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, required=True, help="config file of the study")
    p.add_argument("--scene", required=True, help="scene name, e.g. H1.846_N24_mu0.5")
    p.add_argument("--kind", required=True, help="chain kind: ramp or steady-G<Gamma>")
    p.add_argument("--instance", type=int, required=True)
    p.add_argument("--segment", type=int, required=True)
    p.add_argument("--out", type=Path, required=True, help="segment directory")
    p.add_argument("--restart", type=Path, help="final.restart of the previous segment")


@command("segment", _setup_segment)
def _segment(args: argparse.Namespace) -> int:
    """Run one segment of a chain; write its rows, chain columns included (the workflow job)."""

    seg = segment(args.config, args.scene, args.kind, args.instance, args.segment)
    if args.segment > 0 and args.restart is None:
        raise TapcolumnError("--restart is required for every segment after the first")
    started = time.time()
    table = run_segment(
        seg.physics,
        seg.schedule.gamma_applied.tolist(),
        args.out,
        restart_in=args.restart if args.segment > 0 else None,
        first_tap=int(seg.schedule.tap.iloc[0]),
        engine=seg.config["engine"],
        progress_label=seg.label,
        keep_dump=seg.config["outputs"]["settled_dumps"],
        engine_log=seg.config["outputs"]["engine_logs"],
        annotate=seg.chain_columns,
        engine_settings=engines.config_settings(seg.config["engine"], seg.config),
    )
    # the wall time is what `tapcolumn status` reads (progress.SEGMENT_DONE_RE): Snakemake
    # touches a job's outputs at its end, so their mtimes do not say when the segment started
    print(
        f"{seg.label}: {len(table)} taps done in {time.time() - started:.1f} s, "
        f"mean phi {table.phi.mean():.4f}",
        file=sys.stderr,
    )
    return 0


def _setup_tables(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, required=True)
    p.add_argument("--results", type=Path, required=True, help="results/<run> directory")
    p.add_argument("--taps", type=Path, required=True, help="taps.parquet dataset to write")
    p.add_argument(
        "--lists",
        type=Path,
        help="taps_lists.parquet dataset to write (default: beside --taps)",
    )
    p.add_argument("--steps", type=Path, required=True, help="steps.parquet to write")
    p.add_argument("--timings", type=Path, required=True, help="timings.parquet to write")


@command("tables", _setup_tables)
def _tables(args: argparse.Namespace) -> int:
    """Build results/<run>/taps.parquet (all taps) and steps.parquet, one chain at a time."""

    config = cfg.load(args.config)
    lists = args.lists or args.taps.with_name(layout.table(Path(), "taps_lists").name)
    written = tables.write_run_tables(
        config,
        tables.chain_tables(config, args.results),
        taps=args.taps,
        lists=lists,
        steps=args.steps,
        timings=args.timings,
    )
    print(
        f"{args.taps}: {written.taps} taps of {written.chains} chains; "
        f"{args.steps}: {written.steps} steps",
        file=sys.stderr,
    )
    return 0


def _setup_compare(p: argparse.ArgumentParser) -> None:
    p.add_argument("first", type=Path, help="a parquet table (file or dataset directory)")
    p.add_argument("second", type=Path, help="the table to compare it with")


@command("compare-tables", _setup_compare)
def _compare_tables(args: argparse.Namespace) -> int:
    """Exit 0 when two parquet tables hold the same data byte for byte, field metadata aside."""
    # digests read one row group at a time: a run's taps dataset compares in bounded memory
    if tables.data_digest(args.first) != tables.data_digest(args.second):
        raise TapcolumnError(f"{args.first} and {args.second} hold different data")
    print(f"{args.first} and {args.second}: same data")
    return 0


def _restart_key(text: str) -> tuple[str, str, int, int]:
    parts = text.split("/")
    if len(parts) != 4 or not (parts[2].isdigit() and parts[3].isdigit()):
        raise argparse.ArgumentTypeError(f"{text!r} is not SCENE/KIND/INSTANCE/SEGMENT")
    return parts[0], parts[1], int(parts[2]), int(parts[3])


def _setup_store(p: argparse.ArgumentParser) -> None:
    p.add_argument("--results", type=Path, required=True, help="results/<run> with its tables")
    p.add_argument("--data", type=Path, required=True, help="stored copy, e.g. data/reproduction")
    p.add_argument(
        "--restart",
        type=_restart_key,
        action="append",
        default=[],
        metavar="SCENE/KIND/INSTANCE/SEGMENT",
        help="keep this segment's final.restart too (repeatable)",
    )


@command("store-tables", _setup_store)
def _store_tables(args: argparse.Namespace) -> int:
    """Merge a run's tables into a compact stored copy: scalar taps, steps, Fig. 1's lists."""
    from tapcolumn import stored

    done = stored.store_tables(args.results, args.data, args.restart)
    print(
        f"{args.data}: {done.taps} taps of {len(done.scenes)} scenes "
        f"({', '.join(done.scenes)}), lists of {done.listed_taps}, {done.bytes / 1e6:.2f} MB; "
        f"{done.engine_hours:.2f} core-hours of engine CPU",
        file=sys.stderr,
    )
    return 0


def _setup_restep(p: argparse.ArgumentParser) -> None:
    p.add_argument("data", type=Path, help="stored copy, e.g. data/reproduction")
    p.add_argument(
        "--taps-averaged",
        type=int,
        required=True,
        help="the last taps of a step to average (config analysis.taps_averaged)",
    )


@command("restep", _setup_restep)
def _restep(args: argparse.Namespace) -> int:
    """Rebuild a stored copy's steps from its taps with another number of taps averaged."""
    from tapcolumn import stored

    if not layout.table(args.data, "taps").is_dir():
        raise TapcolumnError(f"{layout.table(args.data, 'taps')}: no stored taps there")
    rows = stored.restep(args.data, args.taps_averaged)
    print(f"{args.data}: {rows} steps, each of its last {args.taps_averaged} taps", file=sys.stderr)
    return 0


def _setup_step_memory(p: argparse.ArgumentParser) -> None:
    p.add_argument("data", type=Path, help="stored copy or results/<run> with taps.parquet")


@command("step-memory", _setup_step_memory)
def _step_memory(args: argparse.Namespace) -> int:
    """Print what a ramp step's taps remember (the previous Gamma, a 2-cycle's phase)."""
    from analysis import step_memory

    path = layout.table(args.data, "taps")
    if not path.is_dir():
        raise TapcolumnError(f"{path}: no taps dataset there")
    wanted = [*step_memory.COLUMNS]
    taps = tables.read_taps(path, wanted, rows={"protocol": "ramp"})
    sys.stdout.write(step_memory.memory_markdown(taps))
    return 0


def _setup_stored_contents(p: argparse.ArgumentParser) -> None:
    p.add_argument("data", type=Path, nargs="+", help="stored copies, e.g. data/reproduction")


@command("stored-contents", _setup_stored_contents)
def _stored_contents(args: argparse.Namespace) -> int:
    """Print the stored copies' scenes, instances, taps and engine CPU (a markdown table)."""
    from tapcolumn import stored

    for dest in args.data:
        if not layout.table(dest, "timings").is_file():
            raise TapcolumnError(f"{layout.table(dest, 'timings')}: no stored timings there")
    sys.stdout.write(stored.contents_markdown(args.data))
    return 0


def _setup_docs_tables(p: argparse.ArgumentParser) -> None:
    p.add_argument("--doc", type=Path, help="the page to write (default: docs/reproduction.md)")
    p.add_argument(
        "--check", action="store_true", help="only check the page shows the stored data's tables"
    )


@command("docs-tables", _setup_docs_tables)
def _docs_tables(args: argparse.Namespace) -> int:
    """Write docs/reproduction.md's stored-scenes and claims tables from the stored copies."""
    from tapcolumn import reproduction_doc

    args.doc = args.doc or reproduction_doc.DOC
    if not args.doc.is_file():
        raise TapcolumnError(f"{args.doc}: no such page")
    text = args.doc.read_text()
    tables = reproduction_doc.generated_tables()
    if args.check:
        stale = reproduction_doc.stale_tables(text, tables)
        if stale:
            raise TapcolumnError(
                f"{args.doc}: stale tables ({'; '.join(stale)}): run `make docs-tables`"
            )
        return 0
    args.doc.write_text(reproduction_doc.replace_tables(text, tables, args.doc))
    print(args.doc)
    return 0


def _setup_remaining(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--config", type=Path, default=Path("config/reproduction.yaml"), help="the study's config"
    )


@command("remaining", _setup_remaining)
def _remaining(args: argparse.Namespace) -> int:
    """Print what the reproduction has left to run: per stored copy and scene, the instances,
    the stored ramp's need, the core-h left and the make commands; the same per pour study
    (Fig. 5's steady states, the spreads); and the budget, spent and left (markdown tables)."""
    from tapcolumn import remaining, reproduction_doc

    if not args.config.is_file():
        raise TapcolumnError(f"{args.config}: no such config")
    claims = reproduction_doc.claims_columns(steady=None)
    copies = {reproduction_doc.COPIES[name]: table for name, table in claims.items()}
    sys.stdout.write("\n".join(remaining.plan_markdown(copies, args.config)))
    return 0


def _setup_claims(p: argparse.ArgumentParser) -> None:
    p.add_argument("--steps", type=Path, required=True, help="steps.parquet")
    p.add_argument("--taps", type=Path, required=True, help="taps.parquet (dataset or one file)")
    p.add_argument("--out", type=Path, required=True, help="output stem (writes .csv and .md)")
    p.add_argument(
        "--steady",
        type=Path,
        help="a steady-state table of pours (fig5_pours.csv): adds Fig. 5's claims",
    )
    p.add_argument("--setting", help="the --steady table's setting to read (e.g. accurate, box2d)")


@command("claims", _setup_claims)
def _claims(args: argparse.Namespace) -> int:
    """The paper's claims measured on a ramp run's tables (analysis.paper_claims)."""
    from analysis import paper_claims
    from tapcolumn import claims

    table = claims.claims_of_tables(args.steps, args.taps, args.steady, args.setting)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out.with_suffix(".csv"), index=False, float_format="%.10g")
    args.out.with_suffix(".md").write_text(paper_claims.claims_markdown(table))
    print(args.out.with_suffix(".md"))
    return 0


def _setup_claims_side_by_side(p: argparse.ArgumentParser) -> None:
    p.add_argument("claims", type=Path, nargs="+", metavar="NAME=CLAIMS_CSV")


@command("claims-side-by-side", _setup_claims_side_by_side)
def _claims_side_by_side(args: argparse.Namespace) -> int:
    """Print several runs' claims.csv as one markdown table, a column per run."""
    from analysis import paper_claims

    runs = {}
    for item in map(str, args.claims):
        name, sep, path = item.partition("=")
        if not sep or not Path(path).is_file():
            raise TapcolumnError(f"claims-side-by-side: {item!r} is not NAME=<existing claims.csv>")
        runs[name] = pd.read_csv(path)
    print(paper_claims.side_by_side_markdown(runs), end="")
    return 0


def _setup_movie(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, required=True, help="config file of the study")
    p.add_argument("--scene", required=True, help="scene name, e.g. H1.846_N24_mu0.5")
    p.add_argument("--restart", type=Path, help="settled state to tap (default: a fresh pour)")
    p.add_argument("--gamma", type=float, default=5.0, help="tap intensity (default 5)")
    p.add_argument(
        "--every",
        type=int,
        default=0,
        metavar="STEPS",
        help="dump every STEPS steps (default 0: 40 frames per flight)",
    )
    p.add_argument("--out", type=Path, required=True, help="directory (writes movie.dump there)")


def movie_every(physics: Any, gamma: float, frames_per_flight: int = 40) -> int:
    """Dump interval giving about `frames_per_flight` frames during the flight 2 v0 / g."""
    flight_steps = 2.0 * gamma / physics.gravity / physics.dt
    return max(1, round(flight_steps / frames_per_flight))


@command("movie", _setup_movie)
def _movie(args: argparse.Namespace) -> int:
    """One tap of a scene with every disk dumped every few steps (DIR/movie.dump), for movies."""

    if not (args.gamma >= 0 and math.isfinite(args.gamma)):
        raise TapcolumnError(f"--gamma = {args.gamma} is out of range: must be >= 0")
    if args.every < 0:
        raise TapcolumnError(f"--every = {args.every} is out of range: must be >= 0")
    config = cfg.load(args.config)
    sc = cfg.scene_by_name(config, args.scene)
    # the config's time step: its Gamma ceiling, or with time_step segment this one tap's
    # Gamma (the deck sets dt after reading the restart, whatever dt the chain ran at)
    physics = scene.deck_physics(
        sc,
        config,
        seed=config["protocol"]["seed"],
        gamma_max=scene.time_step_gamma(config, [args.gamma]),
    )
    every = args.every or movie_every(physics, args.gamma)
    table = run_segment(
        physics,
        [args.gamma],
        args.out,
        restart_in=args.restart,
        engine=config["engine"],
        progress_label=f"{args.scene} movie tap",
        movie_every=every,
        engine_settings=engines.config_settings(config["engine"], config),
    )
    print(
        f"{args.out}/{MOVIE_FILE}: one tap at Gamma = {args.gamma:g} of {args.scene}, "
        f"every {every} steps, {int(table.steps.iloc[0])} steps, "
        f"phi {table.phi.iloc[0]:.4f}",
        file=sys.stderr,
    )
    return 0


def _setup_status(p: argparse.ArgumentParser) -> None:
    p.add_argument("run", help="run name (reads results/<run>/) or a run's directory")
    p.add_argument("--results", type=Path, default=layout.RESULTS, help="results directory")
    p.add_argument("--active", action="store_true", help="list only chains started, not done")
    p.add_argument(
        "--watch", type=float, default=0.0, metavar="SECONDS", help="repeat every SECONDS"
    )


@command("status", _setup_status)
def _status(args: argparse.Namespace) -> int:
    """Print a run's taps done, rate and ETA per chain and for the run (works while it runs)."""
    root = Path(args.run)
    if not (root / layout.CONFIG_FILE).is_file():
        root = layout.run_dir(args.run, args.results)
    reader = progress.Reader(root)
    while True:
        run = reader.read()
        print("\n".join(progress.report(run, all_chains=not args.active)), flush=True)
        if args.watch <= 0 or run.done >= run.total:
            return 0
        time.sleep(args.watch)
        print()
