"""Rule plot_mesh_study: Figures 4-5 and 4-6 of the thesis (Sec. 4.6)."""
from railvib.modalset import ModalSet
from railvib.plotting import mesh_study_figures, save_figure
from railvib.stage import setup_logging
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
sets = {float(h): ModalSet.load(path) for h, path in zip(sm.params.spacings, sm.input.layers)}
fig_freq, fig_conv, table = mesh_study_figures(sets)
save_figure(fig_freq, sm.output.fig_freq_png, sm.output.fig_freq_pdf)
save_figure(fig_conv, sm.output.fig_conv_png, sm.output.fig_conv_pdf)
with open(sm.output.table, "w") as fh:
    fh.write(table)
log.info("mesh study: %d meshes, figures written", len(sets))
