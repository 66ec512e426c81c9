# Validate the config once (one-line errors naming the field), then derive every target list.
import copy
from pathlib import Path

import yaml
from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from tapcolumn import config as tc_config
from tapcolumn import protocol as tc_protocol


# run on the submit host: cost independent of the study (tables and table figures load every tap)
localrules:
    all,
    figures,
    fig2_analytic,


# `from_tables: true` (command line only) rebuilds figures from stored tables: no engine rule
FROM_TABLES = bool(config.pop("from_tables", False))
try:
    STUDY = tc_config.validate(copy.deepcopy(config), source="config")
except tc_config.ConfigError as exc:
    raise WorkflowError(str(exc)) from None
validate(config, schema="../schemas/config.schema.yaml")

RUN = STUDY["run"]
RESULTS = f"results/{RUN}"
SNAPSHOT = f"{RESULTS}/config.yaml"


def write_snapshot(path: str, cfg: dict) -> None:
    """The study's config as jobs read it; rewritten only when it changes (keeps mtimes)."""
    text = yaml.safe_dump(cfg, sort_keys=True)
    target = Path(path)
    if not target.exists() or target.read_text() != text:
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text)


write_snapshot(SNAPSHOT, config)

SCENES = {s["name"]: s for s in STUDY["scenes"]}
CHAIN_DIR = f"{RESULTS}/chains/{{scene}}/{{kind}}/i{{instance}}"
SEGMENT_DIR = f"{CHAIN_DIR}/seg{{segment}}"
# outputs.settled_dumps: false deletes each segment's dump once its rows are parsed
SETTLED_DUMP = f"{SEGMENT_DIR}/settled.dump"
if not STUDY["outputs"]["settled_dumps"]:
    SETTLED_DUMP = temp(SETTLED_DUMP)


def chains():
    """(scene, kind, instance, n_segments) of every chain of the study."""
    out = []
    for name, scene in SCENES.items():
        for kind in tc_protocol.chain_kinds(STUDY, scene):
            n = tc_protocol.n_segments(kind, STUDY)
            for instance in range(STUDY["protocol"]["instances"]):
                out.append((name, kind, instance, n))
    return out


def all_rows():
    return [
        f"{RESULTS}/chains/{scene}/{kind}/i{instance}/seg{seg}/rows.parquet"
        for scene, kind, instance, n in chains()
        for seg in range(n)
    ]


def total_taps() -> int:
    return sum(len(tc_protocol.schedule(kind, STUDY)) for _, kind, _, _ in chains())


# the assembled tables hold every tap (list columns included): ~2.3 GB per million taps measured
TABLE_MEM_MB = 1000 + 3 * total_taps() // 1000


def previous_restart(wildcards):
    seg = int(wildcards.segment)
    if seg == 0:
        return []
    chain = f"{RESULTS}/chains/{wildcards.scene}/{wildcards.kind}/i{wildcards.instance}"
    return f"{chain}/seg{seg - 1}/final.restart"


FIGURES = [
    "fig1_columns",
    "fig2_analytic",
    "fig3_phi_gamma",
    "fig4_scaled",
    "fig6_fluctuations",
]
if STUDY["steady"]["widths"]:
    FIGURES += ["fig5_histograms", "flat_measure"]


def figure_options(figure: str) -> str:
    """Protocol facts a figure cannot read from the tables (e.g. the steady transient)."""
    steady = f"--option transient={STUDY['steady']['transient']}"
    if figure == "fig5_histograms":
        return steady + f" --option H={STUDY['steady']['widths'][0]}"
    if figure == "flat_measure":
        return steady
    return ""


# the animation: one tap at MOVIE_GAMMA of the first scene, from its first ramp segment's restart
MOVIE_GAMMA = 5.0
MOVIE_SCENE = STUDY["scenes"][0]["name"]
MOVIE_RESTART = (
    f"{RESULTS}/chains/{MOVIE_SCENE}/{tc_protocol.RAMP}/i0/seg0/final.restart"
)
MOVIE_DIR = f"{RESULTS}/movie"
# engine-made, so absent when rebuilding from tables; cheap (~10 s at the fast preset): default
MOVIE = [f"{RESULTS}/figures/tap_movie.gif", f"{MOVIE_DIR}/tap_movie_frames.png"]
# the config and the steps table as report entries
REPORT_TABLES = [f"{RESULTS}/report/config.yaml", f"{RESULTS}/report/steps.csv"]

ALL_TARGETS = (
    [f"{RESULTS}/taps.parquet", f"{RESULTS}/steps.parquet"]
    + [f"{RESULTS}/figures/{name}.png" for name in FIGURES]
    + REPORT_TABLES
    + ([] if FROM_TABLES else MOVIE)
)


wildcard_constraints:
    scene=r"[A-Za-z0-9_.+-]+",
    kind=r"ramp|steady-G[0-9.e+-]+",
    instance=r"\d+",
    segment=r"\d+",
