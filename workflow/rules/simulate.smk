# The engine stage: each job runs one segment of one chain, linked to the previous by its restart,
# and writes the segment's rows (chain columns included): nothing is parsed twice.
# Absent when rebuilding figures from stored tables (from_tables: true): no engine can start.


if not FROM_TABLES:
    from tapcolumn import resources as tc_resources
    from tapcolumn import segment as tc_segment

    SEGMENT_COSTS = tc_resources.SegmentCosts(STUDY)

    rule simulate_segment:
        input:
            config=SCENE_SNAPSHOT,
            restart=previous_restart,
        output:
            taps=SEGMENT_TAPS,
            restart=f"{SEGMENT_DIR}/final.restart",
            restart_check=f"{SEGMENT_DIR}/final.restart.check",
            engine_log=[
                f"{SEGMENT_DIR}/{name}"
                for name in tc_segment.kept_log(
                    STUDY["engine"], STUDY["outputs"]["engine_logs"]
                )
            ],
            deck=f"{SEGMENT_DIR}/in.tap",
            dump=(
                [f"{SEGMENT_DIR}/settled.dump"]
                if STUDY["outputs"]["settled_dumps"]
                else []
            ),
        log:
            str(
                tc_layout.segment_log(
                    ROOT, "{scene}", "{kind}", "{instance}", "{segment}"
                )
            ),
        threads: 1
        # from the segment's predicted engine time at its Gamma values (tapcolumn/resources.py),
        # so a Gamma = 20 segment at `accurate` asks for ~100 min and a Gamma = 1 one for ~10;
        # each retry (profile `retries`) asks for attempt x the time and +50 % memory
        resources:
            mem_mb=lambda wc, attempt: SEGMENT_COSTS.mem_mb(
                wc.scene, wc.kind, int(wc.segment), attempt
            ),
            runtime=lambda wc, attempt: SEGMENT_COSTS.runtime_minutes(
                wc.scene, wc.kind, int(wc.segment), attempt
            ),
        params:
            tapcolumn=TAPCOLUMN,
            restart=lambda wc, input: (
                f"--restart {input.restart}" if input.restart else ""
            ),
        shell:
            "{params.tapcolumn} segment --config {input.config} --scene {wildcards.scene}"
            " --kind {wildcards.kind} --instance {wildcards.instance} --segment {wildcards.segment}"
            " --out $(dirname {output.taps}) {params.restart} 2> {log}"

    # The animation's tap (rule tap_movie, figures.smk): one tap with every disk dumped.
    rule movie_tap:
        input:
            config=SNAPSHOT,
            restart=MOVIE_RESTART,
        output:
            dump=f"{MOVIE_DIR}/movie.dump",
            taps=f"{MOVIE_DIR}/taps.parquet",
            engine_log=f"{MOVIE_DIR}/{ENGINE_LOG}",
            # the rest of the one-tap segment it runs
            restart=f"{MOVIE_DIR}/final.restart",
            restart_check=f"{MOVIE_DIR}/final.restart.check",
            settled=f"{MOVIE_DIR}/settled.dump",
            deck=f"{MOVIE_DIR}/in.tap",
        log:
            f"{RESULTS}/logs/simulate/movie_tap.log",
        threads: 1
        resources:
            mem_mb=500,
            runtime=10,
        params:
            tapcolumn=TAPCOLUMN,
            scene=MOVIE_SCENE,
            gamma=MOVIE_GAMMA,
        shell:
            "{params.tapcolumn} movie --config {input.config} --scene {params.scene}"
            " --gamma {params.gamma} --restart {input.restart}"
            " --out $(dirname {output.dump}) 2> {log}"
