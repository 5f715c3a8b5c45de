"""Rule fix_ground: the layers coupled, the ends and the symmetry plane fixed (thesis Sec. 3.7-3.8, 5.4)."""
from threadpoolctl import threadpool_limits

from railvib.ground import fixed_ground
from railvib.modalset import ModalSet
from railvib.stage import setup_logging, with_provenance

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
p = dict(sm.params)
with threadpool_limits(limits=sm.threads):
    fixed = fixed_ground([ModalSet.load(f) for f in sm.input], size_y_m=p["size_y_m"], f_max_hz=p["f_max_hz"],
                         constraint_spacing_m=p["constraint_spacing_m"], dofs="chain", progress=log.info)
section = {k: v for k, v in p.items() if k != "code"}
with_provenance(fixed, "fix_ground", section, p["code"], inputs=list(sm.input)).save(sm.output[0])
log.info("fixed ground: %d modes on %d DOFs", fixed.n_modes, fixed.ndof)
