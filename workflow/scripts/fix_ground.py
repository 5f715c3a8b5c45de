"""Rule fix_ground: the layers coupled, the ends and the symmetry plane fixed (thesis Sec. 3.7-3.8, 5.4)."""
from threadpoolctl import threadpool_limits

from railvib.ground import fixed_from_held, fixed_ground, fixing_dofs
from railvib.modalset import ModalSet
from railvib.stage import setup_logging, with_provenance
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
p = dict(sm.params)
if p["held"]:  # the layers hold the fixed faces at every point: the coupled ground, cut
    fixed = fixed_from_held(ModalSet.load(sm.input[0]), size_y_m=p["size_y_m"], f_max_hz=p["f_max_hz"],
                            progress=log.info)
else:  # the layers' shapes are read only on the rows the reduction and the later stages use
    skeletons = [ModalSet.load(f, modes=False) for f in sm.input]
    rows = fixing_dofs(skeletons, size_y_m=p["size_y_m"], constraint_spacing_m=p["constraint_spacing_m"])
    log.info("reading %s of %s layer DOFs", [int(r.size) for r in rows], [ms.ndof for ms in skeletons])
    layers = [ModalSet.load(f, dofs=r) for f, r in zip(sm.input, rows)]
    with threadpool_limits(limits=sm.threads):
        fixed = fixed_ground(layers, size_y_m=p["size_y_m"], f_max_hz=p["f_max_hz"],
                             constraint_spacing_m=p["constraint_spacing_m"], dofs="chain", progress=log.info)
section = p["section"]
with_provenance(fixed, "fix_ground", section, p["code"], inputs=list(sm.input)).save(sm.output[0])
log.info("fixed ground: %d modes on %d DOFs", fixed.n_modes, fixed.ndof)
