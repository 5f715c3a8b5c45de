"""Benchmark: why the track and soil variants of Chapters 7 and 8 move the levels as they
do, measured on the coupled track-ground systems the studies ran on (issue 20).

For every case of the named studies (default: the track variants and the soil's
Poisson ratio), on its coupled system's modal IRF (``results/system/<key>/irf.h5``,
found through the config's plan), at the rail node nearest the model's middle:

1. the rail's point receptance ``alpha_r(f)`` (:func:`railvib.axle_loads.rail_receptance`,
   static correction included): its static value and its frequency of largest
   magnitude in the band (the track-on-support resonance where the band holds one);
2. the dynamic contact force per unit unevenness of the reference train's first wheel,
   ``T(f) = -1 / (alpha_r + alpha_w + 1/k_c)`` (:func:`railvib.axle_loads.axle_transfer`,
   the moving-irregularity model);
3. the vertical transfer mobility ``M(f)`` from that rail node to each receiver
   (velocity per force, from the same modes);
4. the ground's vertical velocity per unit unevenness ``T M`` and its change against
   the study's reference case, in dB, per one-third octave band (the ratio of the band
   powers, 0.1 Hz lines). This is the insertion gain of the
   variant in the moving-irregularity view; the passages add the quasi-static load and
   several axles, so the study tables' PPV need not follow it band for band, but their
   sign should where the dynamic part dominates;
5. from the case's passage itself (``results/response/<run>.h5``, the study's run):
   the vertical velocity's band energy at the same receivers, against the reference
   case's, in dB, and the share of the first receiver's energy per band.

Run by hand from a checkout whose ``results/`` holds the studies' systems::

    python benchmarks/track_variants.py [--config config/config.yaml] \
        [--studies rail_pad_stiffness,under_ballast_mat] [--receivers-m 5,11,21]

Prints one block per study and appends a JSON line to benchmarks/results.jsonl.
"""

from __future__ import annotations

import argparse
import subprocess
import time
from pathlib import Path

import numpy as np

from railvib import axle_loads, vehicle
from railvib.axle_loads import third_octave_edges_hz
from railvib.config import load_config
from railvib.plan import Plan
from railvib.response import Response
from railvib.system import ModalIRF

try:
    from _record import append_record
except ImportError:  # run from elsewhere
    from benchmarks._record import append_record

DEFAULT_STUDIES = ("rail_pad_stiffness", "track_stiffness", "under_sleeper_pad", "under_ballast_mat",
                   "embankment", "poisson_ratio")


def transfer_mobility(irf: ModalIRF, node: int, freq_hz: np.ndarray) -> np.ndarray:
    """Vertical velocity of every receiver per unit vertical force at rail node ``node``,
    ``(n_receivers, n_f)`` complex, m/(N s)."""
    lam = np.asarray(irf.eigenvalues, complex)
    iw = 2j * np.pi * np.asarray(freq_hz, float)[:, None]
    p = irf.receiver_u[:, 2, :] * irf.rail_w[node][None, :]          # (n_r, n_modes)
    kern = 1.0 / (iw - lam)                                           # (n_f, n_modes)
    kern_c = 1.0 / (iw - np.conj(lam))
    return (iw[:, 0][None, :] * (p @ kern.T + np.conj(p) @ kern_c.T))


def band_gain_db(spectrum, reference, freq_hz: np.ndarray, edges_hz: np.ndarray) -> np.ndarray:
    """Band level of ``spectrum`` over that of ``reference`` (both (n_f,), on equally spaced
    lines ``freq_hz``), ``10 log10(sum |s|^2 / sum |r|^2)`` per band, ``(n_bands,)`` dB."""
    out = []
    for lo, hi in edges_hz:
        sel = (freq_hz >= lo) & (freq_hz < hi)
        out.append(10 * np.log10((np.abs(spectrum[sel]) ** 2).sum() / (np.abs(reference[sel]) ** 2).sum())
                   if sel.any() else np.nan)
    return np.asarray(out)


def passage_bands(path: Path, receivers_m, edges_hz: np.ndarray) -> tuple[np.ndarray, list]:
    """Vertical velocity energy per band ``(n_receivers, n_bands)`` (m^2/s^2, Hann-free
    periodogram sums) at the receivers nearest ``receivers_m``, and their distances, m."""
    r = Response.load(path)
    x_r = r.receiver_xy_m[:, 0]
    pick = [int(np.argmin(np.abs(x_r - d))) for d in receivers_m]
    step_s = float(r.time_s[1] - r.time_s[0])
    out = []
    for i in pick:
        vz = r.receiver_velocity_m_s[i, 2]
        power, f_hz = np.abs(np.fft.rfft(vz)) ** 2, np.fft.rfftfreq(vz.size, step_s)
        out.append([power[(f_hz >= lo) & (f_hz < hi)].sum() for lo, hi in edges_hz])
    return np.asarray(out), [float(x_r[i]) for i in pick]


def case_figures(irf: ModalIRF, axle, k_h: float, freq_hz: np.ndarray, receivers_m) -> dict:
    y = irf.rail_y_m
    node = int(np.argmin(np.abs(y - 0.5 * y[-1])))
    y_mid = float(y[node]) + 1e-9 * (y[1] - y[0])                  # strictly inside, on the node
    alpha = axle_loads.rail_receptance(irf, y_mid, freq_hz)
    static = float(np.real(axle_loads.rail_receptance(irf, y_mid, np.array([0.0]))[0]))
    T = axle_loads.axle_transfer(irf, axle, y_mid, freq_hz, k_h)
    M = transfer_mobility(irf, node, freq_hz)
    x_r = irf.receiver_xy_m[:, 0]
    pick = [int(np.argmin(np.abs(x_r - d))) for d in receivers_m]
    return dict(y_m=float(y[node]), static_nm_n=1e9 * static, alpha=alpha, T=T, V=T[None, :] * M[pick],
                peak_hz=float(freq_hz[int(np.argmax(np.abs(alpha)))]),
                receivers_m=[float(x_r[i]) for i in pick])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default="config/config.yaml")
    ap.add_argument("--studies", default=",".join(DEFAULT_STUDIES))
    ap.add_argument("--receivers-m", default="5,11,21")
    ap.add_argument("--f-low-hz", type=float, default=2.0)
    args = ap.parse_args()
    cfg = load_config(args.config)
    plan = Plan(cfg)
    f_band = float(cfg["ground_mesh"]["f_max_hz"]["track_ground_coupling"])
    freq_hz = np.arange(args.f_low_hz, f_band + 1e-9, 0.1)
    edges = third_octave_edges_hz(args.f_low_hz + 0.5, f_band)
    centres = np.sqrt(edges[:, 0] * edges[:, 1])
    receivers_m = [float(s) for s in args.receivers_m.split(",") if s]
    k_h = float(cfg["contact"]["hertz_constant_n_m1_5"])
    record = dict(benchmark="track_variants", date=time.strftime("%Y-%m-%d"),
                  results_commit=subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                                text=True).stdout.strip(),
                  band_centres_hz=np.round(centres, 1).tolist(), studies={})
    for study in [s for s in args.studies.split(",") if s]:
        ref_case = cfg["studies"][study].get("reference_case")
        cases = plan.study_cases_of(study)
        rows, ref, ref_bands = {}, None, None
        for case in ([ref_case] + [c for c in cases if c != ref_case]):
            rkey = plan.run_of_case[(study, case)]
            run = plan.runs[rkey]
            path = Path("results/system") / run["system"] / "irf.h5"
            if not path.exists():
                print(f"{study}/{case}: {path} missing, skipped")
                continue
            irf = ModalIRF.load(path)
            axle = vehicle.train(run["train"])._axle(0)
            fig = case_figures(irf, axle, k_h, freq_hz, receivers_m)
            if ref is None:
                ref = fig
            gain = [band_gain_db(fig["V"][i], ref["V"][i], freq_hz, edges) for i in range(len(receivers_m))]
            force_gain = band_gain_db(fig["T"], ref["T"], freq_hz, edges)
            resp = Path("results/response") / f"{rkey}.h5"
            passage = {}
            if resp.exists():
                bands, _ = passage_bands(resp, receivers_m, edges)
                ref_bands = bands if ref_bands is None else ref_bands
                passage = dict(passage_gain_db={f"{d:g}": np.round(10 * np.log10(b / rb), 1).tolist()
                                                for d, b, rb in zip(fig["receivers_m"], bands, ref_bands)},
                               passage_share=np.round(bands[0] / bands[0].sum(), 3).tolist())
            rows[case] = dict(run=rkey, **passage, system=run["system"], static_nm_n=round(fig["static_nm_n"], 2),
                              receptance_peak_hz=round(fig["peak_hz"], 1),
                              receptance_peak_nm_n=round(1e9 * float(np.abs(fig["alpha"]).max()), 2),
                              force_gain_db=np.round(force_gain, 1).tolist(),
                              velocity_gain_db={f"{d:g}": np.round(g, 1).tolist()
                                                for d, g in zip(fig["receivers_m"], gain)})
        record["studies"][study] = rows
        print(f"\n{study} (reference case {ref_case}; bands {np.round(centres, 1).tolist()} Hz)")
        for case, r in rows.items():
            print(f"  {case:18s} static {r['static_nm_n']:6.2f} nm/N, "
                  f"|alpha_r| largest at {r['receptance_peak_hz']:5.1f} Hz "
                  f"({r['receptance_peak_nm_n']:.1f} nm/N); "
                  f"force gain {r['force_gain_db']} dB")
            for d, g in r["velocity_gain_db"].items():
                print(f"  {'':18s}   ground velocity gain at {d:>4s} m: {g} dB")
            for d, g in r.get("passage_gain_db", {}).items():
                print(f"  {'':18s}   passage band level against the reference at {d:>4s} m: {g} dB")
            if "passage_share" in r:
                print(f"  {'':18s}   passage energy share per band at the first receiver: {r['passage_share']}")
    append_record(record, indent=None)


if __name__ == "__main__":
    main()
