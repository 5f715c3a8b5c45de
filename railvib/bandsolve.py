"""The band solver of the constrained reductions: bordered shift-invert slicing.

The constrained problem in modal coordinates ``q`` (constraint ``R_r q = 0``, residual
``(Lambda - w2) q`` in the row space of ``R_l``; ``R_r``, ``R_l`` orthonormal rows from
:func:`railvib.constraint.row_basis`) is solved for its band only, by spectrum slicing
with shift-invert Krylov runs (:func:`railvib.eigen.sliced_spectrum`) on the bordered
(Lagrange) system (:class:`BorderedFactor`). A shift-invert solve costs two products
with the r x n constraint rows and one r x r solve; no n x n matrix is formed.

Used by :func:`railvib.reduce.constrained_modes` (``method="band"``). The measurements
behind the ``BAND_*`` settings are in benchmarks/README.md (section "The band
solver's settings").
"""

from __future__ import annotations

import threading
import time
import warnings

import numpy as np
import scipy.linalg as sla

from railvib import eigen
from railvib.modalset import SpectrumWarning

__all__ = ["BorderedFactor", "bordered_band", "band_slice_modes", "project_rows_out", "GETRS_LOCK",
           "BAND_SLICE_MODES", "BAND_SLICE_MODES_MIN", "BAND_SLICE_SMALL_NR", "BAND_KRYLOV", "BAND_CONCURRENT",
           "BAND_SLICE_MODES_CONCURRENT", "BAND_FOLD_TAIL"]

#: Serialises ``scipy.linalg.lu_solve`` across threads: the OpenBLAS ``getrs`` bundled
#: with scipy returns wrong results when two threads call it at once
#: (``python benchmarks/getrs_threads.py``; benchmarks/README.md). It guards the small
#: r x r solves only; the products with the constraint rows still run in parallel.
GETRS_LOCK = threading.Lock()


class BorderedFactor:
    """Shift-inverse of the constrained problem in modal coordinates, for any shift.

    The constrained problem in modal coordinates ``q`` (``R_r q = 0``, residual
    ``(Lambda - w2) q`` in the row space of ``R_l``) is the bordered pencil::

        [[Lambda, -R_l^T], [R_r, 0]] [q; mu] = w2 [[I, 0], [0, 0]] [q; mu].

    With ``D = Lambda - sigma I`` (diagonal) a shift-invert solve costs two products
    with the r x n constraint rows and one solve with the r x r Schur complement
    ``R_r D^-1 R_l^T``: nothing of size n x n is formed. The transposed solve (for
    the left vectors) swaps ``R_r`` and ``R_l`` and uses the transposed Schur
    factors.

    ``factor(sigma) -> solve(b, trans)`` for :func:`railvib.eigen.sliced_spectrum`
    (``b`` a vector or a block); ``factor.many(shifts) -> solve_many(items)`` solves
    ``items = [(slot, b, trans), ...]`` for the shifts ``shifts[slot]`` with one pass
    over the constraint rows per ``trans``, the batched solves of concurrent slices.
    """

    def __init__(self, omega2, R_r, R_l):
        self.omega2, self.R_r, self.R_l = omega2, R_r, R_l

    def _prepare(self, sigma):
        d = self.omega2 - sigma
        d = np.where(d == 0.0, 1e-12 * max(abs(sigma), 1.0), d)
        dinv = 1.0 / d
        return dinv, sla.lu_factor((self.R_r * dinv) @ self.R_l.T, check_finite=False)

    def _apply(self, preps, items):
        """Solutions for ``items = [(slot, b, trans)]`` with the factors ``preps[slot]``."""
        out = [None] * len(items)
        for trans in ("N", "T"):
            sel = [j for j, (_, _, tr) in enumerate(items) if tr == trans]
            if not sel:
                continue
            Ra, Rb, tr = (self.R_r, self.R_l, 0) if trans == "N" else (self.R_l, self.R_r, 1)
            blocks = [items[j][1] if items[j][1].ndim == 2 else items[j][1][:, None] for j in sel]
            widths = [b.shape[1] for b in blocks]
            dinv = np.hstack([np.repeat(preps[items[j][0]][0][:, None], w, axis=1) for j, w in zip(sel, widths)])
            Y = dinv * np.hstack(blocks)
            T = Ra @ Y
            cols = np.cumsum([0] + widths)
            MU = np.empty_like(T)
            with GETRS_LOCK:
                for j, c0, c1 in zip(sel, cols[:-1], cols[1:]):
                    MU[:, c0:c1] = -sla.lu_solve(preps[items[j][0]][1], T[:, c0:c1], trans=tr, check_finite=False)
            X = Y + dinv * (Rb.T @ MU)
            for j, c0, c1 in zip(sel, cols[:-1], cols[1:]):
                out[j] = X[:, c0:c1] if items[j][1].ndim == 2 else X[:, c0]
        return out

    def __call__(self, sigma):
        """``solve(b, trans="N")``: the shift-inverse at ``sigma`` applied to a vector or block."""
        preps = [self._prepare(sigma)]
        return lambda b, trans="N": self._apply(preps, [(0, b, trans)])[0]

    def many(self, shifts):
        """``solve_many(items)`` for the shifts ``shifts``, ``items = [(slot, b, trans), ...]``."""
        preps = [self._prepare(sigma) for sigma in shifts]
        return lambda items: self._apply(preps, items)


#: Most constrained eigenvalues sought per slice (a slice's Krylov work grows faster
#: than linearly with it).
BAND_SLICE_MODES = 400
#: Fewest eigenvalues per slice, and the size ``n r`` (modes x constraint rows) up to
#: which slices that small are used (:func:`band_slice_modes`).
BAND_SLICE_MODES_MIN = 40
BAND_SLICE_SMALL_NR = 3.0e6


def band_slice_modes(n: int, r: int) -> int:
    """Eigenvalues per slice of the band solver for n modes and r constraint rows.

    ARPACK's own work grows faster than linearly with the slice (its basis holds 1.5 k
    + 20 vectors), while a bordered solve costs O(n r). Small problems therefore want
    small slices, large ones larger slices (measured: benchmarks/README.md, "The band
    solver's settings"). Rule: ``k = 40 n r / 3e6``, clipped to
    [BAND_SLICE_MODES_MIN, BAND_SLICE_MODES].
    """
    k = BAND_SLICE_MODES_MIN * n * r / BAND_SLICE_SMALL_NR
    return int(min(max(k, BAND_SLICE_MODES_MIN), BAND_SLICE_MODES))


#: Krylov method of the slices: Krylov-Schur (numpy, GIL released, so concurrent slices
#: run in parallel; faster than ARPACK on the thesis fixing). A slice whose right and
#: left runs disagree is solved again by ARPACK.
BAND_KRYLOV = "schur"
#: Slices solved at once, their bordered solves batched (one pass over the constraint
#: rows for all of them: a block of p >~ 10 vectors costs much less than p solves), and
#: the most eigenvalues per slice then (many smaller slices: the Krylov work is not batched).
BAND_CONCURRENT = 16
BAND_SLICE_MODES_CONCURRENT = 200
#: The fraction more than :data:`BAND_CONCURRENT` slices the last round may take when
#: they finish the band (``fold_tail`` of :func:`railvib.eigen.sliced_spectrum`). Off:
#: folding cost about what the extra round saves.
BAND_FOLD_TAIL = 0.0


def project_rows_out(X: np.ndarray, R: np.ndarray, chunk: int = 512) -> np.ndarray:
    """``X - R^T (R X)`` in place (``R`` with orthonormal rows), in column chunks so that
    no second array of the size of ``X`` is formed."""
    for c in range(0, X.shape[1], chunk):
        X[:, c:c + chunk] -= R.T @ (R @ X[:, c:c + chunk])
    return X



def bordered_band(omega2, R_r, R_l, w2_max, k0, symmetric: bool, say=None):
    """The constrained band by spectrum slicing of the bordered problem.

    Shift-invert Arnoldi (:func:`railvib.eigen.sliced_spectrum`, Krylov method
    :data:`BAND_KRYLOV`) on :func:`BorderedFactor`, in slices of
    :func:`band_slice_modes` eigenvalues (at most :data:`BAND_SLICE_MODES_CONCURRENT`
    when :data:`BAND_CONCURRENT` slices are solved at once). The first slice asks for
    ``k0`` (the free modes in the band plus a margin: the constrained eigenvalues
    interlace above the free ones), so a band that fits in one slice is found in one.
    The later rounds are planned from the free modes' counting function, scaled to
    the constrained count measured on the last accepted slice.

    Returns :class:`railvib.eigen.BandModes` (eigenvalues ascending, right and left
    vectors in modal coordinates with ``left^T right = I``, ``imag``) and a health dict.
    """
    n = omega2.size
    scale = max(float(np.abs(omega2).max()), 1.0)
    k_max = int(min(max(k0, 20), band_slice_modes(n, R_r.shape[0]), BAND_SLICE_MODES, n - 2))
    if BAND_CONCURRENT > 1:
        k_max = min(k_max, BAND_SLICE_MODES_CONCURRENT)
    # first shift at -1 % of the band, not just below 0: the free rigid modes at 0 would
    # make the Schur complement ill-conditioned (constraint residual 1e-10 at -1e-6)
    free = np.sort(omega2)

    def counting(lam):   # the constrained eigenvalues interlace above the free ones
        return float(np.searchsorted(free, lam, side="right"))

    band = eigen.sliced_spectrum(BorderedFactor(omega2, R_r, R_l), n, w2_max, scale, slice_modes=k_max,
                                 symmetric=symmetric, krylov=BAND_KRYLOV, tol=1e-11, lam_start=-0.01 * w2_max,
                                 concurrent=BAND_CONCURRENT, counting=counting, fold_tail=BAND_FOLD_TAIL,
                                 progress=(lambda line: say(f"  band solver: {line}")) if say else None,
                                 biorthonormalise=symmetric)
    # the Krylov vectors lie in the constrained space to round-off; make it exact
    # (R_r, R_l have orthonormal rows) and make left^T right = I. The slices' vectors
    # are biorthonormalised once, here, after the projection; the error is measured
    # on the final vectors by the caller (orthogonality_error of _sliced_nonsymmetric)
    t0 = time.perf_counter()
    right = project_rows_out(band.right, R_r)
    if symmetric:    # the symmetric caller uses the right basis only (a Rayleigh-Ritz step follows)
        left, err = right, band.health["biorth_error"]
    else:
        left, err = eigen.biorthonormal_left(right, project_rows_out(band.left, R_l), measure=False)
    if say:
        say(f"  band: {band.eigenvalues.size} modes projected onto the constraints"
            f"{'' if symmetric else ' and bi-orthonormalised'}, {time.perf_counter() - t0:.1f} s")
    band = eigen.BandModes(band.eigenvalues, right, left, dict(band.health, biorth_error=err), imag=band.imag)
    h = band.health
    health = {"band_solver": f"bordered shift-invert Arnoldi ({BAND_KRYLOV}), sliced", "band_solver_k": k_max,
              "band_solver_slices": int(h["slices"]), "band_solver_overlap_checked": int(h["overlap_checked"]),
              "band_solver_overlap_mismatch": int(h["overlap_mismatch"]),
              "band_solver_rounds": int(h.get("rounds", h["slices"])),
              "band_solver_concurrent": int(h.get("concurrent", 1)),
              "band_solver_seconds": round(float(h["seconds"]), 3)}
    if h["overlap_mismatch"]:
        warnings.warn(f"band solver: {h['overlap_mismatch']} eigenvalues found by one overlapping slice and not "
                      "the other", SpectrumWarning, stacklevel=4)
    return band, health

