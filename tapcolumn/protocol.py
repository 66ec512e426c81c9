"""Tap schedules of the paper's protocols and their split into engine segments.

A chain is one scene x instance x kind ("ramp", or "steady-G<Gamma>"), a fixed sequence of taps
(instances 0 .. `instances(config, scene)` - 1, each seeded by `chain_seed` alone);
a segment is the slice of `taps_per_job` taps one engine process runs. Everything here is a pure
function of the config, so any job can recompute its slice of the schedule.
"""

from __future__ import annotations

import math
import zlib
from typing import Any

import numpy as np
import pandas as pd

RAMP = "ramp"
STEADY_PREFIX = "steady-G"


def ramp_gammas(gamma_max: float, gamma_min: float, gamma_step: float) -> list[float]:
    """Gamma of each step of the down-ramp: gamma_max, gamma_max - dG, ... down to >= gamma_min."""
    n = int(math.floor((gamma_max - gamma_min) / gamma_step + 1e-9)) + 1
    return [round(gamma_max - i * gamma_step, 10) for i in range(n)]


def ramp_schedule(protocol: dict[str, Any]) -> pd.DataFrame:
    """One row per tap of a ramp chain: tap, cycle, step, direction, gamma_nominal.

    Each cycle steps Gamma down from gamma_max to gamma_min and back up through the same values
    (the bottom value is tapped twice, once per direction), `taps_per_step` taps per step.
    """
    down = ramp_gammas(protocol["gamma_max"], protocol["gamma_min"], protocol["gamma_step"])
    per_cycle = [(g, "down") for g in down] + [(g, "up") for g in reversed(down)]
    k = protocol["taps_per_step"]
    rows = []
    step = 0
    for cycle in range(protocol["cycles"]):
        for gamma, direction in per_cycle:
            rows.append((cycle, step, direction, gamma))
            step += 1
    steps = pd.DataFrame(rows, columns=["cycle", "step", "direction", "gamma_nominal"])
    table = steps.loc[steps.index.repeat(k)].reset_index(drop=True)
    table.insert(0, "tap", np.arange(len(table), dtype=np.int64))
    return table


def steady_kind(gamma: float) -> str:
    return f"{STEADY_PREFIX}{gamma:g}"


def steady_schedule(gamma: float, steady: dict[str, Any]) -> pd.DataFrame:
    """A steady-state chain: `transient` + `taps` taps at one Gamma (cycle -1, step 0)."""
    n = steady["transient"] + steady["taps"]
    return pd.DataFrame(
        {
            "tap": np.arange(n, dtype=np.int64),
            "cycle": -1,
            "step": 0,
            "direction": "steady",
            "gamma_nominal": float(gamma),
        }
    )


def schedule(kind: str, config: dict[str, Any]) -> pd.DataFrame:
    if kind == RAMP:
        return ramp_schedule(config["protocol"])
    if kind.startswith(STEADY_PREFIX):
        return steady_schedule(float(kind.removeprefix(STEADY_PREFIX)), config["steady"])
    raise ValueError(f"unknown chain kind {kind!r}")


def n_segments(kind: str, config: dict[str, Any]) -> int:
    return math.ceil(len(schedule(kind, config)) / config["protocol"]["taps_per_job"])


def segment_slice(kind: str, config: dict[str, Any], segment: int) -> pd.DataFrame:
    per_job = config["protocol"]["taps_per_job"]
    table = schedule(kind, config)
    part = table.iloc[segment * per_job : (segment + 1) * per_job]
    if part.empty:
        raise ValueError(f"chain {kind} has no segment {segment}")
    return part.reset_index(drop=True)


def chain_kinds(config: dict[str, Any], scene: dict[str, Any]) -> list[str]:
    kinds = [RAMP]
    widths = {round(w, 6) for w in config["steady"]["widths"]}
    if round(scene["H"], 6) in widths:
        kinds += [steady_kind(g) for g in config["steady"]["gammas"]]
    return kinds


def instances(config: dict[str, Any], scene: dict[str, Any]) -> int:
    """Independent chains of each kind of a scene: its `engine_instances` for the run's engine,
    else its own `instances`, else protocol.instances."""
    by_engine = scene.get("engine_instances", {})
    count = by_engine.get(config.get("engine", "liggghts"), scene.get("instances"))
    # int(): the schema's integer admits 2.0, which range() does not
    return int(config["protocol"]["instances"] if count is None else count)


def chain_seed(base: int, scene_name: str, instance: int, kind: str) -> int:
    """Seed of a chain's pour and jitter, a stable function of (base, scene, instance, kind)."""
    return zlib.crc32(f"{base}/{scene_name}/{instance}/{kind}".encode()) + 1
