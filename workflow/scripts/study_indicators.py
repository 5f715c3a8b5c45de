"""Rule study_indicators: the indicators of every case of a study in one tidy table, with
each case's response health (contact_loss_flag, contact-loss fraction, peak-to-static)."""
from railvib.results import STUDY_COLUMNS, study_rows, write_rows
from railvib.stage import setup_logging
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
rows = study_rows(sm.params.cases, sm.input.indicators, sm.input.responses, sm.params.rows_per_case)
write_rows(rows, sm.output.table, columns=STUDY_COLUMNS)
flagged = sorted({r["case"] for r in rows if r["contact_loss_flag"]})
log.info("%d rows for cases %s; contact-loss cases (contact_loss_flag): %s", len(rows), list(sm.params.cases),
         flagged or "none")
