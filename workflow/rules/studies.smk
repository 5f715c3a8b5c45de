# Parametric studies as targets. Each study collects its stage files and draws the
# thesis' figures (PNG and PDF, named after the figure) plus a tidy table.


rule plot_mesh_study:
    """Thesis Sec. 4.6, Figures 4-5 and 4-6: natural frequency against mode number
    for each in-plane mesh size, and the deviation from the finest mesh."""
    input:
        layers=lambda wc: [layer_file(v) for v in mesh_study_layers().values()],
    output:
        fig_freq_png=report("results/figures/fig4-5_mesh_size_frequencies.png",
                            caption="../report/mesh_study.rst", category="Mesh size (Sec. 4.6)"),
        fig_freq_pdf="results/figures/fig4-5_mesh_size_frequencies.pdf",
        fig_conv_png=report("results/figures/fig4-6_mesh_size_convergence.png",
                            caption="../report/mesh_study.rst", category="Mesh size (Sec. 4.6)"),
        fig_conv_pdf="results/figures/fig4-6_mesh_size_convergence.pdf",
        table="results/studies/mesh_size/table.csv",
    log:
        "logs/plot_mesh_study.log",
    params:
        spacings=lambda wc: list(mesh_study_layers()),
        code=code_hash("plotting"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/plot_mesh_study.py"


rule study_mesh_size:
    """Target: the mesh-size study of Sec. 4.6."""
    input:
        study_targets("mesh_size"),


rule ground_reference:
    """Target: the reference ground of Table 7-3, through the whole chain of Sec. 5.4."""
    input:
        ground_file("reference", "reference"),


rule ground_youngs_modulus:
    """Target: the four grounds of Table 7-13 (Sec. 7.4.1), by scaling the reference
    layer analyses (no new eigen-analysis)."""
    input:
        study_targets("youngs_modulus"),


rule track_reference:
    """Target: the reference track of Tables 7-1 and 7-2, damped (Sec. 5.3)."""
    input:
        track_file("reference", "reference"),
