"""Rule surface_irf: the ground's surface response to a vertical point load (a ground-only check)."""
import numpy as np

from railvib import surface
from railvib.modal import DampedModalSet
from railvib.plotting import save_figure, surface_response_figure
from railvib.stage import provenance, setup_logging
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
p = dict(sm.params)
ms = DampedModalSet.load(sm.input[0])
t = np.arange(0.0, p["duration_s"], p["step_s"])
resp = surface.surface_response(ms, source_xy_m=p["source_xy_m"], distances_m=p["distances_m"], t_s=t,
                                ricker_hz=p["ricker_hz"], freq_hz=np.linspace(1.0, 40.0, 157))
material = surface.homogeneous(p["materials"])
ref = surface.half_space_reference(resp, material) if material else None
rows = surface.rayleigh_comparison(resp, ref, material) if material else []
for row in rows:
    log.info("r = %.1f m: Rayleigh peak model / half-space %.3f, delay %+.1f ms", row["distance_m"],
             row["peak_ratio"], 1e3 * row["delay_s"])
section = {k: v for k, v in p.items() if k not in ("code", "expect")}
surface.save(sm.output.h5, resp, ref, rows, provenance("surface_irf", section, p["code"], input=sm.input[0]))
save_figure(surface_response_figure(resp, ref), sm.output.fig)
log.info("surface response: %d receivers, %d samples; half-space reference: %s", resp.distance_m.size, t.size,
         "yes" if material else "no (layered soil)")
