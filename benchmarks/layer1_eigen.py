"""Benchmark: eigen-analysis of the thesis' layer 1 (Sec. 5.7, Table 5-1).

25 x 50.05 x 3 m, 0.65 m mesh (38 x 77 x 8 cells, 74,070 DOFs), E = 150 MPa,
nu = 0.3, rho = 2000 kg/m^3, every mode below 100 Hz. The thesis took 8.6 h on an
8-core Xeon; the target here is 20 min and 12 GB on 2 cores.

Run by hand (not part of the tests)::

    python benchmarks/layer1_eigen.py [--f-max 100] [--out benchmarks/out/layer1.h5]

Prints wall time, peak resident memory, modes found and the health figures, and
appends a JSON line to benchmarks/results.jsonl.
"""

from __future__ import annotations

import argparse
import resource
import time
from pathlib import Path

from _record import append_record
from railvib.material import Material
from railvib.soil import layer_modes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--f-max", type=float, default=100.0, help="highest frequency kept, Hz")
    ap.add_argument("--method", default="auto", help="solver method: auto, dense, slices")
    ap.add_argument("--slice-modes", type=int, default=400)
    ap.add_argument("--workers", type=int, default=2, help="symmetry classes solved in parallel")
    ap.add_argument("--dense-limit", type=int, default=3000)
    ap.add_argument("--out", default=None, help="optional HDF5 output")
    args = ap.parse_args()
    t0 = time.perf_counter()
    modes = layer_modes(size_m=(25.0, 50.05, 3.0), spacing_m=(0.65, 0.65, 3.0 / 8),
                        material=Material(150e6, 0.3, 2000.0), f_max_hz=args.f_max,
                        solver=dict(method=args.method, slice_modes=args.slice_modes,
                                    dense_limit=args.dense_limit, workers=args.workers),
                        progress=lambda line: print(line, flush=True))
    wall = time.perf_counter() - t0
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        modes.save(args.out)
    # peak resident set of this process and of its (largest) worker process, in GB
    peak_gb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
               + resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * args.workers) / 1024 ** 2
    health = {k: v for k, v in modes.attrs["health"].items() if k != "classes"}
    record = dict(benchmark="layer1_eigen", f_max_hz=args.f_max, wall_s=round(wall, 1),
                  peak_rss_gb=round(peak_gb, 2), modes=modes.n_modes, health=health,
                  solver=dict(method=args.method, slice_modes=args.slice_modes, dense_limit=args.dense_limit,
                              workers=args.workers), machine="2 cores, 24 GiB",
                  date=time.strftime("%Y-%m-%d"))
    append_record(record)


if __name__ == "__main__":
    main()
