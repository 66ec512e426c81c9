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


rule table_figure:
    input:
        taps=RESULTS + "/taps.parquet",
        steps=RESULTS + "/steps.parquet",
    output:
        png=report(
            RESULTS + "/figures/{figure}.png",
            caption="../report/{figure}.rst",
            category="Figures",
        ),
        pdf=RESULTS + "/figures/{figure}.pdf",
    log:
        RESULTS + "/logs/figures/{figure}.log",
    wildcard_constraints:
        figure="fig3_phi_gamma|fig4_scaled|fig5_histograms|fig6_fluctuations|flat_measure",
    params:
        options=lambda wc: figure_options(wc.figure),
    shell:
        "tapcolumn figure {wildcards.figure} --taps {input.taps} --steps {input.steps}"
        " --out {RESULTS}/figures/{wildcards.figure} {params.options} 2> {log}"


rule figures:
    input:
        [f"{RESULTS}/figures/{name}.png" for name in FIGURES],
