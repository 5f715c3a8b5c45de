"""Rule response: a train passage over the uneven rail (thesis Sec. 5.1, 5.2, 5.6)."""
from railvib import unevenness, vehicle
from railvib.response import simulate
from railvib.stage import setup_logging, with_provenance
from railvib.system import ModalIRF

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
run = dict(sm.params.run)
u = run["unevenness"]
band = (u["wavelength_min_m"], u["wavelength_max_m"])
irf = ModalIRF.load(sm.input[0])
train = vehicle.train(run["train"])
y_lo = -run["run_in_m"] - float(train.axle_positions_m[-1]) - 1.0
y_hi = run["run_in_m"] + run["speed_m_s"] * run["time"]["duration_s"] + 1.0
profile = unevenness.profile_function(u["track_class"], u["seed"], y_lo, y_hi, band, u["n_components"])
res = simulate(irf, train, speed_m_s=run["speed_m_s"],
               step_s=run["time"]["step_s"], duration_s=run["time"]["duration_s"],
               k_h=run["contact"]["hertz_constant_n_m1_5"], unevenness=profile, run_in_m=run["run_in_m"],
               rail_residual=irf.rail_residual,
               progress=log.info)
with_provenance(res, "response", run, sm.params.code).save(sm.output[0])
log.info("response: %s", res.attrs["health"])
