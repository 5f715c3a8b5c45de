# The thesis' figures beyond the distance figures (studies.smk): time histories, KB_F(t)
# histories and spectra at the detail receivers, the per-axle-load figures (Figs. 7-9,
# 7-10), the rail profiles (Fig. 7-13) and spectra (Fig. 7-16) of the unevenness study,
# and the Chapter 6 validation figures (Figs. 6-2 ... 6-19) with the measured records a
# user gives (config validation.<site>.measured). The catalogue is railvib.figlist, the
# input functions and figures_of(study) are in figure_inputs.smk; every figure is a PNG
# (in the report), a PDF and a CSV of its data.


include: "figure_inputs.smk"


report: "../report/workflow.rst"


rule plot_figure:
    """One figure of railvib.figlist (PNG for the report, PDF, CSV of its data) from the
    responses or the table of its study, and the site's measured record if configured."""
    input:
        unpack(figure_inputs),
    output:
        png=report(
            "results/figures/{figure}.png",
            caption="../report/figure.rst",
            category=figure_category,
            subcategory=lambda wc: FIGURE_SPECS[wc.figure]["study"],
        ),
        pdf="results/figures/{figure}.pdf",
        csv="results/figures/{figure}.csv",
    log:
        "logs/plot_figure/{figure}.log",
    params:
        expect=expected_inputs,
        figure=lambda wc: FIGURE_SPECS[wc.figure],
        labels=lambda wc: {
            c: rvfigs.case_labels(config, FIGURE_SPECS[wc.figure]["study"])[c]
            for c in figure_cases(FIGURE_SPECS[wc.figure])
        },
        distances_m=config["receivers"]["distances_m"],
        settings=config["indicators"],
        band_hz=resolved_band_hz(),
        profiles=figure_profiles,
        trains=lambda wc: {
            c: rvconfig.deep_merge(
                config["reference"], config["studies"][FIGURE_SPECS[wc.figure]["study"]]["cases"][c] or {}
            )["train"]
            for c in figure_cases(FIGURE_SPECS[wc.figure])
        },
        rows=lambda wc: (
            3 * len(config["receivers"]["distances_m"]) * len(study_cases_of(FIGURE_SPECS[wc.figure]["study"]))
        ),
        caption=lambda wc: figure_caption(FIGURE_SPECS[wc.figure]),
        code=STAGE_CODE["plot_figure"],
    wildcard_constraints:
        figure=_figure_stem_re(),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/plot_figure.py"


rule validation_difference:
    """Chapter 6: prediction minus measurement in dB at every measured distance and
    direction (PPV, KB_F,max, VdB, r.m.s.) of a validation study; a header only when
    the config names no measured record."""
    input:
        table="results/studies/{study}/indicators.csv",
        measured=lambda wc: measured_inputs(wc.study),
    output:
        "results/validation/{study}_difference.csv",
    log:
        "logs/validation_difference/{study}.log",
    params:
        expect=expected_inputs,
        measured=lambda wc: validation_entry(wc.study).get("measured"),
        cases=lambda wc: study_cases_of(wc.study),
        labels=lambda wc: rvfigs.case_labels(config, wc.study),
        settings=config["indicators"],
        rows=lambda wc: 3 * len(config["receivers"]["distances_m"]) * len(study_cases_of(wc.study)),
        code=STAGE_CODE["validation_difference"],
    wildcard_constraints:
        study="|".join(rvfigs.VALIDATION_STUDIES),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/validation_difference.py"
