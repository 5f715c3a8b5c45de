"""Rule irf: rail and rail-to-receiver impulse response functions in modal form (thesis Sec. 5.5),
with the rail's residual flexibility for the truncated track modes."""
import numpy as np

from railvib.h5io import load_arrays
from railvib.modal import DampedModalSet
from railvib.plotting import irf_figure, save_figure
from railvib.stage import setup_logging, with_provenance
from railvib.system import modal_irf
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
residual = load_arrays(sm.input.rail, "RailFlexibility", ("residual_m_n",))["residual_m_n"]
irf = modal_irf(DampedModalSet.load(sm.input.coupled), rail_residual=residual)
with_provenance(irf, "irf", sm.params.section, sm.params.code, inputs=dict(sm.input)).save(sm.output.irf)
save_figure(irf_figure(irf, np.linspace(0.0, 0.5, 1001)), sm.output.fig)
log.info("IRFs: %d modes, %d rail nodes, %d receivers", irf.eigenvalues.size, irf.rail_y_m.size,
         irf.receiver_u.shape[0])
