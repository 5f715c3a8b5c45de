"""Benchmark: the enrichment's class-load basis on the thesis layer 3 (4 m, 0.65 m grid).

:func:`railvib.enrich.load_basis` (SVD of the loads' non-zero class rows) against the
SVD of the whole class-load block ``q^T F`` that it replaced, on the first two symmetry
classes, one BLAS thread (as in the layer workers). Also checks that both span the
same space (difference of the orthogonal projectors).

Run by hand (not part of the tests)::

    python benchmarks/enrich_load_basis.py

Measured 2026-12-18 (idle machine): class 1 (8,892 class DOFs, 517 independent loads
of 4,180) 3.43 s against 62.4 s, class 2 (9,633, 537) 3.66 s against 66.5 s;
projector difference 3.7e-15 and 4.9e-15.
"""

from __future__ import annotations

import time

import numpy as np
from threadpoolctl import threadpool_limits

from railvib import enrich, fdgrid, soil


def main() -> None:
    threadpool_limits(1)
    grid = fdgrid.Grid.from_size((25.0, 50.05, 4.0), (0.65, 0.65, 0.5))
    e_op, kept_xyz, kept_comp, _, face = soil.face_operator(grid)
    f_full = e_op[enrich.load_points(face, kept_xyz, kept_comp, 1.95)].T.tocsc()
    for i, (_, q) in enumerate(fdgrid.symmetry_classes(grid)[:2]):
        t = time.perf_counter()
        basis = enrich.load_basis(q, f_full)
        t_new = time.perf_counter() - t
        block = np.asarray((q.T @ f_full).todense())
        t = time.perf_counter()
        ref, _ = enrich.column_basis(block, None, enrich.RANK_RTOL)
        t_old = time.perf_counter() - t
        diff = np.abs(basis @ basis.T - ref @ ref.T).max()
        print(f"class {i + 1}: {q.shape[1]} class DOFs, {basis.shape[1]} independent loads of {f_full.shape[1]}: "
              f"{t_new:.2f} s against {t_old:.1f} s for the whole block; projector difference {diff:.1e}")


if __name__ == "__main__":
    main()
