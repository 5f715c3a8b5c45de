"""Probe: is ``scipy.linalg.lu_solve`` (LAPACK getrs) safe to call from two threads?

Two Python threads solve with the same LU factors at once (one BLAS thread), 300
times; the results are compared with sequential solves. scipy 1.17.1's bundled
OpenBLAS 0.3.30 is not safe (hence :data:`railvib.bandsolve.GETRS_LOCK`).

Run by hand::

    python benchmarks/getrs_threads.py

Measured 2026-12-18 (``python benchmarks/getrs_threads.py``): wrong results in 0, 0,
3, 3 and 260 of 600 solves at sizes 50, 100, 200, 400 and 1,566 (the thesis fixing's
constraint rows) without the lock, none with it. The count varies from run to run.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import scipy.linalg as sla
from threadpoolctl import ThreadpoolController

from railvib import bandsolve


def wrong_results(r: int, lock: bool, reps: int = 300) -> int:
    rng = np.random.default_rng(0)
    lu = sla.lu_factor(rng.standard_normal((r, r)) + 50 * np.eye(r))
    rhs = [rng.standard_normal((r, 3)) for _ in range(2)]

    def solve(i):
        if lock:
            with bandsolve.GETRS_LOCK:
                return sla.lu_solve(lu, rhs[i], trans=i, check_finite=False)
        return sla.lu_solve(lu, rhs[i], trans=i, check_finite=False)

    ref = [solve(0), solve(1)]
    bad = 0
    with ThreadpoolController().limit(limits=1, user_api="blas"), ThreadPoolExecutor(2) as pool:
        for _ in range(reps):
            for got, want in zip(pool.map(solve, [0, 1]), ref):
                bad += int(np.abs(got - want).max() > 1e-10 * np.abs(want).max())
    return bad


if __name__ == "__main__":
    for size in (50, 100, 200, 400, 1566):
        print(f"size {size}: {wrong_results(size, False)} of 600 wrong without the lock, "
              f"{wrong_results(size, True)} with it", flush=True)
