"""Benchmark: quasi-static and dynamic shares of each train's ground vibration, and the
dynamic axle loads against the moving-irregularity model (issue 20 items 4 and 6).

On a coupled track-ground system of the workflow (the reference case's ``irf.h5``), at
the run parameters of a reference response file (speed, unevenness class, seed and
band, time step, duration, Hertz constant, run-in), for every train of Sec. 7.2.1:

1. the passage over the rough rail and over a smooth one. The smooth passage is the
   quasi-static response of the moving axle loads (plus the sleeper and node passing);
   the difference, rough minus smooth, is the dynamic part excited by the unevenness
   (superposition holds while no wheel loses contact). Mean vertical PPV and KB_F,max
   of each over the receivers, the dynamic share of the vertical velocity energy, and
   the levels divided by the mean axle load (Figs. 7-9, 7-10);
2. one wheel of the train (its lightest, as in tests/test_axle_loads.py) alone on the
   same system over the same rough and smooth rail: the dynamic contact force in the
   model's middle against :func:`railvib.axle_loads.dynamic_force` of the unevenness that
   wheel saw, in one-third octave bands.

``--variant tram_k2=<N/m>`` adds the tram with another secondary stiffness per bogie
(Table 7-7 prints 960 MN/m).

Run by hand (not part of the tests), from the repository root::

    python benchmarks/train_loads.py --response results/response/<run>.h5 --out benchmarks/out/train_loads \
        [--track-class 3] [--variant tram_k2=9.6e5]

Prints a table, writes ``<out>.png`` / ``<out>.json`` and appends a JSON line to
benchmarks/results.jsonl.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import time
from pathlib import Path

import numpy as np

from _record import append_record
from railvib import axle_loads, indicators, unevenness, vehicle
from railvib.response import Response, simulate
from railvib.system import ModalIRF

TRAINS = ("thalys", "eurostar", "ice", "freight", "tram")
KB = {"highpass_f0_hz": 5.6, "tau_s": 0.125}


def _with_k2(train, k2_per_bogie_n_m: float):
    """The train with every axle's secondary stiffness set from ``k2`` per bogie (N/m),
    as railvib.vehicle spreads it: per half axle k2 / n_axles_of_bogie / 2 (2 axles)."""
    axles = tuple(dataclasses.replace(a, k2_n_m=k2_per_bogie_n_m / 4.0) for a in train.axles)
    return dataclasses.replace(train, name=f"{train.name}_k2_{k2_per_bogie_n_m:g}", axles=axles)


def _one_axle(train):
    a = int(np.argmin([ax.wheel_mass_kg for ax in train.axles]))
    return dataclasses.replace(train, axle_positions_m=np.array([0.0]), axle_loads_n=train.axle_loads_n[a:a + 1],
                               axles=train.axles[a:a + 1])


def _levels(v_z, fs):
    """Mean over the receivers of PPV and KB_F,max of vertical velocities (n_rec, n_t), m/s."""
    ppv = np.abs(v_z).max(axis=1)
    kb = np.array([indicators.kb_f_max(s, fs, tau_s=KB["tau_s"], f0_hz=KB["highpass_f0_hz"]) for s in v_z])
    return float(ppv.mean()), float(kb.mean())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--response", required=True, help="a reference-case response file (its run parameters)")
    ap.add_argument("--out", default="benchmarks/out/train_loads", help="output stem (png, json)")
    ap.add_argument("--variant", action="append", default=[], help="tram_k2=<N/m per bogie>, repeatable")
    ap.add_argument("--trains", default=",".join(TRAINS))
    ap.add_argument("--track-class", type=int, default=None, help="unevenness class instead of the response file's")
    ap.add_argument("--merge-rows", default=None,
                    help="stdout of an earlier run with the same --response: its printed rows are put first")
    args = ap.parse_args()
    ref = Response.load(args.response)
    section = ref.attrs["provenance"]["workflow"]["config_section"]
    run = section.get("run", section)          # the response section holds {"run": ..., "health": ...}
    system = run["system"]
    irf_path = Path(args.response).parents[1] / "system" / system / "irf.h5"
    irf = ModalIRF.load(irf_path)
    u = dict(run["unevenness"])
    if args.track_class is not None:
        u["track_class"] = args.track_class
    run["unevenness"] = u
    v = float(run["speed_m_s"])
    h, T_s = float(run["time"]["step_s"]), float(run["time"]["duration_s"])
    k_h = float(run["contact"]["hertz_constant_n_m1_5"])
    band = (u["wavelength_min_m"], u["wavelength_max_m"])
    y_end = float(irf.rail_y_m[-1])
    trains = [vehicle.train(n) for n in args.trains.split(",") if n]
    for var in args.variant:
        name, _, val = var.partition("=")
        if name != "tram_k2":
            raise ValueError(f"--variant {var!r}: only tram_k2=<N/m per bogie> is known")
        trains.append(_with_k2(vehicle.train("tram"), float(val)))
    edges = axle_loads.third_octave_edges_hz(7.0, 32.0)                # 8 ... 31.5 Hz
    rows, spectra = [], {}
    t_start = time.perf_counter()
    for tr in trains:
        y_lo = -run["run_in_m"] - float(tr.axle_positions_m[-1]) - 1.0
        prof = unevenness.profile_function(u["track_class"], u["seed"], y_lo, run["run_in_m"] + v * T_s + 1.0, band,
                                           u["n_components"])
        common = dict(speed_m_s=v, step_s=h, k_h=k_h, run_in_m=run["run_in_m"], rail_residual=irf.rail_residual)
        rough = simulate(irf, tr, duration_s=T_s, unevenness=prof, **common)
        smooth = simulate(irf, tr, duration_s=T_s, **common)
        fs = rough.sampling_rate_hz
        vz_r, vz_s = rough.receiver_velocity_m_s[:, 2], smooth.receiver_velocity_m_s[:, 2]
        vz_d = vz_r - vz_s
        ppv_r, kb_r = _levels(vz_r, fs)
        ppv_s, kb_s = _levels(vz_s, fs)
        ppv_d, kb_d = _levels(vz_d, fs)
        hr = rough.attrs["health"]
        on = (rough.axle_y_m > 0.0) & (rough.axle_y_m < y_end)
        f_dyn = np.where(on, rough.contact_force_n - smooth.contact_force_n, np.nan)
        axle_kn = tr.mean_axle_load_n / 1e3
        # one wheel alone: time domain against the moving-irregularity model
        one = _one_axle(tr)
        dur1 = (run["run_in_m"] + y_end + 2.0) / v
        r1 = simulate(irf, one, duration_s=dur1, unevenness=prof, **common)
        s1 = simulate(irf, one, duration_s=dur1, **common)
        F_td = r1.contact_force_n[0] - s1.contact_force_n[0]
        y1 = r1.axle_y_m[0]
        win = (y1 > 3.0) & (y1 < y_end - 3.0)
        y_mid = 0.5 * y_end
        Tf = lambda f: axle_loads.axle_transfer(irf, one.axles[0], y_mid, f, k_h)  # noqa: E731
        F_fd = axle_loads.dynamic_force(r1.unevenness_m[0], h, Tf)
        cmp = axle_loads.compare_bands(F_td[win], F_fd[win], h, edges)
        f = np.linspace(0.5, 40.0, 4000)
        S_F = axle_loads.force_psd(Tf(f), axle_loads.unevenness_psd_hz(u["track_class"], v, f, band))
        psd_band = np.sqrt([np.trapezoid(np.where((f >= a) & (f < b), S_F, 0.0), f) for a, b in edges])
        row = {"train": tr.name, "axles": tr.n_axles, "mean_axle_load_kn": axle_kn,
               "ppv_rough_mm_s": 1e3 * ppv_r, "ppv_smooth_mm_s": 1e3 * ppv_s, "ppv_dynamic_mm_s": 1e3 * ppv_d,
               "kbfmax_rough_mm_s": 1e3 * kb_r, "kbfmax_smooth_mm_s": 1e3 * kb_s, "kbfmax_dynamic_mm_s": 1e3 * kb_d,
               "dynamic_energy_share": float((vz_d ** 2).sum() / (vz_r ** 2).sum()),
               "ppv_per_100kn_axle_mm_s": 1e3 * ppv_r / axle_kn * 100.0,
               "kbfmax_per_100kn_axle_mm_s": 1e3 * kb_r / axle_kn * 100.0,
               "ppv_smooth_per_100kn_axle_mm_s": 1e3 * ppv_s / axle_kn * 100.0,
               "dynamic_force_rms_over_wheel_load": float(np.nanmean(np.nanstd(f_dyn, axis=1) / tr.wheel_loads_n)),
               "contact_loss_fraction": hr["contact_loss_fraction"], "peak_to_static": hr["peak_to_static"],
               "one_wheel_mass_kg": float(one.axles[0].wheel_mass_kg),
               "one_wheel_contact_loss_samples": r1.attrs["health"]["contact_loss_samples"],
               "one_wheel_band_db": [float(x) for x in np.round(20 * np.log10(cmp["ratio"]), 2)],
               "one_wheel_worst_db": cmp["worst_db"], "one_wheel_rms_ratio": cmp["rms_ratio_total"],
               "one_wheel_td_over_psd": [float(x) for x in np.round(cmp["rms_time_domain_n"] / psd_band, 2)]}
        rows.append(row)
        spectra[tr.name] = {"td": cmp["rms_time_domain_n"].tolist(), "fd": cmp["rms_frequency_domain_n"].tolist(),
                            "psd": psd_band.tolist(), "wheel_load_n": float(one.wheel_loads_n[0])}
        print(json.dumps({k: (round(x, 4) if isinstance(x, float) else x) for k, x in row.items()}), flush=True)
    wall = time.perf_counter() - t_start
    if args.merge_rows:
        lines = Path(args.merge_rows).read_text().splitlines()
        earlier = [json.loads(line) for line in lines if line.startswith('{"train"')]
        rows = [r for r in earlier if r["train"] not in {q["train"] for q in rows}] + rows
    fc = np.sqrt(edges[:, 0] * edges[:, 1])
    _figure(rows, spectra, fc, args.out, run)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    record = {"benchmark": "train_loads", "date": time.strftime("%Y-%m-%d"), "commit": commit,
              "response": str(args.response), "system": system, "speed_km_h": round(v * 3.6, 3),
              "track_class": u["track_class"], "band_centres_hz": [round(x, 1) for x in fc], "wall_s": round(wall, 1),
              "rows": rows, "one_wheel_band_rms_n": spectra}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(f"{args.out}.json").write_text(json.dumps(record, indent=1))
    append_record(record, indent=None)


def _figure(rows, spectra, fc, out, run):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [r["train"] for r in rows]
    x = np.arange(len(rows))
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.4))
    cls = run["unevenness"]["track_class"]
    ax[0].bar(x - 0.2, [r["ppv_rough_mm_s"] for r in rows], 0.4, label=f"rough rail (class {cls})")
    ax[0].bar(x + 0.2, [r["ppv_smooth_mm_s"] for r in rows], 0.4, label="smooth rail (quasi-static)")
    ax[0].set_ylabel("mean vertical PPV over 5-21 m (mm/s)")
    ax[1].bar(x - 0.2, [r["ppv_per_100kn_axle_mm_s"] for r in rows], 0.4, label="rough rail")
    ax[1].bar(x + 0.2, [r["ppv_smooth_per_100kn_axle_mm_s"] for r in rows], 0.4, label="smooth rail")
    ax[1].set_ylabel("PPV per 100 kN mean axle load (mm/s)")
    for a in ax[:2]:
        a.set_xticks(x, names, rotation=20)
        a.legend(fontsize=8)
    for n in [n for n in names if n in spectra]:
        s = spectra[n]
        line, = ax[2].semilogy(fc, np.array(s["td"]) / s["wheel_load_n"], "o", ms=4, label=f"{n} time domain")
        ax[2].semilogy(fc, np.array(s["fd"]) / s["wheel_load_n"], "-", color=line.get_color(), lw=1)
    ax[2].set_xscale("log")
    ax[2].set_xlabel("one-third octave band centre (Hz)")
    ax[2].set_ylabel("dynamic contact force / static wheel load (band rms)")
    ax[2].set_title("one wheel: points time domain, lines moving-irregularity model", fontsize=9)
    ax[2].legend(fontsize=7, ncol=2)
    fig.suptitle(f"Train types at {run['speed_m_s'] * 3.6:.0f} km/h on system {run['system']} "
                 f"(benchmarks/train_loads.py)", fontsize=10)
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(f"{out}.png", dpi=110)


if __name__ == "__main__":
    main()
