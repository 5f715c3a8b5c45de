"""Rule track_modes: undamped modes of the FE track (thesis Sec. 5.3)."""
from threadpoolctl import threadpool_limits

from railvib.stage import setup_logging, with_provenance
from railvib.track import track_modes
from railvib.track.fromconfig import track_from_case
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
track = track_from_case(sm.params.inputs)
log.info("track: length %.2f m, element size %.3f m, modes to %g Hz", track["length_m"], track["mesh_size_m"],
         sm.params.f_max_hz)
with threadpool_limits(limits=sm.threads):
    modes = track_modes(track, sm.params.f_max_hz)
with_provenance(modes, "track_modes", sm.params.section, sm.params.code, track=track).save(sm.output[0])
log.info("track modes: %d modes on %d kept DOFs", modes.n_modes, modes.ndof)
