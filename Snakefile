# tapcolumn: tapping of narrow 2D granular columns vs the exact Edwards ensemble.
# This file is a table of contents; each stage lives in workflow/rules/.
from snakemake.utils import min_version

min_version("9.0")


# The default study, only when no --configfile is given: a --configfile study is that file plus
# the schema's defaults, never mixed with the default study's keys.
if not workflow.overwrite_configfiles:

    configfile: f"{workflow.basedir}/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/config.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/tables.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/studies.smk"


rule all:
    default_target: True
    input:
        ALL_TARGETS,
