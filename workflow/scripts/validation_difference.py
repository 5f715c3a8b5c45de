"""Rule validation_difference: prediction minus measurement in dB at every measured
distance and direction of a Chapter 6 validation study (railvib.figures)."""
from railvib.figlist import measured_files
from railvib.figures import difference_rows, predicted_levels, read_measured
from railvib.plotting import write_table
from railvib.results import read_rows
from railvib.stage import setup_logging
from railvib.verify import start_stage

sm = snakemake  # noqa: F821  (injected by Snakemake)
log = setup_logging(sm.log[0])
start_stage(sm.input, sm.output, sm.params.expect, sm.rule)
rows = read_rows(sm.input.table, sm.params.rows, rebuild="study_indicators")
files = measured_files(sm.params.measured, sm.params.cases)
v_ref = sm.params.settings["vdb"]["v_ref_m_s"]
header = ["case", "distance_m", "direction", "quantity", "predicted", "measured", "difference_db"]
out = []
for case in sm.params.cases:
    if files[case]:
        diff = difference_rows(predicted_levels(rows, case, v_ref), read_measured(files[case], sm.params.settings))
        out += [[sm.params.labels[case], r["distance_m"], r["direction"], r["quantity"], r["predicted"],
                 r["measured"], r["difference_db"]] for r in diff]
write_table(sm.output[0], header, out)
log.info("%d differences (%s)", len(out), "no measured record configured" if not any(files.values()) else
         ", ".join(f"{c}: {', '.join(f)}" for c, f in files.items() if f))
