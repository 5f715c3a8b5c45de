"""Benchmark: one round of the thesis fixing's band solver on the real problem.

``dump`` runs :func:`railvib.ground.fixed_ground` on the scaled thesis layers
(``results/ground/<ground>/layer{1,2,3}.h5`` from ``python benchmarks/ground_thesis.py
--until scale``) up to the first mirror class's bordered band problem and saves its
inputs (free eigenvalues, right and left constraint rows; about 0.6 GB) instead of
solving it. ``round`` then times one round of :func:`railvib.eigen.solve_round` on
them: the first slice alone (``first``) or the 16 slices of the stage log's second
round (``second``), right and left runs, on 2 BLAS threads, and checks each slice's
right and left eigenvalue counts.

Run by hand (not part of the tests)::

    python benchmarks/fix_band_round_thesis.py dump results/ground/g7d704f1827 /tmp/band_inputs.npz
    python benchmarks/fix_band_round_thesis.py round /tmp/band_inputs.npz second schur

Measured 2026-12-18 (idle machine, 2 cores; odd class, 23,273 modes, 1,566 rows) with
this script: dump 1 min 41 s; ``first schur`` 24.1 s (591 batched solves), ``first
arpack`` 46.7 s (562), no right/left mismatch. The 16-slice figures came from the probe
this script was cleaned up from (the same calls, /tmp/probe/round16.py, not kept):
``second schur`` 186.8 s (411 batched solves), ``second arpack`` 225.9 s (442), no
mismatch. Before ``railvib.bandsolve.GETRS_LOCK`` that probe's first slice by
Krylov-Schur gave wrong eigenvalues on both sides (largest 17,899 and 22,242
rad^2/s^2 against 25,795).
"""

from __future__ import annotations

import sys
import time

import numpy as np
from threadpoolctl import threadpool_limits

from railvib import bandsolve, eigen

SECOND_ROUND_SHIFTS = [32615.3, 48061.3, 61912.4, 74296.6, 85338.3, 96257.8, 106522, 116842, 126883, 136258,
                       145238, 153720, 162350, 171008, 179769, 187796]   # rad^2/s^2, logs/fix_ground


class _Dumped(Exception):
    pass


def dump(ground_dir: str, out: str) -> None:
    from railvib.ground import fixed_ground, fixing_dofs
    from railvib.modalset import ModalSet

    files = [f"{ground_dir}/layer{i}.h5" for i in (1, 2, 3)]
    skeletons = [ModalSet.load(f, modes=False) for f in files]
    rows = fixing_dofs(skeletons, size_y_m=50.05, constraint_spacing_m=1.95)      # config/thesis.yaml
    layers = [ModalSet.load(f, dofs=r) for f, r in zip(files, rows)]

    def save(omega2, R_r, R_l, w2_max, k0, symmetric, say=None):
        np.savez(out, omega2=omega2, R_r=R_r, R_l=R_l, w2_max=w2_max, k0=k0)
        raise _Dumped

    bandsolve.bordered_band = save
    with threadpool_limits(limits=2):
        try:
            fixed_ground(layers, size_y_m=50.05, f_max_hz=89.0, constraint_spacing_m=1.95, dofs="chain",
                         progress=print)
        except _Dumped:
            print(f"wrote {out}")


def run_round(path: str, which: str, krylov: str) -> None:
    d = np.load(path)
    omega2, R_r, R_l, w2_max = d["omega2"], d["R_r"], d["R_l"], float(d["w2_max"])
    n = omega2.size
    factor = bandsolve.BorderedFactor(omega2, R_r, R_l)
    plans = [(-0.01 * w2_max, 200)] if which == "first" else [(s, 200) for s in SECOND_ROUND_SHIFTS]
    with threadpool_limits(limits=2):
        t0 = time.perf_counter()
        slices, fig = eigen.solve_round(factor, n, plans, symmetric=False, krylov=krylov, tol=1e-11)
        wall = time.perf_counter() - t0
    mismatch = 0
    for s in slices:
        lr, ll = s.lam_r.real, s.lam_l.real
        mismatch += int(np.count_nonzero((lr > s.lo) & (lr <= s.hi)) != np.count_nonzero((ll > s.lo) & (ll <= s.hi)))
    top = max(float(s.lam_r.real.max()) for s in slices)
    print(f"{which} {krylov}: {wall:.1f} s, {fig['batches']} batched solves of "
          f"{fig['columns'] / max(fig['batches'], 1):.1f} vectors, {len(slices)} slices, right/left count "
          f"mismatch in {mismatch}, largest eigenvalue {top:.6g} rad^2/s^2")


if __name__ == "__main__":
    if sys.argv[1] == "dump":
        dump(sys.argv[2], sys.argv[3])
    else:
        run_round(sys.argv[2], sys.argv[3], sys.argv[4] if len(sys.argv) > 4 else "schur")
