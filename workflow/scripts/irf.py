"""Rule irf: rail and rail-to-receiver impulse response functions in modal form (thesis Sec. 5.5),
with the rail's static correction: the full track on the full ground's (railvib.statics), or, on a
lattice ground, the residual flexibility of the truncated track modes."""
import numpy as np

from railvib import statics
from railvib.h5io import load_arrays
from railvib.modal import DampedModalSet
from railvib.plotting import irf_figure, save_figure
from railvib.stage import setup_logging, with_provenance
from railvib.system import modal_irf
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
coupled = DampedModalSet.load(sm.input.coupled)
if "statics" in sm.input.keys():
    full = statics.load_rail_statics(sm.input.statics)
    irf = statics.with_static_correction(modal_irf(coupled), full["flexibility_m_n"], full["rail_y_m"])
    h = irf.attrs["health"]
    log.info("rail static point flexibility 2 m inside the ends: full %.2f-%.2f nm/N, the modes carry %.2f-%.2f, "
             "the wheels see %.2f-%.2f; residual eigenvalues %.3g to %.3g m/N (negative part removed: %.3g of R)",
             h["rail_static_full_min_nm_n"], h["rail_static_full_max_nm_n"], h["rail_static_modal_min_nm_n"],
             h["rail_static_modal_max_nm_n"], h["rail_static_total_min_nm_n"], h["rail_static_total_max_nm_n"],
             h["rail_static_residual_min_eigenvalue_m_n"], h["rail_static_residual_max_eigenvalue_m_n"],
             h["rail_static_residual_clipped_fraction"])
else:
    residual = load_arrays(sm.input.rail, "RailFlexibility", ("residual_m_n",))["residual_m_n"]
    irf = modal_irf(coupled, rail_residual=residual)
with_provenance(irf, "irf", sm.params.section, sm.params.code, inputs=dict(sm.input)).save(sm.output.irf)
save_figure(irf_figure(irf, np.linspace(0.0, 0.5, 1001)), sm.output.fig)
log.info("IRFs: %d modes, %d rail nodes, %d receivers", irf.eigenvalues.size, irf.rail_y_m.size,
         irf.receiver_u.shape[0])
