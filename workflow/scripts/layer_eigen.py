"""Rule layer_eigen: free-free modes of one soil layer block (thesis Ch. 4)."""
from railvib.enrich import enriched_layer_modes
from railvib.naming import LayerSpec
from railvib.soil import layer_modes
from railvib.stage import setup_logging, with_provenance
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
spec = sm.params.spec
solver = dict(sm.params.solver, workers=sm.threads)  # symmetry classes in parallel
args = (spec["size_m"], spec["spacing_m"], spec["youngs_modulus_pa"], spec["poisson_ratio"],
        spec["density_kg_m3"], spec["f_max_hz"])
scheme, held = spec["fd_scheme"], LayerSpec(**spec).held_faces   # face -> held components ({}: free)
if spec["constraint_spacing_m"] is None:
    modes = layer_modes(*args, solver=solver, progress=log.info, scheme=scheme, held=held)
elif spec["constraint_spacing_m"] == 0:  # residual flexibility at every point of the constrained faces
    modes = enriched_layer_modes(*args, constraint_spacing_m=None, load_faces=LayerSpec(**spec).load_faces,
                                 solver=solver, progress=log.info, scheme=scheme, held=held)
else:  # band modes plus residual-flexibility vectors at the constraint lattice
    modes = enriched_layer_modes(*args, constraint_spacing_m=spec["constraint_spacing_m"], solver=solver,
                                 progress=log.info, scheme=scheme, held=held)
with_provenance(modes, "layer_eigen", sm.params.section, sm.params.code).save(sm.output[0])
log.info("wrote %s: %d modes on %d kept DOFs", sm.output[0], modes.n_modes, modes.ndof)
