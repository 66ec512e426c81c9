# The engine stage: each job runs one segment of one chain, linked to the previous by its restart.
# Absent when rebuilding figures from stored tables (from_tables: true): no engine can start.


if not FROM_TABLES:

    rule simulate_segment:
        input:
            restart=previous_restart,
        output:
            restart=f"{SEGMENT_DIR}/final.restart",
            dump=SETTLED_DUMP,
            engine_log=f"{SEGMENT_DIR}/log.liggghts",
            taps=f"{SEGMENT_DIR}/taps.parquet",
        log:
            f"{RESULTS}/logs/simulate/{{scene}}/{{kind}}/i{{instance}}/seg{{segment}}.log",
        threads: 1
        resources:
            mem_mb=500,
            runtime=60,
        params:
            restart=lambda wc, input: (
                f"--restart {input.restart}" if input.restart else ""
            ),
            config=SNAPSHOT,
        shell:
            "tapcolumn segment --config {params.config} --scene {wildcards.scene}"
            " --kind {wildcards.kind} --instance {wildcards.instance} --segment {wildcards.segment}"
            " --out $(dirname {output.taps}) {params.restart} 2> {log}"

    rule parse_segment:
        input:
            dump=f"{SEGMENT_DIR}/settled.dump",
            engine_log=f"{SEGMENT_DIR}/log.liggghts",
        output:
            f"{SEGMENT_DIR}/rows.parquet",
        log:
            f"{RESULTS}/logs/parse/{{scene}}/{{kind}}/i{{instance}}/seg{{segment}}.log",
        threads: 1
        resources:
            mem_mb=500,
            runtime=10,
        params:
            config=SNAPSHOT,
        shell:
            "tapcolumn parse-segment --config {params.config} --scene {wildcards.scene}"
            " --kind {wildcards.kind} --instance {wildcards.instance} --segment {wildcards.segment}"
            " --dir $(dirname {input.dump}) --out {output} 2> {log}"

    # The animation's tap (rule tap_movie, figures.smk): one tap with every disk dumped.
    rule movie_tap:
        input:
            restart=MOVIE_RESTART,
        output:
            dump=f"{MOVIE_DIR}/movie.dump",
            taps=f"{MOVIE_DIR}/taps.parquet",
            engine_log=f"{MOVIE_DIR}/log.liggghts",
        log:
            f"{RESULTS}/logs/simulate/movie_tap.log",
        threads: 1
        resources:
            mem_mb=500,
            runtime=10,
        params:
            config=SNAPSHOT,
            scene=MOVIE_SCENE,
            gamma=MOVIE_GAMMA,
        shell:
            "tapcolumn movie --config {params.config} --scene {params.scene}"
            " --gamma {params.gamma} --restart {input.restart}"
            " --out $(dirname {output.dump}) 2> {log}"
