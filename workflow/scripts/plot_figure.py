"""Rule plot_figure: one figure of railvib.figlist (PNG, PDF, CSV of its data) from its
study's responses or table, with the site's measured record if the config names one."""
import numpy as np

from railvib import unevenness, vehicle
from railvib.figures import make_figure, read_measured
from railvib.plotting import save_figure, write_table
from railvib.response import Response
from railvib.results import read_rows
from railvib.stage import setup_logging
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
fig, labels = dict(sm.params.figure), dict(sm.params.labels)
kw = {}
if "responses" in sm.input.keys():
    kw["responses"] = {}
    for case, path in zip(labels, sm.input.responses):
        res = Response.load(path)
        kw["responses"][case] = (res.time_s, res.receiver_velocity_m_s)
if "table" in sm.input.keys():
    kw["rows"] = read_rows(sm.input.table, sm.params.rows, rebuild="study_indicators")
if fig["kind"] == "axle_load":  # Table 7-8: the average whole-axle load of each case's train
    kw["axle_loads_n"] = {c: vehicle.train(t).mean_axle_load_n for c, t in sm.params.trains.items()}
if fig["kind"] == "profiles":
    p = sm.params.profiles
    y = np.arange(0.0, p["y_max_m"] + 1e-9, 0.02)
    kw["profiles"] = (y, {c: unevenness.profile(u["track_class"], y, u["seed"],
                                                (u["wavelength_min_m"], u["wavelength_max_m"]), u["n_components"])
                          for c, u in p["runs"].items()})
measured = read_measured(sm.input.measured, sm.params.settings) if sm.input.get("measured") else None
figure, header, table, diff = make_figure(fig, labels=labels, settings=sm.params.settings,
                                          distances_m=sm.params.distances_m, measured=measured,
                                          band_limit_hz=sm.params.band_hz, **kw)
save_figure(figure, sm.output.png, sm.output.pdf)
write_table(sm.output.csv, header, table)
log.info("%s (%s, thesis Figure %s): %d data rows%s", fig["stem"], fig["kind"], fig["thesis"], len(table),
         "".join(f"; {r['quantity']} {r['direction']} {r['distance_m']:g} m: {r['difference_db']:+.2f} dB"
                 for r in diff))
