"""One segment of a chain: its study, deck physics, slice of the schedule and chain columns.

A chain is scene x kind x instance (tapcolumn.protocol); the job that runs a segment derives all
of it from the config, so any segment can run on any node from the config and its restart.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tapcolumn import config as cfg
from tapcolumn import protocol, scene
from tapcolumn.deck import DeckPhysics
from tapcolumn.errors import TapcolumnError

SCHEDULE_COLUMNS = ["tap", "cycle", "step", "direction", "gamma_nominal"]


def jittered(gammas: list[float], eps: float, seed: int) -> list[float]:
    """Gamma (1 + eps xi), xi ~ N(0, 1), clipped at 0; eps = 0 returns the nominal values."""
    if eps <= 0:
        return list(gammas)
    rng = np.random.default_rng(seed)
    xi = rng.standard_normal(len(gammas))
    return [max(0.0, g * (1.0 + eps * x)) for g, x in zip(gammas, xi, strict=True)]


@dataclass(frozen=True)
class Segment:
    """Everything one engine job needs, derived from the config alone."""

    config: dict[str, Any]
    scene: dict[str, Any]
    kind: str
    instance: int
    index: int
    physics: DeckPhysics
    schedule: pd.DataFrame  # the segment's taps: SCHEDULE_COLUMNS + gamma_applied

    @property
    def label(self) -> str:
        return f"{self.scene['name']} {self.kind} instance {self.instance} segment {self.index}"

    def chain_columns(self, rows: pd.DataFrame) -> pd.DataFrame:
        """The engine's per-tap rows with the chain's columns and the schedule's joined in."""
        if rows.tap.tolist() != self.schedule.tap.tolist():
            raise TapcolumnError(
                f"{self.label}: taps {rows.tap.min()}-{rows.tap.max()} do not match the schedule"
            )
        chain = {
            "run": self.config["run"],
            "protocol": "ramp" if self.kind == protocol.RAMP else "steady",
            "kind": self.kind,
            "frictional": self.scene["frictional"],
            "instance": self.instance,
            "segment": self.index,
        }
        return rows.assign(**chain).merge(self.schedule[SCHEDULE_COLUMNS], on="tap", how="left")


def segment(config_path: Path, scene_name: str, kind: str, instance: int, index: int) -> Segment:
    """The segment `index` of chain (scene, kind, instance) of the study in `config_path`."""
    config = cfg.load(config_path)
    sc = cfg.scene_by_name(config, scene_name)
    # no upper bound: a segment reads its scene's share, which has no instance count (instance
    # k is the same chain whatever the count; the workflow asks for the ones it has)
    if instance < 0:
        raise TapcolumnError(f"--instance = {instance} is out of range: must be >= 0")
    try:
        part = protocol.segment_slice(kind, config, index)
    except ValueError as exc:
        raise TapcolumnError(str(exc)) from None
    seed = protocol.chain_seed(config["protocol"]["seed"], sc["name"], instance, kind)
    gammas = jittered(
        part.gamma_nominal.tolist(), sc.get("gamma_jitter", 0.0), seed * 1000003 + index
    )
    # time_step segment: dt for the taps this segment applies, not for the config's hardest
    physics = scene.deck_physics(
        sc, config, seed=seed, gamma_max=scene.time_step_gamma(config, gammas)
    )
    return Segment(config, sc, kind, instance, index, physics, part.assign(gamma_applied=gammas))
