"""Rule study_indicators: the indicators of every case of a study in one tidy table."""
from railvib.results import read_rows, write_rows
from railvib.stage import setup_logging

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
rows = []
for case, path in zip(sm.params.cases, sm.input):
    rows += [dict(r, case=case) for r in read_rows(path)]
write_rows(rows, sm.output.table)
log.info("%d rows for cases %s", len(rows), list(sm.params.cases))
