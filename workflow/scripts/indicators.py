"""Rule indicators: PPV, KB_F,max and VdB of every receiver and direction (thesis Sec. 2.5)."""
from railvib.response import Response
from railvib.results import indicator_rows, write_rows
from railvib.stage import setup_logging
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
res = Response.load(sm.input[0])
rows = indicator_rows(res.receiver_velocity_m_s, res.sampling_rate_hz, sm.params.distances_m, sm.params.settings)
write_rows(rows, sm.output[0])
p = sm.params.passage  # which axles passed the receivers' section by the end (railvib.config.passage)
log.info("%d indicator rows covering %d of %d axles (%s: the last axle passes y = %.3g m at %.3g s)", len(rows),
         p["n_past"], p["n_axles"], "whole passage" if p["n_past"] == p["n_axles"] else "PARTIAL passage",
         p["section_y_m"], p["last_s"])
