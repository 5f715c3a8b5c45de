"""Benchmark: the directly assembled, untruncated damped track-ground system in the
frequency domain (tests/track_ground_direct.py) against the modal chain's results.

On a coupled system of the workflow (default: the reference system of the default
preset), from the same inputs the chain used (the held SBP layer blocks, the Rayleigh
coefficients of its ground and track files, the absorbing dampers, the FE track with its
rail-pad dampers), at each frequency:

1. the rail point receptance |H| (m/N) at the rail node nearest the model's middle;
2. the vertical velocity transfer mobility ((m/s)/N) from that rail node to each receiver,

with the track tied to the ground at every ground surface DOF under it (the reference),
and, from the same factorisations, tied at the 3 m and 2 m lattices only (the modal
chain's Sec. 3.10 interface, untruncated). Printed next to the modal results of IRF files
(``--modal label=path``: rail receptance from :func:`railvib.axle_loads.rail_receptance`,
with the IRF's static residual; mobility from the modal sum) and of a residual-coupling
prototype's ``.npz`` (``--resid``; keys lam, rail_u, rail_w, rail_y, recv_u, F_full_rail).

Run by hand from the directory whose results/ hold the system (not part of the tests)::

    PYTHONPATH=<repo> python <repo>/benchmarks/track_ground_direct.py --system sc01a0fbc5d \\
        --modal "3 m lattice=results/system/sc01a0fbc5d/irf.h5" --out /tmp/direct_out/direct.json

Uses METIS nested dissection (``pip install pymetis``) when installed, else reverse
Cuthill-McKee (much slower). Appends a JSON line to benchmarks/results.jsonl.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))     # first: tests/track_ground_direct.py is the helper

import track_ground_direct as tgd  # noqa: E402
from _record import append_record, self_peak_rss_gb  # noqa: E402

from railvib import plan as rvplan  # noqa: E402
from railvib import statics  # noqa: E402
from railvib.axle_loads import rail_receptance  # noqa: E402
from railvib.config import load_config  # noqa: E402
from railvib.system import ModalIRF  # noqa: E402
from railvib.track.fromconfig import track_from_case  # noqa: E402

FREQS_HZ = (2.0, 5.0, 9.3, 12.0, 15.0, 18.5, 22.0, 26.0, 30.0, 34.0)


def _beta(path: str) -> float:
    m = re.search(r"beta([0-9.eE+-]+?)\.h5$", path)
    if m is None:
        raise ValueError(f"no Rayleigh beta in the file name {path!r}")
    return float(m.group(1))


def modal_sums(lam, rail_u, rail_w, recv_u_z, j, freq_hz):
    """Rail point receptance at node j (m/N, modal part) and the vertical velocity
    mobility to each receiver ((m/s)/N): ``sum_r p/(iw - lam) + conj(p)/(iw - conj(lam))``."""
    iw = 2j * np.pi * np.asarray(freq_hz, float)[:, None]
    lam = np.asarray(lam, complex)
    p = rail_u[j] * rail_w[j]
    H = (p / (iw - lam) + np.conj(p) / (iw - np.conj(lam))).sum(axis=1)
    q = recv_u_z * rail_w[j][None, :]                             # (n_recv, n_modes)
    Y = iw * ((q[None] / (iw - lam)[:, None, :]) + np.conj(q[None]) / (iw - np.conj(lam))[:, None, :]).sum(axis=2)
    return H, Y                                                   # (n_f,), (n_f, n_recv)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="config/config.yaml")
    ap.add_argument("--system", default="sc01a0fbc5d")
    ap.add_argument("--freqs", default=",".join(f"{f:g}" for f in FREQS_HZ), help="Hz, comma separated")
    ap.add_argument("--modal", action="append", default=[], help="label=irf.h5 (repeatable)")
    ap.add_argument("--resid", default=None, help="a residual-coupling prototype's .npz")
    ap.add_argument("--spacings", default="3,2", help="lattice spacings (m) tied as well, comma separated")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--solver", default="auto", choices=["auto", "pardiso", "metis", "rcm"],
                    help="pardiso: MKL PARDISO's Schur complement (RAILVIB_MKL_RT); metis/rcm: SuperLU last block; "
                         "auto: pardiso when MKL is found")
    ap.add_argument("--out", default=None, help="write the numbers as JSON here")
    ap.add_argument("--no-record", action="store_true", help="do not append to benchmarks/results.jsonl")
    args = ap.parse_args(argv)
    freqs = np.array([float(x) for x in args.freqs.split(",")])
    spacings = [None] + [float(x) for x in args.spacings.split(",") if x]

    cfg = load_config(args.config)
    plan = rvplan.Plan(cfg)
    sysent = plan.system_entry(args.system)
    gkey = sysent["ground"].split("/")[2]
    tkey = sysent["track"].split("/")[2]
    gm = cfg["ground_mesh"]
    tent = plan.track_entry(tkey)
    if abs(_beta(sysent["track"]) - tent["beta_s"]) > 1e-15:
        raise ValueError(f"the track file {sysent['track']} is not the track entry's beta {tent['beta_s']}")
    receivers_xy = rvplan.receiver_points(cfg)
    if args.modal:      # the chain's receiver DOFs (nearest z DOF; a tie between equidistant DOFs is broken by
        # DOF order, which differs between the chain's and the merged ground's numbering)
        receivers_xy = ModalIRF.load(args.modal[0].split("=", 1)[1]).receiver_xy_m
    t0 = time.perf_counter()
    ground = tgd.ground_side(statics.ground_blocks(plan.ground_statics_blocks(gkey)), plan.ground_materials(gkey),
                             size_x_m=gm["size_x_m"], size_y_m=gm["size_y_m"], spacing_m=plan.ground_spacing(gkey),
                             nz_cells=gm["nz_cells_per_layer"], alpha_1_s=plan.ground_entry(gkey)["alpha_1_s"],
                             beta_s=_beta(sysent["ground"]), receivers_xy_m=receivers_xy,
                             track_half_width_m=rvplan.track_footprint_half_width(cfg), scheme=plan.fd_scheme)
    track = tgd.track_side(track_from_case(tent["inputs"]), alpha_1_s=tent["alpha_1_s"], beta_s=tent["beta_s"])
    t_asm = time.perf_counter() - t0
    print(f"assembled in {t_asm:.1f} s: ground {ground.info}, track {track.info}", flush=True)
    _, rail_y = tgd.rail_order(track)
    j = int(np.argmin(np.abs(rail_y - rail_y[-1] / 2)))
    recv = ground.dofs.group("receivers").reshape(-1, 3)
    recv_xy = ground.dofs.coords[recv[:, 2], :2]
    with threadpool_limits(limits=args.threads):
        solver = args.solver
        if solver == "auto":
            solver = "pardiso" if tgd._mkl_rt() is not None else "metis"
        res = tgd.frequency_response(ground, track, freqs, spacings=spacings, rail_nodes=[j], ordering=solver,
                                     progress=lambda s: print(s, flush=True))
    w = 2 * np.pi * freqs
    rows = {}
    for s in spacings:
        o = res[str(s)]
        label = "direct, every point" if s is None else f"direct, {s:g} m lattice"
        rows[label] = dict(H=o["H_rail"][:, j, 0], Y=1j * w[:, None] * o["H_recv"][:, :, 2, 0], n_ties=o["n_ties"])
    for item in args.modal:
        label, path = item.split("=", 1)
        irf = ModalIRF.load(path)
        jm = int(np.argmin(np.abs(irf.rail_y_m - irf.rail_y_m[-1] / 2)))
        if abs(irf.rail_y_m[jm] - rail_y[j]) > 1e-6 or not np.allclose(irf.receiver_xy_m, recv_xy, atol=1e-6):
            raise ValueError(f"{path}: rail node or receivers differ from the direct model's")
        _, Y = modal_sums(irf.eigenvalues, irf.rail_u, irf.rail_w, irf.receiver_u[:, 2, :], jm, freqs)
        rows[label] = dict(H=rail_receptance(irf, irf.rail_y_m[jm], freqs), Y=Y, n_modes=int(irf.eigenvalues.size))
    if args.resid and Path(args.resid).exists():
        z = np.load(args.resid)
        jr = int(np.argmin(np.abs(z["rail_y"] - z["rail_y"][-1] / 2)))
        H, Y = modal_sums(z["lam"], z["rail_u"], z["rail_w"], z["recv_u"][2::3], jr, freqs)
        R = z["F_full_rail"][jr, jr] - statics.modal_static_flexibility(z["lam"], z["rail_u"], z["rail_w"])[jr, jr]
        rows["residual coupling"] = dict(H=H + R, Y=Y, n_modes=int(z["lam"].size))

    print(f"\nrail point receptance |H| (nm/N) at y = {rail_y[j]:.3f} m")
    print(f"{'f (Hz)':>8s}" + "".join(f"{k:>24s}" for k in rows))
    for k, f in enumerate(freqs):
        print(f"{f:8.1f}" + "".join(f"{1e9 * abs(r['H'][k]):24.3f}" for r in rows.values()))
    for i, xy in enumerate(recv_xy):
        print(f"\nvertical transfer mobility |Y| (nm/s/N) to the receiver at x = {xy[0]:.1f} m")
        print(f"{'f (Hz)':>8s}" + "".join(f"{k:>24s}" for k in rows))
        for k, f in enumerate(freqs):
            print(f"{f:8.1f}" + "".join(f"{1e9 * abs(r['Y'][k, i]):24.3f}" for r in rows.values()))
    ref = rows["direct, every point"]
    print("\nratio to the direct reference, mean over the frequencies >= 8 Hz of |Y| / |Y_direct| (all receivers), "
          "and of |H| / |H_direct|")
    band = freqs >= 8.0
    summary = {}
    for k, r in rows.items():
        ry = float(np.mean(np.abs(r["Y"][band]) / np.abs(ref["Y"][band])))
        rh = float(np.mean(np.abs(r["H"][band]) / np.abs(ref["H"][band])))
        summary[k] = dict(mobility_ratio_8hz_up=round(ry, 4), receptance_ratio_8hz_up=round(rh, 4))
        print(f"  {k:28s} mobility {ry:6.3f}   receptance {rh:6.3f}")
    record = dict(benchmark="track_ground_direct", system=args.system, freq_hz=freqs.tolist(),
                  rail_y_m=float(rail_y[j]), receiver_x_m=recv_xy[:, 0].tolist(),
                  n_ground_dofs=res["n_ground"], n_track_dofs=res["n_track"], n_ties_all=res["n_ties_all"],
                  assembly_s=round(t_asm, 1), seconds_per_frequency=np.round(res["seconds"], 1).tolist(),
                  solver=solver, factor_health=res["health"], peak_rss_gb=round(self_peak_rss_gb(), 2),
                  threads=args.threads, summary=summary,
                  receptance_nm_n={k: np.round(1e9 * np.abs(r["H"]), 4).tolist() for k, r in rows.items()},
                  mobility_nm_s_n={k: np.round(1e9 * np.abs(r["Y"]), 4).tolist() for k, r in rows.items()})
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(record, indent=1))
    if args.no_record:
        print(json.dumps(record))
    else:
        append_record(record, indent=None)


if __name__ == "__main__":
    main()
