"""Benchmark: time and memory of add_dampers' dense step after ``dgeev`` (non-symmetric).

Builds a synthetic real modal state pencil like the absorbing boundary's
(:func:`railvib.pencil.pencil_modes`): ``m = 2 k`` states of ``k`` complex damped
modes (block-diagonal ``E``, ``F`` of :class:`railvib.pencil.StateLayout`), and
``E2 = E + Bw^T Bu`` from ``n_d`` random dampers, then runs ``_pencil_modes``. The
resident set is sampled every 20 ms; printed: the time of ``dgeev`` and of the
normalisation and checks, and the peak resident set above the one before the call
during each, in units of ``m^2`` doubles (one real m x m matrix).

Run by hand, with the library to measure first on the path::

    python benchmarks/pencil_memory.py 4000
    PYTHONPATH=/tmp/oldrv python benchmarks/pencil_memory.py 4000   # an older checkout

Measured 2026-12-18 (2 cores): see benchmarks/README.md.
"""

from __future__ import annotations

import sys
import threading
import time

import numpy as np
import scipy.sparse as sp

from railvib import pencil


def _rss_bytes() -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


def main() -> None:
    m = int(sys.argv[1])
    k = m // 2
    rng = np.random.default_rng(7)
    a = -rng.uniform(1.0, 20.0, k)
    b = np.sort(rng.uniform(10.0, 600.0, k))
    j0 = 2 * np.arange(k)
    rows = np.concatenate([j0, j0 + 1, j0, j0 + 1])
    cols = np.concatenate([j0, j0 + 1, j0 + 1, j0])
    E = sp.csr_matrix((np.concatenate([np.ones(k), -np.ones(k), np.zeros(k), np.zeros(k)]), (rows, cols)), (m, m))
    F = sp.csr_matrix((np.concatenate([a, -a, -b, -b]), (rows, cols)), (m, m))
    n_d = int(1.3 * m)
    Bu = 0.05 * rng.standard_normal((n_d, m))
    Bw = Bu + 0.01 * rng.standard_normal((n_d, m))
    E2 = Bw.T @ Bu
    del Bu, Bw
    E2[np.arange(m), np.arange(m)] += E.diagonal()

    phase = {"name": "dgeev", "base": _rss_bytes(), "peak": {}}
    stop = threading.Event()

    def sample():
        while not stop.is_set():
            name = phase["name"]
            phase["peak"][name] = max(phase["peak"].get(name, 0), _rss_bytes() - phase["base"])
            time.sleep(0.02)

    times = {}
    t0 = [time.perf_counter()]

    def say(line):
        times[phase["name"]] = time.perf_counter() - t0[0]
        t0[0] = time.perf_counter()
        if "dgeev" in line:
            phase["name"] = "normalisation"

    th = threading.Thread(target=sample, daemon=True)
    th.start()
    lam, X, Y, fac, health = pencil.pencil_modes(E2, F, False, say=say)
    stop.set()
    th.join()
    unit = m * m * 8
    print(f"m = {m}: dgeev {times['dgeev']:.1f} s, peak +{phase['peak']['dgeev'] / unit:.2f} m^2 doubles; "
          f"normalisation {times['normalisation']:.1f} s, peak +{phase['peak']['normalisation'] / unit:.2f} "
          f"m^2 doubles; orthogonality error {health['orthogonality_error']:.2g}, "
          f"left vectors from {health.get('left_vectors_from', 'E2')}, "
          f"linked entries {health.get('biorth_linked_entries', '-')} of {k * k}")


if __name__ == "__main__":
    main()
