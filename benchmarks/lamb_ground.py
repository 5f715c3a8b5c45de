"""Lamb's problem on the assembled ground: the model's surface velocity against Pekeris.

A homogeneous ground built with the library as the workflow builds it (three layers
of E = 150 MPa, nu = 0.25, rho = 2000 kg/m^3, 3 + 3 + 4 m, plan 25 x 20.15 m, 1 m grid,
8 cells per layer, enriched layer modes, ends and symmetry plane fixed, modes to
36 Hz, beta = 0, Lysmer dampers on the bottom and the far side). A vertical 12 Hz
Ricker force acts on the surface at x = 0.5 m, y = L_y / 2 (the half model: its mirror
image at x = -0.5 m is the other half of the load); the vertical velocity at
r = 3 ... 9 m along x is compared with Pekeris' closed form for the half-space under
the load and its image (:mod:`railvib.lamb`), in the window before the first
reflection: Rayleigh-peak amplitude ratio, arrival delay and apparent speed.

    python benchmarks/lamb_ground.py --scheme sbp4 --points lattice
    python benchmarks/lamb_ground.py --scheme w-afda --points lattice
    python benchmarks/lamb_ground.py --scheme sbp4 --points all

``--points all`` is the workflow's ``ground_constraint_points: all``: the layers hold
the ends and the symmetry plane in their FD problems (``held``), are enriched at every
interface point and coupled there; fixing adds no rows.

Prints one line per receiver and a summary, and appends a row to
benchmarks/results.jsonl.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from railvib import ground, modal, surface
from railvib.enrich import Enrichment
from railvib.material import Material
from railvib.naming import ENRICHED_FACES_HELD
from railvib.soil import layer_modes

E, NU, RHO = 150e6, 0.25, 2000.0
LX, LY, H, NZ = 25.0, 20.15, 1.0, 8
THICK = (3.0, 3.0, 4.0)
F_LAYER = {3.0: 60.0, 4.0: 66.0}
F_FIX = 36.0
X_LOAD = 0.5
RADII = np.arange(3.0, 10.0, 1.0)
F_RICKER, DT, T_END = 12.0, 5e-4, 0.4


def build(scheme: str, points: str, say=print):
    held = points == "all"
    spacing = None if held else 3.0
    faces = ENRICHED_FACES_HELD if held else None
    base = {}
    for t in sorted(set(THICK)):
        t0 = time.perf_counter()
        base[t] = layer_modes(size_m=(LX, LY, t), spacing_m=(H, H, t / NZ), material=Material(E, NU, RHO),
                              f_max_hz=F_LAYER[t],
                              enrichment=Enrichment(constraint_spacing_m=spacing, load_faces=faces), scheme=scheme,
                              progress=lambda s: None, held=held)
        say(f"layer {t} m: {base[t].n_modes} modes, {time.perf_counter() - t0:.1f} s")
    layers, depth = [], 0.0
    for i, t in enumerate(THICK):
        layers.append(ground.place_layer(base[t], depth, f"layer_{i + 1}"))
        depth += t
    t0 = time.perf_counter()
    if held:
        coupled = ground.couple_layers(layers, f_max_hz=F_FIX, constraint_spacing_m=None, dofs="chain")
        fixed = ground.fixed_from_held(coupled, size_y_m=LY, f_max_hz=F_FIX)
    else:
        fixed = ground.fixed_ground(layers, size_y_m=LY, f_max_hz=F_FIX, constraint_spacing_m=spacing,
                                    dofs="chain")
    say(f"fixed: {fixed.n_modes} modes, {time.perf_counter() - t0:.1f} s")
    dms = modal.damp(fixed, beta_s=0.0)
    mats = [dict(name=f"layer_{i + 1}", thickness_m=t, youngs_modulus_pa=E, poisson_ratio=NU, density_kg_m3=RHO)
            for i, t in enumerate(THICK)]
    t0 = time.perf_counter()
    recv = np.column_stack([X_LOAD + RADII, np.full(RADII.size, LY / 2)])
    ab = ground.absorbing_ground(dms, mats, size_x_m=LX, size_y_m=LY, spacing_m=H, nz_cells=NZ,
                                 receivers_xy_m=recv, track_half_width_m=1.0, scheme=scheme)
    say(f"absorbing: {ab.n_modes} modes, {time.perf_counter() - t0:.1f} s")
    return ab


def compare(ab, say=print, save_to=None) -> dict:
    """The comparison of :mod:`railvib.surface` (the rule surface_irf's), summarised;
    with ``save_to`` the response and the reference are written there (HDF5)."""
    material = dict(youngs_modulus_pa=E, poisson_ratio=NU, density_kg_m3=RHO)
    t = np.arange(0.0, T_END, DT)
    resp = surface.surface_response(ab, source_xy_m=(X_LOAD, LY / 2), distances_m=RADII, t_s=t,
                                    ricker_hz=F_RICKER, freq_hz=[F_RICKER])
    ref = surface.half_space_reference(resp, material)
    comp = surface.rayleigh_comparison(resp, ref, material)
    if save_to is not None:
        surface.save(save_to, resp, ref, comp, dict(benchmark="lamb_ground"))
    rows = [dict(r_m=c["distance_m"], peak_ratio=c["peak_ratio"], rms_ratio=c["rms_ratio"],
                 delay_ms=1e3 * c["delay_s"], xcorr_delay_ms=1e3 * c["xcorr_delay_s"],
                 peak_delay_ms=1e3 * c["peak_delay_s"], arrival_error=c["arrival_error"]) for c in comp]
    for row in rows:
        say(f"r = {row['r_m']:4.1f} m: peak model / Pekeris {row['peak_ratio']:.3f}, r.m.s. {row['rms_ratio']:.3f}, "
            f"arrival {row['delay_ms']:+.2f} ms ({100 * row['arrival_error']:+.2f} % of r / V_R; "
            f"cross-correlation lag {row['xcorr_delay_ms']:+.2f} ms; largest samples "
            f"{row['peak_delay_ms']:+.1f} ms apart)")
    vr = Material(E, NU, RHO).rayleigh_wave_speed_m_s
    r = np.array([row["r_m"] for row in rows])
    t_arr = np.array([row["delay_ms"] for row in rows]) * 1e-3 + r / vr
    speed = float(np.polyfit(t_arr, r, 1)[0])
    say(f"apparent Rayleigh speed {speed:.1f} m/s = {speed / vr:.3f} of V_R = {vr:.1f} m/s")
    return dict(peak_ratio_min=min(row["peak_ratio"] for row in rows),
                peak_ratio_max=max(row["peak_ratio"] for row in rows),
                delay_ms_max=max(abs(row["delay_ms"]) for row in rows),
                arrival_error_max=max(abs(row["arrival_error"]) for row in rows),
                apparent_speed_ratio=speed / vr, receivers=rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scheme", default="sbp4", choices=("sbp4", "w-afda"))
    ap.add_argument("--points", default="lattice", choices=("lattice", "all"))
    args = ap.parse_args()
    t0 = time.perf_counter()
    with threadpool_limits(limits=2):
        ab = build(args.scheme, args.points)
        out = Path(__file__).with_name("out")
        out.mkdir(exist_ok=True)
        summary = compare(ab, save_to=out / f"lamb_{args.scheme}_{args.points}.h5")
    row = dict(benchmark="lamb_ground", scheme=args.scheme, points=args.points, held=args.points == "all",
               date=time.strftime("%Y-%m-%d"),
               seconds=round(time.perf_counter() - t0, 1), **summary)
    with open(Path(__file__).with_name("results.jsonl"), "a") as fh:
        fh.write(json.dumps(row) + "\n")
    print(json.dumps({k: v for k, v in row.items() if k != "receivers"}))


if __name__ == "__main__":
    main()
