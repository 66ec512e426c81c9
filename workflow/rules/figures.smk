# Figures: each reads only the stored tables (or nothing, for the analytic Fig. 2).


rule fig2_analytic:
    output:
        png=report(
            f"{RESULTS}/figures/fig2_analytic.png",
            caption="../report/fig2_analytic.rst",
            category="Figures",
        ),
        pdf=f"{RESULTS}/figures/fig2_analytic.pdf",
    log:
        f"{RESULTS}/logs/figures/fig2_analytic.log",
    params:
        tapcolumn=TAPCOLUMN,
        stem=lambda wc, output: output.png.removesuffix(".png"),
    shell:
        "{params.tapcolumn} figure fig2_analytic --out {params.stem} 2> {log}"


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

for _figure in [f for f in TABLE_FIGURES if f in FIGURES]:

    rule:
        name:
            f"table_figure_{_figure}"
        input:
            **figure_inputs(_figure),
            code=ANALYSIS_CODE,
        output:
            png=report(
                f"{RESULTS}/figures/{_figure}.png",
                caption=f"../report/{_figure}.rst",
                category="Figures",
            ),
            pdf=f"{RESULTS}/figures/{_figure}.pdf",
            tables=[
                f"{RESULTS}/figures/{_figure}{suffix}"
                for suffix in FIGURE_TABLES.get(_figure, [])
            ],
        log:
            f"{RESULTS}/logs/figures/{_figure}.log",
        resources:
            mem_mb=TABLE_MEM_MB,
            runtime=30,
        params:
            tapcolumn=TAPCOLUMN,
            figure=_figure,
            tables=figure_table_flags,
            options=figure_options(_figure),
            stem=lambda wc, output: output.png.removesuffix(".png"),
        shell:
            "{params.tapcolumn} figure {params.figure} {params.tables}"
            " --out {params.stem} {params.options} 2> {log}"


rule figures:
    input:
        [f"{RESULTS}/figures/{name}.png" for name in FIGURES],


# The paper's claims measured on the ramp (docs/reproduction.md): tables only, so `make paper`
# rebuilds it from the stored copy too. Fig. 5's claims come from the stored steady states of
# the study fig5_pours, in the setting of the engine and preset that made the ramp's tables
# (none if not stored).
STEADY_SETTING = tc_claims.steady_setting(TABLES_ORIGIN)
STEADY_INPUT = [STORED_STEADY] if Path(STORED_STEADY).is_file() else []


rule paper_claims:
    input:
        STEADY_INPUT,
        code=ANALYSIS_CODE,
        steps=TABLES["steps"],
        taps=TABLES["taps"],
    output:
        md=f"{RESULTS}/claims.md",
        csv=f"{RESULTS}/claims.csv",
    log:
        f"{RESULTS}/logs/claims.log",
    resources:
        mem_mb=TABLE_MEM_MB,
        runtime=30,
    params:
        tapcolumn=TAPCOLUMN,
        stem=lambda wc, output: output.md.removesuffix(".md"),
        steady=(
            f"--steady {STORED_STEADY} --setting {STEADY_SETTING}"
            if STEADY_INPUT
            else ""
        ),
    shell:
        "{params.tapcolumn} claims --steps {input.steps} --taps {input.taps}"
        " --out {params.stem} {params.steady} 2> {log}"


# The config and the per-step table, for the report (tables only: runs from stored tables too).
rule report_tables:
    input:
        config=SNAPSHOT,
        steps=TABLES["steps"],
    output:
        config=report(
            f"{RESULTS}/report/config.yaml",
            caption="../report/config.rst",
            category="Tables",
        ),
        steps=report(
            f"{RESULTS}/report/steps.csv",
            caption="../report/steps.rst",
            category="Tables",
        ),
    log:
        f"{RESULTS}/logs/report_tables.log",
    run:
        import shutil
        import pandas as pd

        shutil.copyfile(input.config, output.config)
        pd.read_parquet(input.steps).to_csv(output.steps, index=False)


if not FROM_TABLES:

    # One tap at Gamma = MOVIE_GAMMA from the engine's movie dump (rule movie_tap, simulate.smk).
    rule tap_movie:
        input:
            dump=f"{MOVIE_DIR}/movie.dump",
            taps=f"{MOVIE_DIR}/taps.parquet",
            engine_log=f"{MOVIE_DIR}/{ENGINE_LOG}",
        output:
            gif=report(
                f"{RESULTS}/figures/tap_movie.gif",
                caption="../report/tap_movie.rst",
                category="Figures",
                subcategory="Animation",
            ),
            strip=report(
                f"{MOVIE_DIR}/tap_movie_frames.png",
                caption="../report/tap_movie_frames.rst",
                category="Figures",
                subcategory="Animation",
            ),
        log:
            f"{RESULTS}/logs/figures/tap_movie.log",
        params:
            tapcolumn=TAPCOLUMN,
            stem=lambda wc, output: output.gif.removesuffix(".gif"),
        shell:
            "{params.tapcolumn} figure tap_movie --taps {input.taps} --out {params.stem}"
            " --option movie={input.dump} --option log={input.engine_log}"
            " --option strip={output.strip} 2> {log}"


# The progress figures read their tables' files themselves, and only the columns they draw
# (analysis.figures.phi_trace / cost_per_gamma): no `--taps`, which would load every column.
TRACE_FIGURES = {
    "phi_trace": {"taps": TABLES["taps"], "steps": TABLES["steps"]},
    "cost_per_gamma": {"taps": TABLES["taps"], "timings": TABLES["timings"]},
}
# their command-line tables and options, as text fixed here: a rule's shell text is formatted
# when its job runs, by when the loop below has moved on to the last figure
TRACE_FIGURE_ARGS = {
    "phi_trace": f"--steps {TABLES['steps']} --option taps_table={TABLES['taps']}"
    f" --option taps_averaged={tc_config.step_taps(STUDY)}",
    "cost_per_gamma": f"--option taps_table={TABLES['taps']}"
    f" --option timings={TABLES['timings']}",
}

for _figure in [f for f in TRACE_FIGURES if f in FIGURES]:

    rule:
        name:
            f"trace_figure_{_figure}"
        input:
            **TRACE_FIGURES[_figure],
        output:
            png=report(
                f"{RESULTS}/figures/{_figure}.png",
                caption=f"../report/{_figure}.rst",
                category="Figures",
                subcategory="Progress",
            ),
            pdf=f"{RESULTS}/figures/{_figure}.pdf",
        log:
            f"{RESULTS}/logs/figures/{_figure}.log",
        resources:
            mem_mb=TABLE_MEM_MB,
            runtime=30,
        params:
            tapcolumn=TAPCOLUMN,
            figure=_figure,
            args=TRACE_FIGURE_ARGS[_figure],
            stem=lambda wc, output: output.png.removesuffix(".png"),
        shell:
            "{params.tapcolumn} figure {params.figure} --out {params.stem} {params.args}"
            " 2> {log}"
