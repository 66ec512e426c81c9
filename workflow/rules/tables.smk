# Tidy tables every figure reads: all taps of all chains (two parquet datasets, scalar and list
# columns apart), and the per-Gamma-step averages; built one chain at a time (tapcolumn.tables).


if not FROM_TABLES:

    rule tables:
        input:
            config=SNAPSHOT,
            segments=[str(p) for p in tc_layout.segment_tables(STUDY, ROOT)],
        output:
            taps=directory(TABLES["taps"]),
            lists=directory(TABLES["taps_lists"]),
            steps=TABLES["steps"],
            timings=TABLES["timings"],
        log:
            f"{RESULTS}/logs/tables.log",
        threads: 1
        resources:
            mem_mb=TABLE_MEM_MB,
            runtime=30,
        params:
            tapcolumn=TAPCOLUMN,
            results=lambda wc, output: Path(output.taps).parent,
        shell:
            "{params.tapcolumn} tables --config {input.config} --results {params.results}"
            " --taps {output.taps} --lists {output.lists} --steps {output.steps}"
            " --timings {output.timings} 2> {log}"
