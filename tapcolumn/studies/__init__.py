"""The long studies as declarative sweeps that the workflow runs, resumes and summarises.

A study (config/studies.yaml, schema workflow/schemas/studies.schema.yaml) is settings x cells x
pours: every (setting, cell) is one job (workflow/rules/studies.smk) that runs fresh pours
through the project's one runner (the seam tapcolumn.studies.run) and appends one row per pour
to its cache (tapcolumn.studies.cache), so a stopped study resumes; adaptive plans (pours until
a target standard error) run their rounds inside the job (tapcolumn.studies.sweep decides from
the cache). Summaries are pure functions of the runs (analysis.studies).

    snakemake accuracy_cost --cores 2        # or paired_pours, cross_engine, engine_speed, ...
    python -m tapcolumn.studies store paired_pours   # its tables to data/studies/

Modules: spec (config -> CellSpec), sweep (which seeds next), cache (rows on disk), run (the
runner seam), cell (one cell's job), summarise (each target's files).
"""

from tapcolumn.studies.spec import CellSpec, PourPlan, Study, StudyError, load, validate

__all__ = ["CellSpec", "PourPlan", "Study", "StudyError", "load", "validate"]
