"""Eigen-solvers for the real, non-negative spectra of the soil-layer operators.

The W-AFDA operator ``A = M^-1 K`` is not symmetric, yet its spectrum in the
resolved band is real and non-negative (docs/wafda.md). We need every eigenvalue
``omega^2 <= omega_max^2`` with its right AND left eigenvectors, normalised so that
``Y^T X = I`` (in the M-scaled coordinates used here, see :func:`band_modes`).

Two methods, chosen by problem size:

``dense``
    LAPACK ``geev`` (``scipy.linalg.eig``) with left and right vectors. Exact and
    robust; O(n^3) time and about 5 n^2 doubles of memory.
``slices``
    Spectrum slicing by shift-invert Arnoldi (ARPACK ``eigs``) on a SuperLU
    factorisation of ``A - sigma I``, and on its transpose for the left vectors.
    Each slice asks for the ``k`` eigenvalues nearest its shift ``sigma``; since the
    spectrum is real, all eigenvalues within the distance ``r`` of the k-th are then
    known, and the slice certifies the interval ``[sigma - r, sigma + r]`` (less a
    margin). The next shift is planned from the measured eigenvalue density so that
    the intervals overlap; a slice that leaves a gap is kept and the gap is filled by
    a smaller slice; eigenvalues are accepted only from the part of a slice that
    extends the certified range, so none is counted twice and no gap is left
    (:func:`sliced_spectrum`, which also serves the bordered constrained problems
    of :mod:`railvib.bandsolve` through a factorisation callback). Where one solve is a
    pass over dense rows (the bordered problems), several slices are solved at once
    in rounds, one thread per slice and side, their solves gathered into one batched
    pass (:class:`_Batcher`, :func:`_sliced_rounds`).

Both return eigenvalues sorted ascending and report numerical health figures:
the largest imaginary part met (relative), and the bi-orthogonality error.
"""

from __future__ import annotations

import contextlib
import dataclasses
import threading
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from railvib.krylov import KRYLOV, run_krylov


@dataclass(frozen=True)
class BandModes:
    """Eigenpairs of ``A x = lam x`` with ``lam <= lam_max``.

    Attributes
    ----------
    eigenvalues : ndarray (k,)
        Real eigenvalues (omega^2 in rad^2/s^2), ascending.
    right, left : ndarray (n, k)
        Right and left eigenvectors with ``left.T @ right = I``.
    health : dict
        ``max_rel_imag`` (largest |Im lam| / max |lam| among the kept eigenvalues),
        ``biorth_error`` (max |left^T right - I|), ``method``, timings.
    imag : ndarray (k,) or None
        Imaginary parts of the eigenvalues before they were made real (a complex
        pair ``a +- ib`` is returned as the real basis of its invariant subspace,
        both columns at ``a``); None where not recorded.
    """

    eigenvalues: np.ndarray
    right: np.ndarray
    left: np.ndarray
    health: dict = field(default_factory=dict)
    imag: np.ndarray | None = None


def biorthonormal_left(x: np.ndarray, y: np.ndarray, measure: bool = True) -> tuple[np.ndarray, float | None]:
    """Rescale the left vectors so that y^T x = I; handles degenerate eigenvalues.

    Returns the new left vectors and ``max |y^T x - I|`` measured on them, or None with
    ``measure=False`` (for a caller that measures it on its final vectors: each check
    is another k x k Gram matrix of n-vectors).
    """
    g = y.T @ x
    y_new = np.linalg.solve(g, y.T).T  # y_new^T x = g^-1 g = I
    if not measure:
        return y_new, None
    err = float(np.abs(y_new.T @ x - np.eye(x.shape[1])).max()) if x.shape[1] else 0.0
    return y_new, err


def _realify(lam: np.ndarray, vecs: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Real eigenvalues and real vectors spanning the same invariant subspaces.

    Eigenvalues are grouped into clusters that agree to ``1e-10 scale``, or whose
    conjugates do (a repeated eigenvalue, a conjugate pair, the rigid cluster at 0).
    For a cluster of size k the real and imaginary parts of its k
    vectors span its real invariant subspace; the k leading left singular vectors of
    ``[Re V, Im V]`` are returned as its real basis. (A complex vector of a repeated
    real eigenvalue is a complex combination of real eigenvectors, so rotating out
    one phase is not enough.) The largest |Im lam| / scale is returned for reporting.
    """
    max_imag = float(np.abs(lam.imag).max() / scale) if lam.size else 0.0
    v = np.asarray(vecs, dtype=complex)
    out = np.empty(v.shape)
    if lam.size == 0:
        return lam.real.copy(), out, max_imag
    order = np.argsort(lam.real, kind="stable")
    tol = 1e-10 * scale
    start = 0
    while start < order.size:
        stop = start + 1
        ref = lam[order[start]]
        # a cluster: eigenvalues equal to ``ref`` or to its conjugate, to tol. (A window of
        # 2 |Im ref| also swept real neighbours into a pair's cluster: measured on a
        # strongly non-symmetric test problem, stiffness coupling 1.6e-3 between modes.)
        while stop < order.size and min(abs(lam[order[stop]] - ref), abs(lam[order[stop]] - ref.conjugate())) <= tol:
            stop += 1
        idx = order[start:stop]
        block = v[:, idx]
        if idx.size == 1 and abs(lam[idx[0]].imag) <= tol:
            col = block[:, 0]
            i = np.argmax(np.abs(col))
            col = col * (abs(col[i]) / col[i]) if col[i] != 0 else col
            out[:, idx[0]] = col.real
        else:
            basis = np.linalg.svd(np.hstack([block.real, block.imag]), full_matrices=False)[0][:, : idx.size]
            out[:, idx] = basis
        start = stop
    return lam.real.copy(), out, max_imag


def dense_band(a: np.ndarray, lam_max: float, lam_min: float = -np.inf) -> BandModes:
    """All eigenpairs of a dense matrix with ``lam_min <= Re(lam) <= lam_max``."""
    t0 = time.perf_counter()
    a = np.asarray(a, dtype=float)
    lam, vl, vr = sla.eig(a, left=True, right=True, check_finite=False)
    scale = float(np.abs(lam).max()) if lam.size else 1.0
    sel = np.flatnonzero((lam.real <= lam_max) & (lam.real >= lam_min))
    sel = sel[np.argsort(lam.real[sel])]
    lam_k, xr, max_imag = _realify(lam[sel], vr[:, sel], scale)
    _, yl, _ = _realify(lam[sel], vl[:, sel].conj(), scale)
    yl, err = biorthonormal_left(xr, yl)
    return BandModes(lam_k, xr, yl, dict(method="dense", max_rel_imag=max_imag, biorth_error=err,
                                         seconds=time.perf_counter() - t0, n=a.shape[0]))


def dense_band_symmetric(a: np.ndarray, lam_max: float) -> BandModes:
    """All eigenpairs of a dense symmetric matrix with ``lam <= lam_max`` (LAPACK ``syevr``).

    ``left = right`` (orthonormal); ``max_rel_imag`` and ``biorth_error`` are 0 by
    construction, the latter measured.
    """
    t0 = time.perf_counter()
    a = np.asarray(a, dtype=float)
    if a.shape[0] == 0:
        return BandModes(np.zeros(0), np.zeros((0, 0)), np.zeros((0, 0)), dict(method="dense-symmetric"))
    lam, v = sla.eigh(a, subset_by_value=(-np.inf, lam_max), driver="evr", check_finite=False)
    err = float(np.abs(v.T @ v - np.eye(lam.size)).max()) if lam.size else 0.0
    return BandModes(lam, v, v, dict(method="dense-symmetric", max_rel_imag=0.0, biorth_error=err,
                                     seconds=time.perf_counter() - t0, n=a.shape[0]))


def band_modes_symmetric(a: sp.spmatrix, lam_max: float, *, method: str = "auto", dense_limit: int = 3000,
                         slice_modes: int = 400, progress=None) -> BandModes:
    """Eigenpairs with ``lam <= lam_max`` of a symmetric matrix (one Krylov run per slice).

    As :func:`band_modes`, for ``a = a^T``: dense ``eigh`` below ``dense_limit``, else
    spectrum slicing with ``symmetric=True`` (no transposed runs, ``left = right``).
    """
    if method not in ("auto", "dense", "slices"):
        raise ValueError(f"solver method must be 'auto', 'dense' or 'slices'; got {method!r}")
    n = a.shape[0]
    if method == "dense" or (method == "auto" and n <= dense_limit):
        return dense_band_symmetric(a.toarray() if sp.issparse(a) else np.asarray(a), lam_max)
    a = sp.csr_matrix(a, dtype=float)
    eye = sp.identity(n, format="csr")

    def factor(sigma):
        return splu_solver(sp.csc_matrix(a - sigma * eye))[0]

    scale = float(abs(a).sum(axis=1).max())
    band = sliced_spectrum(factor, n, lam_max, scale, slice_modes=slice_modes, symmetric=True,
                           progress=progress, biorthonormalise=False)
    q, _ = np.linalg.qr(band.right) if band.right.shape[1] else (band.right, None)
    # Ritz vectors of separate slices are orthogonal to round-off; one Rayleigh-Ritz
    # step on their span makes them orthonormal to machine precision
    hq = q.T @ (a @ q)
    lam, w = np.linalg.eigh((hq + hq.T) / 2)
    v = q @ w
    err = float(np.abs(v.T @ v - np.eye(lam.size)).max()) if lam.size else 0.0
    health = dict(band.health, method="slices-symmetric", biorth_error=err)
    return BandModes(lam, v, v, health)


def splu_solver(a: sp.csc_matrix):
    """Sparse LU (SuperLU, COLAMD ordering) with plain and transposed solves.

    Measured on a thesis layer-1 symmetry class (8,892 DOFs): COLAMD gives the least
    fill (10.3 M entries; MMD_AT_PLUS_A 17.3 M, MMD_ATA 13.8 M) and 0.019 s per solve.
    SuperLU's ``relax``, ``panel_size`` and ``diag_pivot_thresh`` change neither the
    fill nor the times. Its transposed solve is twice as fast as the plain one (idle
    2-core AMD EPYC 2.0 GHz, one thread, 2026-12-18: factorisation 9.2 s, plain solve
    37.2 ms, transposed 18.6 ms, a 2-column plain block 71.5 ms). Solving the right
    run too by transposed solves, with a second factorisation (of ``a^T``), was
    measured and not adopted: one slice of k = 300 (557 solves per run) took 49.3 s
    against 50.4 s, the second factorisation taking most of what the faster solves
    saved (``python benchmarks/layer_slice.py``).
    """
    lu = spla.splu(sp.csc_matrix(a), permc_spec="COLAMD")
    return (lambda b, trans="N": lu.solve(b, trans=trans)), "superlu"


@dataclass(frozen=True)
class _Slice:
    """One shift-invert slice: the k right and left eigenpairs nearest ``sigma``.

    All eigenvalues in ``[lo, hi] = sigma -+ radius`` are among them (the spectrum is
    real and they are the k nearest, less a 2 % margin).
    """

    sigma: float
    radius: float
    lam_r: np.ndarray
    right: np.ndarray
    lam_l: np.ndarray
    left: np.ndarray
    seconds: float

    @property
    def lo(self) -> float:
        return self.sigma - self.radius

    @property
    def hi(self) -> float:
        return self.sigma + self.radius


def _solve_slice(factor, n: int, sigma: float, k: int, *, symmetric: bool, krylov: str, tol: float,
                 margin: float = 0.98) -> _Slice:
    ts = time.perf_counter()
    solve = factor(sigma)
    lr, xr = run_krylov(krylov, solve, n, sigma, k, "N", tol)
    ll, yl = (lr, xr) if symmetric else run_krylov(krylov, solve, n, sigma, k, "T", tol)
    radius = margin * float(np.abs(lr - sigma).max())
    return _Slice(sigma, radius, lr, xr, ll, yl, time.perf_counter() - ts)


class _Batcher:
    """Gathers the shift-invert solves of concurrent Krylov runs into batched solves.

    Each Krylov run (one slice and one side, in its own thread) calls :meth:`solve`
    with its slot, vector (or block) and ``trans``, and waits. When every run still
    active has a solve waiting, the last to arrive applies ``solve_many`` to all of
    them at once and wakes the others. A bordered solve is a pass over the dense
    constraint rows (:func:`railvib.bandsolve.BorderedFactor`): p vectors in one pass
    cost little more than one, so p slices in lockstep share it. Each run receives
    exactly the vectors a run of its own would: the result does not depend on the
    batching (test: ``test_concurrent_slices_equal_sequential``).
    """

    def __init__(self, solve_many, n_active: int):
        self._solve_many = solve_many
        self._cv = threading.Condition()
        self._waiting: list = []
        self._results: dict = {}
        self._active = n_active
        self.batches = 0
        self.columns = 0

    def _run(self) -> None:       # with the lock held
        items, self._waiting = self._waiting, []
        try:
            out = self._solve_many([it[1] for it in items])
        except BaseException as err:   # every waiting run re-raises it
            out = [err] * len(items)
        self.batches += 1
        self.columns += sum(1 if it[1][1].ndim == 1 else it[1][1].shape[1] for it in items)
        for it, o in zip(items, out):
            self._results[it[0]] = o
        self._cv.notify_all()

    def solve(self, slot: int, b: np.ndarray, trans: str) -> np.ndarray:
        with self._cv:
            ticket = object()
            self._waiting.append((ticket, (slot, b, trans)))
            if len(self._waiting) >= self._active:
                self._run()
            while ticket not in self._results:
                self._cv.wait()
            out = self._results.pop(ticket)
        if isinstance(out, BaseException):
            raise out
        return out

    def done(self) -> None:
        """A run has finished: the remaining ones no longer wait for it."""
        with self._cv:
            self._active -= 1
            if self._waiting and len(self._waiting) >= self._active:
                self._run()


def solve_round(factor, n: int, plans: list[tuple[float, int]], *, symmetric: bool, krylov: str, tol: float,
                 margin: float = 0.98) -> tuple[list[_Slice], dict]:
    """Solve the slices ``plans`` (shift, eigenvalue count) at once, their solves batched.

    One thread per slice and side runs the Krylov method; their shift-invert solves go
    through a :class:`_Batcher` on ``factor.many(shifts)``. Returns the slices (in the
    order of ``plans``) and the batching figures.
    """
    ts = time.perf_counter()
    solve_many = factor.many([sigma for sigma, _ in plans])
    sides = ("N",) if symmetric else ("N", "T")
    runs = [(i, trans) for i in range(len(plans)) for trans in sides]
    blas = contextlib.nullcontext()
    pool = None
    if krylov == "schur":
        # The Krylov threads run in parallel on one BLAS thread each. (OpenBLAS takes its
        # thread count from the main thread's setting: raising it inside a worker thread
        # has no effect, measured.) The batched solve, run while every Krylov thread
        # waits, is split in two halves solved in two threads instead.
        from concurrent.futures import ThreadPoolExecutor

        from threadpoolctl import ThreadpoolController

        ctl = ThreadpoolController()
        n_blas = max([lib.num_threads for lib in ctl.select(user_api="blas").lib_controllers] or [1])
        blas = ctl.limit(limits=1, user_api="blas")
        batched = solve_many
        pool = ThreadPoolExecutor(max_workers=max(n_blas, 1), thread_name_prefix="batched-solve")

        def solve_many(items):
            groups = _split_items(items, n_blas)
            if len(groups) == 1:
                return batched(items)
            parts = list(pool.map(lambda g: batched([items[j] for j in g]), groups))
            out = [None] * len(items)
            for g, part in zip(groups, parts):
                for j, x in zip(g, part):
                    out[j] = x
            return out
    batcher = _Batcher(solve_many, len(runs))
    found: dict = {}

    def run(i: int, trans: str) -> None:
        sigma, k = plans[i]
        try:
            found[i, trans] = run_krylov(krylov, lambda b, tr: batcher.solve(i, b, tr), n, sigma, k, trans, tol)
        except BaseException as err:   # re-raised in the calling thread below
            found[i, trans] = err
        finally:
            batcher.done()

    threads = [threading.Thread(target=run, args=r, name=f"slice-{r[0]}-{r[1]}", daemon=True) for r in runs]
    try:
        with blas:
            for t in threads:
                t.start()
            for t in threads:
                t.join()
    finally:
        if pool is not None:
            pool.shutdown()
    for key in runs:
        if isinstance(found[key], BaseException):
            raise found[key]
    seconds = time.perf_counter() - ts
    slices = []
    for i, (sigma, _) in enumerate(plans):
        lr, xr = found[i, "N"]
        ll, yl = (lr, xr) if symmetric else found[i, "T"]
        radius = margin * float(np.abs(lr - sigma).max())
        slices.append(_Slice(sigma, radius, lr, xr, ll, yl, seconds))
    return slices, {"batches": batcher.batches, "columns": batcher.columns, "seconds": seconds}


def _split_items(items: list, n_groups: int) -> list[list[int]]:
    """Indices of ``items`` (``(slot, b, trans)``) in at most ``n_groups`` groups of about
    equal width, each group of one ``trans`` where possible (a group is one pass over the
    constraint rows per ``trans`` it holds)."""
    if n_groups <= 1 or len(items) <= 1:
        return [list(range(len(items)))]
    width = [1 if it[1].ndim == 1 else it[1].shape[1] for it in items]
    by_trans = [[j for j, it in enumerate(items) if it[2] == tr] for tr in ("N", "T")]
    by_trans = [g for g in by_trans if g]
    if len(by_trans) >= n_groups:
        return by_trans
    g = by_trans[0]                       # one trans only: split it by width
    half = np.searchsorted(np.cumsum([width[j] for j in g]), 0.5 * sum(width[j] for j in g))
    half = int(min(max(half, 1), len(g) - 1))
    return [g[:half], g[half:]]


def _count_inverse(counting, target: float, lo: float, hi: float) -> float:
    """Smallest lam in [lo, hi] with ``counting(lam) >= target`` (bisection; hi if none)."""
    if counting(hi) < target:
        return hi
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if counting(mid) >= target:
            hi = mid
        else:
            lo = mid
        if hi - lo <= 1e-12 * max(abs(hi), 1.0):
            break
    return hi


def _plan_round(covered: float, lam_max: float, windows: list[tuple[float, float]], counting, k_max: int,
                n_slices: int, lam_hi: float, overlap: float = 0.15, fill: float = 0.9) -> list[tuple[float, int]]:
    """Shifts and eigenvalue counts of up to ``n_slices`` slices solved together.

    ``counting(lam)`` estimates the number of eigenvalues below lam (an upper bound of
    the increments is safe: a slice then reaches further than planned and overlaps
    more). The uncovered parts of ``(covered, lam_max]`` (less the ``windows`` of
    slices already solved) are filled from below: each slice starts ``overlap / 2`` of
    its eigenvalues below the previous one's predicted end and is planned to hold
    ``fill`` of its ``k_max`` eigenvalues, its shift at the midpoint of its interval
    (the k eigenvalues nearest a real shift fill a symmetric interval). A part that
    needs fewer than ``k_max`` gets one slice sized for it, with 30 % and 5 % of
    ``k_max`` to spare, as in :func:`plan_slice`.
    """
    gaps, x = [], covered
    for lo, hi in sorted(windows):
        if lo > x:
            gaps.append((x, min(lo, lam_max)))
        x = max(x, hi)
        if x >= lam_max:
            break
    if x < lam_max:
        gaps.append((x, lam_max))
    plans: list[tuple[float, int]] = []
    for a, b in gaps:
        x = a
        while x < b and len(plans) < n_slices:
            lo_count = counting(x) - 0.5 * overlap * k_max
            lo = _count_inverse(counting, lo_count, x - (b - a) - abs(x), x) if lo_count > counting(-np.inf) else x
            need = counting(b) - lo_count
            # every shift lies above x, so that each slice extends what is covered (an
            # estimate with a step at b would otherwise centre a slice below x)
            if 1.3 * need + 0.05 * k_max + 5 <= k_max:
                plans.append((0.5 * (max(lo, 2 * x - b) + b), int(np.ceil(1.3 * need + 0.05 * k_max + 5))))
                x = b
            else:
                hi = min(_count_inverse(counting, lo_count + fill * k_max, x, lam_hi), b)
                plans.append((0.5 * (max(lo, 2 * x - hi) + hi), k_max))
                x = hi
        if len(plans) >= n_slices:
            break
    return plans


#: Default ``fold_tail`` of :func:`sliced_spectrum`: a round may take up to this
#: fraction more than ``concurrent`` slices when they finish the band, rather than
#: leaving them to a round of their own. Off (0); the band solver of the fixing sets
#: its own (:data:`railvib.bandsolve.BAND_FOLD_TAIL`, where its cost is measured).
FOLD_TAIL = 0.0


def round_plans(plans: list, concurrent: int, fold: float | None = None) -> list:
    """The slices of one round from ``plans`` (all the slices needed to finish the band,
    or more than ``2 concurrent``, in :func:`_plan_round`'s order): all of them if they
    are at most ``(1 + fold) concurrent``, else the first ``concurrent``. ``fold``
    defaults to :data:`FOLD_TAIL` as set at the call."""
    fold = FOLD_TAIL if fold is None else fold
    return plans if len(plans) <= int(concurrent * (1.0 + fold)) else plans[:concurrent]


def _density_counting(s: _Slice, covered: float):
    """A counting function for :func:`_plan_round` from the density measured on slice
    ``s``, growing as sqrt(lam) as in :func:`plan_slice` (its value at ``covered`` is 0,
    negative below)."""
    density, lam0 = _density(s)

    def counting(lam):
        lam = float(lam)
        # integral of d0 sqrt(max(l, lam0) / lam0) from covered to lam
        def prim(x):
            return density * x if x <= lam0 else density * (lam0 + (2.0 / 3.0) * (x ** 1.5 - lam0 ** 1.5)
                                                            / np.sqrt(lam0))
        return prim(lam) - prim(covered)
    return counting


def _scaled_counting(counting, s: _Slice, margin: float = 1.1):
    """``counting`` scaled by ``margin sqrt(rho)`` (at most 1), where ``rho`` is the
    ratio of eigenvalues found to those it predicts in the upper half of slice ``s``.

    For a constrained problem ``counting`` (the unconstrained eigenvalues) bounds the
    increments from above, but at low frequency it may predict twice as many as
    there are (measured on the synthetic problem of benchmarks/fix_band_thesis.py at
    23,500 modes and 1,570 rows: 866 constrained below 37 Hz against 1,700 free), and
    slices planned with it would overlap by half. The ratio grows towards 1 with
    frequency, as the constraints' deficit saturates (at most the number of rows):
    scaled by ``1.3 rho`` measured on the first slice, the slices planned on that
    problem each left a gap of about half their width (filled in two more rounds,
    448.7 s in all), hence the square root.
    """
    mid = 0.5 * (max(s.sigma, s.lo) + s.hi)
    found = np.count_nonzero((s.lam_r.real > mid) & (s.lam_r.real <= s.hi))
    predicted = counting(s.hi) - counting(mid)
    ratio = min(1.0, margin * np.sqrt(found / predicted)) if predicted > 0 and found > 0 else 1.0
    return lambda lam: ratio * counting(lam)


def _assemble(lams: list, rights: list, lefts: list, imags: list, lam_max: float):
    """The accepted slices' pairs with ``lam <= lam_max``, ascending, in one allocation
    per array (each slice's part is freed once placed; at thesis size one basis is
    about 1 GB, and the copies made by concatenating, filtering and reordering in turn
    had doubled the peak)."""
    lam = np.concatenate(lams)
    im = np.concatenate(imags)
    idx = np.flatnonzero(lam <= lam_max)
    idx = idx[np.argsort(lam[idx], kind="stable")]
    position = np.full(lam.size, -1, dtype=np.intp)
    position[idx] = np.arange(idx.size)
    n = rights[0].shape[0]
    x = np.empty((n, idx.size))
    y = np.empty((n, idx.size))
    start = 0
    for j in range(len(lams)):
        pos = position[start:start + lams[j].size]
        take = pos >= 0
        x[:, pos[take]] = rights[j][:, take]
        y[:, pos[take]] = lefts[j][:, take]
        rights[j] = lefts[j] = None
        start += lams[j].size
    return lam[idx], x, y, im[idx]


class _Accepted:
    """The eigenpairs accepted so far, slice by slice in ascending order.

    ``covered``: every eigenvalue below it has been accepted. :meth:`take` accepts the
    part of a slice above ``covered`` and counts, where the slice overlaps the covered
    range, its eigenvalues there against those already accepted (``overlap_checked``,
    ``overlap_mismatch``: found by one slice and not by the other, should be 0).
    """

    def __init__(self, scale: float):
        self.scale = scale
        self.covered = -np.inf
        self.lams: list = []
        self.rights: list = []
        self.lefts: list = []
        self.imags: list = []
        self.overlap_checked = 0
        self.overlap_mismatch = 0

    def take(self, s: _Slice) -> int:
        if np.isfinite(self.covered) and self.lams:
            done = np.concatenate(self.lams)
            found = int(np.count_nonzero((s.lam_r.real > s.lo) & (s.lam_r.real <= self.covered)))
            known = int(np.count_nonzero((done > s.lo) & (done <= self.covered)))
            self.overlap_checked += known
            self.overlap_mismatch += abs(found - known)
        lam_s, x, y, im = _accept(s, self.covered, s.hi, self.scale)
        self.lams.append(lam_s)
        self.rights.append(x)
        self.lefts.append(y)
        self.imags.append(im)
        self.covered = s.hi
        return lam_s.size

    def assemble(self, lam_max: float):
        """:func:`_assemble` of the accepted pairs (frees the parts)."""
        return _assemble(self.lams, self.rights, self.lefts, self.imags, lam_max)


def _eta(t0: float, covered: float, lam_start: float, lam_max: float) -> str:
    """Elapsed time and the time left of a slicer that has certified the band up to
    ``covered`` (railvib.progress: the work taken to grow with the mode count)."""
    from railvib import progress

    return progress.eta(t0, progress.band_fraction(covered, lam_start, lam_max))


def _sliced_rounds(factor, n: int, lam_max: float, scale: float, *, slice_modes: int, symmetric: bool,
                   krylov: str, tol: float, lam_start: float, concurrent: int, counting, progress,
                   biorthonormalise: bool = True, fold_tail: float | None = None):
    """:func:`sliced_spectrum` with ``concurrent`` slices solved at once (batched solves)."""
    t0 = time.perf_counter()
    k_max = min(slice_modes, n - 2)
    covered = -np.inf
    pending: list[tuple[int, _Slice]] = []     # (number, slice): solved, not yet accepted
    max_imag, n_slices, n_rounds = 0.0, 0, 0
    batches = columns = stalled = 0
    last = None
    say = progress or (lambda line: None)

    acc = _Accepted(scale)

    while covered < lam_max:
        if not np.isfinite(covered):       # the first slice alone: the k lowest eigenvalues
            plans = [(lam_start, k_max)]
        else:
            count = _scaled_counting(counting, last) if counting is not None else _density_counting(last, covered)
            plans = round_plans(_plan_round(covered, lam_max, [(p.lo, p.hi) for _, p in pending], count, k_max,
                                           2 * concurrent + 1, scale), concurrent, fold_tail)
        n_rounds += 1
        solved, figures = solve_round(factor, n, plans, symmetric=symmetric, krylov=krylov, tol=tol)
        batches += figures["batches"]
        columns += figures["columns"]
        say(f"round {n_rounds}: {len(plans)} slices at once, {figures['batches']} batched solves of "
            f"{figures['columns'] / max(figures['batches'], 1):.1f} vectors, {figures['seconds']:.1f} s")
        for s in solved:
            n_slices += 1
            max_imag = max(max_imag, float(np.abs(s.lam_r.imag).max() / scale))
            pending.append((n_slices, s))
        del solved     # the round's Krylov vectors live on in ``pending`` only until accepted
        pending.sort(key=lambda item: item[1].lo)
        before = covered
        while pending and (not np.isfinite(covered) or pending[0][1].lo <= covered):
            num, s = pending.pop(0)
            if s.hi <= covered:
                say(f"slice {num}: shift {s.sigma:.6g} rad^2/s^2, {s.lam_r.size} eigenvalues: inside the "
                    "covered range, not needed")
                continue
            try:
                got = acc.take(s)
            except SliceMismatch as err:
                if krylov == "arpack":
                    raise
                say(f"slice {num}: {err}; solved again by ARPACK")
                s = _solve_slice(factor, n, s.sigma, int(s.lam_r.size), symmetric=symmetric, krylov="arpack",
                                 tol=tol)
                got = acc.take(s)
            covered = acc.covered
            empty = np.zeros((n, 0))
            last = dataclasses.replace(s, right=empty, left=empty)   # planning needs its eigenvalues only
            say(f"slice {num}: shift {s.sigma:.6g} rad^2/s^2 ({krylov}), {s.lam_r.size} eigenvalues, "
                f"accepted {got}, certified up to f = {np.sqrt(max(s.hi, 0)) / (2 * np.pi):.2f} Hz")
        s = None
        if np.isfinite(covered):
            say(f"round {n_rounds}: certified to {np.sqrt(max(min(covered, lam_max), 0)) / (2 * np.pi):.2f} of "
                f"{np.sqrt(lam_max) / (2 * np.pi):.2f} Hz, {_eta(t0, covered, lam_start, lam_max)}")
        stalled = stalled + 1 if covered == before else 0
        if stalled >= 5:
            raise RuntimeError(f"band solver: 5 rounds without extending the certified range beyond "
                               f"{covered:.6g} (band end {lam_max:.6g}); the eigenvalue estimate misleads the "
                               "planner")
        if pending and covered < lam_max:
            say(f"gap above f = {np.sqrt(max(covered, 0)) / (2 * np.pi):.2f} Hz: {len(pending)} slices wait "
                "for the next round")
    for num, s in pending:     # beyond the band: counted for the record only
        say(f"slice {num}: shift {s.sigma:.6g} rad^2/s^2: beyond the band, not needed")
    pending = last = None
    lam, x, y, im = acc.assemble(lam_max)
    y, err = biorthonormal_left(x, y) if biorthonormalise else (y, None)
    overlap_checked, overlap_mismatch = acc.overlap_checked, acc.overlap_mismatch
    if overlap_mismatch:
        say(f"WARNING: {overlap_mismatch} eigenvalues found by one overlapping slice and not the other")
    return BandModes(lam, x, y, dict(method="slices", krylov=krylov, max_rel_imag=max_imag, biorth_error=err,
                                     slices=n_slices, rounds=n_rounds, concurrent=concurrent,
                                     batched_solves=batches, batched_columns=columns,
                                     overlap_checked=overlap_checked, overlap_mismatch=overlap_mismatch,
                                     seconds=time.perf_counter() - t0, n=n), imag=im)


class SliceMismatch(RuntimeError):
    """The right and left Krylov runs of a slice found different eigenvalues."""


def _accept(s: _Slice, lo: float, hi: float, scale: float):
    """Real eigenpairs of slice ``s`` with ``lo < Re lam <= hi`` (right and left matched)."""
    take_r = np.flatnonzero((s.lam_r.real > lo) & (s.lam_r.real <= hi))
    take_l = np.flatnonzero((s.lam_l.real > lo) & (s.lam_l.real <= hi))
    if take_r.size != take_l.size:
        raise SliceMismatch(f"slice at sigma={s.sigma:.6g}: {take_r.size} right but {take_l.size} left "
                            "eigenvalues in the accepted window; increase slice_modes")
    order_r = take_r[np.lexsort((s.lam_r.imag[take_r], s.lam_r.real[take_r]))]
    order_l = take_l[np.lexsort((s.lam_l.imag[take_l], s.lam_l.real[take_l]))]
    if np.abs(s.lam_r.real[order_r] - s.lam_l.real[order_l]).max(initial=0) > 1e-6 * scale:
        raise SliceMismatch(f"slice at sigma={s.sigma:.6g}: left and right eigenvalues disagree")
    lam, x, _ = _realify(s.lam_r[order_r], s.right[:, order_r], scale)
    _, y, _ = _realify(s.lam_l[order_l], s.left[:, order_l], scale)
    return lam, x, y, s.lam_r.imag[order_r]


def _density(s: _Slice) -> tuple[float, float]:
    """Eigenvalues per unit lam in the upper half of slice ``s``, and where it was measured."""
    base = max(s.sigma, 0.0)
    found = np.count_nonzero((s.lam_r.real >= base) & (s.lam_r.real <= s.hi))
    width = max(s.hi - base, 1e-300)
    return max(found, 1) / width, base + 0.5 * width


def plan_slice(covered: float, target: float, density: float, lam0: float, k_max: int,
          overlap: float = 0.15) -> tuple[float, int]:
    """Shift and eigenvalue count of the next slice, from the measured density.

    The density is extrapolated as ``d(lam) = d0 sqrt(lam / lam0)`` (a 3-D body's
    counting function grows as lam^(3/2)); on a thesis layer-1 class the constant
    extrapolation used before left a gap after the first slice in 2 of 8 classes, each
    costing a whole discarded slice. If the interval up to ``target`` (the band's end,
    or a slice kept beyond a gap) needs fewer than ``k_max`` eigenvalues, one slice
    centred on it asks for just those (with 30 % and 5 % of ``k_max`` to spare);
    otherwise the slice asks for ``k_max`` and overlaps the covered range by
    ``overlap`` of its radius.
    """
    def dens(lam):
        return density * np.sqrt(max(lam, lam0) / lam0)

    mid = 0.5 * (covered + target)
    need = 1.3 * dens(target) * (target - covered) + 0.05 * k_max + 5
    if need <= k_max:
        return mid, int(np.ceil(need))
    r = k_max / (2 * dens(covered))
    for _ in range(8):                       # fixed point of r = k / (2 d(covered + (1 - overlap) r))
        r = k_max / (2 * dens(covered + (1 - overlap) * r))
    return covered + (1 - overlap) * r, k_max


def sliced_spectrum(factor, n: int, lam_max: float, scale: float, *, slice_modes: int = 400,
                    symmetric: bool = False, krylov: str = "arpack", tol: float = 1e-10,
                    lam_start: float | None = None, concurrent: int = 1, counting=None,
                    progress=None, biorthonormalise: bool = True, fold_tail: float | None = None) -> BandModes:
    """All eigenpairs with ``Re lam <= lam_max`` of an operator with a real band spectrum.

    Parameters
    ----------
    factor : callable(sigma) -> solve
        Returns ``solve(b, trans)`` applying ``(A - sigma I)^-1`` (``trans="N"``) or its
        transpose (``"T"``) to a vector or an (n, p) block. ``A`` itself is never needed.
    n : int
        Order of ``A``.
    lam_max : float
        Upper end of the band (omega_max^2 in rad^2/s^2).
    scale : float
        A bound on |lam| over the operator (relative tolerances, reporting).
    slice_modes : int
        Most eigenvalues requested per slice (k).
    symmetric : bool
        ``A`` is symmetric: the left vectors are the right ones (one Krylov run per
        slice instead of two).
    krylov : "arpack" or "block"
        :func:`railvib.krylov.krylov_arpack` (one vector per solve) or :func:`railvib.krylov.krylov_block`.
    tol : float
        Relative residual of the accepted Ritz pairs.
    lam_start : float, optional
        Shift of the first slice (default ``-1e-6 lam_max``: just below the rigid
        modes at 0).
    concurrent : int
        Slices solved at once, their solves batched (:func:`solve_round`); needs a
        ``factor`` with a ``many(shifts) -> solve_many(items)`` method (``items``: a
        list of ``(slot, b, trans)``, the result a list of solutions). 1: one slice
        after another, each planned from the density measured on the one before.
        A round that finishes the band may take up to ``(1 + fold_tail) concurrent``
        slices (:func:`round_plans`).
    counting : callable(lam) -> float, optional
        With ``concurrent > 1``: an estimate of the number of eigenvalues below lam
        (e.g. the unconstrained eigenvalues of a constrained problem, whose
        eigenvalues interlace above them), used to plan each round of slices, scaled
        to the count found in the upper half of the last accepted slice
        (:func:`_scaled_counting`). Without it the density measured on that slice is
        extrapolated (:func:`_density_counting`). The first slice is always solved
        alone. A wrong estimate costs time, never eigenvalues: a gap left between
        planned slices is filled by the next round.
    progress : callable(str), optional
        Receives one line per slice (shift, eigenvalues accepted, seconds).
    fold_tail : float, optional
        See ``concurrent``; default :data:`FOLD_TAIL` (0: no folding).
    biorthonormalise : bool
        Rescale the left vectors so that ``left^T right = I`` (default). False returns
        them as the slices give them (unit length, ``biorth_error`` None), for a caller
        that modifies the vectors and biorthonormalises them itself (the bordered band
        of :func:`railvib.bandsolve.bordered_band`).

    Notes
    -----
    Slices are accepted in ascending order, each from the top of the certified range
    (``covered``) to its own upper end. A slice whose disc starts above ``covered``
    (the density grew faster than predicted) is kept, and the gap below it is filled
    by a slice sized for the gap. Where a new slice overlaps the covered range, its
    eigenvalues there are counted against those already accepted: the health figure
    ``overlap_mismatch`` (should be 0) is the number of eigenvalues found by one slice
    and not by the other.
    """
    if krylov not in KRYLOV:
        raise ValueError(f"krylov must be one of {sorted(KRYLOV)}; got {krylov!r}")
    if isinstance(slice_modes, bool) or not isinstance(slice_modes, (int, np.integer)) or slice_modes < 1:
        raise ValueError(f"slice_modes (eigenvalues per slice) must be a positive integer; got {slice_modes!r}")
    if not np.isfinite(lam_max):
        raise ValueError(f"lam_max (band end, rad^2/s^2) must be finite; got {lam_max!r}")
    if isinstance(concurrent, bool) or not isinstance(concurrent, (int, np.integer)) or concurrent < 1:
        raise ValueError(f"concurrent (slices solved at once) must be a positive integer; got {concurrent!r}")
    if concurrent > 1 and not callable(getattr(factor, "many", None)):
        raise ValueError("concurrent > 1 needs a factor with a many(shifts) method for batched solves")
    if concurrent > 1:
        return _sliced_rounds(factor, n, lam_max, scale, slice_modes=slice_modes, symmetric=symmetric,
                              krylov=krylov, tol=tol,
                              lam_start=-1e-6 * lam_max if lam_start is None else float(lam_start),
                              concurrent=int(concurrent), counting=counting, progress=progress,
                              biorthonormalise=biorthonormalise, fold_tail=fold_tail)
    t0 = time.perf_counter()
    k_max = min(slice_modes, n - 2)
    sigma, k = (-1e-6 * lam_max if lam_start is None else float(lam_start)), k_max
    covered = -np.inf          # every eigenvalue below this has been accepted
    stash = None               # a slice beyond a gap, accepted once the gap is filled
    max_imag, n_slices = 0.0, 0

    acc = _Accepted(scale)

    while covered < lam_max:
        n_slices += 1
        s = _solve_slice(factor, n, sigma, k, symmetric=symmetric, krylov=krylov, tol=tol)
        max_imag = max(max_imag, float(np.abs(s.lam_r.imag).max() / scale))
        if np.isfinite(covered) and s.lo > covered:
            if progress:
                progress(f"slice {n_slices}: shift {sigma:.6g}, {k} eigenvalues: its range starts at "
                         f"{s.lo:.6g}, above the covered {covered:.6g}; kept, and the gap is filled first "
                         f"({s.seconds:.1f} s)")
            stash = s if stash is None or s.lo < stash.lo else stash
        else:
            got = acc.take(s)
            covered = acc.covered
            if progress:
                progress(f"slice {n_slices}: shift {sigma:.6g} rad^2/s^2 ({krylov}), {k} eigenvalues, "
                         f"accepted {got}, certified up to f = {np.sqrt(max(s.hi, 0)) / (2 * np.pi):.2f} Hz, "
                         f"{s.seconds:.1f} s, {_eta(t0, covered, 0.0, lam_max)}")
            if stash is not None and stash.lo <= covered:
                got = acc.take(stash)
                covered = acc.covered
                if progress:
                    progress(f"slice kept beyond the gap (shift {stash.sigma:.6g}): accepted {got}, certified up "
                             f"to f = {np.sqrt(max(stash.hi, 0)) / (2 * np.pi):.2f} Hz")
                s, stash = stash, None
        if covered >= lam_max:
            break
        density, lam0 = _density(s)
        target = stash.lo if stash is not None else lam_max
        sigma, k = plan_slice(covered, target, density, lam0, k_max)
    s = stash = None
    lam, x, y, im = acc.assemble(lam_max)
    y, err = biorthonormal_left(x, y) if biorthonormalise else (y, None)
    overlap_checked, overlap_mismatch = acc.overlap_checked, acc.overlap_mismatch
    if overlap_mismatch and progress:
        progress(f"WARNING: {overlap_mismatch} eigenvalues found by one overlapping slice and not the other")
    return BandModes(lam, x, y, dict(method="slices", krylov=krylov, max_rel_imag=max_imag, biorth_error=err,
                                     slices=n_slices, overlap_checked=overlap_checked,
                                     overlap_mismatch=overlap_mismatch,
                                     seconds=time.perf_counter() - t0, n=n), imag=im)


def sliced_band(a: sp.spmatrix, lam_max: float, *, slice_modes: int = 400, krylov: str = "arpack",
                progress=None) -> BandModes:
    """All eigenpairs with ``lam <= lam_max`` of a sparse matrix with a real spectrum.

    Parameters
    ----------
    a : sparse (n, n)
    lam_max : float
        Upper end of the band (omega_max^2 in rad^2/s^2).
    slice_modes : int
        Most eigenvalues requested per slice (k).
    krylov : "arpack" or "block"
        See :func:`sliced_spectrum`.
    progress : callable(str), optional
        Receives one line per slice (shift, eigenvalues accepted, seconds).

    Each slice factorises ``a - sigma I`` once (SuperLU, :func:`splu_solver`) and runs the
    Krylov method on it and on its transpose; see :func:`sliced_spectrum`.
    """
    a = sp.csr_matrix(a, dtype=float)
    n = a.shape[0]
    eye = sp.identity(n, format="csr")

    def factor(sigma):
        return splu_solver(sp.csc_matrix(a - sigma * eye))[0]

    scale = float(abs(a).sum(axis=1).max())  # bound on |lam|
    return sliced_spectrum(factor, n, lam_max, scale, slice_modes=slice_modes, krylov=krylov,
                           progress=progress)


def band_modes(a: sp.spmatrix, lam_max: float, *, method: str = "auto", dense_limit: int = 3000,
               slice_modes: int = 400, progress=None) -> BandModes:
    """Eigenpairs of ``a`` with eigenvalue <= ``lam_max`` by the method named (or by size)."""
    if method not in ("auto", "dense", "slices"):
        raise ValueError(f"solver method must be 'auto', 'dense' or 'slices'; got {method!r}")
    n = a.shape[0]
    if method == "dense" or (method == "auto" and n <= dense_limit):
        dense = a.toarray() if sp.issparse(a) else np.asarray(a)
        return dense_band(dense, lam_max)
    return sliced_band(a, lam_max, slice_modes=slice_modes, progress=progress)
