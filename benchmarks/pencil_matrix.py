"""Benchmark: the damped state problem's standard matrix, ``H = F^-1 E2`` (block-
diagonal ``F`` inverted in closed form) against ``G = E2^-1 F`` (LU of ``E2`` and m
triangular solves), as ``pencil.pencil_matrix`` forms them for ``dgeev``.

The modal ``F`` of m = 2 k states (k complex pairs, :class:`railvib.pencil.StateLayout`)
and a dense random ``E2``, seed 7; each route timed 3 times, the fastest kept.

Run by hand, on an idle machine::

    python benchmarks/pencil_matrix.py 4000
"""

from __future__ import annotations

import sys
import time

import numpy as np
import scipy.sparse as sp

from _record import append_record
from railvib import pencil


def main(m: int) -> None:
    k = m // 2
    rng = np.random.default_rng(7)
    a, b = -rng.uniform(1.0, 20.0, k), np.sort(rng.uniform(10.0, 600.0, k))
    j0 = 2 * np.arange(k)
    rows, cols = np.concatenate([j0, j0 + 1, j0, j0 + 1]), np.concatenate([j0, j0 + 1, j0 + 1, j0])
    F = sp.csr_matrix((np.concatenate([a, -a, -b, -b]), (rows, cols)), (2 * k, 2 * k))
    E2 = np.eye(2 * k) + 0.05 * rng.standard_normal((2 * k, 2 * k))
    times = {}
    for route, limit in (("H = F^-1 E2", pencil.LEFT_FROM_F_MAX_COND), ("G = E2^-1 F", 0.0)):
        pencil.LEFT_FROM_F_MAX_COND, keep = limit, pencil.LEFT_FROM_F_MAX_COND
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            M, Finv = pencil.pencil_matrix(E2, F)
            inverted = Finv is not None
            best = min(best, time.perf_counter() - t0)
            del M
        pencil.LEFT_FROM_F_MAX_COND = keep
        assert inverted == (route[0] == "H")
        times[route] = best
        print(f"m = {2 * k}: {route}: {best:.2f} s (fastest of 3)", flush=True)
    append_record({"benchmark": "pencil_matrix", "m": 2 * k, "H_s": round(times["H = F^-1 E2"], 3),
                   "G_s": round(times["G = E2^-1 F"], 3), "machine": "2 cores, 24 GiB",
                   "date": time.strftime("%Y-%m-%d")}, indent=None)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 4000)
