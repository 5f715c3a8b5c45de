"""Rule damp_ground: Rayleigh damping of the fixed ground modes (thesis Sec. 3.5)."""
from railvib import modal
from railvib.modalset import ModalSet
from railvib.stage import setup_logging, with_provenance
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
damped = modal.damp(ModalSet.load(sm.input[0]), beta_s=sm.params.beta_s, alpha_1_s=sm.params.alpha_1_s)
section = sm.params.section
with_provenance(damped, "damp_ground", section, sm.params.code).save(sm.output[0])
log.info("damped ground: %d modes, beta %g s", damped.n_modes, sm.params.beta_s)
