# The study's config as a rule output: each job reads the share it depends on.


# The study as its jobs read it (defaults filled): a rule output, not a file written while
# the Snakefile is parsed, so a dry run or --lint writes nothing.
rule study_config:
    output:
        SNAPSHOT,
    log:
        f"{RESULTS}/logs/config/study.log",
    params:
        text=tc_config.dump(SNAPSHOT_CONFIG),
    run:
        Path(output[0]).write_text(params.text)


rule scene_config:
    output:
        SCENE_SNAPSHOT,
    log:
        f"{RESULTS}/logs/config/{{scene}}.log",
    params:
        text=scene_snapshot_text,
    run:
        Path(output[0]).write_text(params.text)
