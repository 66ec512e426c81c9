# Figures: each reads only the stored tables (or nothing, for the analytic Fig. 2).


rule fig2_analytic:
    output:
        png=report(
            RESULTS + "/figures/fig2_analytic.png",
            caption="../report/fig2_analytic.rst",
            category="Figures",
        ),
        pdf=RESULTS + "/figures/fig2_analytic.pdf",
    log:
        RESULTS + "/logs/figures/fig2_analytic.log",
    shell:
        "tapcolumn figure fig2_analytic --out {RESULTS}/figures/fig2_analytic 2> {log}"


# One rule per table figure: a report caption cannot contain wildcards, so the figures that
# read the tables are rules of their own (same command), each with its caption file.
TABLE_FIGURES = [
    "fig1_columns",
    "fig3_phi_gamma",
    "fig4_scaled",
    "fig5_histograms",
    "fig6_fluctuations",
    "flat_measure",
]

for _figure in TABLE_FIGURES:

    rule:
        name:
            f"table_figure_{_figure}"
        input:
            taps=RESULTS + "/taps.parquet",
            steps=RESULTS + "/steps.parquet",
        output:
            png=report(
                RESULTS + f"/figures/{_figure}.png",
                caption=f"../report/{_figure}.rst",
                category="Figures",
            ),
            pdf=RESULTS + f"/figures/{_figure}.pdf",
        log:
            RESULTS + f"/logs/figures/{_figure}.log",
        resources:
            mem_mb=TABLE_MEM_MB,
            runtime=30,
        params:
            figure=_figure,
            options=figure_options(_figure),
        shell:
            "tapcolumn figure {params.figure} --taps {input.taps} --steps {input.steps}"
            " --out {RESULTS}/figures/{params.figure} {params.options} 2> {log}"


rule figures:
    input:
        [f"{RESULTS}/figures/{name}.png" for name in FIGURES],


# The config and the per-step table, for the report (tables only: runs from stored tables too).
rule report_tables:
    input:
        config=SNAPSHOT,
        steps=RESULTS + "/steps.parquet",
    output:
        config=report(
            RESULTS + "/report/config.yaml",
            caption="../report/config.rst",
            category="Tables",
        ),
        steps=report(
            RESULTS + "/report/steps.csv",
            caption="../report/steps.rst",
            category="Tables",
        ),
    run:
        import shutil
        import pandas as pd

        shutil.copyfile(input.config, output.config)
        pd.read_parquet(input.steps).to_csv(output.steps, index=False)


if not FROM_TABLES:

    # One tap at Gamma = MOVIE_GAMMA from the engine's movie dump (rule movie_tap, simulate.smk).
    rule tap_movie:
        input:
            dump=MOVIE_DIR + "/movie.dump",
            taps=MOVIE_DIR + "/taps.parquet",
            engine_log=MOVIE_DIR + "/log.liggghts",
        output:
            gif=report(
                RESULTS + "/figures/tap_movie.gif",
                caption="../report/tap_movie.rst",
                category="Figures",
                subcategory="Animation",
            ),
            strip=report(
                MOVIE_DIR + "/tap_movie_frames.png",
                caption="../report/tap_movie_frames.rst",
                category="Figures",
                subcategory="Animation",
            ),
        log:
            RESULTS + "/logs/figures/tap_movie.log",
        shell:
            "tapcolumn figure tap_movie --taps {input.taps} --out {RESULTS}/figures/tap_movie"
            " --option movie={input.dump} --option strip={output.strip} 2> {log}"
