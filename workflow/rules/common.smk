# Validate the config once (one-line errors naming the field), then derive every target list.
import copy
import math
import shlex
import sys
from pathlib import Path

from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

try:
    import analysis
    from tapcolumn import claims as tc_claims
    from tapcolumn import config as tc_config
    from tapcolumn import engines as tc_engines
    from tapcolumn import layout as tc_layout
    from tapcolumn import protocol as tc_protocol
    from tapcolumn import stored as tc_stored
except ImportError as exc:
    raise WorkflowError(
        f"this Snakemake's Python ({sys.executable}) cannot import tapcolumn ({exc}): "
        "run `make venv` and start the workflow as .venv/bin/snakemake (or `make run`)"
    ) from None


# run on the submit host: cheap, or independent of the study's size
localrules:
    all,
    figures,
    fig2_analytic,
    study_config,
    scene_config,


# `from_tables` (command line only) rebuilds figures from stored tables: no engine rule. `true`:
# the run's own tables (results/<run>/); a directory: the tables stored there, e.g.
# data/reproduction (`make paper`, tapcolumn.stored)
_FROM_TABLES = config.pop("from_tables", False)
FROM_TABLES = _FROM_TABLES not in (False, "false", "False", None)
TABLES_DIR = (
    Path(_FROM_TABLES)
    if FROM_TABLES and _FROM_TABLES not in (True, "true", "True")
    else None
)
if TABLES_DIR is not None and not (TABLES_DIR / "steps.parquet").is_file():
    raise WorkflowError(
        f"from_tables={TABLES_DIR}: no stored tables there (no steps.parquet)"
    )
# `only_widths` and `only_mu` (command line only: one value or a list) keep the scenes of those
# widths / friction coefficients: one piece of a study run at a time (docs/reproduction.md). A
# scene's segments depend on its own share of the config only, so a piece's chains are the
# whole study's


def keep_scenes(key: str, field: str, default: float) -> None:
    wanted = config.pop(key, None)
    if wanted is None:
        return
    values = wanted if isinstance(wanted, list) else [wanted]
    try:
        values = [float(v) for v in values]
    except (TypeError, ValueError):
        raise WorkflowError(
            f"{key}={wanted}: not a number or a list of numbers"
        ) from None
    kept = [
        sc
        for sc in config.get("scenes", [])
        if any(
            math.isclose(float(sc.get(field, default)), v, rel_tol=1e-9) for v in values
        )
    ]
    if not kept:
        raise WorkflowError(f"{key}={wanted}: no scene of the config has that {field}")
    config["scenes"] = kept


keep_scenes("only_widths", "H", -1.0)
keep_scenes("only_mu", "mu", 0.5)


def instance_list(wanted) -> list[int]:
    """only_instances from the command line: k, a list of k, or a range "a-b" (both kept)."""
    text = str(wanted).strip()
    first, dash, last = text.partition("-")
    try:
        if isinstance(wanted, list):
            return [int(v) for v in wanted]
        if dash:
            return list(range(int(first), int(last) + 1))
        return [int(text)]
    except (TypeError, ValueError):
        raise WorkflowError(
            f"only_instances={wanted}: not an instance, a list of them or a range a-b"
        ) from None


if "only_instances" in config:
    config["only_instances"] = instance_list(config["only_instances"])
# a --configfile's `studies:` section replaces those studies of config/studies.yaml (studies.smk)
STUDIES_OVERRIDES = config.pop("studies", {})
try:
    STUDY = tc_config.validate(copy.deepcopy(config), source="config")
    SNAPSHOT_CONFIG = tc_config.snapshot(config, source="config")
except tc_config.ConfigError as exc:
    raise WorkflowError(str(exc)) from None
validate(config, schema="../schemas/config.schema.yaml")

# the project's command with this Snakemake's own Python: no reliance on PATH
TAPCOLUMN = f"{shlex.quote(sys.executable)} -m tapcolumn"

RUN = STUDY["run"]
ROOT = tc_layout.run_dir(RUN)
RESULTS = str(ROOT)
SNAPSHOT = str(tc_layout.run_config(ROOT))
SCENE_SNAPSHOT = str(tc_layout.scene_config(ROOT, "{scene}"))
SEGMENT_DIR = str(
    tc_layout.segment_dir(ROOT, "{scene}", "{kind}", "{instance}", "{segment}")
)
SEGMENT_TAPS = f"{SEGMENT_DIR}/{tc_layout.SEGMENT_TAPS}"
ENGINE_LOG = tc_engines.spec(STUDY["engine"]).log_name
# figures and claims are made anew when the analysis code changes (an input: its mtime)
ANALYSIS_CODE = sorted(str(p) for p in Path(analysis.__file__).parent.rglob("*.py"))
# what made the tables the figures and claims read: a stored copy records it (origin.yaml), a
# run's own tables are this config's
try:
    TABLES_ORIGIN = (
        tc_stored.read_origin(TABLES_DIR)
        if TABLES_DIR is not None
        else {k: str(STUDY[k]) for k in tc_stored.ORIGIN_KEYS}
    )
except tc_stored.TapcolumnError as exc:
    raise WorkflowError(str(exc)) from None
# the study fig5_pours' pours and steady states as stored in the data folder (studies.smk):
# Fig. 5's claims and figure for `make paper`
STORED_POURS = str(tc_layout.STORED_POURS)
STORED_STEADY = str(tc_layout.STORED_STEADY)
SCENES = {s["name"]: s for s in STUDY["scenes"]}
CHAINS = list(tc_layout.chains(STUDY))
if not CHAINS:
    raise WorkflowError(
        f"only_instances={config.get('only_instances')}: no chain of the config has those instances"
    )


def scene_snapshot_text(wildcards) -> str:
    """One scene's share of the study: its segments re-run when (and only when) it changes."""
    return tc_config.dump(tc_config.scene_share(SNAPSHOT_CONFIG, wildcards.scene))


def total_taps() -> int:
    return sum(len(tc_protocol.schedule(c.kind, STUDY)) for c in CHAINS)


# tables and figures read one chain (or partition) at a time: bounded at any scale. Measured
# (benchmarks/scale.py, synthetic rows): tables 516 MB peak at paper.yaml's 7.6 M taps and 514 MB
# at twice its instances; each figure at most 411 MB
TABLE_MEM_MB = 2000


def previous_restart(wildcards):
    seg = int(wildcards.segment)
    if seg == 0:
        return []
    chain = tc_layout.chain_dir(
        ROOT, wildcards.scene, wildcards.kind, wildcards.instance
    )
    return str(chain / f"seg{seg - 1}" / "final.restart")


FIGURES = [
    "fig1_columns",
    "fig2_analytic",
    "fig3_phi_gamma",
    "fig4_scaled",
    "fig6_fluctuations",
]
if STUDY["steady"]["widths"]:
    FIGURES += ["fig5_histograms", "flat_measure"]
# the traces behind the step means, and the engine's cost per tap (figures.smk, TRACE_FIGURES);
# stored tables without timings.parquet (from_tables) give no cost figure
FIGURES += ["phi_trace"]
if not FROM_TABLES or tc_layout.table(TABLES_DIR or ROOT, "timings").exists():
    FIGURES += ["cost_per_gamma"]
# tables a figure writes beside its png and pdf (analysis.figures)
FIGURE_TABLES = {"fig5_histograms": [".csv"], "flat_measure": [".csv"]}


def figure_options(figure: str) -> str:
    """Protocol facts a figure cannot read from the tables (e.g. the steady transient)."""
    steady = f"--option transient={STUDY['steady']['transient']}"
    if figure == "fig5_histograms":
        return steady + f" --option H={STUDY['steady']['widths'][0]}"
    if figure == "flat_measure":
        return steady
    if figure == "fig6_fluctuations":
        return f"--option pool={STUDY['analysis']['fluctuations_pool']}"
    return ""


# the animation: one tap at MOVIE_GAMMA of the first scene, from its first ramp segment's restart
MOVIE_GAMMA = 5.0
MOVIE_SCENE = STUDY["scenes"][0]["name"]
MOVIE_RESTART = str(
    tc_layout.segment_dir(ROOT, MOVIE_SCENE, tc_protocol.RAMP, 0, 0) / "final.restart"
)
MOVIE_DIR = f"{RESULTS}/movie"
# engine-made, so absent when rebuilding from tables; cheap (~10 s at the fast preset): default
MOVIE = [f"{RESULTS}/figures/tap_movie.gif", f"{MOVIE_DIR}/tap_movie_frames.png"]
# the config and the steps table as report entries
REPORT_TABLES = [f"{RESULTS}/report/config.yaml", f"{RESULTS}/report/steps.csv"]
TABLES = {
    name: str(tc_layout.table(TABLES_DIR or ROOT, name)) for name in tc_layout.TABLES
}

# the tables each figure reads (its module's READS; tests/test_tables.py keeps them equal): Figs.
# 3, 4, 6 the steps only; Fig. 1 also the list columns, of its chosen taps only
FIGURE_READS = {
    "fig1_columns": ["taps", "taps_lists"],
    "fig3_phi_gamma": ["steps"],
    "fig4_scaled": ["steps"],
    "fig5_histograms": ["taps"],
    "fig6_fluctuations": ["steps"],
    "flat_measure": ["taps"],
}
FIGURE_FLAGS = {"taps": "--taps", "taps_lists": "--lists", "steps": "--steps"}
# stored tables of the one-file format (taps.parquet a file, list columns inside): no lists input
ONE_FILE_TAPS = FROM_TABLES and Path(TABLES["taps"]).is_file()


def figure_inputs(figure: str) -> dict[str, str]:
    names = FIGURE_READS.get(figure, ["taps", "steps"])
    return {n: TABLES[n] for n in names if not (n == "taps_lists" and ONE_FILE_TAPS)}


def figure_table_flags(wildcards, input) -> str:
    return " ".join(
        f"{FIGURE_FLAGS[k]} {shlex.quote(str(v))}"
        for k, v in input.items()
        if k in FIGURE_FLAGS
    )


ALL_TARGETS = (
    [TABLES["taps"], TABLES["steps"]]
    + [f"{RESULTS}/figures/{name}.png" for name in FIGURES]
    + REPORT_TABLES
    + ([] if FROM_TABLES else MOVIE)
)


wildcard_constraints:
    scene=r"[A-Za-z0-9_.+-]+",
    kind=r"ramp|steady-G[0-9.e+-]+",
    instance=r"\d+",
    segment=r"\d+",
