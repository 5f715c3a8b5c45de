"""Rule couple_ground: the layers coupled at their interfaces (thesis Sec. 3.7, 5.4)."""
from threadpoolctl import threadpool_limits

from railvib.ground import couple_layers
from railvib.modalset import ModalSet
from railvib.stage import setup_logging, with_provenance

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
p = dict(sm.params)
with threadpool_limits(limits=sm.threads):
    ground = couple_layers([ModalSet.load(f) for f in sm.input], f_max_hz=p["f_max_hz"],
                           constraint_spacing_m=p["constraint_spacing_m"], progress=log.info)
section = {k: v for k, v in p.items() if k != "code"}
with_provenance(ground, "couple_ground", section, p["code"], inputs=list(sm.input)).save(sm.output[0])
log.info("coupled ground: %d modes on %d DOFs", ground.n_modes, ground.ndof)
