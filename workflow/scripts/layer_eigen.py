"""Rule layer_eigen: free-free modes of one soil layer block (thesis Ch. 4)."""
from railvib.enrich import Enrichment
from railvib.naming import LayerSpec
from railvib.soil import layer_modes
from railvib.stage import setup_logging, with_provenance
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
spec = LayerSpec(**sm.params.spec)
solver = dict(sm.params.solver, workers=sm.threads)  # symmetry classes in parallel
if spec.constraint_spacing_m is None:
    enrichment = None
elif spec.every_face_point:  # residual flexibility at every point of the constrained faces
    enrichment = Enrichment(constraint_spacing_m=None, load_faces=spec.load_faces)
else:  # band modes plus residual-flexibility vectors at the constraint lattice
    enrichment = Enrichment(constraint_spacing_m=spec.constraint_spacing_m)
modes = layer_modes(size_m=spec.size_m, spacing_m=spec.spacing_m, material=spec.material, f_max_hz=spec.f_max_hz,
                    solver=solver, progress=log.info, scheme=spec.fd_scheme, held=spec.held_faces,
                    enrichment=enrichment)  # held: face -> held components ({}: free)
with_provenance(modes, "layer_eigen", sm.params.section, sm.params.code).save(sm.output[0])
log.info("wrote %s: %d modes on %d kept DOFs", sm.output[0], modes.n_modes, modes.ndof)
