"""Rule fix_ground: fixed ends and the symmetry plane (thesis Sec. 3.8, 5.4)."""
from threadpoolctl import threadpool_limits

from railvib import modal
from railvib.ground import fixing_constraints
from railvib.modalset import ModalSet
from railvib.stage import setup_logging, with_provenance

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
coupled = ModalSet.load(sm.input[0])
c = fixing_constraints(coupled, size_y_m=sm.params.size_y_m, spacing_m=sm.params.constraint_spacing_m)
log.info("fixing %d DOFs of %d; %d modes in", c.shape[0], coupled.ndof, coupled.n_modes)
with threadpool_limits(limits=sm.threads):
    fixed = modal.fix(coupled, c, sm.params.f_max_hz)
section = dict(f_max_hz=sm.params.f_max_hz, size_y_m=sm.params.size_y_m,
               constraint_spacing_m=sm.params.constraint_spacing_m)
with_provenance(fixed, "fix_ground", section, sm.params.code).save(sm.output[0])
log.info("fixed ground: %d modes, constraint rank %s", fixed.n_modes, fixed.attrs["health"].get("constraint_rank"))
