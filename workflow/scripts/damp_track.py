"""Rule damp_track: Rayleigh damping and rail-pad dampers of the track (thesis Sec. 5.3)."""
from railvib.modalset import ModalSet
from railvib.stage import setup_logging, with_provenance
from railvib.track.damping import damp_track
from railvib.track.fromconfig import track_from_case
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
track = track_from_case(sm.params.inputs)
damped = damp_track(ModalSet.load(sm.input[0]), track, beta_s=sm.params.beta_s, alpha_1_s=sm.params.alpha_1_s)
section = sm.params.section
with_provenance(damped, "damp_track", section, sm.params.code).save(sm.output[0])
log.info("damped track: %d modes, beta %g s, rail-pad dampers added", damped.n_modes, sm.params.beta_s)
