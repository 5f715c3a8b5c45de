"""Rule couple_track: the damped track on the damped, absorbing ground (thesis Sec. 5.4, Figure 5-13)."""
from threadpoolctl import threadpool_limits

from railvib import statics
from railvib.modal import DampedModalSet
from railvib.stage import setup_logging, with_provenance
from railvib.system import couple_track_ground
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
p = dict(sm.params)
ties = statics.load_rail_statics(sm.input.statics) if p["ties"] == "all" else None
with threadpool_limits(limits=sm.threads):
    system = couple_track_ground(DampedModalSet.load(sm.input.ground), DampedModalSet.load(sm.input.track),
                                 f_max_hz=p["f_max_hz"], constraint_spacing_m=p["constraint_spacing_m"],
                                 progress=log.info, tie_statics=ties)
section = p["section"]
with_provenance(system, "couple_track", section, p["code"], inputs=dict(sm.input)).save(sm.output[0])
log.info("coupled track-ground system: %d damped modes on %d DOFs", system.n_modes, system.ndof)
