"""Benchmark: ``modal.add_dampers`` on two mirror classes: one after another
(``workers=1``), their ``dgeev`` at once in two processes (``workers=2``), and that on
one DOF of each mirror pair (``workers=2, mirror=``, as the boundary-damping rule).

A synthetic damped set in the proportions of the thesis absorbing boundary's, solved
by the non-symmetric path (left shapes given): an even and an odd class of ``k``
complex modes each (state size ``m = 2 k`` per class) on ``2 m`` DOFs, m and their
mirror images (thesis: 23,585 for m = 11,300), of which 62 % carry dampers (thesis:
14,692) and 38 % are kept (the surface: 8,893), both sets mirror-symmetric. The damped
set's shapes, right and left, are then about 8 m^2 doubles (thesis: 8.56 GB, 8.4 m^2).
Seed 11. Printed per run: wall time, the
progress lines (state matrix, ``dgeev``, normalisation, shapes) and the peak of the
process tree's summed PSS above the start (the damped set already held; forked
workers' shared pages counted once), also in units of ``m^2`` doubles (one real
m x m matrix), so that it can be scaled to the thesis' m = 11,300 (1.02 GB). The
eigenvalues of each run are compared with the first's.

Run by hand, on an idle machine::

    python benchmarks/dampers_classes.py 1500
    PYTHONPATH=/tmp/oldrv python benchmarks/dampers_classes.py 1500   # an older checkout (workers=1 only)
"""

from __future__ import annotations

import os
import sys
import threading
import time

import numpy as np
import scipy.sparse as sp
from threadpoolctl import threadpool_limits

from _record import append_record
from ground_thesis import _tree_memory_bytes
from railvib import modal


def _tree_pss_bytes(pid: int) -> int:
    return _tree_memory_bytes(pid)[1]


def _damped_set(k: int, rng) -> tuple:
    """Two mirror classes (even, odd) of k modes each on the same 2 m DOFs: m DOFs and
    their mirror images (``perm``, ``sign = 1``), undamped modes 1.6-89 Hz, real random
    shapes, left shapes a separate copy so that the non-symmetric path runs, Rayleigh
    damping beta = 0.0004 s as the thesis ground. Returns (dms, C, c, classes, kept
    DOFs, (perm, sign))."""
    from railvib.modalset import ModalSet

    m = 2 * k
    half = m
    ndof = 2 * half
    perm = np.concatenate([np.arange(half, ndof), np.arange(half)])
    sign = np.ones(ndof)
    freq_hz = np.sort(rng.uniform(1.6, 89.0, 2 * k))
    shapes = np.zeros((ndof, 2 * k))
    classes = np.zeros(2 * k, int)
    for cls, parity in ((0, 1), (1, -1)):
        cols = np.arange(cls, 2 * k, 2)
        A = rng.standard_normal((half, k)) / np.sqrt(ndof)
        shapes[:half, cols], shapes[half:, cols] = A, parity * A
        classes[cols] = parity
    coords = np.zeros((ndof, 3))
    coords[:, 0] = np.arange(ndof)
    ms = ModalSet(freq_hz=freq_hz, shapes=shapes, coords=coords, component=np.zeros(ndof, int),
                  left_shapes=shapes.copy())
    dms = modal.damp(ms, beta_s=4e-4)
    d_half = np.sort(rng.choice(half, int(0.62 * half), replace=False))
    damped = np.concatenate([d_half, d_half + half])
    C = sp.csr_matrix((np.ones(damped.size), (np.arange(damped.size), damped)), shape=(damped.size, ndof))
    c_half = rng.uniform(20.0, 80.0, d_half.size)
    c = np.concatenate([c_half, c_half])
    keep = np.setdiff1d(np.arange(ndof), damped)
    return dms, C, c, classes, keep, (perm, sign)


def _run(dms, C, c, classes, keep, workers: int, dof_map=None) -> tuple:
    base = _tree_pss_bytes(os.getpid())
    peak = [0]
    stop = threading.Event()

    def sample():
        while not stop.is_set():
            peak[0] = max(peak[0], _tree_pss_bytes(os.getpid()) - base)
            time.sleep(0.05)

    th = threading.Thread(target=sample, daemon=True)
    th.start()
    t0 = time.perf_counter()
    kw = {"workers": workers} if workers > 1 else {}     # (an older library has no workers)
    if dof_map is not None:
        kw["mirror"] = dof_map
    with threadpool_limits(limits=2):
        out = modal.add_dampers(dms, C, c, classes=classes, dofs=keep,
                                progress=lambda line: print(f"    {line}", flush=True), **kw)
    wall = time.perf_counter() - t0
    stop.set()
    th.join()
    return out, wall, peak[0]


def main(k: int) -> None:
    import inspect

    dms, C, c, classes, keep, dof_map = _damped_set(k, np.random.default_rng(11))
    m = 2 * k
    unit = m * m * 8
    rec = {"benchmark": "dampers_classes", "k": k, "state_size_per_class": m, "ndof": dms.ndof,
           "n_dampers": int(c.size), "dofs_kept": int(keep.size)}
    params = inspect.signature(modal.add_dampers).parameters
    runs = [("workers1", 1, None)]
    if "workers" in params:
        runs.append(("workers2", 2, None))
    if "mirror" in params:
        runs.append(("workers2_mirror", 2, dof_map))
    results = {}
    for name, workers, dmap in runs:
        print(f"{name}:", flush=True)
        out, wall, peak = _run(dms, C, c, classes, keep, workers, dmap)
        results[name] = out
        print(f"  {wall:.1f} s, peak PSS +{peak / 1e9:.2f} GB = {peak / unit:.2f} m^2 doubles", flush=True)
        rec[f"{name}_wall_s"] = round(wall, 1)
        rec[f"{name}_peak_pss_m2"] = round(peak / unit, 2)
    a = results["workers1"]
    for name, b in results.items():
        if name != "workers1":
            rec[f"{name}_eigenvalue_max_rel_diff"] = float(np.abs(a.eigenvalues - b.eigenvalues).max()
                                                           / np.abs(a.eigenvalues).max())
    rec["orthogonality_error"] = a.attrs["health"]["orthogonality_error"]
    rec["library"] = modal.__file__
    rec.update(machine="2 cores, 24 GiB", date=time.strftime("%Y-%m-%d"))
    append_record(rec)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1500)
