"""Rule ground_statics: the full ground's static flexibility under the track (railvib.statics)."""
from threadpoolctl import threadpool_limits

from railvib import statics
from railvib.stage import provenance, setup_logging
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
with threadpool_limits(limits=sm.threads):
    result = statics.ground_static_flexibility(statics.ground_blocks(sm.params.blocks),
                                               track_half_width_m=sm.params.track_half_width_m, progress=log.info)
statics.save_ground_statics(sm.output[0], result,
                            provenance("ground_statics", sm.params.section, sm.params.code))
log.info("ground statics: %d surface DOFs under the track, bandwidth %d, %.1f s", result["coords"].shape[0],
         result["health"]["bandwidth"], result["health"]["seconds"])
