# The long studies (config/studies.yaml, schema workflow/schemas/studies.schema.yaml) as targets:
#   snakemake accuracy_cost | paired_pours | cross_engine | jitter_exploration | cost_vs_n
#             | engine_speed | hard_vs_soft | fig5_pours | studies
#             [--profile workflow/profiles/slurm]
# One job per (study, setting, cell) runs its pours through the workflow's runner and caches one
# row per pour (results/studies/<study>/cache/), so a stopped study resumes where it stopped;
# an adaptive plan runs its rounds inside that job (tapcolumn/studies/cell.py says why).
import shlex
import sys
from pathlib import Path

from snakemake.exceptions import WorkflowError

from tapcolumn.errors import TapcolumnError
from tapcolumn.studies import summarise as tc_summaries
from tapcolumn.studies import targets as tc_studies

try:
    STUDIES = tc_studies.load(STUDIES_OVERRIDES, root=Path(workflow.basedir))
except TapcolumnError as exc:
    raise WorkflowError(str(exc)) from None
STUDY_DIR = "results/studies/{study}"
# the studies' command with this Snakemake's own Python: no reliance on PATH
STUDIES_COMMAND = f"{shlex.quote(sys.executable)} -m tapcolumn.studies"


# A cell's spec and a study's record: rule outputs whose text is a parameter, so a dry run
# writes nothing and a changed setting reruns exactly its cells (params trigger).
rule study_cell_spec:
    output:
        f"{STUDY_DIR}/specs/{{setting}}/{{cell}}.json",
    log:
        f"{STUDY_DIR}/logs/specs/{{setting}}/{{cell}}.log",
    wildcard_constraints:
        study=r"[A-Za-z][A-Za-z0-9_]*",
        setting=r"[A-Za-z0-9_.+-]+",
        cell=r"[A-Za-z0-9_.+-]+",
    localrule: True
    params:
        text=lambda wc: tc_studies.cell_spec_text(
            STUDIES, wc.study, wc.setting, wc.cell
        ),
    run:
        Path(output[0]).write_text(params.text)


rule study_record:
    output:
        f"{STUDY_DIR}/study.json",
    log:
        f"{STUDY_DIR}/logs/record.log",
    wildcard_constraints:
        study=r"[A-Za-z][A-Za-z0-9_]*",
    localrule: True
    params:
        text=lambda wc: tc_studies.record_text(STUDIES, wc.study),
    run:
        Path(output[0]).write_text(params.text)


rule study_cell:
    input:
        f"{STUDY_DIR}/specs/{{setting}}/{{cell}}.json",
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
        mem_mb=lambda wc: tc_studies.study(STUDIES, wc.study).resources["mem_mb"],
        runtime=lambda wc: tc_studies.study(STUDIES, wc.study).resources["runtime"],
    params:
        studies=STUDIES_COMMAND,
        cache=f"{STUDY_DIR}/cache/{{setting}}/{{cell}}.csv",
        failed=f"{STUDY_DIR}/failed/{{setting}}/{{cell}}",
    shell:
        "{params.studies} run-cell --spec {input} --cache {params.cache}"
        " --failed {params.failed} --out {output} 2> {log}"


rule study_runs:
    input:
        lambda wc: tc_studies.cell_outputs(STUDIES, wc.study),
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
    params:
        studies=STUDIES_COMMAND,
    shell:
        "{params.studies} collect --out {output} {input} 2> {log}"


# One target per study summary, named as the study (cross_engine also reads its ablation).
# hard_vs_soft also reads paired_pours' runs table, but not as an input: the soft pours take
# hours, so its summary takes whichever table exists (tapcolumn.studies.summarise.SOFT_RUNS)
# and says which; rerun it (snakemake -R hard_vs_soft) once paired_pours has more pours.
for _target, _names in tc_summaries.STUDIES.items():

    rule:
        name:
            _target
        input:
            runs=[f"results/studies/{n}/runs.csv" for n in _names],
            record=f"results/studies/{_target}/study.json",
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
            studies=STUDIES_COMMAND,
            out=lambda wc, output: Path(output[0]).parent,
            walls=lambda wc, input: (
                f"--walls-runs {input.runs[1]}" if len(input.runs) > 1 else ""
            ),
            target=_target,
        shell:
            "{params.studies} summarise {params.target} --record {input.record}"
            " --runs {input.runs[0]} {params.walls} --out {params.out} 2> {log}"


rule studies:
    input:
        [
            f"results/studies/{t}/{tc_summaries.OUTPUTS[t][0]}"
            for t in tc_summaries.STUDIES
        ],
    localrule: True


# Fig. 5 for `make paper`: the study fig5_pours' stored pours (STORED_POURS) summarised again
# into the run's figures, with no engine.


rule fig5_pours_stored:
    input:
        runs=STORED_POURS,
        record="results/studies/fig5_pours/study.json",
    output:
        [
            f"{RESULTS}/figures/fig5_pours/{f}"
            for f in tc_summaries.OUTPUTS["fig5_pours"]
        ],
    log:
        f"{RESULTS}/logs/figures/fig5_pours.log",
    localrule: True
    resources:
        mem_mb=2000,
        runtime=30,
    params:
        studies=STUDIES_COMMAND,
        out=lambda wc, output: Path(output[0]).parent,
    shell:
        "{params.studies} summarise fig5_pours --record {input.record}"
        " --runs {input.runs} --out {params.out} 2> {log}"


# `make paper`: every figure and the claims from stored tables, with Fig. 5's stored pours
# when the study fig5_pours is stored.
rule paper:
    input:
        rules.figures.input,
        rules.paper_claims.output,
        (rules.fig5_pours_stored.output if Path(STORED_POURS).is_file() else []),
    localrule: True
