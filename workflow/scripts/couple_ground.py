"""Rule couple_ground: the layers coupled at their interfaces (thesis Sec. 3.7, 5.4)."""
from threadpoolctl import threadpool_limits

from railvib import trench
from railvib.ground import couple_layers, coupling_dofs
from railvib.modalset import ModalSet
from railvib.stage import setup_logging, with_provenance
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
p = dict(sm.params)
# the layers' shapes are read only on the interface rows and the surface, far side and bottom
skeletons = [ModalSet.load(f, modes=False) for f in sm.input]
interfaces = p["interfaces"]  # a trench ground's face pairs (Sec. 8.3), None for plain layers
if interfaces is None:
    rows = coupling_dofs(skeletons, constraint_spacing_m=p["constraint_spacing_m"])
else:
    rows = trench.coupling_dofs(skeletons, interfaces)
log.info("reading %s of %s layer DOFs", [int(r.size) for r in rows], [ms.ndof for ms in skeletons])
layers = [ModalSet.load(f, dofs=r) for f, r in zip(sm.input, rows)]
with threadpool_limits(limits=sm.threads):
    if interfaces is None:
        ground = couple_layers(layers, f_max_hz=p["f_max_hz"], constraint_spacing_m=p["constraint_spacing_m"],
                               dofs="chain", progress=log.info)
    else:
        ground = trench.couple_blocks(layers, interfaces, f_max_hz=p["f_max_hz"], dofs="chain", progress=log.info)
section = p["section"]
with_provenance(ground, "couple_ground", section, p["code"], inputs=list(sm.input)).save(sm.output[0])
log.info("coupled ground: %d modes on %d DOFs", ground.n_modes, ground.ndof)
