"""Eigen-solvers for the real, non-negative spectra of the soil-layer operators.

The W-AFDA operator ``A = M^-1 K`` is not symmetric, yet its spectrum in the
resolved band is real and non-negative (NUMERICS.md). We need every eigenvalue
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
    margin). The next shift is placed so that the intervals overlap; eigenvalues
    are accepted only from the part of a slice that extends the certified range,
    so none is counted twice and no gap is left.

Both return eigenvalues sorted ascending and report numerical health figures:
the largest imaginary part met (relative), and the bi-orthogonality error.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

log = logging.getLogger(__name__)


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
    """

    eigenvalues: np.ndarray
    right: np.ndarray
    left: np.ndarray
    health: dict = field(default_factory=dict)


def _biorthonormalise(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
    """Rescale the left vectors so that y^T x = I; handles degenerate eigenvalues."""
    g = y.T @ x
    y_new = np.linalg.solve(g, y.T).T  # y_new^T x = g^-1 g = I
    err = float(np.abs(y_new.T @ x - np.eye(x.shape[1])).max()) if x.shape[1] else 0.0
    return y_new, err


def _realify(lam: np.ndarray, vecs: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Real eigenvalues and real vectors spanning the same invariant subspaces.

    Eigenvalues are grouped into clusters that agree to ``1e-10 scale`` (a repeated
    eigenvalue, a conjugate pair with a round-off imaginary part such as the rigid
    cluster at 0). For a cluster of size k the real and imaginary parts of its k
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
        while stop < order.size and abs(lam[order[stop]] - lam[order[start]]) <= tol + abs(lam[order[start]].imag) * 2:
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
    yl, err = _biorthonormalise(xr, yl)
    return BandModes(lam_k, xr, yl, dict(method="dense", max_rel_imag=max_imag, biorth_error=err,
                                         seconds=time.perf_counter() - t0, n=a.shape[0]))


def _lu(a: sp.csc_matrix):
    """Sparse LU (SuperLU, COLAMD ordering) with plain and transposed solves.

    Measured on a thesis layer-1 symmetry class (8,892 DOFs): COLAMD gives the least
    fill (10.3 M entries; MMD_AT_PLUS_A 17.3 M, MMD_ATA 13.8 M) and 0.019 s per solve.
    """
    lu = spla.splu(sp.csc_matrix(a), permc_spec="COLAMD")
    return (lambda b, trans="N": lu.solve(b, trans=trans)), "superlu"


def _slice(a: sp.csr_matrix, sigma: float, k: int, transpose: bool, solve):
    n = a.shape[0]
    op = spla.LinearOperator((n, n), matvec=lambda b: solve(b, "T" if transpose else "N"), dtype=float)
    mat = a.T if transpose else a
    lam, vec = spla.eigs(mat, k=k, sigma=sigma, OPinv=op, which="LM", tol=1e-10, ncv=min(n - 1, 2 * k + 20))
    return lam, vec


def sliced_band(a: sp.spmatrix, lam_max: float, *, slice_modes: int = 400, progress=None) -> BandModes:
    """All eigenpairs with ``lam <= lam_max`` of a sparse matrix with a real spectrum.

    Parameters
    ----------
    a : sparse (n, n)
    lam_max : float
        Upper end of the band (omega_max^2 in rad^2/s^2).
    slice_modes : int
        Eigenvalues requested per slice (k).
    progress : callable(str), optional
        Receives one line per slice (shift, eigenvalues accepted, seconds).
    """
    t0 = time.perf_counter()
    a = sp.csr_matrix(a, dtype=float)
    n = a.shape[0]
    scale = float(abs(a).sum(axis=1).max())  # bound on |lam|
    k = min(slice_modes, n - 2)
    # the lowest eigenvalues are ~0 (rigid modes): start slightly below zero
    sigma = -1e-6 * lam_max
    covered = -np.inf          # every eigenvalue below this has been accepted
    lams, rights, lefts = [], [], []
    max_imag = 0.0
    margin = 0.98
    n_slices = 0
    while covered < lam_max:
        n_slices += 1
        ts = time.perf_counter()
        solve, backend = _lu(sp.csc_matrix(a - sigma * sp.identity(n)))
        lr, xr = _slice(a, sigma, k, False, solve)
        ll, yl = _slice(a, sigma, k, True, solve)
        max_imag = max(max_imag, float(np.abs(lr.imag).max() / scale))
        radius = margin * float(np.abs(lr - sigma).max())
        lo = covered if np.isfinite(covered) else -np.inf
        hi = sigma + radius
        if sigma - radius > covered and np.isfinite(covered):
            # gap between slices: move the shift back and redo
            if progress:
                progress(f"slice {n_slices}: shift {sigma:.6g} leaves a gap above {covered:.6g}; moved back")
            sigma = covered + 0.5 * radius
            continue
        take_r = np.flatnonzero((lr.real > lo) & (lr.real <= hi))
        take_l = np.flatnonzero((ll.real > lo) & (ll.real <= hi))
        if take_r.size != take_l.size:
            raise RuntimeError(f"slice at sigma={sigma:.6g}: {take_r.size} right but {take_l.size} left "
                               "eigenvalues in the accepted window; increase slice_modes")
        order_r = take_r[np.argsort(lr.real[take_r])]
        order_l = take_l[np.argsort(ll.real[take_l])]
        if np.abs(np.sort(lr.real[take_r]) - np.sort(ll.real[take_l])).max(initial=0) > 1e-6 * scale:
            raise RuntimeError(f"slice at sigma={sigma:.6g}: left and right eigenvalues disagree")
        lam_r, x, _ = _realify(lr[order_r], xr[:, order_r], scale)
        _, y, _ = _realify(ll[order_l], yl[:, order_l], scale)
        lams.append(lam_r)
        rights.append(x)
        lefts.append(y)
        covered = hi
        if progress:
            progress(f"slice {n_slices}: shift {sigma:.6g} rad^2/s^2 ({backend}), accepted {lam_r.size}, "
                     f"certified up to f = {np.sqrt(max(hi, 0)) / (2 * np.pi):.2f} Hz, "
                     f"{time.perf_counter() - ts:.1f} s")
        # Place the next shift from the eigenvalue density just measured: k eigenvalues
        # at that density span 2 r_next. (The first slice's disc reaches below 0,
        # where there are none, so its own radius overestimates the next one.) The
        # 0.6 margin allows for the density growing with frequency; a gap would cost a
        # discarded slice.
        width = hi - (max(lo, sigma - radius) if np.isfinite(lo) else max(sigma - radius, lam_r.min()))
        density = max(lam_r.size, 1) / max(width, 1e-300)
        r_next = min(radius, k / (2 * density))
        sigma = hi + 0.6 * r_next
    lam = np.concatenate(lams)
    x = np.hstack(rights)
    y = np.hstack(lefts)
    keep = lam <= lam_max
    lam, x, y = lam[keep], x[:, keep], y[:, keep]
    order = np.argsort(lam)
    lam, x, y = lam[order], x[:, order], y[:, order]
    y, err = _biorthonormalise(x, y)
    return BandModes(lam, x, y, dict(method="slices", max_rel_imag=max_imag, biorth_error=err,
                                     slices=n_slices, seconds=time.perf_counter() - t0, n=n))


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
