"""Rule boundary_damp_ground: absorbing dampers on z = L_z and x = L_x (thesis Sec. 3.9, 5.4)."""
from threadpoolctl import threadpool_limits

from railvib.ground import absorbing_ground
from railvib.modal import DampedModalSet
from railvib.stage import setup_logging, with_provenance
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
p = dict(sm.params)
with threadpool_limits(limits=sm.threads):
    ground = absorbing_ground(DampedModalSet.load(sm.input[0]), p.pop("layers"), **{
        k: p[k] for k in ("size_x_m", "size_y_m", "spacing_m", "nz_cells", "receivers_xy_m", "track_half_width_m",
                          "scheme")},
        workers=sm.threads, progress=log.info)
with_provenance(ground, "boundary_damp_ground", sm.params.section, sm.params.code).save(sm.output[0])
log.info("absorbing ground: %d modes, %s dampers", ground.n_modes, ground.attrs["health"].get("n_dampers"))
