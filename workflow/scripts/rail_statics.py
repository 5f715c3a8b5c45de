"""Rule rail_statics: the rail's static flexibility of the full track on the full ground (railvib.statics)."""
import numpy as np

from railvib import statics
from railvib.modalset import ModalSet
from railvib.stage import provenance, setup_logging
from railvib.track.fromconfig import track_from_case
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
track = ModalSet.load(sm.input.track, modes=False)
F, health, blocks = statics.full_rail_flexibility(statics.load_ground_statics(sm.input.ground), track,
                                                  track_from_case(sm.params.inputs), progress=log.info,
                                                  return_blocks=True)
rail_y_m = track.coords[track.group("rail"), 1]
j = int(np.argmin(np.abs(rail_y_m - rail_y_m.mean())))
health["static_mid_m_per_n"] = float(F[j, j])
statics.save_rail_statics(sm.output[0], F, rail_y_m, health,
                          provenance("rail_statics", sm.params.section, sm.params.code), blocks)
log.info("full rail flexibility at mid-length: %.4g m/N (%d ties)", F[j, j], health["n_ties"])
