"""Benchmark: one shift-invert slice of a thesis layer-1 symmetry class, two ways.

The class (8,892 DOFs) of ``benchmarks/layer1_eigen.py``'s layer (25 x 50.05 x 3 m,
0.65 x 0.65 x 0.375 m cells, E = 150 MPa, nu = 0.3, rho = 2000 kg/m^3), one slice of
k eigenvalues at the shift given (Hz), right and left ARPACK runs, one BLAS thread:

- ``lib``: :func:`railvib.eigen.splu_solver`, one SuperLU factorisation of ``a - sigma I``,
  plain solves for the right run and transposed ones for the left run;
- ``both``: factorisations of ``a - sigma I`` and of its transpose, both runs by
  SuperLU's transposed solves (twice as fast as its plain ones here).

Run by hand (not part of the tests)::

    python benchmarks/layer_slice.py [--k 300] [--shift-hz 60]

Prints the times and solve counts of both and appends a JSON line to
benchmarks/results.jsonl.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_limits

from _record import append_record
from railvib import eigen, fdgrid, krylov
from railvib.material import Material


def _class_matrix() -> sp.csr_matrix:
    grid = fdgrid.Grid.from_size((25.0, 50.05, 3.0), (0.65, 0.65, 0.375))
    k, m = fdgrid.system_matrices(grid, Material(150e6, 0.3, 2000.0))
    _, q = fdgrid.symmetry_classes(grid)[0]
    kc = (q.T @ k @ q).tocsr()
    mc = np.asarray((q.T @ sp.diags(m) @ q).diagonal()).ravel()
    return (sp.diags(1.0 / mc) @ kc).tocsr()


def _both_factors(a):
    lu = spla.splu(sp.csc_matrix(a), permc_spec="COLAMD")
    lu_t = spla.splu(sp.csc_matrix(a.T), permc_spec="COLAMD")
    return lambda b, trans="N": (lu_t if trans == "N" else lu).solve(b, trans="T")


def _slice(a, sigma: float, k: int, variant: str) -> dict:
    n = a.shape[0]
    calls = {"N": 0, "T": 0}
    t0 = time.perf_counter()
    shifted = sp.csc_matrix(a - sigma * sp.identity(n, format="csr"))
    raw = _both_factors(shifted) if variant == "both" else eigen.splu_solver(shifted)[0]

    def solve(b, trans="N"):
        calls[trans] += 1
        return raw(b, trans)

    t1 = time.perf_counter()
    lam_r, _ = krylov.krylov_arpack(solve, n, sigma, k, "N", 1e-10)
    t2 = time.perf_counter()
    lam_l, _ = krylov.krylov_arpack(solve, n, sigma, k, "T", 1e-10)
    t3 = time.perf_counter()
    return dict(factor_s=round(t1 - t0, 2), right_s=round(t2 - t1, 2), left_s=round(t3 - t2, 2),
                total_s=round(t3 - t0, 2), solves_right=calls["N"], solves_left=calls["T"],
                lam=np.sort(lam_r.real), lam_left=np.sort(lam_l.real))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--k", type=int, default=300, help="eigenvalues of the slice")
    ap.add_argument("--shift-hz", type=float, default=60.0, help="shift, Hz")
    args = ap.parse_args()
    a = _class_matrix()
    sigma = (2 * math.pi * args.shift_hz) ** 2
    with threadpool_limits(limits=1):
        runs = {variant: _slice(a, sigma, args.k, variant) for variant in ("lib", "both")}
    scale = float(np.abs(runs["lib"]["lam"]).max())
    record = dict(benchmark="layer_slice", n=int(a.shape[0]), k=args.k, shift_hz=args.shift_hz,
                  eig_diff_rel=float(np.abs(runs["lib"]["lam"] - runs["both"]["lam"]).max() / scale),
                  right_left_diff_rel=float(np.abs(runs["both"]["lam"] - runs["both"]["lam_left"]).max() / scale),
                  **{f"{v}_{key}": val for v, r in runs.items() for key, val in r.items()
                     if key not in ("lam", "lam_left")},
                  machine="2 cores, 24 GiB", date=time.strftime("%Y-%m-%d"))
    append_record(record)


if __name__ == "__main__":
    main()
