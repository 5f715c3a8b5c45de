"""Rule rail_flexibility: residual (static) flexibility of the rail for the truncated track modes."""
from railvib import h5io
from railvib.modalset import ModalSet
from railvib.stage import provenance, setup_logging
from railvib.track.fromconfig import track_from_case
from railvib.track.modes import rail_residual_flexibility, rail_static_flexibility
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
modes = ModalSet.load(sm.input[0])
flex = rail_static_flexibility(track_from_case(sm.params.inputs))
resid = rail_residual_flexibility(modes, flex)
j = flex.shape[0] // 2
health = {"static_mid_m_per_n": float(flex[j, j]), "residual_mid_m_per_n": float(resid[j, j]), "n_rail": int(j * 2)}
with h5io.atomic_h5(sm.output[0]) as h5:
    h5io.write_header(h5, "RailFlexibility",
                      provenance=provenance("rail_flexibility", sm.params.section, sm.params.code), health=health,
                      units={"flexibility_m_n": "m/N", "residual_m_n": "m/N"})
    h5.create_dataset("flexibility_m_n", data=flex)
    h5.create_dataset("residual_m_n", data=resid)
log.info("rail flexibility at mid-length: static %.3g m/N, residual for the %d kept modes %.3g m/N",
         flex[j, j], modes.n_modes, resid[j, j])
