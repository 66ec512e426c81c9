# Tidy tables every figure reads: all taps of all chains, and the per-Gamma-step averages.


if not FROM_TABLES:

    rule tables:
        input:
            rows=all_rows(),
        output:
            taps=RESULTS + "/taps.parquet",
            steps=RESULTS + "/steps.parquet",
            timings=RESULTS + "/timings.parquet",
        log:
            RESULTS + "/logs/tables.log",
        threads: 1
        resources:
            mem_mb=TABLE_MEM_MB,
            runtime=30,
        params:
            config=SNAPSHOT,
        shell:
            "tapcolumn tables --config {params.config} --results {RESULTS}"
            " --taps {output.taps} --steps {output.steps} --timings {output.timings} 2> {log}"
