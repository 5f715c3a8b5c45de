"""Rule scale_layer: layer modes by exact material scaling (thesis Sec. 3.11)."""
from railvib.ground import scaled_layer
from railvib.modalset import ModalSet
from railvib.stage import setup_logging, with_provenance
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
p = sm.params.scaling
layer = scaled_layer(ModalSet.load(sm.input[0]), **p)
with_provenance(layer, "scale_layer", sm.params.section, sm.params.code, base=sm.input[0]).save(sm.output[0])
log.info("%s: E x %.4g, rho x %.4g, %d modes kept (cut-off %s Hz; None: all, an enriched basis)",
         p["name"], p["E_ratio"], p["rho_ratio"], layer.n_modes, p["f_max_hz"])
