"""Benchmark: the response stage alone at the thesis' size (issue 5, Sec. 5.6).

Thalys (26 axles), 9 s at 0.5 ms (18,000 steps), 500 rail nodes, 9 receivers x 3
components, over a coupled track-ground modal set of ``--modes`` damped modes spread
over 0.5-89 Hz (the thesis' band). The coupled set of the thesis' resolution is not
computed here (its track-ground coupling is its own benchmark), so the modes are
synthetic but physical in structure: symmetric shapes u* = phi / sqrt(2 i omega_d)
(Eq. 100) with Rayleigh damping beta = 0.0004 s, phi_r(y) = a_r sin(k_r y + theta_r)
along a 50.05 m rail, scaled so that the rail's static flexibility is about 1 mm per
100 kN. The cost per step depends only on the sizes, which are the thesis'.

Run by hand (not part of the tests)::

    python benchmarks/response_thesis.py [--modes 3000]

Prints the wall time and peak memory and appends a JSON line to benchmarks/results.jsonl.
Target: 60 s (thesis Table 5-1: 0.3 h).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from _record import append_record, self_peak_rss_gb
from railvib import unevenness, vehicle
from railvib.response import simulate
from railvib.system import ModalIRF


def synthetic_irf(n_modes: int, n_rail: int = 500, n_receivers: int = 9, length_m: float = 50.05, seed: int = 0):
    rng = np.random.default_rng(seed)
    f = np.sort(rng.uniform(0.5, 89.0, n_modes))
    w = 2 * np.pi * f
    zeta = 4e-4 * w / 2 + 0.02
    lam = -zeta * w + 1j * w * np.sqrt(1 - zeta ** 2)
    y = np.linspace(0.0, length_m, n_rail)
    k = rng.uniform(0.05, 6.0, n_modes)
    phi = np.sin(np.outer(y, k) + rng.uniform(0, 2 * np.pi, n_modes)) * np.sin(np.pi * y / length_m)[:, None]
    scale = np.sqrt(1e-8 / np.mean(np.sum(phi ** 2 / w ** 2, axis=1)))
    phi *= scale
    u = phi / np.sqrt(2j * w * np.sqrt(1 - zeta ** 2))
    recv = rng.standard_normal((n_receivers, 3, n_modes)) * scale * 0.1 / np.sqrt(2j * w * np.sqrt(1 - zeta ** 2))
    return ModalIRF(eigenvalues=lam, rail_u=u, rail_w=u, rail_y_m=y, receiver_u=recv,
                    receiver_xy_m=np.column_stack([np.arange(5.0, 23.0, 2.0), np.full(n_receivers, 25.0)]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--modes", type=int, default=3000, help="coupled damped modes")
    args = ap.parse_args()
    irf = synthetic_irf(args.modes)
    train = vehicle.train("thalys")
    prof = unevenness.profile_function(3, 2016, -220.0, 270.0, (100 / 3.6 / 89.0, 304.8), 4000)
    t0 = time.perf_counter()
    res = simulate(irf, train, speed_m_s=100 / 3.6, step_s=5e-4, duration_s=9.0, k_h=1.153e11,
                   unevenness=prof, progress=lambda s: print(s, flush=True))
    wall = time.perf_counter() - t0
    peak_gb = self_peak_rss_gb()
    rec = {"benchmark": "response_thesis", "date": time.strftime("%Y-%m-%d"), "modes": args.modes,
           "rail_nodes": int(irf.rail_y_m.size), "axles": int(train.n_axles), "steps": int(res.time_s.size - 1),
           "wall_s": round(wall, 1), "peak_rss_gb": round(peak_gb, 2), "health": res.attrs["health"]}
    append_record(rec, indent=None)


if __name__ == "__main__":
    main()
