"""Benchmark: ``modal.add_dampers`` on two symmetry classes, one after another
(``workers=1``) against their ``dgeev`` at once in two processes (``workers=2``).

A synthetic damped set in the proportions of the thesis absorbing boundary's, solved
by the non-symmetric path (left shapes given): per class ``k`` complex modes (state
size ``m = 2 k``) on ``m`` DOFs of its own, so ``2 m`` DOFs in all (thesis: 23,585 for
m = 11,300), of which 62 % carry dampers (thesis: 14,692) and 38 % are kept (the
surface: 8,893). The damped set's shapes, right and left, are then about 8 m^2 doubles
(thesis: 8.56 GB, 8.4 m^2). The two classes share no DOF, so the dampers couple no two
classes (the mirror split's condition). Seed 11. Printed per run: wall time, the
progress lines (state matrix, ``dgeev``, normalisation, shapes) and the peak of the
process tree's summed PSS above the start (the damped set already held; forked
workers' shared pages counted once), also in units of ``m^2`` doubles (one real
m x m matrix), so that it can be scaled to the thesis' m = 11,300 (1.02 GB). The two
results are compared.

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
from railvib import modal


def _tree_pss_bytes(pid: int) -> int:
    total, todo = 0, [pid]
    while todo:
        p = todo.pop()
        try:
            with open(f"/proc/{p}/smaps_rollup") as fh:
                total += next((int(line.split()[1]) for line in fh if line.startswith("Pss:")), 0) * 1024
            for task in os.listdir(f"/proc/{p}/task"):
                with open(f"/proc/{p}/task/{task}/children") as fh:
                    todo += [int(c) for c in fh.read().split()]
        except (FileNotFoundError, ProcessLookupError):
            continue
    return total


def _damped_set(k: int, rng) -> tuple:
    """Two classes of k modes each (undamped modes 1.6-89 Hz, real random shapes, left
    shapes a separate copy so that the non-symmetric path runs, Rayleigh damping beta =
    0.0004 s as the thesis ground); returns (dms, C, c, classes, kept DOFs)."""
    from railvib.modalset import ModalSet

    m = 2 * k
    ndof_class = m
    ndof = 2 * ndof_class
    freq_hz = np.sort(rng.uniform(1.6, 89.0, 2 * k))
    shapes = np.zeros((ndof, 2 * k))
    classes = np.zeros(2 * k, int)
    for cls in (0, 1):
        cols = np.arange(cls, 2 * k, 2)
        shapes[cls * ndof_class:(cls + 1) * ndof_class, cols] = rng.standard_normal((ndof_class, k)) / np.sqrt(
            ndof_class)
        classes[cols] = cls
    coords = np.zeros((ndof, 3))
    coords[:, 0] = np.arange(ndof)
    ms = ModalSet(freq_hz=freq_hz, shapes=shapes, coords=coords, component=np.zeros(ndof, int),
                  left_shapes=shapes.copy())
    dms = modal.damp(ms, 4e-4)
    damped = np.concatenate([np.arange(c * ndof_class, c * ndof_class + int(0.62 * ndof_class)) for c in (0, 1)])
    C = sp.csr_matrix((np.ones(damped.size), (np.arange(damped.size), damped)), shape=(damped.size, ndof))
    c = rng.uniform(20.0, 80.0, damped.size)
    keep = np.setdiff1d(np.arange(ndof), damped)
    return dms, C, c, classes, keep


def _run(dms, C, c, classes, keep, workers: int) -> tuple:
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
    with threadpool_limits(limits=2):
        out = modal.add_dampers(dms, C, c, classes=classes, dofs=keep,
                                progress=lambda line: print(f"    {line}", flush=True), **kw)
    wall = time.perf_counter() - t0
    stop.set()
    th.join()
    return out, wall, peak[0]


def main(k: int) -> None:
    dms, C, c, classes, keep = _damped_set(k, np.random.default_rng(11))
    m = 2 * k
    unit = m * m * 8
    rec = {"benchmark": "dampers_classes", "k": k, "state_size_per_class": m, "ndof": dms.ndof,
           "n_dampers": int(c.size), "dofs_kept": int(keep.size)}
    results = {}
    import inspect

    for workers in (1, 2) if "workers" in inspect.signature(modal.add_dampers).parameters else (1,):
        print(f"workers = {workers}:", flush=True)
        out, wall, peak = _run(dms, C, c, classes, keep, workers)
        results[workers] = out
        print(f"  {wall:.1f} s, peak PSS +{peak / 1e9:.2f} GB = {peak / unit:.2f} m^2 doubles", flush=True)
        rec[f"workers{workers}_wall_s"] = round(wall, 1)
        rec[f"workers{workers}_peak_pss_m2"] = round(peak / unit, 2)
    a, b = results[1], results.get(2)
    if b is not None:
        rec["eigenvalue_max_rel_diff"] = float(np.abs(a.eigenvalues - b.eigenvalues).max()
                                               / np.abs(a.eigenvalues).max())
    rec["orthogonality_error"] = a.attrs["health"]["orthogonality_error"]
    rec["library"] = modal.__file__
    rec.update(machine="2 cores, 24 GiB", date=time.strftime("%Y-%m-%d"))
    append_record(rec)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1500)
