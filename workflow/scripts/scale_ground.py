"""Rule scale_ground: a fixed ground from its family's fixed ground by exact material scaling (thesis Sec. 3.11)."""
from railvib.ground import scaled_ground
from railvib.modalset import ModalSet
from railvib.stage import setup_logging, with_provenance
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
p = sm.params.scaling
fixed = scaled_ground(ModalSet.load(sm.input[0]), **p, progress=log.info)
with_provenance(fixed, "scale_ground", sm.params.section, sm.params.code, base=sm.input[0]).save(sm.output[0])
log.info("fixed ground: %d modes on %d DOFs", fixed.n_modes, fixed.ndof)
