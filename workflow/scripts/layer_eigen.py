"""Rule layer_eigen: free-free modes of one soil layer block (thesis Ch. 4)."""
from railvib.soil import layer_modes
from railvib.stage import provenance, setup_logging

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
spec = sm.params.spec
solver = dict(sm.params.solver, workers=sm.threads)  # symmetry classes in parallel
modes = layer_modes(spec["size_m"], spec["spacing_m"], spec["youngs_modulus_pa"], spec["poisson_ratio"],
                    spec["density_kg_m3"], spec["f_max_hz"], solver=solver, progress=log.info)
attrs = dict(modes.attrs)
attrs["provenance"] = {**attrs["provenance"],
                       **provenance("layer_eigen", dict(spec=spec, solver=sm.params.solver), sm.params.code)}
modes.replace(attrs=attrs).save(sm.output[0])
log.info("wrote %s: %d modes on %d kept DOFs", sm.output[0], modes.n_modes, modes.ndof)
