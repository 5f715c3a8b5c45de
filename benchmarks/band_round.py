"""Benchmark: one round of concurrent band-solver slices at thesis size.

The round of :func:`railvib.eigen.solve_round` that the fixing's band solver
(:func:`railvib.bandsolve.bordered_band`) runs: ``P`` slices of ``k`` eigenvalues each,
right and left Krylov runs, their bordered solves batched. The problem is the
synthetic one of ``fix_band_thesis.py`` (one mirror class of the thesis fixing:
23,500 modes, 1,570 rows); the shifts are spaced ``STEP`` input modes apart from the
30 % point of the spectrum.

Run by hand (not part of the tests)::

    python benchmarks/band_round.py N_MODES N_ROWS P K STEP KRYLOV
    python benchmarks/band_round.py 23500 1570 16 200 300 arpack

Prints the wall and CPU time of the round, the time spent in the batched solves and
the batching figures. Measured 2026-12-18 (idle machine, 2 cores): ``arpack`` 241.3 s
(CPU / wall 1.97, solves 95.1 s); with one BLAS thread 319.2 s (CPU / wall 1.03:
ARPACK holds the GIL); ``schur`` 205.1 s (solves 161.5 s; 180.2 s with convergence
checks inside a cycle, since removed); ``32 100 150``: arpack 220.9 s, schur 171.1 s.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

from fix_band_thesis import synthetic_problem
from railvib import bandsolve, eigen


def main() -> None:
    n, r, n_slices, k, step = (int(a) for a in sys.argv[1:6])
    krylov = sys.argv[6] if len(sys.argv) > 6 else "arpack"
    omega2, R_r, R_l, _ = synthetic_problem(n, r, 89.0, 0.05, 1)
    R_r = np.linalg.qr(R_r.T)[0].T.copy()          # orthonormal rows, as constraint.row_basis gives
    R_l = np.linalg.qr(R_l.T)[0].T.copy()
    factor = bandsolve.BorderedFactor(omega2, R_r, R_l)
    w2 = np.sort(omega2)
    plans = [(w2[int(n * 0.3) + step * i], k) for i in range(n_slices)]
    inner = [0.0]
    many = factor.many

    def timed_many(shifts):
        solve_many = many(shifts)

        def run(items):
            t = time.perf_counter()
            out = solve_many(items)
            inner[0] += time.perf_counter() - t
            return out
        return run

    factor.many = timed_many
    t0, c0 = time.perf_counter(), os.times()
    _, fig = eigen.solve_round(factor, n, plans, symmetric=False, krylov=krylov, tol=1e-11)
    c1, t1 = os.times(), time.perf_counter()
    cpu = (c1.user - c0.user) + (c1.system - c0.system)
    print(f"n={n} r={r} P={n_slices} k={k} {krylov}: wall {t1 - t0:.1f} s, cpu {cpu:.1f} s "
          f"(x{cpu / (t1 - t0):.2f}), solves {inner[0]:.1f} s, {fig}")


if __name__ == "__main__":
    main()
