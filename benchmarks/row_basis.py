"""Benchmark: the fixing's row basis of one mirror class, on all rows and on one row of each pair.

A mirror class of the thesis fixing has 23,273 modes under the 3,140 interface and
fixing rows, but a row and its mirror image impose the same condition on a mode of
definite parity (:func:`railvib.mirror.class_rows`), so the class's rank is 1,570. The
row basis (:func:`railvib.constraint.row_basis`, an economy SVD) is taken twice per class
(right and left shapes). Here the rows are random: ``N_ROWS`` of them, stacked twice
(the mirror pairs), against the ``N_ROWS`` alone. Seed 0.

Run by hand, on an idle machine::

    python benchmarks/row_basis.py 23273 1570
"""

from __future__ import annotations

import sys
import time

import numpy as np

from railvib import constraint


def main(n_modes: int, n_rows: int) -> None:
    rows = np.random.default_rng(0).standard_normal((n_rows, n_modes))
    for name, S in (("one row of each pair", rows), ("all rows (pairs)", np.vstack([rows, -rows]))):
        t0 = time.perf_counter()
        _, rank, _ = constraint.row_basis(S, constraint.RANK_RTOL)
        print(f"{name}: {S.shape[0]} x {S.shape[1]}, rank {rank}, {time.perf_counter() - t0:.1f} s", flush=True)


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:3]]
    main(*(args if len(args) == 2 else (23273, 1570)))
