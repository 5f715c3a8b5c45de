"""Rule plot_<study>: KB_F,max and PPV (vertical) against distance for every case of a study."""
from railvib.plotting import distance_figure, save_figure
from railvib.results import read_rows
from railvib.stage import setup_logging
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
rows = read_rows(sm.input.table, sm.params.n_rows, rebuild="study_indicators")
kb, ppv = sm.params.figures[:2]
labels = dict(sm.params.labels)
save_figure(distance_figure(rows, "kbfmax_m_s", title=f"Figure {kb}: {sm.params.title}", labels=labels),
            sm.output.kb_png, sm.output.kb_pdf)
save_figure(distance_figure(rows, "ppv_m_s", title=f"Figure {ppv}: {sm.params.title}", labels=labels),
            sm.output.ppv_png, sm.output.ppv_pdf)
log.info("figures %s and %s drawn from %d rows", kb, ppv, len(rows))
