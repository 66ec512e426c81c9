# Tidy tables every figure reads: all taps of all chains, and the per-Gamma-step averages.


if not FROM_TABLES:

    rule tables:
        input:
            rows=all_rows(),
        output:
            taps=f"{RESULTS}/taps.parquet",
            steps=f"{RESULTS}/steps.parquet",
            timings=f"{RESULTS}/timings.parquet",
        log:
            f"{RESULTS}/logs/tables.log",
        threads: 1
        resources:
            mem_mb=TABLE_MEM_MB,
            runtime=30,
        params:
            config=SNAPSHOT,
            results=RESULTS,
        shell:
            "tapcolumn tables --config {params.config} --results {params.results}"
            " --taps {output.taps} --steps {output.steps} --timings {output.timings} 2> {log}"
