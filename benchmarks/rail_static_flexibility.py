"""Benchmark: the static flexibility the wheels see along the rail of a coupled
track-ground system, and a smooth-rail passage at two speeds.

For a modal set the static receptance of rail node i is the modal sum
``2 Re sum_r U_ir W_ir / (-lambda_r)`` (m/N) plus the rail's static correction
(``ModalIRF.rail_residual``: the full track on the full ground minus the modal part,
:mod:`railvib.statics`, or on a lattice ground the residual of the truncated track modes
alone). On an infinite, uniform track it would not depend on the position along the
track except at the sleepers; the modal part alone ripples where the truncated ground
modes leave their mark, and the track modes' residual alone does not remove it. A wheel of load W
at speed v riding over a ripple of amplitude dh and wavelength L sees an effective
unevenness W dh at the frequency v / L, present on a perfectly smooth rail.

Run by hand, from the repository root::

    python benchmarks/rail_static_flexibility.py results/response/<run>.h5 [--speeds-km-h 100,300]

The response file names the system (its irf.h5) and the run parameters (step, Hertz
constant, run-in). Prints the static flexibility every 0.5 m, the range of the rail's point receptance
along the model at a few frequencies (``--receptance-hz``) and, per speed, the
smooth-rail vertical PPV at the receivers and the first wheel's contact force range
(per unit static wheel load) in bands of its position along the model.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from railvib import axle_loads, statics, vehicle
from railvib.response import Response, simulate
from railvib.system import ModalIRF


def static_rail_flexibility(irf: ModalIRF) -> tuple[np.ndarray, np.ndarray]:
    """(modal, residual) static point flexibility of every rail node, m/N, shape (n_rail,).

    The modal part is ``2 Re sum_r U W / (-lambda_r)`` (:func:`railvib.statics.modal_static_flexibility`,
    the IRFs' convention; before 2026-12-22 this benchmark printed half of it)."""
    modal = np.diag(statics.modal_static_flexibility(irf.eigenvalues, irf.rail_u, irf.rail_w)).copy()
    res = np.zeros_like(modal) if irf.rail_residual is None else np.diag(np.atleast_2d(irf.rail_residual)).copy()
    return modal, res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("response")
    ap.add_argument("--speeds-km-h", default="100,300")
    ap.add_argument("--train", default="thalys")
    ap.add_argument("--receptance-hz", default="0,5,10,15,18.5,22,30",
                    help="frequencies (Hz) at which to print the rail's point receptance range along y = 2..L-2 m")
    args = ap.parse_args()
    section = Response.load(args.response).attrs["provenance"]["workflow"]["config_section"]
    run = section.get("run", section)
    irf = ModalIRF.load(Path(args.response).parents[1] / "system" / run["system"] / "irf.h5")
    modal, res = static_rail_flexibility(irf)
    y = irf.rail_y_m
    inner = (y > 2.0) & (y < y[-1] - 2.0)
    total = modal + res
    f_top_hz = np.abs(irf.eigenvalues).max() / 2 / np.pi
    print(f"system {run['system']}: {irf.eigenvalues.size} modes to {f_top_hz:.1f} Hz, "
          f"{y.size} rail nodes over {y[-1]:.2f} m")
    print(f"static point flexibility 2 m from the ends on: {1e9 * total[inner].min():.2f} to "
          f"{1e9 * total[inner].max():.2f} nm/N (modal part {1e9 * modal[inner].min():.2f} to "
          f"{1e9 * modal[inner].max():.2f}, static correction {1e9 * res[inner].min():.2f} to "
          f"{1e9 * res[inner].max():.2f})")
    for yy in np.arange(0.0, y[-1] + 1e-9, 0.5):
        i = int(np.argmin(np.abs(y - yy)))
        print(f"  y {y[i]:6.2f} m  modal {1e9 * modal[i]:7.3f}  residual {1e9 * res[i]:7.3f}  "
              f"total {1e9 * total[i]:7.3f} nm/N")
    ys = np.arange(2.0, y[-1] - 2.0 + 1e-9, 0.25)
    for f_hz in [float(x) for x in args.receptance_hz.split(",") if x]:
        amp = np.abs([axle_loads.rail_receptance(irf, yy, np.array([f_hz]))[0] for yy in ys])
        print(f"rail point receptance at {f_hz:5.1f} Hz, y = 2..{y[-1] - 2.0:.2f} m: {1e9 * amp.min():6.2f} to "
              f"{1e9 * amp.max():6.2f} nm/N (max/min {amp.max() / amp.min():.2f})", flush=True)
    tr = vehicle.train(args.train)
    h, k_h = float(run["time"]["step_s"]), float(run["contact"]["hertz_constant_n_m1_5"])
    for kmh in [float(s) for s in args.speeds_km_h.split(",") if s]:
        v = kmh / 3.6
        duration = (run["run_in_m"] + y[-1] + float(tr.axle_positions_m[-1]) + 5.0) / v
        s = simulate(irf, tr, speed_m_s=v, step_s=h, k_h=k_h, run_in_m=run["run_in_m"],
                     rail_residual=irf.rail_residual, duration_s=duration)
        ppv = 1e3 * np.abs(s.receiver_velocity_m_s[:, 2]).max(axis=1)
        f_rel, y0 = s.contact_force_n[0] / tr.wheel_loads_n[0], s.axle_y_m[0]
        bands = [(0.0, 2.0), (2.0, 8.0), (8.0, 12.0), (12.0, y[-1] - 2.0), (y[-1] - 2.0, y[-1])]
        sel = [(a, b, f_rel[(y0 >= a) & (y0 < b)]) for a, b in bands]
        rng = "; ".join(f"{a:.0f}-{b:.0f} m: {f.min():.2f}-{f.max():.2f}" for a, b, f in sel if f.size)
        print(f"{args.train} {kmh:.0f} km/h, smooth rail: vertical PPV (mm/s) {np.round(ppv, 2).tolist()}; "
              f"first wheel F/W by position: {rng}", flush=True)
        # where the first receiver's vertical velocity has its energy, and whether its
        # largest samples come while an axle enters or leaves the model (clamped ends)
        vz = s.receiver_velocity_m_s[0, 2]
        amp, f_hz = np.abs(np.fft.rfft(vz)), np.fft.rfftfreq(vz.size, h)
        edges = [0.0, 5.0, 12.0, 20.0, 28.0, 36.0, 0.5 / h]
        share = [float((amp[(f_hz >= a) & (f_hz < b)] ** 2).sum()) for a, b in zip(edges[:-1], edges[1:])]
        share = np.asarray(share) / sum(share)
        top = np.argsort(np.abs(vz))[-50:]
        at_end = sum(bool(np.any((np.abs(s.axle_y_m[:, j]) < 2.0) | (np.abs(s.axle_y_m[:, j] - y[-1]) < 2.0)))
                     for j in top)
        inside = (s.axle_y_m > 4.0) & (s.axle_y_m < y[-1] - 4.0)
        f_all = s.contact_force_n / tr.wheel_loads_n[:, None]
        print(f"  receiver 0 energy by band {[f'{a:g}-{b:g} Hz' for a, b in zip(edges[:-2], edges[1:-1])]}+: "
              f"{np.round(share, 3).tolist()}; of its 50 largest samples {at_end} with an axle within 2 m of "
              f"a model end; every wheel 4 m inside the ends: F/W {f_all[inside].min():.2f}-{f_all[inside].max():.2f}",
              flush=True)


if __name__ == "__main__":
    main()
