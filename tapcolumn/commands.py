"""Engine-side subcommands of `tapcolumn` (render, tap); importing this registers them."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from tapcolumn import config as cfg
from tapcolumn.cli import command
from tapcolumn.errors import TapcolumnError

DEFAULT_CONFIG = cfg.REPO / "config.yaml"
DECKS = cfg.REPO / "decks"
DEMO_GAMMAS = (20.0, 10.0, 5.0, 1.0, 5.0)  # the committed decks' gammas.txt: a short demo ramp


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


def jittered(gammas: list[float], eps: float, seed: int) -> list[float]:
    """Gamma (1 + eps xi), xi ~ N(0, 1), clipped at 0; eps = 0 returns the nominal values."""
    if eps <= 0:
        return list(gammas)
    rng = np.random.default_rng(seed)
    xi = rng.standard_normal(len(gammas))
    return [max(0.0, g * (1.0 + eps * x)) for g, x in zip(gammas, xi, strict=True)]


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
    p.add_argument("--engine", default=None, help="liggghts (default: the config's)")


@command("tap", _setup_tap)
def _tap(args: argparse.Namespace) -> int:
    """Run taps at one Gamma and write DIR/taps.parquet, DIR/final.restart, DIR/settled.dump."""
    from tapcolumn import engine, scene

    if not (args.gamma >= 0 and math.isfinite(args.gamma)):
        raise TapcolumnError(f"--gamma = {args.gamma} is out of range: must be >= 0")
    if args.taps < 1:
        raise TapcolumnError(f"--taps = {args.taps} is out of range: must be >= 1")
    config = cfg.load(args.config)
    sc = scene_from_flags(args, config)
    params = scene.deck_parameters(
        sc,
        config,
        seed=args.seed,
        preset_name=args.preset,
        # the time step of the config's workflow runs, so a `tap` reproduces them
        gamma_max=max(scene.gamma_ceiling(config), args.gamma),
        dt=args.dt,
    )
    params.monitor_overlap_every = args.monitor_overlap
    table = engine.run_segment(
        params,
        [args.gamma] * args.taps,
        args.out,
        restart_in=args.restart,
        engine=args.engine or config["engine"],
    )
    print(
        f"{args.out}/taps.parquet: {len(table)} taps, mean phi {table.phi.mean():.4f}, "
        f"{table.cpu_seconds.sum():.2f} s engine time"
    )
    return 0


def _setup_render(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, default=DEFAULT_CONFIG)
    p.add_argument("--out", type=Path, default=DECKS, help="directory of the rendered decks")
    p.add_argument("--check", action="store_true", help="only report decks that are stale")


def render_all(config: dict[str, Any], out: Path) -> dict[Path, str]:
    """The committed decks: one directory per scene with in.tap (fresh pour) and gammas.txt."""
    from tapcolumn import render, scene

    files: dict[Path, str] = {}
    for sc in config["scenes"]:
        params = scene.deck_parameters(sc, config, seed=config["protocol"]["seed"])
        files[out / sc["name"] / "in.tap"] = render.render_deck(params, config["engine"])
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


def _setup_chain_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, required=True, help="config file of the study")
    p.add_argument("--scene", required=True, help="scene name, e.g. H1.846_N24_mu0.5")
    p.add_argument("--kind", required=True, help="chain kind: ramp or steady-G<Gamma>")
    p.add_argument("--instance", type=int, required=True)
    p.add_argument("--segment", type=int, required=True)


def _setup_segment(p: argparse.ArgumentParser) -> None:
    _setup_chain_args(p)
    p.add_argument("--out", type=Path, required=True, help="segment directory")
    p.add_argument("--restart", type=Path, help="final.restart of the previous segment")


def segment_context(args: argparse.Namespace) -> tuple[dict[str, Any], Any, Any]:
    """Config, deck parameters and schedule slice of one chain segment."""
    from tapcolumn import protocol, scene

    config = cfg.load(args.config)
    sc = cfg.scene_by_name(config, args.scene)
    if args.instance < 0 or args.instance >= config["protocol"]["instances"]:
        raise TapcolumnError(f"--instance = {args.instance} is out of range for the config")
    try:
        part = protocol.segment_slice(args.kind, config, args.segment)
    except ValueError as exc:
        raise TapcolumnError(str(exc)) from None
    seed = protocol.chain_seed(config["protocol"]["seed"], sc["name"], args.instance, args.kind)
    params = scene.deck_parameters(sc, config, seed=seed)
    gammas = jittered(
        part.gamma_nominal.tolist(), sc.get("gamma_jitter", 0.0), seed * 1000003 + args.segment
    )
    part = part.assign(gamma_applied=gammas)
    return config, params, part


@command("segment", _setup_segment)
def _segment(args: argparse.Namespace) -> int:
    """Run one segment of a chain (the Snakemake simulate rule calls this)."""
    from tapcolumn import engine

    config, params, part = segment_context(args)
    if args.segment > 0 and args.restart is None:
        raise TapcolumnError("--restart is required for every segment after the first")
    label = f"{args.scene} {args.kind} instance {args.instance} segment {args.segment}"
    table = engine.run_segment(
        params,
        part.gamma_applied.tolist(),
        args.out,
        restart_in=args.restart if args.segment > 0 else None,
        first_tap=int(part.tap.iloc[0]),
        engine=config["engine"],
        progress_label=label,
    )
    print(f"{label}: {len(table)} taps done, mean phi {table.phi.mean():.4f}", file=sys.stderr)
    return 0


def _setup_parse(p: argparse.ArgumentParser) -> None:
    _setup_chain_args(p)
    p.add_argument("--dir", type=Path, required=True, help="finished segment directory")
    p.add_argument("--out", type=Path, required=True, help="rows.parquet to write")


@command("parse-segment", _setup_parse)
def _parse_segment(args: argparse.Namespace) -> int:
    """Per-tap rows of a finished segment from its log and settled dump (MDAnalysis)."""
    from tapcolumn import engine

    config, params, part = segment_context(args)
    rows = engine.parse_run_dir(params, args.dir)
    if rows.tap.tolist() != part.tap.tolist():
        raise TapcolumnError(
            f"{args.dir}: taps {rows.tap.min()}-{rows.tap.max()} do not match the schedule"
        )
    sc = cfg.scene_by_name(config, args.scene)
    chain = {
        "run": config["run"],
        "protocol": "ramp" if args.kind == "ramp" else "steady",
        "kind": args.kind,
        "frictional": sc["frictional"],
        "instance": args.instance,
        "segment": args.segment,
    }
    rows = rows.assign(**chain).merge(
        part[["tap", "cycle", "step", "direction", "gamma_nominal"]], on="tap", how="left"
    )
    write_table_atomic(rows, args.out)
    return 0


def write_table_atomic(table: Any, path: Path) -> None:
    """Write a parquet table under a temporary name and rename: never a half-written table."""
    import os

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    table.to_parquet(tmp, index=False)
    os.replace(tmp, path)


def _setup_tables(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, required=True)
    p.add_argument("--results", type=Path, required=True, help="results/<run> directory")
    p.add_argument("--taps", type=Path, required=True, help="taps.parquet to write")
    p.add_argument("--steps", type=Path, required=True, help="steps.parquet to write")
    p.add_argument("--timings", type=Path, required=True, help="timings.parquet to write")


def expected_rows(config: dict[str, Any], results: Path) -> list[Path]:
    """rows.parquet of every segment of every chain of a config (same list as the workflow)."""
    from tapcolumn import protocol

    paths = []
    for sc in config["scenes"]:
        for kind in protocol.chain_kinds(config, sc):
            for instance in range(config["protocol"]["instances"]):
                for seg in range(protocol.n_segments(kind, config)):
                    paths.append(
                        results
                        / "chains"
                        / sc["name"]
                        / kind
                        / f"i{instance}"
                        / f"seg{seg}"
                        / "rows.parquet"
                    )
    return paths


@command("tables", _setup_tables)
def _tables(args: argparse.Namespace) -> int:
    """Assemble results/<run>/taps.parquet (all taps) and steps.parquet (per Gamma step)."""
    import pandas as pd

    from analysis import steps as step_stats
    from tapcolumn.cli import read_table

    config = cfg.load(args.config)
    parts = [read_table(p) for p in expected_rows(config, args.results)]
    taps = pd.concat(parts, ignore_index=True).sort_values(
        ["protocol", "scene", "kind", "instance", "tap"], kind="stable"
    )
    taps = taps.reset_index(drop=True)
    taps = taps.rename(columns={"phi": "phi_measured", "V": "V_measured"})
    source = "rigid" if config["analysis"]["volume"] == "rigid" else "measured"
    taps.insert(taps.columns.get_loc("phi_measured"), "phi", taps[f"phi_{source}"])
    taps.insert(taps.columns.get_loc("phi_measured"), "V", taps[f"V_{source}"])
    # engine time varies run to run; kept apart so taps.parquet is byte-identical on rerun
    timing_cols = ["scene", "kind", "instance", "tap", "gamma", "steps", "cpu_seconds"]
    timings = taps[timing_cols]
    taps = taps.drop(columns=["cpu_seconds"])
    steps = step_stats.aggregate_steps(taps, config["protocol"]["taps_averaged"])
    write_table_atomic(taps, args.taps)
    write_table_atomic(steps, args.steps)
    write_table_atomic(timings, args.timings)
    print(f"{args.taps}: {len(taps)} taps; {args.steps}: {len(steps)} steps", file=sys.stderr)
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


def movie_every(params: Any, gamma: float, frames_per_flight: int = 40) -> int:
    """Dump interval giving about `frames_per_flight` frames during the flight 2 v0 / g."""
    flight_steps = 2.0 * gamma / params.gravity / params.dt
    return max(1, round(flight_steps / frames_per_flight))


@command("movie", _setup_movie)
def _movie(args: argparse.Namespace) -> int:
    """One tap of a scene with every disk dumped every few steps (DIR/movie.dump), for movies."""
    from tapcolumn import engine, scene

    if not (args.gamma >= 0 and math.isfinite(args.gamma)):
        raise TapcolumnError(f"--gamma = {args.gamma} is out of range: must be >= 0")
    if args.every < 0:
        raise TapcolumnError(f"--every = {args.every} is out of range: must be >= 0")
    config = cfg.load(args.config)
    sc = cfg.scene_by_name(config, args.scene)
    # the config's time step (its Gamma ceiling), as the chain the restart comes from used
    params = scene.deck_parameters(sc, config, seed=config["protocol"]["seed"])
    params.movie_every = args.every or movie_every(params, args.gamma)
    table = engine.run_segment(
        params,
        [args.gamma],
        args.out,
        restart_in=args.restart,
        engine=config["engine"],
        progress_label=f"{args.scene} movie tap",
    )
    print(
        f"{args.out}/{engine.MOVIE_FILE}: one tap at Gamma = {args.gamma:g} of {args.scene}, "
        f"every {params.movie_every} steps, {int(table.steps.iloc[0])} steps, "
        f"phi {table.phi.iloc[0]:.4f}",
        file=sys.stderr,
    )
    return 0
