"""Benchmark: LAPACK ``dgeev`` (right and left vectors) on one and on two BLAS threads.

Decides whether the absorbing boundary's mirror classes (``modal.add_dampers``: one
dense ``dgeev`` per class) would gain from running in two processes with one thread
each instead of one after another with two threads. Random dense n x n matrix, seed 0.

Run by hand, on an idle machine::

    python benchmarks/geev_threads.py 3000
"""

from __future__ import annotations

import sys
import time

import numpy as np
import scipy.linalg as sla
from threadpoolctl import threadpool_limits


def main(n: int) -> None:
    a = np.random.default_rng(0).standard_normal((n, n))
    geev, = sla.get_lapack_funcs(("geev",), (a,))
    for threads in (1, 2):
        with threadpool_limits(limits=threads):
            t0 = time.perf_counter()
            geev(a.copy(), compute_vl=1, compute_vr=1)
            print(f"n = {n}, threads = {threads}: dgeev right + left {time.perf_counter() - t0:.1f} s", flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3000)
