# Parametric studies as targets. Each study collects its stage files and draws the
# thesis' figures (PNG and PDF, named after the figure) plus a tidy table.


rule plot_mesh_study:
    """Thesis Sec. 4.6, Figures 4-5 and 4-6: natural frequency against mode number
    for each in-plane mesh size, and the deviation from the finest mesh."""
    input:
        layers=lambda wc: [layer_file(v) for v in mesh_study_layers().values()],
    output:
        fig_freq_png=report(
            "results/figures/fig4-5_mesh_size_frequencies.png",
            caption="../report/mesh_study.rst",
            category="Mesh size (Sec. 4.6)",
        ),
        fig_freq_pdf="results/figures/fig4-5_mesh_size_frequencies.pdf",
        fig_conv_png=report(
            "results/figures/fig4-6_mesh_size_convergence.png",
            caption="../report/mesh_study.rst",
            category="Mesh size (Sec. 4.6)",
        ),
        fig_conv_pdf="results/figures/fig4-6_mesh_size_convergence.pdf",
        table="results/studies/mesh_size/table.csv",
    log:
        "logs/plot_mesh_study.log",
    params:
        expect=expected_inputs,
        spacings=lambda wc: list(mesh_study_layers()),
        code=STAGE_CODE["plot_mesh_study"],
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/plot_mesh_study.py"


rule ground_reference:
    """Target: the reference ground of Table 7-3, through the whole chain of Sec. 5.4,
    and its free coupled modes (Figure 5-9)."""
    input:
        ground_file("reference", "reference"),
        f"results/ground/{ground_of('reference', 'reference')}/coupled.h5",


rule ground_youngs_modulus:
    """Target: the four grounds of Table 7-13 (Sec. 7.4.1), by scaling the reference
    layer analyses (no new eigen-analysis)."""
    input:
        study_grounds("youngs_modulus"),


rule track_reference:
    """Target: the reference track of Tables 7-1 and 7-2, damped (Sec. 5.3)."""
    input:
        track_file("reference", "reference"),


rule study_indicators:
    """A Chapter 7/8 study: the indicators of every case in one tidy table, with each
    case's response health (contact_loss_flag: a confirmed contact-loss case)."""
    input:
        indicators=lambda wc: [run_indicator_file(wc.study, c) for c in study_cases_of(wc.study)],
        responses=lambda wc: [
            run_indicator_file(wc.study, c).replace("_indicators.csv", ".h5") for c in study_cases_of(wc.study)
        ],
    output:
        table="results/studies/{study}/indicators.csv",
    log:
        "logs/study_indicators/{study}.log",
    params:
        expect=expected_inputs,
        cases=lambda wc: study_cases_of(wc.study),
        rows_per_case=3 * len(config["receivers"]["distances_m"]),
        code=STAGE_CODE["study_indicators"],
    wildcard_constraints:
        study="(?!mesh_size)[a-z0-9_]+",
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/study_indicators.py"


# One plotting rule per study with distance figures (their file names carry the
# thesis' figure numbers, not the study name).
for _study in [s for s in config["studies"] if rvstudies.study(s).distance_figures]:
    _kb, _ppv = rvstudies.figure_stems(_study)[:2]

    rule:
        """Figures KB_F,max and PPV against distance from the track centre for every case
        of a study (thesis Figs. 7-1/7-2, 7-27/7-28, ...), vertical component."""
        name:
            f"plot_{_study}"
        input:
            table=f"results/studies/{_study}/indicators.csv",
        output:
            kb_png=report(
                f"results/figures/{_kb}.png",
                caption="../report/distance.rst",
                category="Parametric studies (Ch. 7, 8)",
            ),
            kb_pdf=f"results/figures/{_kb}.pdf",
            ppv_png=report(
                f"results/figures/{_ppv}.png",
                caption="../report/distance.rst",
                category="Parametric studies (Ch. 7, 8)",
            ),
            ppv_pdf=f"results/figures/{_ppv}.pdf",
        log:
            f"logs/plot_study/{_study}.log",
        params:
            expect=expected_inputs,
            n_rows=3 * len(config["receivers"]["distances_m"]) * len(study_cases_of(_study)),
            title=lambda wc, _s=_study: config["studies"][_s].get("description", _s),  # data, not a template
            figures=list(rvstudies.study(_study).distance_figures),
            labels=lambda wc, _s=_study: rvfigs.case_labels(config, _s),  # legends as the thesis names the cases
            code=STAGE_CODE["plot_study_distance"],
        conda:
            "../envs/railvib.yaml"
        script:
            "../scripts/plot_study_distance.py"


# One target rule per study of the config (railvib.studies.STUDIES names it: study_<name>,
# validation_leuze, validation_mevergnies): its figures and its table. A study whose cases
# need a stage the chain does not build yet (trench) is refused with the reason.
for _s in [rvstudies.study(s) for s in config["studies"]]:

    rule:
        """Target: one study of the thesis (railvib.studies.STUDIES), its figures and its table."""
        name:
            f"{_s.target}"
        input:
            study_target_input(_s.name),

    # its description in --list-target-rules: the study's section and description in the config
    workflow.get_rule(_s.target).docstring = study_target_doc(_s.name)


rule figures:
    """Target: every figure of every study the chain can build (railvib.studies.STUDIES)."""
    input:
        [f for s in ready_studies() for f in PLAN.figure_files(s)],
