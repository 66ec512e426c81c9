# The long studies (config/studies.yaml, schema workflow/schemas/studies.schema.yaml) as targets:
#   snakemake accuracy_cost | paired_pours | cross_engine | jitter_exploration | cost_vs_n
#             | engine_speed   [--profile workflow/profiles/slurm]
# One job per (study, setting, cell) runs its pours through the workflow's runner and caches one
# row per pour (results/studies/<study>/cache/), so a stopped study resumes where it stopped;
# an adaptive plan runs its rounds inside that job (tapcolumn/studies/cell.py says why).
# Included before common.smk: it takes its `studies` section out of the config first.
from pathlib import Path

from snakemake.exceptions import WorkflowError

from tapcolumn import config as tc_config
from tapcolumn.errors import TapcolumnError
from tapcolumn.studies import spec as tc_study
from tapcolumn.studies import summarise as tc_summaries

# a --configfile with a `studies:` section replaces those studies of config/studies.yaml
_study_overrides = config.pop("studies", {})
_study_source = str(tc_study.DEFAULT_PATH) + (" + --configfile" if _study_overrides else "")
try:
    _study_raw = tc_config.read_yaml(tc_study.DEFAULT_PATH)
    _study_raw["studies"].update(_study_overrides or {})
    STUDIES = tc_study.validate(
        _study_raw, source=_study_source, root=Path(workflow.basedir)
    )
except TapcolumnError as exc:
    raise WorkflowError(str(exc)) from None
STUDY_DIR = "results/studies/{study}"


def study(name):
    if name not in STUDIES:
        raise WorkflowError(f"no study {name!r} (studies: {', '.join(STUDIES)})")
    return STUDIES[name]


def study_cell_spec(wildcards):
    """The cell's spec file, (re)written when it changes: a changed setting reruns its cells."""
    spec = study(wildcards.study).cell(wildcards.setting, wildcards.cell)
    path = tc_study.cell_spec_path(wildcards.study, wildcards.setting, wildcards.cell)
    tc_study.write_if_changed(path, tc_study.dump(spec.to_dict()))
    return path


def study_cells(name):
    return [
        f"results/studies/{name}/cells/{c.setting}/{c.cell}.parquet"
        for c in study(name).cells
    ]


def study_record(name):
    path = f"results/studies/{name}/study.json"
    text = tc_study.dump(tc_study.study_record(study(name)))
    tc_study.write_if_changed(path, text)
    return path


rule study_cell:
    input:
        study_cell_spec,
    output:
        f"{STUDY_DIR}/cells/{{setting}}/{{cell}}.parquet",
    log:
        f"{STUDY_DIR}/logs/{{setting}}/{{cell}}.log",
    wildcard_constraints:
        study=r"[A-Za-z][A-Za-z0-9_]*",
        setting=r"[A-Za-z0-9_.+-]+",
        cell=r"[A-Za-z0-9_.+-]+",
    threads: 1
    resources:
        mem_mb=lambda wc: study(wc.study).resources["mem_mb"],
        runtime=lambda wc: study(wc.study).resources["runtime"],
    params:
        cache=f"{STUDY_DIR}/cache/{{setting}}/{{cell}}.csv",
        failed=f"{STUDY_DIR}/failed/{{setting}}/{{cell}}",
    shell:
        "python -m tapcolumn.studies run-cell --spec {input} --cache {params.cache}"
        " --failed {params.failed} --out {output} 2> {log}"


rule study_runs:
    input:
        lambda wc: study_cells(wc.study),
    output:
        f"{STUDY_DIR}/runs.csv",
    log:
        f"{STUDY_DIR}/logs/runs.log",
    wildcard_constraints:
        study=r"[A-Za-z][A-Za-z0-9_]*",
    localrule: True
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    shell:
        "python -m tapcolumn.studies collect --out {output} {input} 2> {log}"


# One target per study summary, named as the study (cross_engine also reads its ablation).
for _target, _names in tc_summaries.STUDIES.items():

    rule:
        name:
            _target
        input:
            runs=[f"results/studies/{n}/runs.csv" for n in _names],
            record=lambda wc, t=_target: study_record(t),
        output:
            [f"results/studies/{_target}/{f}" for f in tc_summaries.OUTPUTS[_target]],
        log:
            f"results/studies/{_target}/logs/summary.log",
        localrule: True
        threads: 1
        resources:
            mem_mb=2000,
            runtime=30,
        params:
            out=f"results/studies/{_target}",
            walls=(
                f"--walls-runs results/studies/{_names[1]}/runs.csv"
                if len(_names) > 1
                else ""
            ),
            target=_target,
        shell:
            "python -m tapcolumn.studies summarise {params.target} --record {input.record}"
            " --runs {input.runs[0]} {params.walls} --out {params.out} 2> {log}"


rule studies:
    input:
        [
            f"results/studies/{t}/{tc_summaries.OUTPUTS[t][0]}"
            for t in tc_summaries.STUDIES
        ],
    localrule: True
