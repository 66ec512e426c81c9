"""Where a run's files live: the one description of the results layout.

The workflow's rules (workflow/rules/*.smk) and the command line both build their paths here, so
a segment the rules wrote is the segment the tables command reads. Every path is relative to the
working directory (the repository, for the workflow).

    results/<run>/config.yaml                        the study's config as jobs read it
    results/<run>/chains/<scene>/config.yaml         one scene's share of it (its segments' input)
    results/<run>/chains/<scene>/<kind>/i<k>/seg<s>/ one engine segment: deck, log, dump, restart,
                                                     taps.parquet (its rows, chain columns included)
    results/<run>/logs/simulate/<scene>/<kind>/i<k>/seg<s>.log   a segment job's log (its wall time)
    results/<run>/taps.parquet/                      the taps' scalar columns: a parquet dataset,
                                                     <protocol>/<scene>/<kind>/part-0.parquet
                                                     (one row group per chain; tapcolumn.tables)
    results/<run>/taps_lists.parquet/                their list columns (heights, xs), same layout
    results/<run>/{steps,timings}.parquet            the per-step and engine-cost tables
    results/<run>/figures/                           the figures
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tapcolumn import protocol

RESULTS = Path("results")
CONFIG_FILE = "config.yaml"  # a run's (or a scene's) config as its jobs read it
SEGMENT_TAPS = "taps.parquet"  # a segment's rows; its presence marks the segment finished
TABLES = ("taps", "taps_lists", "steps", "timings")
DATASETS = ("taps", "taps_lists")  # directories of parquet files, the others single files
# the study fig5_pours' pours and steady states as stored in the data folder (`make paper`)
STORED_POURS = Path("data/studies/fig5_pours_runs.csv")
STORED_STEADY = Path("data/studies/fig5_pours.csv")

# Path parts may be Snakemake wildcards ("{scene}"), so the rules' patterns come from here too.
Part = str | int


def run_dir(run: str, results: Path = RESULTS) -> Path:
    """results/<run>: the root of every other path of the run."""
    return results / run


def run_config(root: Path) -> Path:
    return root / CONFIG_FILE


def table(root: Path, name: str) -> Path:
    """results/<run>/<name>.parquet for name in TABLES (a directory for name in DATASETS)."""
    if name not in TABLES:
        raise ValueError(f"table {name!r} is not one of {', '.join(TABLES)}")
    return root / f"{name}.parquet"


def scene_dir(root: Path, scene: Part) -> Path:
    return root / "chains" / str(scene)


def scene_config(root: Path, scene: Part) -> Path:
    return scene_dir(root, scene) / CONFIG_FILE


def chain_dir(root: Path, scene: Part, kind: Part, instance: Part) -> Path:
    return scene_dir(root, scene) / str(kind) / f"i{instance}"


def segment_dir(root: Path, scene: Part, kind: Part, instance: Part, segment: Part) -> Path:
    return chain_dir(root, scene, kind, instance) / f"seg{segment}"


def segment_log(root: Path, scene: Part, kind: Part, instance: Part, segment: Part) -> Path:
    """The log of a segment's job: its progress lines and, last, its taps and wall time."""
    chain = root / "logs" / "simulate" / str(scene) / str(kind) / f"i{instance}"
    return chain / f"seg{segment}.log"


@dataclass(frozen=True)
class Chain:
    """One chain of a study: scene x kind x instance, split into n_segments engine segments."""

    scene: str
    kind: str
    instance: int
    n_segments: int


def chains(config: dict[str, Any]) -> Iterator[Chain]:
    """Every chain of a validated config, in the order of its scenes (each its own instances, or
    those of them in `only_instances`)."""
    kept = config.get("only_instances")
    for sc in config["scenes"]:
        for kind in protocol.chain_kinds(config, sc):
            n = protocol.n_segments(kind, config)
            for instance in range(protocol.instances(config, sc)):
                if kept is None or instance in kept:
                    yield Chain(sc["name"], kind, instance, n)


def segment_tables(config: dict[str, Any], root: Path) -> list[Path]:
    """taps.parquet of every segment of every chain of a config (the tables rule's inputs)."""
    return [
        segment_dir(root, c.scene, c.kind, c.instance, s) / SEGMENT_TAPS
        for c in chains(config)
        for s in range(c.n_segments)
    ]
