"""The seam between the studies and the project's runner: the only module here that builds deck
parameters or starts an engine.

A study's run is what a workflow segment is: a scene (tapcolumn.config.validate /
derive_scene), its frozen deck physics under one preset (tapcolumn.scene.deck_physics), and one
segment of taps from a fresh pour (tapcolumn.segment.run_segment: scratch directory, invariants
checked, outputs moved into place last). Nothing here edits a deck or its physics: every
knob of a study is a config key (preset keys, scene keys, material), so the deck a study runs is
the deck the workflow would render for that config. When the runner's interface changes, this
module is the one to adapt.
"""

from __future__ import annotations

import copy
import os
import shutil
import socket
import subprocess
import tempfile
import time
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import pandas as pd

from tapcolumn import config as cfg
from tapcolumn import engines, scene
from tapcolumn.chain import jittered
from tapcolumn.deck import DeckPhysics
from tapcolumn.errors import EngineError
from tapcolumn.restitution import restitution_spread
from tapcolumn.segment import run_segment
from tapcolumn.studies.spec import CellSpec, StudyError
from tapcolumn.supervise import children_cpu

# the scene keys a study may set (wall_mu needs the decks' wall friction knob)
SCENE_KNOBS = ("H", "N", "mu", "wall_mu", "restitution", "tap", "sine_frequency", "gamma_jitter")
# the jitter of pour p is drawn with seed p + 14: the exploration study's pours 3, 4, ... had
# jitter seeds 17, 18, ..., and a seed shared with the pour's x offsets would tie the two draws
JITTER_SEED_OFFSET = 14


@dataclass(frozen=True)
class PourResult:
    taps: pd.DataFrame | None  # the runner's per-tap rows; None when the pour failed
    facts: dict[str, Any]  # what the deck was: N, dt, calibrated restitution, timing, ...
    failure: str = ""  # the engine's one-line error when the pour failed


def study_config(spec: CellSpec) -> dict[str, Any]:
    """The tapcolumn config of spec's runs, validated: one scene, the study's preset as 'study'."""
    knobs = spec.knobs
    material = dict(spec.material)
    scene_keys = {k: knobs[k] for k in SCENE_KNOBS if k in knobs}
    if "disk_mass" in knobs:
        n = knobs.get("N", cfg.equal_height_n(knobs["H"]))
        material["total_mass"] = float(knobs["disk_mass"]) * n
    raw = {
        "run": "study",
        "engine": knobs["engine"],
        "preset": "study",
        "material": material,
        "presets": {"study": dict(spec.preset)},
        "scenes": [scene_keys],
    }
    try:
        return cfg.validate(copy.deepcopy(raw), source=spec.label())
    except cfg.ConfigError as exc:
        raise StudyError(str(exc)) from None


def deck_parameters(spec: CellSpec, seed: int) -> DeckPhysics:
    """Deck physics of pour `seed` of spec (the pour's disk positions follow from the seed)."""
    config = study_config(spec)
    # gamma_max own: as a workflow segment under time_step segment, dt for the pour's own taps
    gamma_max = max(tap_intensities(spec, seed)) if spec.gamma_own else spec.gamma_max
    params = scene.deck_physics(
        config["scenes"][0], config, seed=seed, preset_name="study", gamma_max=gamma_max
    )
    if "wall_mu" in spec.knobs and params.wall_mu != spec.knobs["wall_mu"]:
        raise StudyError(
            f"{spec.label()}: wall_mu = {spec.knobs['wall_mu']} did not reach the deck"
        )
    return params


def tap_intensities(spec: CellSpec, seed: int) -> list[float]:
    gammas = [float(spec.knobs["gamma"])] * spec.taps
    eps = float(spec.knobs.get("gamma_jitter", 0.0))
    return jittered(gammas, eps, seed + JITTER_SEED_OFFSET)


def deck_facts(params: DeckPhysics) -> dict[str, Any]:
    """The deck's own numbers a study reports (the calibrated restitution's spread over impact
    speeds 0.1-40, base and pair impacts, by the replay of the engine's arithmetic)."""
    spread = restitution_spread(params.restitution_input, params)
    return {
        "scene": params.name,
        "N": params.N,
        "restitution": params.restitution,
        "disk_mass": params.mass,
        "wall_mu": params.wall_mu,
        "dt": params.dt,
        "restitution_input": params.restitution_input,
        "e_eff_min": min(spread),
        "e_eff_max": max(spread),
    }


def engine_cpu(engine: str) -> float:
    """CPU seconds used so far by the engine's processes: the finished child processes, and
    for an in-process engine (box2d) this process itself, else its CPU/wall would read 0."""
    own = time.process_time() if engines.spec(engine).module else 0.0
    return children_cpu() + own


def run_pour(
    spec: CellSpec,
    seed: int,
    work: Path,
    keep_failed: Path | None = None,
    keep: Path | None = None,
) -> PourResult:
    """A fresh pour (seed) tapped spec.taps times at spec's knobs by the project's runner.

    A pour the engine cannot finish (EngineError: not settled, an invariant broken, a crash)
    is a result with `failure` set; its engine directory is moved to keep_failed if given. A
    finished pour's outputs (taps.parquet, the engine log, the settled dump, ...) are moved to
    `keep` if given, else deleted. Errors of the study itself (a bad knob, a missing engine)
    are raised.
    """
    params = deck_parameters(spec, seed)
    facts = deck_facts(params)
    if spec.box2d:  # Box2D steps at its own dt, not the soft deck's (module box2d_engine)
        facts["dt"] = float(spec.box2d["dt"])
    gammas = tap_intensities(spec, seed)
    work.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=f"seed{seed}-", dir=work))
    facts |= {"host": socket.gethostname(), "load_start": os.getloadavg()[0]}
    wall0, cpu0 = time.perf_counter(), engine_cpu(spec.knobs["engine"])
    try:
        taps = run_segment(
            params,
            gammas,
            scratch,
            engine=spec.knobs["engine"],
            progress_label=f"{spec.label()}, seed {seed}",
            engine_settings=spec.box2d or None,
        )
        failure = ""
        if keep is not None:
            shutil.rmtree(keep, ignore_errors=True)
            keep.parent.mkdir(parents=True, exist_ok=True)
            shutil.move(scratch, keep)
    except EngineError as exc:
        taps, failure = None, str(exc)
        if keep_failed is not None and (scratch / "failed").is_dir():
            shutil.rmtree(keep_failed, ignore_errors=True)
            keep_failed.parent.mkdir(parents=True, exist_ok=True)
            shutil.move(scratch / "failed", keep_failed)
    finally:
        facts |= {
            "wall_seconds": time.perf_counter() - wall0,
            "engine_cpu_seconds": engine_cpu(spec.knobs["engine"]) - cpu0,
        }
        shutil.rmtree(scratch, ignore_errors=True)
    return PourResult(taps=taps, facts=facts, failure=failure)


def check_engine(engine: str) -> str:
    """The engine's executable (EngineError naming the engine when it is missing)."""
    return engines.find(engine)


def engine_version(engine: str) -> str:
    """The engine's version line (informative; 'unknown' when it does not say)."""
    record = engines.spec(engine)
    if record.module:  # an in-process engine: its Python package's version
        try:
            version = metadata.version(record.python_package)
        except metadata.PackageNotFoundError:
            return "unknown"
        return f"{record.python_package} {version}"
    try:
        out = subprocess.run(
            [engines.find(engine), "-h"], capture_output=True, text=True, timeout=30
        ).stdout
    except Exception:  # noqa: BLE001 - the version is informative only
        return "unknown"
    return next((line.strip() for line in out.splitlines() if "Version" in line), "unknown")
