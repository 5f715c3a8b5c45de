"""Rule response: a train passage over the uneven rail (thesis Sec. 5.1, 5.2, 5.6), gated on
its health (config response_health; railvib.response.check_health).

A passage whose contact-loss fraction or peak contact force is beyond its limit is run
again at twice the sub-steps: if both agree it is resolved contact loss (physics), which
is logged and flagged in the response file's health; otherwise, or if the step does not
resolve the contact at all, the stage fails with a message naming the case."""
from threadpoolctl import threadpool_limits

from railvib import unevenness, vehicle
from railvib.response import check_health, health_excess, simulate
from railvib.stage import setup_logging, with_provenance
from railvib.system import ModalIRF
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
run = dict(sm.params.run)
limits = dict(sm.params.health)
u = run["unevenness"]
band = (u["wavelength_min_m"], u["wavelength_max_m"])
case = (f"{sm.wildcards.run} ({', '.join(sm.params.cases) or 'no study case'}: {run['train']} at "
        f"{run['speed_m_s'] * 3.6:.0f} km/h, unevenness class {u['track_class']})")
irf = ModalIRF.load(sm.input[0])
train = vehicle.train(run["train"])
y_lo = -run["run_in_m"] - float(train.axle_positions_m[-1]) - 1.0
y_hi = run["run_in_m"] + run["speed_m_s"] * run["time"]["duration_s"] + 1.0
profile = unevenness.profile_function(u["track_class"], u["seed"], y_lo, y_hi, band, u["n_components"])
passage = dict(speed_m_s=run["speed_m_s"], step_s=run["time"]["step_s"], duration_s=run["time"]["duration_s"],
               k_h=run["contact"]["hertz_constant_n_m1_5"], unevenness=profile, run_in_m=run["run_in_m"],
               rail_residual=irf.rail_residual)
# the rule's threads (1): thousands of small products per second of passage, which a second
# BLAS thread only slows down when the cores are busy
with threadpool_limits(limits=sm.threads):
    res = simulate(irf, train, substep_omega_h=limits["substep_omega_h"], progress=log.info, **passage)
    health = res.attrs["health"]
    log.info("response: %s", health)
    excess = health_excess(health, limits)
    repeat = None
    if excess and "contact_omega_h_peak" not in excess:
        log.info("response %s: %s beyond the limits; the same passage at %d sub-steps to tell physics from "
                 "numerics", case, ", ".join(excess), 2 * health["substeps"])
        repeat = simulate(irf, train, substeps=2 * health["substeps"], **passage).attrs["health"]
        log.info("repeat: %s", repeat)
health.update(check_health(health, limits, case=case, repeat_health=repeat))
with_provenance(res, "response", sm.params.section, sm.params.code).save(sm.output[0])
log.info("response health: %s", health)
