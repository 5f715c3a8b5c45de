"""Modal toolkit: scale, couple, fix, damp and add dampers in modal coordinates.

Implements thesis Ch. 3 (Secs. 3.5, 3.7-3.11) as read in docs/modal.md (left
shapes of a non-symmetric operator: docs/wafda.md). Every
operation takes modal sets and returns a NEW object; nothing is modified in place.

Coordinates and conventions
---------------------------
A :class:`~railvib.modalset.ModalSet` holds right shapes ``Phi`` and (for a
non-symmetric operator) left shapes ``Psi`` with ``Psi^T M Phi = I`` and
``Psi^T K Phi = Lambda = diag(omega^2)``; the modal equations are
``q'' + Lambda q = Psi^T F``, ``u = Phi q``.

Constraints (``couple``, ``fix``)
    A linear constraint ``C u = 0`` on the kept DOFs becomes ``S q = 0`` with
    ``S = C Phi``. We never partition ``S`` (the ``S_d^-1`` of Eq. 144 is fragile,
    Sec. 3.10); instead the admissible modal coordinates are ``q = T p`` with
    ``T`` an orthonormal basis of ``null(S)`` from an SVD. The rank enforced is
    the number of singular values ``s_i > rank_rtol * s_max`` (default
    :data:`RANK_RTOL` = 1e-9: far above round-off of redundant constraints,
    ~1e-16 * n, and far below any constraint that still carries information; the
    ratios found are reported in ``attrs["health"]``).

    Symmetric inputs: ``T^T T = I``, ``K_p = T^T Lambda T`` (Eqs. 147-149 with an
    orthonormal ``T``), solved by ``eigh``; new shapes ``Phi T X`` (Eq. 151).

    Non-symmetric inputs (Petrov-Galerkin). The constraint forces are ``C^T mu``
    (Newton's third law holds whatever the symmetry of ``K``), so in modal
    coordinates they enter as ``Psi^T C^T mu``. With the trial basis
    ``T_r = null(C Phi)`` and the test basis ``T_l = null(C Psi)`` (which kills the
    constraint forces) the constrained equations are::

        (T_l^T T_r) p'' + (T_l^T Lambda T_r) p = T_l^T Psi^T F.

    The small generalised problem ``K_r x = w^2 M_r x`` is solved densely with the
    real LAPACK ``dgeev`` (so real eigenvalues come out exactly real and complex
    ones in exact conjugate pairs); left vectors are ``Y^T = X^-1 M_r^-1``, which
    makes ``Y^T M_r X = I`` exact even inside degenerate clusters. New shapes are
    ``Phi T_r X`` (right) and ``Psi T_l Y`` (left), so that
    ``left^T M right = I`` again. The number of test directions equals the rank
    enforced on the right; ``T_l`` spans the ``n - rank`` least singular directions
    of ``C Psi``.

Damped modes (``damp``, ``add_dampers``): see :class:`DampedModalSet`.

Scaling: all dense. ``couple``/``fix`` cost O(n^3) time and ~3 n^2 * 8 bytes for
n retained input modes; ``add_dampers`` costs a dense real eigenproblem of size
2n, O((2n)^3) time and ~6 (2n)^2 * 8 bytes.
"""

from __future__ import annotations

import dataclasses
import hashlib
import threading
import time
import warnings
from dataclasses import dataclass, field
from os import PathLike

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from railvib import h5io
from railvib.mirror import class_rows, row_mirror
from railvib._checks import nonnegative, positive
from railvib.modalset import (ModalSet, check_dof_fields, dof_subset, read_common, subset_dof_fields, subset_groups,
                              write_common)

__all__ = [
    "DampedModalSet", "TruncationWarning", "SpectrumWarning", "scale", "couple", "fix",
    "damp", "add_dampers", "selection_matrix", "join", "couple_damped", "RANK_RTOL", "BAND_MARGIN",
]

#: Relative singular-value tolerance for the rank of a constraint matrix.
RANK_RTOL = 1e-9
#: |omega^2| <= ZERO_RTOL * max(input omega^2) is snapped to exactly 0 (rigid modes).
ZERO_RTOL = 1e-9
#: |Im omega^2| <= IMAG_RTOL * max(input omega^2) counts as round-off (real mode). Measured
#: round-off on the test systems is ~1e-17 relative; 1e-9 leaves a wide margin while a
#: genuinely complex pair at 1 Hz in a 110 Hz band (|Im| / max ~ 1e-6) is still caught.
IMAG_RTOL = 1e-9
#: A realified complex pair with |Im| / Re omega^2 above this is warned about.
REALIFY_WARN_RTOL = 1e-2
#: Inputs should hold modes up to at least BAND_MARGIN * f_max (else TruncationWarning).
BAND_MARGIN = 1.1
#: A mode is treated as critically damped (a Jordan pair) when the half-split
#: |lambda_1 - lambda_2| / 2 of its two eigenvalues is <= CRITICAL_RTOL * c_r.
CRITICAL_RTOL = 1e-6


class TruncationWarning(RuntimeWarning):
    """The retained input band is too close to the requested f_max: truncation biases the result."""


class SpectrumWarning(RuntimeWarning):
    """Complex, negative or nearly defective eigenvalues were found (and dropped or kept as stated)."""


# --------------------------------------------------------------------------- helpers
def _groups(groups) -> dict[str, np.ndarray]:
    return {str(k): np.asarray(v, dtype=np.int64).reshape(-1) for k, v in (groups or {}).items()}


_check_positive = positive        # shared checks (railvib._checks), unit in the message
_check_nonnegative = nonnegative


def _require(obj, cls, name: str) -> None:
    if not isinstance(obj, cls):
        raise TypeError(f"{name} must be a {cls.__name__}; got {type(obj).__name__}")


def _as_constraint(C, name: str, ndof: int):
    """Validate a constraint/selection matrix of shape (n_c, ndof); sparse (CSR) or dense float."""
    if sp.issparse(C):
        C = sp.csr_array(C, dtype=float)
    else:
        C = np.asarray(C, dtype=float)
        if C.ndim == 1 and C.size == ndof:
            C = C.reshape(1, -1)
        if C.ndim != 2:
            raise ValueError(f"{name} must be a 2-D matrix (n_c, {ndof}); got an array of shape {C.shape}")
    if C.shape[1] != ndof:
        raise ValueError(f"{name} has {C.shape[1]} columns but the modal set has ndof = {ndof}; "
                         f"{name}.shape = {C.shape}")
    data = C.data if sp.issparse(C) else C
    if not np.all(np.isfinite(data)):
        raise ValueError(f"{name} contains non-finite entries")
    return C


def _matmul(C, X) -> np.ndarray:
    return np.asarray(C @ X)


def _fingerprint(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        if sp.issparse(a):   # hash the canonical CSR parts: no dense copy of a large constraint matrix
            c = sp.csr_array(a, dtype=float)
            c.sum_duplicates()
            c.sort_indices()
            h.update(str(c.shape).encode())
            for part in (c.data, c.indices.astype(np.int64), c.indptr.astype(np.int64)):
                h.update(np.ascontiguousarray(part).tobytes())
            continue
        a = np.ascontiguousarray(np.asarray(a))
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def selection_matrix(ndof: int, index) -> sp.csr_array:
    """Sparse matrix selecting DOFs ``index`` out of ``ndof``: ``(C u)_k = u[index[k]]``.

    Parameters
    ----------
    ndof : int
        Number of kept DOFs of the modal set the matrix acts on.
    index : array of int, shape (n_c,)

    Returns
    -------
    scipy.sparse.csr_array, shape (n_c, ndof)
    """
    index = np.asarray(index, dtype=np.int64).reshape(-1)
    if index.size and (index.min() < 0 or index.max() >= ndof):
        raise ValueError(f"index must lie in 0..{ndof - 1}; got min {index.min()}, max {index.max()}")
    n = index.size
    return sp.csr_array((np.ones(n), (np.arange(n), index)), shape=(n, ndof))


def _warn_band(ms: ModalSet, f_max: float, name: str) -> float:
    top = float(ms.freq_hz.max()) if ms.n_modes else 0.0
    if top < BAND_MARGIN * f_max:
        warnings.warn(
            f"{name}: highest retained input mode {top:.6g} Hz < {BAND_MARGIN} * f_max = "
            f"{BAND_MARGIN * f_max:.6g} Hz; modal truncation will bias the result near f_max",
            TruncationWarning, stacklevel=3)
    return top


def _svd_rank(S: np.ndarray, rtol: float, rank: int | None):
    """Economy SVD of S (gesdd, gesvd as fallback) and its numerical rank (unless given)."""
    try:
        _, s, vh = sla.svd(S, full_matrices=False, lapack_driver="gesdd", check_finite=False)
    except np.linalg.LinAlgError:  # pragma: no cover - gesdd convergence failure
        _, s, vh = sla.svd(S, full_matrices=False, lapack_driver="gesvd", check_finite=False)
    if rank is None:
        rank = int(np.count_nonzero(s > rtol * s[0])) if s[0] > 0 else 0
    return s, vh, rank


def _null_space(S: np.ndarray, rtol: float, rank: int | None = None):
    """Orthonormal basis T (n, n - rank) of the numerical null space of S (n_c, n).

    ``rank`` is the number of singular values > ``rtol * s_max`` unless given.
    Returns ``T, rank, s`` (s the singular values, descending).
    """
    n = S.shape[1]
    if S.shape[0] == 0 or n == 0:
        return np.eye(n), 0, np.zeros(0)
    s, vh, rank = _svd_rank(S, rtol, rank)
    if rank == 0:
        return np.eye(n), 0, s
    if vh.shape[0] == n:
        return np.ascontiguousarray(vh[rank:].T), rank, s
    q, _ = sla.qr(vh[:rank].T, mode="full", check_finite=False)
    return np.ascontiguousarray(q[:, rank:]), rank, s


def _sv_health(s: np.ndarray, rank: int, prefix: str = "") -> dict:
    if s.size == 0 or s[0] == 0:
        return {f"{prefix}sv_ratio_min_enforced": None, f"{prefix}sv_ratio_max_dropped": None}
    return {f"{prefix}sv_ratio_min_enforced": float(s[rank - 1] / s[0]) if rank else None,
            f"{prefix}sv_ratio_max_dropped": float(s[rank] / s[0]) if rank < s.size else 0.0}


def _row_basis(S: np.ndarray, rtol: float, rank: int | None = None):
    """Orthonormal rows (rank, n) spanning the row space of S, the rank and the singular values."""
    n = S.shape[1]
    if S.shape[0] == 0 or n == 0:
        return np.zeros((0, n)), 0, np.zeros(0)
    s, vh, rank = _svd_rank(S, rtol, rank)
    return np.ascontiguousarray(vh[:rank]), rank, s


def _pencil_pairs(Kr: np.ndarray, Mr: np.ndarray):
    """Real eigen-decomposition of the small pencil ``Kr x = w2 Mr x``.

    Real LAPACK ``dgeev`` of ``Mr^-1 Kr``: real eigenvalues come out exactly real,
    complex ones in exact conjugate pairs (``+Im`` first). Returns ``lam_re, lam_im``
    (a pair's two columns both carry ``(a, |b|)``), the real basis ``Xr`` (real
    eigenvectors; Re and Im parts of a pair's vector) and ``Y`` with
    ``Y^T Mr Xr = I`` exactly (``Y^T = Xr^-1 Mr^-1``), so that ``Y^T Kr Xr`` is
    diagonal except for the ``[[a, b], [-b, a]]`` blocks of the pairs.
    """
    m = Kr.shape[0]
    lu = sla.lu_factor(Mr, check_finite=False)
    G = sla.lu_solve(lu, Kr, check_finite=False)
    lam, V = sla.eig(G, check_finite=False)
    Xr = np.empty((m, m))
    lam_re, lam_im = lam.real.copy(), lam.imag.copy()
    j = 0
    while j < m:
        if lam_im[j] == 0.0:
            Xr[:, j] = V[:, j].real
            j += 1
        else:
            Xr[:, j], Xr[:, j + 1] = V[:, j].real, V[:, j].imag
            lam_re[j + 1], lam_im[j + 1] = lam_re[j], abs(lam_im[j])
            lam_im[j] = abs(lam_im[j])
            j += 2
    Z = np.linalg.inv(Xr)
    Y = sla.lu_solve(lu, Z.T, trans=1, check_finite=False)  # Y^T = X^-1 M_r^-1
    cond = float(np.linalg.norm(Xr, 1) * np.linalg.norm(Z, 1))
    return lam_re, lam_im, Xr, Y, cond


#: Serialises ``scipy.linalg.lu_solve`` across threads. LAPACK ``getrs`` of the OpenBLAS
#: bundled with scipy 1.17.1 (0.3.30, pthreads) returns wrong results when two Python
#: threads call it at once with the BLAS limited to one thread:
#: ``python benchmarks/getrs_threads.py`` (2026-12-18) gave 260 of 600 concurrent
#: solves with a 1,566 x 1,566 factor different from the sequential ones, 3 of 600 at
#: 400 and at 200, none at 100 (a probe of numpy's matmul and solve and of scipy's
#: dgemm, eigvals and solve_triangular the same way showed none). The
#: Krylov-Schur rounds split the batched solves over two threads
#: (:func:`railvib.eigen._solve_round`); that is what made their slices miss
#: eigenvalues on the thesis fixing. The solves it guards are the small r x r ones;
#: the products with the constraint rows still run in parallel.
_GETRS_LOCK = threading.Lock()


class _bordered_factor:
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
            with _GETRS_LOCK:
                for j, c0, c1 in zip(sel, cols[:-1], cols[1:]):
                    MU[:, c0:c1] = -sla.lu_solve(preps[items[j][0]][1], T[:, c0:c1], trans=tr, check_finite=False)
            X = Y + dinv * (Rb.T @ MU)
            for j, c0, c1 in zip(sel, cols[:-1], cols[1:]):
                out[j] = X[:, c0:c1] if items[j][1].ndim == 2 else X[:, c0]
        return out

    def __call__(self, sigma):
        preps = [self._prepare(sigma)]
        return lambda b, trans="N": self._apply(preps, [(0, b, trans)])[0]

    def many(self, shifts):
        preps = [self._prepare(sigma) for sigma in shifts]
        return lambda items: self._apply(preps, items)


#: Most constrained eigenvalues sought per slice of the band solver.
BAND_SLICE_MODES = 400
#: Fewest eigenvalues per slice, and the size ``n r`` (modes x constraint rows) up to
#: which slices that small are used (see :func:`_band_slice_modes`).
BAND_SLICE_MODES_MIN = 40
BAND_SLICE_SMALL_NR = 3.0e6


def _band_slice_modes(n: int, r: int) -> int:
    """Eigenvalues per slice of the band solver for n modes and r constraint rows.

    ARPACK's own work grows faster than linearly with the slice (its basis holds 1.5 k
    + 20 vectors), while a bordered solve costs O(n r). Small problems therefore want
    small slices, large ones larger slices. Measured on the synthetic problem of
    ``benchmarks/fix_band_thesis.py`` (non-symmetric, whole band to 89 Hz, 2026-12-12):
    3,750 modes and 500 rows, 1,514 eigenvalues: 24.6 s with k = 40, 43.0 s (80), 67.6 s
    (120), 83.7 s (200), 105 s (350), about 140 s (600); 15,000 modes and 2,000 rows,
    first slice: 0.84 s per accepted eigenpair with k = 40, 0.51 s with k = 120, about
    0.5 s with k = 400. On the default reference ground (6,072 modes, 820 rows, split
    in two mirror classes) fix_ground took 10.9 s (k = 40), 9.3 s (80), 34.9 s (600).
    Rule: ``k = 40 n r / 3e6``, clipped to [BAND_SLICE_MODES_MIN, BAND_SLICE_MODES].
    """
    k = BAND_SLICE_MODES_MIN * n * r / BAND_SLICE_SMALL_NR
    return int(min(max(k, BAND_SLICE_MODES_MIN), BAND_SLICE_MODES))


#: Krylov method of the band solver's slices (:func:`railvib.eigen.sliced_spectrum`):
#: Krylov-Schur (:func:`railvib.eigen._krylov_schur`, numpy, GIL released, so the
#: concurrent slices' Krylov work runs in parallel; scipy's ARPACK holds the GIL, CPU
#: / wall 1.03 on one BLAS thread). Measured on the thesis fixing's odd class (23,273
#: modes, 1,566 rows; the problem dumped by benchmarks/fix_band_round_thesis.py,
#: 2026-12-18): its second round's 16 slices of k = 200 at once 186.8 s against 225.9 s
#: with ARPACK (the probe that script comes from), the same eigenvalues and no
#: right/left mismatch; its first slice alone 24.1 s against 46.7 s
#: (``python benchmarks/fix_band_round_thesis.py round /tmp/band_inputs.npz first
#: schur|arpack``). In the fixing stage (2026-12-18, 09:27) the class's rounds took
#: 37.5 + 215.5 + 192.0 + 77.3 s against ARPACK's 58.2 + 255.6 + 238.8 + 107.3 s.
#: An earlier trial (2026-12-18) had its
#: slices miss eigenvalues: scipy's getrs is not thread-safe (:data:`_GETRS_LOCK`).
#: A slice whose right and left runs still disagree is solved again by ARPACK. The
#: block method (4x cheaper per vector here) failed to converge the first
#: 400-eigenvalue slice of a thesis-size problem (15,000 modes, 2,000 rows: 334 of
#: 400 in 2,112 vectors).
BAND_KRYLOV = "schur"
#: Slices of the band solver solved at once, their bordered solves batched (one pass
#: over the constraint rows for all of them, :class:`_bordered_factor`), and the most
#: eigenvalues per slice then. Each slice holds its Krylov bases (2 x n x (1.5 k + 20))
#: and Ritz vectors while its round runs: about 0.3 GB at n = 23,500 and k = 200.
#: A batch of p vectors costs much less than p single solves only for p >~ 10
#: (OpenBLAS on this machine, r = 1,570 rows by n = 23,500: 8.7 ms for the product
#: with one vector, 22.7 ms with 8, 28.8 ms with 16, 40.2 ms with 32), while ARPACK's
#: own orthogonalisation (not batched) grows with k: hence many smaller slices.
#: Measured on the synthetic problem (23,500 modes, 1,570 rows, band of 1,684
#: constrained eigenvalues): 582.4 s one slice after another (k = 400), 419.5 s with
#: up to 16 at once (k = 200); on the thesis fixing (2026-12-13, one mirror class of
#: 23,273 modes under 1,570 rows, about 5,400 in the band) 12.4 and 13.3 min for the
#: two classes' row bases and bands, in 4 rounds each, against about 26 min per class
#: estimated one slice after another; see
#: benchmarks/README.md.
BAND_CONCURRENT = 16
BAND_SLICE_MODES_CONCURRENT = 200
#: The band solver's last round may take up to this fraction more than
#: :data:`BAND_CONCURRENT` slices when they finish the band (``fold_tail`` of
#: :func:`railvib.eigen.sliced_spectrum`), rather than leaving a round of a few slices.
#: Off: 3 more slices made a round of 16 32 % longer and took 0.32 GB each
#: (``python benchmarks/band_round.py 23500 1570 P 200 300 schur``, 2-core AMD EPYC
#: 2.0 GHz, 2026-12-18: P = 16 332.9 s and 5.59 GB max RSS, P = 19 439.9 s and
#: 6.55 GB), while the thesis fixing's last round of 3 slices took 64-77 s against
#: 192-212 s for its round of 16 before it (2026-12-18, a faster machine): about the same.
BAND_FOLD_TAIL = 0.0


def _project_rows_out(X: np.ndarray, R: np.ndarray, chunk: int = 512) -> np.ndarray:
    """``X - R^T (R X)`` in place (``R`` with orthonormal rows), in column chunks so that
    no second array of the size of ``X`` is formed."""
    for c in range(0, X.shape[1], chunk):
        X[:, c:c + chunk] -= R.T @ (R @ X[:, c:c + chunk])
    return X


def _weighted_gram(L: np.ndarray, w: np.ndarray, X: np.ndarray, chunk: int = 512) -> np.ndarray:
    """``L^T diag(w) X`` in column chunks (no temporary of the size of ``X``)."""
    out = np.empty((L.shape[1], X.shape[1]))
    for c in range(0, X.shape[1], chunk):
        out[:, c:c + chunk] = L.T @ (w[:, None] * X[:, c:c + chunk])
    return out


def _bordered_band(omega2, R_r, R_l, w2_max, k0, symmetric: bool, say=None):
    """The constrained band by spectrum slicing of the bordered problem.

    Shift-invert Arnoldi (:func:`railvib.eigen.sliced_spectrum`, Krylov method
    :data:`BAND_KRYLOV`) on :func:`_bordered_factor`, in slices of
    :func:`_band_slice_modes` eigenvalues (at most :data:`BAND_SLICE_MODES_CONCURRENT`
    when :data:`BAND_CONCURRENT` slices are solved at once). The first slice asks for
    ``k0`` (the free modes in the band plus a margin: the constrained eigenvalues
    interlace above the free ones), so a band that fits in one slice is found in one.
    The later rounds are planned from the free modes' counting function, scaled to
    the constrained count measured on the last accepted slice.

    Returns :class:`railvib.eigen.BandModes` (eigenvalues ascending, right and left
    vectors in modal coordinates with ``left^T right = I``, ``imag``) and a health dict.
    """
    from railvib import eigen

    n = omega2.size
    scale = max(float(np.abs(omega2).max()), 1.0)
    k_max = int(min(max(k0, 20), _band_slice_modes(n, R_r.shape[0]), BAND_SLICE_MODES, n - 2))
    if BAND_CONCURRENT > 1:
        k_max = min(k_max, BAND_SLICE_MODES_CONCURRENT)
    # first shift at -1 % of the band, not just below 0: the free rigid modes at 0 would
    # make the Schur complement ill-conditioned (constraint residual 1e-10 at -1e-6)
    free = np.sort(omega2)

    def counting(lam):   # the constrained eigenvalues interlace above the free ones
        return float(np.searchsorted(free, lam, side="right"))

    band = eigen.sliced_spectrum(_bordered_factor(omega2, R_r, R_l), n, w2_max, scale, slice_modes=k_max,
                                 symmetric=symmetric, krylov=BAND_KRYLOV, tol=1e-11, lam_start=-0.01 * w2_max,
                                 concurrent=BAND_CONCURRENT, counting=counting, fold_tail=BAND_FOLD_TAIL,
                                 progress=(lambda line: say(f"  band solver: {line}")) if say else None,
                                 biorthonormalise=symmetric)
    # the Krylov vectors lie in the constrained space to round-off; make it exact
    # (R_r, R_l have orthonormal rows) and make left^T right = I. The slices' vectors
    # are biorthonormalised once, here, after the projection; the error is measured
    # on the final vectors by the caller (orthogonality_error of _sliced_nonsymmetric)
    t0 = time.perf_counter()
    right = _project_rows_out(band.right, R_r)
    if symmetric:    # the symmetric caller uses the right basis only (a Rayleigh-Ritz step follows)
        left, err = right, band.health["biorth_error"]
    else:
        left, err = eigen._biorthonormalise(right, _project_rows_out(band.left, R_l), measure=False)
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


#: Reduced problems with more input modes than this (and a band well inside the
#: spectrum) are solved by :func:`_bordered_band` instead of a dense ``dgeev``.
DENSE_REDUCED_LIMIT = 1500


def _result_health(health: dict, S_r, s_r_full, Qr, w2) -> dict:
    """Constraint residual (relative to the largest singular value of ``C Phi``), modes
    kept and rigid modes, added to ``health``."""
    k = w2.size
    health["constraint_residual_rel"] = (float(np.abs(S_r @ Qr).max() / s_r_full[0])
                                         if k and s_r_full.size and s_r_full[0] > 0 else 0.0)
    health["modes_kept"] = int(k)
    health["n_rigid"] = int(np.count_nonzero(w2 == 0.0))
    return health


def _constrained_modes(omega2, S_r, S_l, w2_max, rank_rtol, complex_pairs: str = "realify",
                       method: str = "auto", progress=None):
    """Solve the constrained problem in (stacked) modal coordinates.

    Parameters
    ----------
    omega2 : (n,) input eigenvalues omega^2 (rad^2/s^2)
    S_r : (n_c, n) constraint matrix on right shapes, ``C Phi``
    S_l : (n_c, n) or None; ``C Psi`` for a non-symmetric set
    w2_max : float, keep modes with omega^2 <= w2_max
    complex_pairs : "realify" (default) or "drop"
        A complex pair ``a +- i b`` of the reduced non-symmetric problem (its
        projection is not normal, though the full operator's band spectrum is
        real): "realify" keeps the pair's real invariant subspace as two modes at
        ``omega^2 = a`` (the skew part ``b`` of the modal stiffness is discarded;
        ``max_rel_imag_realified`` reports ``|b| / a``), "drop" discards it.
    method : "auto", "dense" or "band"
        "dense": null-space basis and ``dgeev`` of the whole reduced problem.
        "band": :func:`_bordered_band` (shift-invert Arnoldi on the bordered
        system) finds the band's right and left invariant subspaces, then the same
        Petrov-Galerkin step is done on them; O(n r) per solve, no n x n matrix.
        "auto": "band" when ``n > DENSE_REDUCED_LIMIT`` and fewer than n/3 input
        modes lie in the band.

    Returns
    -------
    w2 : (k,) ascending; Qr : (n, k); Ql : (n, k) or None; health : dict
    """
    if complex_pairs not in ("realify", "drop"):
        raise ValueError(f"complex_pairs must be 'realify' or 'drop'; got {complex_pairs!r}")
    if method not in ("auto", "dense", "band"):
        raise ValueError(f"method must be 'auto', 'dense' or 'band'; got {method!r}")
    n = omega2.size
    scale = float(omega2.max()) if n and omega2.max() > 0 else 1.0
    zero_tol = ZERO_RTOL * scale
    health: dict = {"modes_in": int(n), "n_constraints": int(S_r.shape[0]), "rank_rtol": rank_rtol}
    n_band_in = int(np.count_nonzero(omega2 <= w2_max))
    use_band = method == "band" or (method == "auto" and n > DENSE_REDUCED_LIMIT and 3 * n_band_in < n)

    if use_band:
        R_r, rank, s_r = _row_basis(S_r, rank_rtol)
        health["constraint_rank"] = int(rank)
        health.update(_sv_health(s_r, rank))
        if S_l is None:
            R_l, s_l = R_r, s_r
        else:
            R_l, _, s_l = _row_basis(S_l, rank_rtol, rank=rank)
            health.update(_sv_health(s_l, rank, prefix="left_"))
            left_rank = int(np.count_nonzero(s_l > rank_rtol * s_l[0])) if s_l.size and s_l[0] > 0 else 0
            health["left_constraint_rank"] = left_rank
        k0 = n_band_in + 20   # constrained eigenvalues interlace above the free ones
        band, h_band = _bordered_band(omega2, R_r, R_l, w2_max, k0, S_l is None, say=progress)
        health.update(h_band)
        s_r_full = s_r
        if S_l is not None:
            t0 = time.perf_counter()
            out = _sliced_nonsymmetric(band, omega2, S_r, s_r_full, w2_max, complex_pairs, health)
            if progress:
                progress(f"  health figures (orthogonality, modal stiffness, constraint residual): "
                         f"{time.perf_counter() - t0:.1f} s")
            return out
        # symmetric: a Rayleigh-Ritz step on the (orthonormalised) band basis below
        Tr = np.linalg.qr(band.right)[0]
    else:
        Tr, rank, s_r_full = _null_space(S_r, rank_rtol)
        health["constraint_rank"] = int(rank)
        health.update(_sv_health(s_r_full, rank))
        if S_l is not None:
            Tl, _, s_l = _null_space(S_l, rank_rtol, rank=rank)
            health.update(_sv_health(s_l, rank, prefix="left_"))
            left_rank = int(np.count_nonzero(s_l > rank_rtol * s_l[0])) if s_l.size and s_l[0] > 0 else 0
            health["left_constraint_rank"] = left_rank
            if left_rank != rank:
                warnings.warn(f"rank of C Psi ({left_rank}) differs from rank of C Phi ({rank}); "
                              f"using {rank} test constraints", SpectrumWarning, stacklevel=3)
    m = Tr.shape[1]

    if S_l is None:  # ---------------------------------------------------- symmetric
        Kr = Tr.T @ (omega2[:, None] * Tr)
        Kr = 0.5 * (Kr + Kr.T)
        if m:
            w2, X = sla.eigh(Kr, subset_by_value=(-np.inf, w2_max + zero_tol), driver="evr")
        else:
            w2, X = np.zeros(0), np.zeros((0, 0))
        neg = w2 < -zero_tol
        if np.any(neg):  # cannot happen for omega2 >= 0 beyond round-off
            warnings.warn(f"{int(neg.sum())} negative constrained eigenvalues dropped "
                          f"(min {w2.min():.3g} rad^2/s^2)", SpectrumWarning, stacklevel=3)
        keep = ~neg
        w2, X = w2[keep], X[:, keep]
        w2 = np.where(np.abs(w2) <= zero_tol, 0.0, w2)
        keep = w2 <= w2_max
        w2, X = w2[keep], X[:, keep]
        Qr = Tr @ X
        k = w2.size
        health["orthogonality_error"] = float(np.abs(Qr.T @ Qr - np.eye(k)).max()) if k else 0.0
        health["stiffness_error_rel"] = (float(np.abs(Qr.T @ (omega2[:, None] * Qr) - np.diag(w2)).max()
                                              / scale) if k else 0.0)
        return w2, Qr, None, _result_health(health, S_r, s_r_full, Qr, w2)

    # ----------------------------------------------------------------- non-symmetric
    if m == 0:
        health.update(modes_kept=0, n_rigid=0, orthogonality_error=0.0, stiffness_error_rel=0.0,
                      max_abs_imag_omega2=0.0, n_complex_dropped=0, n_complex_realified=0)
        return np.zeros(0), np.zeros((n, 0)), np.zeros((n, 0)), health
    if Tl.shape[1] != m:
        raise RuntimeError(f"null spaces of C Phi and C Psi differ in size: {m} right but {Tl.shape[1]} "
                           "left basis vectors")
    Mr = Tl.T @ Tr
    Kr = Tl.T @ (omega2[:, None] * Tr)
    lam_re, lam_im, Xr, Y, cond = _pencil_pairs(Kr, Mr)
    health["cond_eigenvectors_1"] = cond
    imag_tol = IMAG_RTOL * scale
    cplx = np.abs(lam_im) > imag_tol
    in_band = lam_re <= w2_max
    n_cplx = int(np.count_nonzero(cplx & in_band))
    neg = lam_re < -zero_tol
    rel_im = np.abs(lam_im) / np.maximum(np.abs(lam_re), zero_tol)
    if complex_pairs == "drop":
        if n_cplx:
            warnings.warn(f"{n_cplx} eigenvalues of the reduced non-symmetric problem in the band are "
                          f"complex (max |Im omega^2| = {np.abs(lam_im[cplx & in_band]).max():.3g}); "
                          f"dropped", SpectrumWarning, stacklevel=3)
        neg &= ~cplx
        keep = ~cplx & ~neg & in_band
        health["n_complex_dropped"] = n_cplx
        health["n_complex_realified"] = 0
    else:
        keep = ~neg & in_band
        health["n_complex_dropped"] = 0
        health["n_complex_realified"] = n_cplx
        health["max_rel_imag_realified"] = float(rel_im[keep & cplx].max()) if np.any(keep & cplx) else 0.0
        if n_cplx and health["max_rel_imag_realified"] > REALIFY_WARN_RTOL:
            warnings.warn(f"{n_cplx} eigenvalues of the reduced non-symmetric problem in the band are complex "
                          f"(max |Im|/Re omega^2 = {health['max_rel_imag_realified']:.3g}); kept as real pairs "
                          f"at Re omega^2", SpectrumWarning, stacklevel=3)
    if np.any(neg & in_band):
        warnings.warn(f"{int(np.count_nonzero(neg & in_band))} negative reduced eigenvalues dropped "
                      f"(min {lam_re[neg].min():.3g} rad^2/s^2)", SpectrumWarning, stacklevel=3)
    health["max_abs_imag_omega2"] = float(np.abs(lam_im[keep & ~cplx]).max()) if np.any(keep & ~cplx) else 0.0
    health["max_abs_imag_omega2_all"] = float(np.abs(lam_im).max())
    idx = np.flatnonzero(keep)
    w2 = lam_re[idx]
    w2 = np.where(np.abs(w2) <= zero_tol, 0.0, w2)
    order = np.argsort(w2, kind="stable")
    idx, w2 = idx[order], w2[order]
    X, Yk = Xr[:, idx], Y[:, idx]
    Qr, Ql = Tr @ X, Tl @ Yk
    k = w2.size
    health["orthogonality_error"] = float(np.abs(Ql.T @ Qr - np.eye(k)).max()) if k else 0.0
    offdiag = Ql.T @ (omega2[:, None] * Qr) - np.diag(w2)
    if complex_pairs == "realify" and k:   # the discarded skew parts are reported separately
        health["stiffness_skew_rel"] = float(np.abs(offdiag).max() / scale)
        ii = np.arange(k)
        offdiag[ii, ii] = 0.0
        pos = {j: i for i, j in enumerate(idx)}
        for i, j in enumerate(idx):   # zero the 2 x 2 pair blocks
            if cplx[j]:
                for jj in (j - 1, j + 1):
                    if jj in pos and cplx[jj] and lam_re[jj] == lam_re[j]:
                        offdiag[i, pos[jj]] = 0.0
    health["stiffness_error_rel"] = float(np.abs(offdiag).max() / scale) if k else 0.0
    return w2, Qr, Ql, _result_health(health, S_r, s_r_full, Qr, w2)


def _sliced_nonsymmetric(band, omega2, S_r, s_r_full, w2_max, complex_pairs, health):
    """Finish :func:`_constrained_modes` from sliced right/left eigenpairs (non-symmetric).

    The slices return the constrained modes themselves (bi-orthonormal, complex pairs
    as real pairs at Re omega^2), so no reduced eigenproblem is solved; the same
    health figures as the dense route are measured on the result.
    """
    n = omega2.size
    scale = float(omega2.max()) if n and omega2.max() > 0 else 1.0
    zero_tol = ZERO_RTOL * scale
    w2, Qr, Ql = band.eigenvalues, band.right, band.left
    im = band.imag if band.imag is not None else np.zeros(w2.size)
    cplx = np.abs(im) > IMAG_RTOL * scale
    neg = w2 < -zero_tol
    if np.any(neg):
        warnings.warn(f"{int(neg.sum())} negative reduced eigenvalues dropped (min {w2[neg].min():.3g} rad^2/s^2)",
                      SpectrumWarning, stacklevel=3)
    n_cplx = int(np.count_nonzero(cplx & ~neg))
    rel_im = np.abs(im) / np.maximum(np.abs(w2), zero_tol)
    if complex_pairs == "drop":
        if n_cplx:
            warnings.warn(f"{n_cplx} eigenvalues of the reduced non-symmetric problem in the band are complex "
                          f"(max |Im omega^2| = {np.abs(im[cplx]).max():.3g}); dropped", SpectrumWarning,
                          stacklevel=3)
        keep = ~cplx & ~neg
        health.update(n_complex_dropped=n_cplx, n_complex_realified=0)
    else:
        keep = ~neg
        health.update(n_complex_dropped=0, n_complex_realified=n_cplx,
                      max_rel_imag_realified=float(rel_im[keep & cplx].max()) if np.any(keep & cplx) else 0.0)
        if n_cplx and health["max_rel_imag_realified"] > REALIFY_WARN_RTOL:
            warnings.warn(f"{n_cplx} eigenvalues of the reduced non-symmetric problem in the band are complex "
                          f"(max |Im|/Re omega^2 = {health['max_rel_imag_realified']:.3g}); kept as real pairs "
                          f"at Re omega^2", SpectrumWarning, stacklevel=3)
    health["max_abs_imag_omega2"] = float(np.abs(im[keep & ~cplx]).max()) if np.any(keep & ~cplx) else 0.0
    health["max_abs_imag_omega2_all"] = float(np.abs(im).max()) if im.size else 0.0
    w2 = np.where(np.abs(w2) <= zero_tol, 0.0, w2)[keep]
    if not np.all(keep):
        Qr, Ql = Qr[:, keep], Ql[:, keep]
    if complex_pairs == "drop" and np.any(cplx):
        Ql = np.linalg.solve(Ql.T @ Qr, Ql.T).T        # re-biorthonormalise after dropping
    k = w2.size
    health["cond_eigenvectors_1"] = float(np.linalg.norm(Qr, 1) * np.linalg.norm(Ql, 1)) if k else 0.0
    health["orthogonality_error"] = float(np.abs(Ql.T @ Qr - np.eye(k)).max()) if k else 0.0
    offdiag = _weighted_gram(Ql, omega2, Qr) - np.diag(w2)
    if k:
        health["stiffness_skew_rel"] = float(np.abs(offdiag).max() / scale)
        same = np.abs(w2[:, None] - w2[None, :]) <= 1e-9 * scale   # realified pairs and clusters
        offdiag[same] = 0.0
    health["stiffness_error_rel"] = float(np.abs(offdiag).max() / scale) if k else 0.0
    return w2, Qr, Ql, _result_health(health, S_r, s_r_full, Qr, w2)


#: Health figures that add up over independent symmetry classes (the rest: the maximum
#: over the classes for numbers, per class only for anything else).
_CLASS_SUM_KEYS = ("modes_in", "constraint_rank", "left_constraint_rank", "modes_kept",
                   "n_rigid", "n_complex_dropped", "n_complex_realified", "band_solver_slices",
                   "band_solver_overlap_checked", "band_solver_overlap_mismatch", "band_solver_seconds",
                   "band_solver_rounds",
                   "entries_passed_through", "state_size", "n_real_eigenvalues", "n_jordan",
                   "n_jordan_touched")


def _check_classes(classes, n: int, name: str) -> np.ndarray:
    labels = np.asarray(classes).reshape(-1)
    if labels.size != n or not np.issubdtype(labels.dtype, np.integer):
        raise ValueError(f"{name} must hold one integer symmetry-class label per input mode ({n}); got "
                         f"{labels.size} labels of dtype {labels.dtype}")
    return labels


def _merge_class_health(per_class: dict) -> dict:
    """One health dict from the health of independent classes: counts summed,
    errors and other numbers maximised, a summary per class under ``symmetry_classes``."""
    keys = set.intersection(*(set(h) for h in per_class.values())) if per_class else set()
    out = {}
    for key in sorted(keys):
        vals = [h[key] for h in per_class.values()]
        if key in _CLASS_SUM_KEYS and all(isinstance(v, (int, float)) for v in vals):
            out[key] = sum(vals)
        elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            out[key] = max(vals)
        elif all(v == vals[0] for v in vals):
            out[key] = vals[0]
    out["symmetry_classes"] = {str(k): {"modes_in": int(h.get("modes_in", 0)),
                                        "modes_kept": int(h.get("modes_kept", 0)),
                                        "constraint_rows": h.get("n_constraints"),
                                        "constraint_rank": h.get("constraint_rank")}
                               for k, h in per_class.items()}
    return out


def _constrained_by_class(omega2, S_r, S_l, w2_max, rank_rtol, complex_pairs, method, progress, labels,
                          form=None, rows_of=None):
    """:func:`_constrained_modes` per symmetry class, merged (ascending eigenvalues).

    Exact when the constraint rows couple no two classes (their row space is the sum of
    the classes' row spaces), e.g. mirror-invariant rows on modes of definite parity
    (:mod:`railvib.mirror`). Each class's problem has its modes only, so a bordered
    solve costs ``n_c r`` and the class's band needs fewer slices.

    ``form(idx, Q, side)``, if given, maps a class's right (``side="r"``) or left
    (``"l"``) modal vectors ``Q`` (on the input modes ``idx``) to what is merged
    instead (e.g. the physical shapes on the kept DOFs), as soon as the class is
    solved: the merged bases then never hold the block-sparse n x k modal
    coordinates (2 x 4.3 GB at thesis size, 2026-12-13). Returns ``w2, Qr, Ql,
    health`` with ``Qr``, ``Ql`` merged from ``form``'s outputs.

    ``rows_of(label)``, if given, names the constraint rows that constrain a class as
    all rows do (e.g. one row of each mirror pair, :func:`railvib.mirror.class_rows`):
    the class's row basis is then the decomposition of those rows only.
    """
    say = progress or (lambda s: None)
    n = omega2.size
    parts, per_class = [], {}
    for lab in np.unique(labels):
        idx = np.flatnonzero(labels == lab)
        rows = slice(None) if rows_of is None else rows_of(lab)
        used = S_r.shape[0] if rows_of is None else rows.size
        say(f"symmetry class {lab}: {idx.size} of {n} input modes, {used} of {S_r.shape[0]} constraint rows")
        sub = (lambda S: S[:, idx]) if rows_of is None else (lambda S: S[np.ix_(rows, idx)])
        w2_c, Qr_c, Ql_c, h_c = _constrained_modes(omega2[idx], sub(S_r), None if S_l is None else sub(S_l),
                                                   w2_max, rank_rtol, complex_pairs, method, progress)
        if form is not None:
            t0 = time.perf_counter()
            Qr_c = form(idx, Qr_c, "r")
            Ql_c = None if Ql_c is None else form(idx, Ql_c, "l")
            say(f"  class {lab}: shapes formed on {Qr_c.shape[0]} DOFs, {time.perf_counter() - t0:.1f} s")
        parts.append([idx, w2_c, Qr_c, Ql_c])
        per_class[int(lab)] = h_c
    k = sum(p[1].size for p in parts)
    w2 = np.concatenate([p[1] for p in parts]) if parts else np.zeros(0)
    order = np.argsort(w2, kind="stable")
    position = np.empty(k, dtype=np.intp)
    position[order] = np.arange(k)        # column of each class's mode in the merged order
    # filled in the final order, each class's part freed once placed: at thesis size the
    # merged bases are 2 x 4 GB, and a reordering copy of them ran out of memory
    rows = n if form is None else (parts[0][2].shape[0] if parts else 0)
    Qr = np.zeros((rows, k))
    Ql = None if S_l is None else np.zeros((rows, k))
    col = 0
    for part in parts:
        idx, w2_c = part[0], part[1]
        cols = position[col:col + w2_c.size]
        target = np.ix_(idx, cols) if form is None else (slice(None), cols)
        Qr[target] = part[2]
        if Ql is not None:
            Ql[target] = part[3]
        part[2] = part[3] = None
        col += w2_c.size
    return w2[order], Qr, Ql, _merge_class_health(per_class)


def _stacked_shapes(bases: list, rows: list, mode_off: np.ndarray, idx: np.ndarray, Q: np.ndarray,
                    chunk: int = 2048, fill=None) -> np.ndarray:
    """``Phi_stacked[keep, idx] @ Q`` for block-diagonal stacked sets: set i's shapes
    ``bases[i]`` on its kept rows ``rows[i]``, its modes ``mode_off[i]:mode_off[i+1]``.
    Formed in row blocks; the result is (sum of rows, Q.shape[1]). With ``fill`` (per
    set ``(formed, other, source, factor)``, positions in ``rows[i]``,
    :func:`_mirror_fill` times the class parity) only the rows ``formed`` are formed
    and ``out[other] = factor * out[source]``."""
    out = np.empty((sum(r.size for r in rows), Q.shape[1]))
    at = 0
    for i, (base, r) in enumerate(zip(bases, rows)):
        sel = (idx >= mode_off[i]) & (idx < mode_off[i + 1])
        local, Qi = idx[sel] - mode_off[i], Q[sel]
        pos_all = np.arange(r.size) if fill is None else fill[i][0]
        for c in range(0, pos_all.size, chunk):
            pos = pos_all[c:c + chunk]
            out[at + pos] = base[np.ix_(r[pos], local)] @ Qi if local.size else 0.0
        if fill is not None:
            _, other, source, factor = fill[i]
            for c in range(0, other.size, chunk):
                out[at + other[c:c + chunk]] = factor[c:c + chunk, None] * out[at + source[c:c + chunk]]
        at += r.size
    return out


def _check_parities(labels: np.ndarray) -> np.ndarray:
    """``labels`` if all are mirror parities +1 / -1 (what ``mirror=`` needs), else ValueError."""
    if not set(np.unique(labels).tolist()) <= {-1, 1}:
        raise ValueError(f"mirror: classes must be mirror parities +1 / -1; got labels "
                         f"{np.unique(labels)[:6].tolist()}")
    return labels


def _mirror_fill(rows: np.ndarray, mirror, ndof: int, name: str = "mirror"):
    """``(formed, other, source, sign)`` for the sorted kept DOFs ``rows`` of a set of
    ``ndof`` DOFs under the DOF mirror ``(perm, sign)``: positions in ``rows`` of the
    DOFs ``d <= perm[d]`` (formed) and of the others, their mirror images' positions,
    and ``sign[d]`` of the others (times the class parity it gives their factor)."""
    perm, sign = (np.asarray(a) for a in mirror)
    if perm.shape != (ndof,) or sign.shape != (ndof,) or not np.array_equal(np.sort(perm), np.arange(ndof)):
        raise ValueError(f"{name} must be (perm, sign), a permutation of the {ndof} DOFs and their signs")
    pr = perm[rows]
    src = np.searchsorted(rows, pr)
    if np.any(src >= rows.size) or np.any(rows[np.minimum(src, max(rows.size - 1, 0))] != pr):
        raise ValueError(f"{name}: the kept DOFs are not mapped onto themselves")
    rep = rows <= pr
    other = np.flatnonzero(~rep)
    return np.flatnonzero(rep), other, src[other], sign[rows[other]].astype(float)


def _freq_from_w2(w2: np.ndarray) -> np.ndarray:
    return np.sqrt(np.maximum(w2, 0.0)) / (2.0 * np.pi)


# --------------------------------------------------------------------------- scale
def scale(ms: ModalSet, E_ratio: float = 1.0, rho_ratio: float = 1.0) -> ModalSet:
    """Modes of the same model with Young's modulus times ``a`` and density times ``b``.

    Thesis Sec. 3.11, Eqs. 165-171: ``K -> a K``, ``M -> b M`` gives
    ``omega -> sqrt(a/b) omega`` and ``phi -> phi / sqrt(b)`` (Eq. 169; also the
    left shapes). Exact for a homogeneous block (K linear in E, M in rho, same
    Poisson's ratio). For damped sets scale the undamped modes and damp afterwards
    (docs/modal.md: Eq. 172 holds only if every zeta_r is unchanged).

    Parameters
    ----------
    ms : ModalSet
    E_ratio : float
        ``a = E_new / E_old`` (> 0).
    rho_ratio : float
        ``b = rho_new / rho_old`` (> 0).

    Returns
    -------
    ModalSet
        New set: ``freq_hz * sqrt(a/b)``, ``shapes / sqrt(b)``, ``left_shapes / sqrt(b)``,
        ``mass_kg * b``.
    """
    if isinstance(ms, DampedModalSet):
        raise TypeError("scale() takes an undamped ModalSet: scale the undamped modes, then damp() "
                        "(Eq. 172 is exact only for unchanged damping ratios; docs/modal.md)")
    _require(ms, ModalSet, "ms")
    a = _check_positive(E_ratio, "E_ratio", "(dimensionless)")
    b = _check_positive(rho_ratio, "rho_ratio", "(dimensionless)")
    sb = np.sqrt(b)
    attrs = dict(ms.attrs)
    attrs["provenance"] = {"operation": "scale", "E_ratio": a, "rho_ratio": b,
                           "input": ms.attrs.get("provenance", {})}
    attrs["health"] = dict(ms.attrs.get("health", {}), modes_kept=int(ms.n_modes))
    return ms.replace(freq_hz=ms.freq_hz * np.sqrt(a / b), shapes=ms.shapes / sb,
                      left_shapes=None if ms.left_shapes is None else ms.left_shapes / sb,
                      mass_kg=None if ms.mass_kg is None else ms.mass_kg * b, attrs=attrs)


def _pair_inputs(a, b, Ca, Cb, f_max, rank_rtol, names, cls):
    """Validate the inputs of a two-set coupling; returns f_max, rank_rtol, Ca, Cb."""
    _require(a, cls, "a")
    _require(b, cls, "b")
    f_max = _check_positive(f_max, "f_max", "Hz")
    rank_rtol = _check_positive(rank_rtol, "rank_rtol", "(relative)")
    Ca = _as_constraint(Ca, "Ca", a.ndof)
    Cb = _as_constraint(Cb, "Cb", b.ndof)
    if Ca.shape[0] != Cb.shape[0]:
        raise ValueError(f"Ca and Cb must have the same number of rows (constraints); "
                         f"got Ca.shape = {Ca.shape}, Cb.shape = {Cb.shape}")
    if (len(names) != 2 or not all(isinstance(x, str) and x and "/" not in x for x in names)
            or names[0] == names[1]):
        raise ValueError(f"names must be two distinct non-empty strings without '/'; got {names!r}")
    return f_max, rank_rtol, Ca, Cb


# --------------------------------------------------------------------------- couple / fix
def couple(a: ModalSet, b: ModalSet, Ca, Cb, f_max: float, *, names: tuple[str, str] = ("a", "b"),
           rank_rtol: float = RANK_RTOL, complex_pairs: str = "realify", method: str = "auto",
           progress=None) -> ModalSet:
    """Rigidly couple two modal sets: ``Ca u_a = Cb u_b`` (thesis Sec. 3.7).

    The constraint in stacked modal coordinates is ``S [q_a; q_b] = 0`` with
    ``S = [Ca Phi_a, -Cb Phi_b]``; the coupled modes are found in ``null(S)`` (see
    the module docstring; Petrov-Galerkin with ``[Ca Psi_a, -Cb Psi_b]`` if either
    set is non-symmetric).

    Parameters
    ----------
    a, b : ModalSet
        Subsystem modes (all retained modes are used; pre-select with ``.below()``).
    Ca : (n_c, a.ndof) sparse or dense
        Selects or interpolates (Sec. 3.10) a's displacements at the n_c interface
        points/directions; dimensionless weights.
    Cb : (n_c, b.ndof) sparse or dense
        The same for b, row for row.
    f_max : float
        Keep coupled modes with frequency <= f_max (Hz). A
        :class:`TruncationWarning` is emitted if an input's highest mode is below
        ``BAND_MARGIN * f_max``.
    names : (str, str)
        Group prefixes. The result has groups ``"<names[0]>:<g>"`` for each group g
        of a, ``"<names[1]>:<g>"`` for each group of b (offset by a.ndof), and the
        merged union under the bare name ``"<g>"`` (so ``"face_x0"`` of two stacked
        layers becomes both layers' faces). ``":"`` rather than ``"/"`` because HDF5
        would turn ``"/"`` into nested groups.
    rank_rtol : float
        Relative singular-value tolerance for the constraint rank.
    complex_pairs, method, progress
        See :func:`_constrained_modes` ("realify" complex pairs of the reduced
        non-symmetric problem or "drop" them; "dense" or "band" solver; a callable
        receiving progress lines).

    Returns
    -------
    ModalSet
        Mass-normalised modes on the DOFs of a followed by those of b (coords,
        component and mass_kg concatenated; an interface DOF appears once per side,
        each copy carrying its own side's lumped mass; both copies move alike).
        ``left_shapes`` is None only if both inputs are symmetric.
    """
    f_max, rank_rtol, Ca, Cb = _pair_inputs(a, b, Ca, Cb, f_max, rank_rtol, names, ModalSet)
    top_a = _warn_band(a, f_max, "couple: a")
    top_b = _warn_band(b, f_max, "couple: b")

    na = a.n_modes
    omega2 = np.concatenate([a.omega_rad_s ** 2, b.omega_rad_s ** 2])
    S_r = np.hstack([_matmul(Ca, a.shapes), -_matmul(Cb, b.shapes)])
    symmetric = a.is_symmetric and b.is_symmetric
    S_l = None if symmetric else np.hstack([_matmul(Ca, a.left), -_matmul(Cb, b.left)])
    w2max = (2.0 * np.pi * f_max) ** 2
    w2, Qr, Ql, health = _constrained_modes(omega2, S_r, S_l, w2max, rank_rtol, complex_pairs, method, progress)

    shapes = np.vstack([a.shapes @ Qr[:na], b.shapes @ Qr[na:]])
    left = None if symmetric else np.vstack([a.left @ Ql[:na], b.left @ Ql[na:]])
    groups = {f"{names[0]}:{k}": v for k, v in a.groups.items()}
    groups.update({f"{names[1]}:{k}": v + a.ndof for k, v in b.groups.items()})
    for k in sorted(set(a.groups) | set(b.groups)):
        if k in groups:  # a bare name would shadow a prefixed one: keep the prefixed
            continue
        parts = []
        if k in a.groups:
            parts.append(a.groups[k])
        if k in b.groups:
            parts.append(b.groups[k] + a.ndof)
        groups[k] = np.concatenate(parts)
    mass = (np.concatenate([a.mass_kg, b.mass_kg])
            if a.mass_kg is not None and b.mass_kg is not None else None)
    health.update(modes_in=[int(na), int(b.n_modes)], max_input_freq_hz=[top_a, top_b],
                  symmetric=bool(symmetric))
    attrs = {"provenance": {"operation": "couple", "f_max_hz": f_max, "names": list(names),
                            "n_constraints": int(Ca.shape[0]), "rank_rtol": rank_rtol,
                            "constraint_fingerprint": _fingerprint(Ca, Cb),
                            "inputs": [a.attrs.get("provenance", {}), b.attrs.get("provenance", {})]},
             "health": health}
    return ModalSet(freq_hz=_freq_from_w2(w2), shapes=shapes, left_shapes=left,
                    coords=np.vstack([a.coords, b.coords]),
                    component=np.concatenate([a.component, b.component]),
                    groups=groups, mass_kg=mass, attrs=attrs)


def fix(ms: ModalSet, C, f_max: float, *, rank_rtol: float = RANK_RTOL, complex_pairs: str = "realify",
        method: str = "auto", progress=None) -> ModalSet:
    """Impose ``C u = 0`` (fixed faces, symmetry planes; thesis Sec. 3.8).

    Parameters
    ----------
    ms : ModalSet
    C : (n_c, ms.ndof) sparse or dense
        Constraint rows; a selection matrix (see :func:`selection_matrix`) fixes
        DOFs, an interpolation matrix fixes interpolated points (Sec. 3.10).
    f_max : float
        Keep modes with frequency <= f_max (Hz); TruncationWarning as in :func:`couple`.
    rank_rtol : float
        Relative singular-value tolerance for the constraint rank.
    complex_pairs, method, progress
        As in :func:`couple`.

    Returns
    -------
    ModalSet
        On the same DOFs (coords, component, groups, mass_kg unchanged).
    """
    _require(ms, ModalSet, "ms")
    f_max = _check_positive(f_max, "f_max", "Hz")
    rank_rtol = _check_positive(rank_rtol, "rank_rtol", "(relative)")
    C = _as_constraint(C, "C", ms.ndof)
    top = _warn_band(ms, f_max, "fix")
    omega2 = ms.omega_rad_s ** 2
    S_r = _matmul(C, ms.shapes)
    S_l = None if ms.is_symmetric else _matmul(C, ms.left_shapes)
    w2, Qr, Ql, health = _constrained_modes(omega2, S_r, S_l, (2.0 * np.pi * f_max) ** 2, rank_rtol,
                                            complex_pairs, method, progress)
    health.update(max_input_freq_hz=top, symmetric=bool(ms.is_symmetric))
    attrs = dict(ms.attrs)
    attrs["provenance"] = {"operation": "fix", "f_max_hz": f_max, "n_constraints": int(C.shape[0]),
                           "rank_rtol": rank_rtol, "constraint_fingerprint": _fingerprint(C),
                           "input": ms.attrs.get("provenance", {})}
    attrs["health"] = health
    return ms.replace(freq_hz=_freq_from_w2(w2), shapes=ms.shapes @ Qr,
                      left_shapes=None if Ql is None else ms.left_shapes @ Ql, attrs=attrs)


def join(sets: list[ModalSet], C, f_max: float, *, names: list[str] | None = None,
         rank_rtol: float = RANK_RTOL, complex_pairs: str = "realify", method: str = "auto",
         classes=None, dofs=None, progress=None, mirror=None) -> ModalSet:
    """Constrain several modal sets at once: ``C [u_1; u_2; ...] = 0``.

    One reduction for what :func:`couple` and :func:`fix` do in steps: with every
    subsystem mode kept, coupling the sets pairwise and then fixing gives the same
    modes as one call with the interface and fixing rows stacked in ``C`` (the
    constrained space is the same). Doing it at once avoids the intermediate
    eigen-solutions, which must keep every mode so as not to truncate
    (thesis Secs. 3.7-3.8; docs/modal.md: null space of the constraint matrix).

    Parameters
    ----------
    sets : list of ModalSet
        Subsystems; the result's DOFs are theirs, in order.
    C : (n_c, sum of ndof) sparse or dense
        Constraint rows on the concatenated DOFs (coupling rows ``[.., Ca, .., -Cb, ..]``,
        fixing rows selecting DOFs); dimensionless weights.
    f_max : float
        Keep modes with frequency <= f_max (Hz).
    names : list of str, optional
        Group prefixes (default ``"s0", "s1", ...``); groups as in :func:`couple`:
        ``"<name>:<g>"`` per set plus the merged bare ``"<g>"``.
    rank_rtol, complex_pairs, method, progress
        As in :func:`couple`.
    classes : array of int, shape (sum of n_modes,), optional
        A symmetry-class label per input mode (the sets' modes in order), e.g. the
        mirror parity of :func:`railvib.mirror.mode_parity`. The caller asserts that
        ``C`` couples no two classes (for a mirror: the mirror maps the rows of ``C``
        onto themselves, :func:`railvib.mirror.rows_invariant`); each class is then
        reduced alone, which is exact and cheaper. The health records each class.
    dofs : array of int, optional
        The concatenated DOFs to keep in the result (sorted, unique); default all.
        The shapes are formed on these rows only, which saves memory when later
        stages read a few faces of a large model.
    mirror : list of (perm, sign), optional
        With ``classes`` of mirror parity (+1 / -1): each set's DOF mirror
        (:func:`railvib.mirror.dof_mirror`, in the set's own DOF numbers), under which a
        class-``p`` shape obeys ``u[perm[d]] = p sign[d] u[d]``. The shapes are then
        formed on one kept DOF of each mirror pair and mirrored to the other (each
        set's kept DOFs must map onto themselves; checked), and each class is
        constrained by one row of each mirror pair of rows of ``C``
        (:func:`railvib.mirror.class_rows`; the rows must map onto themselves,
        checked): a row and its mirror image impose the same condition on a mode of
        definite parity. The result is the same to round-off.

    Returns
    -------
    ModalSet
        Mass-normalised modes on the concatenated DOFs.
    """
    if not sets:
        raise ValueError("join needs at least one modal set; got an empty list")
    for i, ms in enumerate(sets):
        _require(ms, ModalSet, f"sets[{i}]")
    names = list(names) if names is not None else [f"s{i}" for i in range(len(sets))]
    if (len(names) != len(sets) or len(set(names)) != len(names)
            or not all(isinstance(x, str) and x and "/" not in x and ":" not in x for x in names)):
        raise ValueError(f"names must be {len(sets)} distinct non-empty strings without '/' or ':'; got {names!r}")
    f_max = _check_positive(f_max, "f_max", "Hz")
    rank_rtol = _check_positive(rank_rtol, "rank_rtol", "(relative)")
    ndofs = [ms.ndof for ms in sets]
    offsets = np.concatenate([[0], np.cumsum(ndofs)]).astype(int)
    C = _as_constraint(C, "C", int(offsets[-1]))
    tops = [_warn_band(ms, f_max, f"join: {nm}") for ms, nm in zip(sets, names)]
    symmetric = all(ms.is_symmetric for ms in sets)
    C = sp.csc_matrix(C) if sp.issparse(C) else np.asarray(C)
    blocks = [C[:, offsets[i]:offsets[i + 1]] for i in range(len(sets))]
    S_r = np.hstack([_matmul(b, ms.shapes) for b, ms in zip(blocks, sets)])
    S_l = None if symmetric else np.hstack([_matmul(b, ms.left) for b, ms in zip(blocks, sets)])
    omega2 = np.concatenate([ms.omega_rad_s ** 2 for ms in sets])
    mode_off = np.concatenate([[0], np.cumsum([ms.n_modes for ms in sets])]).astype(int)
    n_total = int(offsets[-1])
    keep = np.arange(n_total) if dofs is None else dof_subset(dofs, n_total)
    rows = [keep[(keep >= offsets[i]) & (keep < offsets[i + 1])] - offsets[i] for i in range(len(sets))]

    fills = rows_of = None
    if mirror is not None:
        if classes is None or len(mirror) != len(sets):
            raise ValueError(f"mirror needs classes and one (perm, sign) per set ({len(sets)}); got "
                             f"{'no classes' if classes is None else f'{len(mirror)} maps'}")
        lab = _check_parities(_check_classes(classes, omega2.size, "classes"))
        fills = [_mirror_fill(r, mp, ms.ndof, f"mirror[{i}]") for i, (r, mp, ms) in enumerate(zip(rows, mirror, sets))]
        row_map = row_mirror(C, np.concatenate([np.asarray(mp[0]) + off for mp, off in zip(mirror, offsets)]),
                             np.concatenate([np.asarray(mp[1], dtype=float) for mp in mirror]))
        if row_map is None:
            raise ValueError("mirror: the rows of C are not mapped onto themselves (each up to sign), so the "
                             "classes are not constrained apart")
        rows_of = lambda parity: class_rows(row_map, int(parity))   # noqa: E731

    def form(idx, Q, side):
        """Physical shapes on the kept DOFs of the stacked modes ``idx`` times ``Q``."""
        fill = None
        if fills is not None and idx.size:
            parity = int(lab[idx[0]])
            fill = [(f[0], f[1], f[2], parity * f[3]) for f in fills]
        return _stacked_shapes([ms.shapes if side == "r" else ms.left for ms in sets], rows, mode_off, idx, Q,
                               fill=fill)

    if classes is None:
        w2, Qr, Ql, health = _constrained_modes(omega2, S_r, S_l, (2.0 * np.pi * f_max) ** 2, rank_rtol,
                                                complex_pairs, method, progress)
        every = np.arange(omega2.size)
        shapes = form(every, Qr, "r")
        left = None if symmetric else form(every, Ql, "l")
    else:
        labels = _check_classes(classes, omega2.size, "classes")
        w2, shapes, left, health = _constrained_by_class(omega2, S_r, S_l, (2.0 * np.pi * f_max) ** 2, rank_rtol,
                                                         complex_pairs, method, progress, labels, form=form,
                                                         rows_of=rows_of)
    groups = {}
    for nm, ms, off in zip(names, sets, offsets):
        groups.update({f"{nm}:{k}": v + off for k, v in ms.groups.items()})
    for k in sorted({g for ms in sets for g in ms.groups}):
        if k in groups:
            continue
        groups[k] = np.concatenate([ms.groups[k] + off for ms, off in zip(sets, offsets) if k in ms.groups])
    mass = (np.concatenate([ms.mass_kg for ms in sets]) if all(ms.mass_kg is not None for ms in sets) else None)
    if dofs is not None:
        groups = subset_groups(groups, keep, n_total)
        mass = None if mass is None else mass[keep]
        health["dofs_kept"] = int(keep.size)
    if fills is not None:
        health["mirror_rows_formed"] = int(sum(f[0].size for f in fills))
        health["n_constraints"] = int(C.shape[0])       # the classes' figures: the rows each used
    health.update(modes_in=[int(ms.n_modes) for ms in sets], max_input_freq_hz=tops, symmetric=bool(symmetric))
    attrs = {"provenance": {"operation": "join", "f_max_hz": f_max, "names": names,
                            "n_constraints": int(C.shape[0]), "rank_rtol": rank_rtol,
                            "complex_pairs": complex_pairs, "constraint_fingerprint": _fingerprint(C),
                            "inputs": [ms.attrs.get("provenance", {}) for ms in sets]},
             "health": health}
    return ModalSet(freq_hz=_freq_from_w2(w2), shapes=shapes, left_shapes=left,
                    coords=np.vstack([ms.coords for ms in sets])[keep],
                    component=np.concatenate([ms.component for ms in sets])[keep],
                    groups=groups, mass_kg=mass, attrs=attrs)


# --------------------------------------------------------------------------- damped sets
@dataclass(frozen=True, eq=False)
class DampedModalSet:
    """Damped (complex) modes of a viscously damped structure on its kept DOFs.

    The state-space eigenproblem (thesis Sec. 3.4) ``A psi' + B psi = 0`` with
    ``A = [[0, M], [M, C]]``, ``B = [[-M, 0], [0, K]]`` has eigenvectors
    ``psi = [lambda u; u]`` normalised with the TRANSPOSE, ``psi^T A psi = 1``
    (Eq. 53; for Rayleigh damping ``u_r = phi_r / sqrt(2 i omega_d,r)``, Eq. 100).
    Conjugate pairs are stored once. The impulse response (displacement at i per
    unit impulse at j, m/(N s)) is::

        h_ij(t) = 2 Re sum_r u_ri w_rj exp(lambda_r t)
                  + sum_s phi^J_si psi^J_sj t exp(sigma_s t),        t >= 0,

    with ``w = left_shapes`` (``= shapes`` when symmetric) and the Jordan part below.

    Parameters
    ----------
    eigenvalues : ndarray, shape (n,), complex, 1/s
        ``lambda_r = -zeta_r omega_r + i omega_d,r`` with ``Im >= 0``. Entries with
        ``Im == 0`` are REAL eigenvalues (overdamped modes give two, at
        ``-c/2 +- sqrt(c^2/4 - omega^2)``); each real eigenvalue is a single state
        (it has no conjugate), so it is stored once with its state vector scaled by
        ``1/sqrt(2)``: ``u = u_state / sqrt(2)``. Then the same ``2 Re sum`` holds
        for every entry.
    shapes : ndarray, shape (ndof, n), complex, m sqrt(s/kg)
        Displacement parts ``u*`` of the normalised right state eigenvectors.
    coords, component, groups, mass_kg, attrs
        As in :class:`~railvib.modalset.ModalSet`.
    left_shapes : ndarray, shape (ndof, n), complex, optional
        Displacement parts ``w*`` of the left eigenvectors (non-symmetric
        operator); ``None`` means ``w* = u*``.
    jordan_shapes : ndarray, shape (ndof, n_j), real, m/sqrt(kg), optional
        Modes whose state-space eigenvalue is a double, defective root ``sigma``
        (a 2x2 Jordan block, no eigenvector basis): undamped rigid-body modes
        (omega = 0, no mass-proportional damping: ``sigma = 0``, contribution
        ``phi psi^T t``, the rigid term of Eq. 33) and, exceptionally, critically
        damped modes (``sigma = -omega``, contribution ``phi psi^T t exp(sigma t)``).
    jordan_left_shapes : ndarray, shape (ndof, n_j), optional
        Their left shapes; ``None`` means equal to ``jordan_shapes``.
    jordan_sigma : ndarray, shape (n_j,), 1/s
        The double roots (<= 0).
    """

    eigenvalues: np.ndarray
    shapes: np.ndarray
    coords: np.ndarray
    component: np.ndarray
    left_shapes: np.ndarray | None = None
    jordan_shapes: np.ndarray | None = None
    jordan_left_shapes: np.ndarray | None = None
    jordan_sigma: np.ndarray | None = None
    groups: dict = field(default_factory=dict)
    mass_kg: np.ndarray | None = None
    attrs: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        lam = np.asarray(self.eigenvalues, dtype=complex).reshape(-1)
        shapes = np.asarray(self.shapes, dtype=complex)
        if shapes.ndim != 2:
            raise ValueError(f"shapes must be 2-D (ndof, n); got shape {shapes.shape}")
        ndof, n = shapes.shape
        if lam.size != n:
            raise ValueError(f"shapes has {n} columns but eigenvalues has {lam.size} entries")
        if np.any(lam.imag < 0) or not np.all(np.isfinite(lam)):
            raise ValueError("eigenvalues must be finite with Im >= 0 (conjugates are implied)")
        left = self.left_shapes
        if left is not None:
            left = np.asarray(left, dtype=complex)
            if left.shape != shapes.shape:
                raise ValueError(f"left_shapes shape {left.shape} differs from shapes {shapes.shape}")
        js = np.zeros((ndof, 0)) if self.jordan_shapes is None else np.asarray(self.jordan_shapes, float)
        if js.ndim != 2 or js.shape[0] != ndof:
            raise ValueError(f"jordan_shapes must have shape ({ndof}, n_j); got {js.shape}")
        sig = (np.zeros(js.shape[1]) if self.jordan_sigma is None
               else np.asarray(self.jordan_sigma, float).reshape(-1))
        if sig.size != js.shape[1] or np.any(sig > 0) or not np.all(np.isfinite(sig)):
            raise ValueError(f"jordan_sigma must hold {js.shape[1]} finite values <= 0")
        jl = self.jordan_left_shapes
        if jl is not None:
            jl = np.asarray(jl, float)
            if jl.shape != js.shape:
                raise ValueError(f"jordan_left_shapes shape {jl.shape} differs from {js.shape}")
        if js.shape[1] and (left is None) != (jl is None):
            raise ValueError("jordan_left_shapes must be given exactly when left_shapes is "
                             "(non-symmetric set with Jordan modes)")
        coords, comp, groups, mass = check_dof_fields(ndof, self.coords, self.component, self.groups,
                                                      self.mass_kg)
        for name, value in (("eigenvalues", lam), ("shapes", shapes), ("left_shapes", left),
                            ("jordan_shapes", js), ("jordan_left_shapes", jl), ("jordan_sigma", sig),
                            ("coords", coords), ("component", comp), ("groups", groups),
                            ("mass_kg", mass), ("attrs", dict(self.attrs))):
            object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ views
    @property
    def n_modes(self) -> int:
        """Number of stored eigenvalue entries (conjugates not counted)."""
        return self.eigenvalues.size

    @property
    def n_jordan(self) -> int:
        return self.jordan_sigma.size

    @property
    def ndof(self) -> int:
        return self.shapes.shape[0]

    @property
    def is_symmetric(self) -> bool:
        return self.left_shapes is None

    @property
    def left(self) -> np.ndarray:
        return self.shapes if self.left_shapes is None else self.left_shapes

    @property
    def jordan_left(self) -> np.ndarray:
        return self.jordan_shapes if self.jordan_left_shapes is None else self.jordan_left_shapes

    @property
    def is_real(self) -> np.ndarray:
        """Boolean mask (n,): entries that are real (overdamped) eigenvalues."""
        return self.eigenvalues.imag == 0.0

    @property
    def natural_freq_hz(self) -> np.ndarray:
        """``|lambda| / 2 pi`` (Hz); the undamped frequency for an oscillatory entry."""
        return np.abs(self.eigenvalues) / (2.0 * np.pi)

    @property
    def damped_freq_hz(self) -> np.ndarray:
        """``Im(lambda) / 2 pi`` (Hz)."""
        return self.eigenvalues.imag / (2.0 * np.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        """``-Re(lambda) / |lambda|`` for oscillatory entries; NaN for real entries."""
        lam = self.eigenvalues
        with np.errstate(invalid="ignore", divide="ignore"):
            z = -lam.real / np.abs(lam)
        return np.where(self.is_real, np.nan, z)

    def group(self, name: str) -> np.ndarray:
        try:
            return self.groups[name]
        except KeyError:
            raise KeyError(f"no DOF group {name!r}; this DampedModalSet has {sorted(self.groups)}") from None

    def replace(self, **changes) -> "DampedModalSet":
        return dataclasses.replace(self, **changes)

    # ------------------------------------------------------------------ HDF5
    UNITS = {"eigenvalues": "1/s", "shapes": "m*sqrt(s/kg)", "left_shapes": "m*sqrt(s/kg)",
             "jordan_shapes": "m/sqrt(kg)", "jordan_left_shapes": "m/sqrt(kg)", "jordan_sigma": "1/s",
             "coords": "m", "component": "0=x,1=y,2=z", "mass_kg": "kg"}

    def save(self, path: str | PathLike) -> None:
        """Write to HDF5 atomically (kind ``"DampedModalSet"``)."""
        with h5io.atomic_h5(path) as h5:
            h5io.write_header(h5, "DampedModalSet", provenance=self.attrs.get("provenance"),
                              health=self.attrs.get("health"), units=self.UNITS)
            h5.attrs["attrs"] = h5io.to_json({k: v for k, v in self.attrs.items()
                                              if k not in ("provenance", "health")})
            write_common(h5, self)
            h5.create_dataset("eigenvalues", data=self.eigenvalues)
            h5.create_dataset("shapes", data=self.shapes)
            if self.left_shapes is not None:
                h5.create_dataset("left_shapes", data=self.left_shapes)
            h5.create_dataset("jordan_shapes", data=self.jordan_shapes)
            h5.create_dataset("jordan_sigma", data=self.jordan_sigma)
            if self.jordan_left_shapes is not None:
                h5.create_dataset("jordan_left_shapes", data=self.jordan_left_shapes)

    @classmethod
    def load(cls, path: str | PathLike) -> "DampedModalSet":
        """Read a DampedModalSet written by :meth:`save`.

        Raises
        ------
        railvib.h5io.StageFileError
            For a missing, truncated, foreign or other-kind file.
        """
        with h5io.open_stage(path, "DampedModalSet") as h5:
            h5io.require(h5, ("eigenvalues", "shapes", "coords", "component", "jordan_shapes",
                              "jordan_sigma"))
            common = read_common(h5)
            opt = {k: (h5[k][...] if k in h5 else None) for k in ("left_shapes", "jordan_left_shapes")}
            return cls(eigenvalues=h5["eigenvalues"][...], shapes=h5["shapes"][...],
                       jordan_shapes=h5["jordan_shapes"][...], jordan_sigma=h5["jordan_sigma"][...],
                       **opt, **common)


# --------------------------------------------------------------------------- damp
def _scaled_columns(X: np.ndarray, src: np.ndarray, scale: np.ndarray, chunk: int = 2048) -> np.ndarray:
    """``X[:, src] * scale`` (complex) in row blocks: one output allocation, no
    temporary of the size of X."""
    out = np.empty((X.shape[0], src.size), complex)
    for r in range(0, X.shape[0], chunk):
        out[r:r + chunk] = X[r:r + chunk, src] * scale
    return out


def damp(ms: ModalSet, beta: float, alpha: float = 0.0) -> DampedModalSet:
    """Rayleigh damping ``C = alpha M + beta K`` on undamped modes (thesis Sec. 3.5).

    Each mode has ``c_r = alpha + beta omega_r^2`` (= 2 zeta_r omega_r) and roots
    of ``lambda^2 + c_r lambda + omega_r^2 = 0``:

    * underdamped (zeta < 1): ``lambda = -c/2 + i omega_d``,
      ``u* = phi / sqrt(2 i omega_d)`` (Eq. 100), ``w* = psi / sqrt(2 i omega_d)``;
    * overdamped (zeta > 1, including rigid modes when alpha > 0): two real
      eigenvalues ``lambda = -c/2 +- delta``, ``delta = sqrt(c^2/4 - omega^2)``,
      each stored once with ``u* = phi / sqrt(2 (2 lambda + c))`` (complex sqrt;
      the extra 1/sqrt(2) of a real entry, see :class:`DampedModalSet`); their sum is
      ``phi psi^T (e^{lambda_1 t} - e^{lambda_2 t}) / (2 delta)``;
    * critically damped to within ``delta <= CRITICAL_RTOL * c`` and undamped rigid
      modes (omega = 0 = c): a Jordan pair, ``h = phi psi^T t exp(-c t / 2)``
      (``phi psi^T t`` for rigid modes, Eq. 33).

    Parameters
    ----------
    ms : ModalSet
        Undamped modes (rigid modes must have ``freq_hz == 0`` exactly to be
        treated as rigid; a tiny positive frequency is used as given).
    beta : float
        Stiffness-proportional coefficient, s (thesis' "damping ratio 0.0004 s").
    alpha : float
        Mass-proportional coefficient, 1/s.

    Returns
    -------
    DampedModalSet
    """
    _require(ms, ModalSet, "ms")
    beta = _check_nonnegative(beta, "beta", "s")
    alpha = _check_nonnegative(alpha, "alpha", "1/s")
    w = ms.omega_rad_s
    k = w ** 2
    c = alpha + beta * k
    disc = c * c - 4.0 * k          # (lambda_1 - lambda_2)^2
    half_split = 0.5 * np.sqrt(np.abs(disc))
    jordan = half_split <= CRITICAL_RTOL * c
    jordan |= (c == 0.0) & (k == 0.0)
    under = (disc < 0) & ~jordan
    over = (disc > 0) & ~jordan
    phi, psi = ms.shapes, ms.left
    # the entries in mode order: one per underdamped mode, two per overdamped one
    src, lam, scale = [], [], []
    for r in range(ms.n_modes):
        if under[r]:
            wd = half_split[r]
            src.append(r)
            lam.append(complex(-0.5 * c[r], wd))
            scale.append(1.0 / np.sqrt(2j * wd))
        elif over[r]:
            for sign in (+1.0, -1.0):
                lr = -0.5 * c[r] + sign * half_split[r]
                src.append(r)
                lam.append(complex(lr, 0.0))
                scale.append(1.0 / np.sqrt(complex(2.0 * (2.0 * lr + c[r]))))
    src = np.asarray(src, dtype=np.int64)
    lam_arr, scale = np.asarray(lam, dtype=complex), np.asarray(scale, dtype=complex)
    n = src.size
    # (2 lambda + c) s^2 = 1 for an oscillatory entry, 2 (2 lambda + c) s^2 = 1 for a real one
    fac = np.where(lam_arr.imag == 0, 2.0, 1.0)
    norm_err = float(np.abs((2 * lam_arr + c[src]) * fac * scale * scale - 1.0).max()) if n else 0.0
    U = _scaled_columns(phi, src, scale)
    W = None if ms.is_symmetric else _scaled_columns(psi, src, scale)
    jl = None if ms.is_symmetric else psi[:, jordan].real.copy()
    zeta = np.divide(c, 2 * w, out=np.full_like(c, np.inf), where=w > 0)
    health = {"modes_in": int(ms.n_modes), "modes_kept": int(ms.n_modes), "n_entries": int(n),
              "n_oscillatory": int(under.sum()), "n_overdamped_modes": int(over.sum()),
              "n_real_eigenvalues": int(2 * over.sum()), "n_jordan": int(jordan.sum()),
              "n_rigid": int(np.count_nonzero(jordan & (k == 0))),
              "zeta_min": float(zeta.min()) if zeta.size else None,
              "zeta_max_finite": float(zeta[np.isfinite(zeta)].max()) if np.isfinite(zeta).any() else None,
              "normalisation_error": float(norm_err), "orthogonality_error": 0.0}
    attrs = {k_: v for k_, v in ms.attrs.items() if k_ not in ("provenance", "health")}
    attrs["provenance"] = {"operation": "damp", "beta_s": beta, "alpha_1_s": alpha,
                           "input": ms.attrs.get("provenance", {})}
    attrs["health"] = health
    return DampedModalSet(eigenvalues=lam_arr, shapes=U, left_shapes=W,
                          jordan_shapes=phi[:, jordan].real.copy(), jordan_left_shapes=jl,
                          jordan_sigma=-0.5 * c[jordan], coords=ms.coords, component=ms.component,
                          groups=ms.groups, mass_kg=ms.mass_kg, attrs=attrs)


# --------------------------------------------------------------------------- add_dampers
def _real_phase(v: np.ndarray) -> complex:
    """Unit complex p such that v * p is real (for v real up to one complex factor)."""
    if v.size == 0:
        return 1.0 + 0j
    z = v.reshape(-1)[np.argmax(np.abs(v))]
    return np.conj(z) / abs(z) if z != 0 else 1.0 + 0j


class _StateLayout:
    """Column layout of the real first-order modal form of some entries and Jordan modes.

    A conjugate pair (lambda = a + i b, u, w), i.e. states eta, conj(eta), is written
    with eta = (xi_1 + i xi_2)/sqrt(2): displacement basis ``sqrt(2) [Re u, -Im u]``,
    ``E = diag(1, -1)``, ``F = [[a, -b], [-b, -a]]`` (a similarity of the complex form
    ``(I) eta' = Lambda eta``). A real entry is the single state ``sqrt(2) u`` made real
    by a unit phase (``E = F / lambda = +-1``). A Jordan mode (phi, psi, sigma) uses
    the states (q', q): displacement ``[0, phi]``, ``E = [[0, 1], [1, c]]``,
    ``F = [[1, 0], [0, -k]]`` with ``c = -2 sigma``, ``k = sigma^2``.

    Holds only the layout (columns, phases) and the sparse ``E``, ``F`` (m x m), so that
    the real bases ``U_r`` may be formed on any rows (:meth:`real`) without forming
    them on all DOFs.
    """

    def __init__(self, dms: DampedModalSet, entries: np.ndarray, jordan_sigma: np.ndarray):
        sym = dms.is_symmetric
        lam = dms.eigenvalues[entries]
        cplx = lam.imag > 0
        width = np.where(cplx, 2, 1)
        self.start = np.concatenate([[0], np.cumsum(width)[:-1]]).astype(np.int64) if lam.size else np.zeros(0, int)
        n_e = int(width.sum())
        self.jstart = n_e + 2 * np.arange(jordan_sigma.size, dtype=np.int64)
        self.m = n_e + 2 * int(jordan_sigma.size)
        self.cplx = cplx
        real_idx = np.flatnonzero(~cplx)
        self.phase_u = np.ones(lam.size, complex)
        self.phase_w = np.ones(lam.size, complex)
        e_real = np.ones(real_idx.size)
        for k, r in enumerate(real_idx):
            U_r = dms.shapes[:, entries[r]]
            W_r = U_r if sym else dms.left[:, entries[r]]
            pu = _real_phase(U_r)
            pw = pu if sym else _real_phase(W_r)
            for vec, ph in ((U_r, pu), (W_r, pw)):
                if np.abs((vec * ph).imag).max(initial=0.0) > 1e-8 * np.abs(vec).max(initial=0.0):
                    raise ValueError(f"entry {int(entries[r])} has a real eigenvalue but its shape is not "
                                     f"real up to one complex factor; not a valid DampedModalSet")
            self.phase_u[r], self.phase_w[r] = pu, pw
            e_real[k] = 1.0 if (pu * pw).real >= 0 else -1.0
        rows, cols, e_val, f_val = [], [], [], []
        j0 = self.start[cplx]
        a, b = lam[cplx].real, lam[cplx].imag
        # complex pairs: E = diag(1, -1), F = [[a, -b], [-b, -a]]
        rows += [j0, j0 + 1, j0, j0 + 1]
        cols += [j0, j0 + 1, j0 + 1, j0]
        e_val += [np.ones(j0.size), -np.ones(j0.size), np.zeros(j0.size), np.zeros(j0.size)]
        f_val += [a, -a, -b, -b]
        jr = self.start[real_idx]
        rows.append(jr)
        cols.append(jr)
        e_val.append(e_real)
        f_val.append(e_real * lam[real_idx].real)
        js, sg = self.jstart, np.asarray(jordan_sigma, float)
        rows += [js, js + 1, js + 1, js]
        cols += [js, js + 1, js, js + 1]
        e_val += [np.zeros(js.size), -2.0 * sg, np.ones(js.size), np.ones(js.size)]
        f_val += [np.ones(js.size), -sg * sg, np.zeros(js.size), np.zeros(js.size)]
        r_all, c_all = np.concatenate(rows).astype(np.int64), np.concatenate(cols).astype(np.int64)
        self.E = sp.csr_matrix((np.concatenate(e_val), (r_all, c_all)), shape=(self.m, self.m))
        self.F = sp.csr_matrix((np.concatenate(f_val), (r_all, c_all)), shape=(self.m, self.m))
        self.E.eliminate_zeros()
        self.F.eliminate_zeros()

    def real(self, Z: np.ndarray, ZJ: np.ndarray | None = None, side: str = "u") -> np.ndarray:
        """The real basis on some rows: ``Z`` (rows, n_entries) complex entry shapes,
        ``ZJ`` (rows, n_jordan) real Jordan shapes; ``side`` "u" (right) or "w" (left)."""
        out = np.zeros((Z.shape[0], self.m))
        r2 = np.sqrt(2.0)
        jc = self.start[self.cplx]
        zc = Z[:, self.cplx]
        out[:, jc] = r2 * zc.real
        out[:, jc + 1] = -r2 * zc.imag
        if np.any(~self.cplx):
            ph = (self.phase_u if side == "u" else self.phase_w)[~self.cplx]
            out[:, self.start[~self.cplx]] = (r2 * Z[:, ~self.cplx] * ph).real
        if self.jstart.size:
            out[:, self.jstart + 1] = ZJ
        return out


def _real_state_basis(dms: DampedModalSet, entries: np.ndarray, jordan_U, jordan_W, jordan_sigma):
    """Real first-order modal form of the given entries and Jordan modes (:class:`_StateLayout`).

    Returns ``Ur (ndof, m)``, ``Wr (ndof, m)`` (None if symmetric), ``E (m, m)``,
    ``F (m, m)`` (dense) with the modal equations ``E s' = F s + Wr^T f``, ``u = Ur s``.
    """
    lay = _StateLayout(dms, entries, np.asarray(jordan_sigma, float))
    Ur = lay.real(dms.shapes[:, entries], jordan_U, "u")
    Wr = None if dms.is_symmetric else lay.real(dms.left[:, entries], jordan_W, "w")
    return Ur, Wr, lay.E.toarray(), lay.F.toarray()


def _real_times_complex(A, Z: np.ndarray) -> np.ndarray:
    """``A @ Z`` for real ``A`` (dense or sparse) and complex ``Z`` as two real products
    (numpy would promote a dense ``A`` to complex: twice the memory, four times the work)."""
    out = np.empty((A.shape[0], Z.shape[1]), complex)
    out.real = A @ np.ascontiguousarray(Z.real)
    out.imag = A @ np.ascontiguousarray(Z.imag)
    return out


def _complex_eigvecs(w: np.ndarray, v: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Columns ``idx`` (entries with ``Im w >= 0``) of dgeev's real eigenvector array as
    complex vectors: a pair ``w_j, w_j+1 = conj(w_j)``, ``Im w_j > 0``, is stored as
    ``v_j +- i v_j+1``."""
    out = np.empty((v.shape[0], idx.size), complex)
    out.real = v[:, idx]
    out.imag = 0.0
    pos = w.imag[idx] > 0
    out.imag[:, pos] = v[:, idx[pos] + 1]
    return out


def _symmetric_normalise(X: np.ndarray, E: np.ndarray, tol: float = 1e-6):
    """Scale/rotate columns of X so that X^T E X = I (transpose, complex symmetric).

    Columns belonging to a degenerate eigenvalue (detected by non-negligible
    off-diagonal entries of X^T E X) are orthogonalised together with the inverse
    principal square root of their (complex symmetric) Gram block.
    """
    G = X.T @ _real_times_complex(E, X)
    k = G.shape[0]
    d = np.sqrt(np.abs(np.diag(G)))
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.abs(G) / np.outer(d, d)
    np.fill_diagonal(rel, 0.0)
    link = rel > tol
    label = -np.ones(k, dtype=int)
    nclusters, max_cluster = 0, 1
    Xn = X.astype(complex, copy=True)
    for i in range(k):
        if label[i] >= 0:
            continue
        stack, members = [i], []
        label[i] = nclusters
        while stack:
            p = stack.pop()
            members.append(p)
            for q in np.flatnonzero(link[p] & (label < 0)):
                label[q] = nclusters
                stack.append(q)
        members = np.array(sorted(members))
        if members.size == 1:
            Xn[:, members[0]] = X[:, members[0]] / np.sqrt(complex(G[members[0], members[0]]))
        else:
            Gc = G[np.ix_(members, members)]
            Z = np.linalg.inv(sla.sqrtm(Gc.astype(complex)))
            Xn[:, members] = X[:, members] @ Z
            max_cluster = max(max_cluster, members.size)
        nclusters += 1
    return Xn, max_cluster


#: Largest 1-norm condition number of the modal ``F`` for which the damped state
#: problem is solved as ``H = F^-1 E2`` (``F`` block diagonal: O(m^2)) and the left
#: state vectors are taken from ``F^-T``, rather than as ``G = E2^-1 F`` with ``E2^-T``
#: (:func:`_pencil_matrix`).
LEFT_FROM_F_MAX_COND = 1.0e8
#: Off-diagonal entries of the scaled ``Y^T E2 X`` above this are corrected (a sparse
#: solve over the linked entries, e.g. a degenerate cluster); below it they are the
#: reported orthogonality error.
BIORTH_LINK_TOL = 1.0e-12
#: Above this fraction of linked entries the correction is one dense solve instead
#: (a synthetic pencil with random dampers, ``python benchmarks/pencil_memory.py
#: 4000``, linked so many that the sparse LU took 3 times the dense normalisation).
BIORTH_SPARSE_MAX = 1.0e-3


def _left_state_vectors(P: np.ndarray, E2) -> np.ndarray:
    """Left state vectors ``Y = E2^-T P`` (m, k), ``Y^T E2 = P^T``, from the left
    eigenvectors ``P`` of ``G = E2^-1 F`` (``P^T G = Lambda P^T``): the route when
    ``F`` is singular or ill-conditioned (:func:`_pencil_matrix`; else ``H = F^-1 E2``
    is solved and ``Y = F^-T P``). ``E2`` is factored here (its factors are not held
    through ``dgeev``: at the thesis size they are 1 GB per class)."""
    lu = sla.lu_factor(E2, check_finite=False)
    Y = np.empty_like(P)
    Y.real = sla.lu_solve(lu, P.real, trans=1, check_finite=False)
    Y.imag = sla.lu_solve(lu, P.imag, trans=1, check_finite=False)
    return Y


def _biorthonormalise_left(Y: np.ndarray, Gm: np.ndarray, tol: float = BIORTH_LINK_TOL, chunk: int = 1024):
    """Left vectors ``Y'`` with ``Y'^T E2 X = I`` from ``Gm = Y^T E2 X`` (k, k).

    Distinct eigenvalues give an ``Gm`` diagonal to round-off: ``Y' = Y D^-1``,
    ``D = diag(Gm)``. Off-diagonal entries of ``S = D^-1 Gm - I`` above ``tol``
    (degenerate or clustered eigenvalues, whose dgeev vectors are not biorthogonal)
    are removed with ``Y'^T = (I + S_b)^-1 D^-1 Y^T``, ``S_b`` the entries above
    ``tol``: a sparse solve over the linked entries, not a dense (k x k) one. The
    remaining error ``(I + S_b)^-1 (S - S_b)`` is returned as computed.

    ``Y`` and ``Gm`` are overwritten (at the thesis size each is 0.5-1 GB: no copies).
    Returns ``Y'``, the orthogonality error ``max |Y'^T E2 X - I|`` (None when more than
    :data:`BIORTH_SPARSE_MAX` of the entries are linked: then ``Y'^T = (I + S)^-1 D^-1
    Y^T`` by one dense solve and the caller measures the error) and the number of
    linked (corrected) entries.
    """
    import scipy.sparse.linalg as spla

    d = np.diag(Gm).copy()
    S = Gm
    S /= d[:, None]
    S[np.diag_indices_from(S)] -= 1.0
    Y /= d
    big = np.abs(S) > tol
    n_linked = int(np.count_nonzero(big))
    if not n_linked:
        return Y, float(np.abs(S).max()), 0
    k = S.shape[0]
    # Y'^T = (I + S_b)^-1 Y^T, applied to Y's rows in blocks, in place (a row block of Y
    # is an F-ordered column block of Y^T): no second array of the size of Y
    if n_linked > BIORTH_SPARSE_MAX * k * k:   # not sparse: one dense LU, error measured by the caller
        S[np.diag_indices_from(S)] += 1.0
        lu = sla.lu_factor(S, check_finite=False, overwrite_a=True)
        for r0 in range(0, Y.shape[0], chunk):
            Y[r0:r0 + chunk] = sla.lu_solve(lu, Y[r0:r0 + chunk].T, check_finite=False).T
        return Y, None, n_linked
    r, c = np.nonzero(big)
    Sb = sp.csc_matrix((S[r, c], (r, c)), shape=(k, k))
    fl = spla.splu(sp.csc_matrix(sp.identity(k, dtype=complex, format="csc") + Sb))
    for r0 in range(0, Y.shape[0], chunk):
        Y[r0:r0 + chunk] = fl.solve(np.asfortranarray(Y[r0:r0 + chunk].T)).T
    S[r, c] = 0.0
    err = 0.0
    for c0 in range(0, k, chunk):
        err = max(err, float(np.abs(fl.solve(np.asfortranarray(S[:, c0:c0 + chunk]))).max()))
    return Y, err, n_linked


def _pencil_modes(E2, F, sym: bool, w_max: float | None = None, say=lambda line: None):
    """Damped modes of the real first-order modal form ``E2 s' = F s + Wr^T f``, in
    modal state coordinates.

    Real ``dgeev`` of ``H = F^-1 E2`` (eigenvalues ``1 / lambda``; ``F`` block
    diagonal, :func:`_pencil_matrix`), or of ``G = E2^-1 F`` when ``F`` is singular or
    ill-conditioned (overdamped eigenvalues come out exactly real, complex ones in
    exact conjugate pairs); entries with ``Im lambda >= 0`` kept (and
    ``|lambda| <= w_max`` if given), ordered by ``|lambda|``, normalised with the
    transpose ``y^T E2 x = 1`` (``y = x`` when symmetric, degenerate clusters
    handled by :func:`_symmetric_normalise`).

    Non-symmetric: the left vectors come from the same ``dgeev`` call (a left vector
    ``p`` of ``H`` gives ``y = F^-T p``, a sparse block-diagonal product; one of ``G``
    gives ``y = E2^-T p``, :func:`_left_state_vectors`), and only the kept half is
    biorthonormalised from ``Y^T E2 X`` (:func:`_biorthonormalise_left`: a diagonal
    scaling, and a sparse solve over the linked entries of degenerate clusters), where
    the inverse of the whole m x m complex eigenvector matrix costs about as much as
    ``dgeev`` itself at the thesis size. Only the kept half of the eigenvectors is
    made complex. Health: ``eigenvalue_condition_max``, the largest condition number
    ``|v| |x| / |v^H x|`` of an eigenvalue of ``H`` (or ``G``); non-symmetric also
    ``left_vectors_from`` and ``biorth_linked_entries``.

    The three steps are also used apart (:func:`add_dampers` solves the classes'
    ``dgeev`` at once in :func:`_geev_many`): :func:`_pencil_matrix`, :func:`_geev`,
    :func:`_pencil_vectors`.

    Parameters
    ----------
    E2 : (m, m) real, dense
    F : (m, m) real, dense or sparse
    sym : bool
        ``E2`` and ``F`` symmetric (then ``y = x``).

    Returns
    -------
    lam : (k,) complex, 1/s
    X, Y : (m, k) complex
        Right and left state vectors (``Y is X`` when symmetric), ``Y^T E2 X = I``.
    fac : (k,) float
        The ``1/sqrt(2)`` of a real eigenvalue's entry in :class:`DampedModalSet` (else 1).
    health : dict
    """
    G, Finv = _pencil_matrix(E2, F)
    eig = _geev_many([G], sym, say=say)[0]
    del G
    return _pencil_vectors(E2, F, sym, eig, Finv, w_max, say)


def _sparse_inverse(F):
    """``F^-1`` (sparse, CSR) of the sparse block-diagonal modal ``F``
    (:class:`_StateLayout`: blocks of 1 and 2 states) if its 1-norm condition number
    is at most :data:`LEFT_FROM_F_MAX_COND`, else None (a Jordan mode at 0 makes it
    singular; a sparse ``F`` with larger blocks is not inverted here). Each block is
    inverted in closed form: O(m)."""
    from scipy.sparse import csgraph

    if not sp.issparse(F) or not F.shape[0]:
        return None
    Fc = sp.csr_matrix(F)
    Fc.eliminate_zeros()
    _, label = csgraph.connected_components(Fc, directed=False)
    size = np.bincount(label)
    if size.max() > 2:
        return None
    order = np.argsort(label, kind="stable")
    first = np.concatenate([[0], np.cumsum(size)[:-1]])
    i = order[first]                                   # each block's first state
    two = size == 2
    j = np.where(two, order[np.minimum(first + 1, order.size - 1)], i)
    a = np.asarray(Fc[i, i]).ravel()
    b = np.where(two, np.asarray(Fc[i, j]).ravel(), 0.0)
    c = np.where(two, np.asarray(Fc[j, i]).ravel(), 0.0)
    d = np.where(two, np.asarray(Fc[j, j]).ravel(), 1.0)
    det = a * d - b * c
    if np.any(det == 0.0):
        return None
    one = ~two
    rows = np.concatenate([i[one], i[two], i[two], j[two], j[two]])
    cols = np.concatenate([i[one], i[two], j[two], i[two], j[two]])
    vals = np.concatenate([1.0 / a[one], (d / det)[two], (-b / det)[two], (-c / det)[two], (a / det)[two]])
    Finv = sp.csr_matrix((vals, (rows, cols)), shape=Fc.shape)
    cond = float(abs(Fc).sum(axis=0).max()) * float(abs(Finv).sum(axis=0).max())
    if not np.isfinite(cond) or cond > LEFT_FROM_F_MAX_COND:
        return None
    return Finv


def _pencil_matrix(E2, F, out: np.ndarray | None = None, chunk: int = 1024) -> tuple:
    """The standard matrix of the pencil ``F x = lambda E2 x``, Fortran order, written
    into ``out`` if given (an F-ordered float array, e.g. shared with a forked worker,
    :func:`_shared_empty`).

    ``H = F^-1 E2`` (eigenvalues ``1 / lambda``, the same right vectors) when ``F`` is
    sparse and well conditioned (:func:`_sparse_inverse`): ``F`` is block diagonal, so
    that costs O(m^2), where ``G = E2^-1 F`` costs an LU factorisation and m
    triangular solves, 2.7 m^3 flops (``python benchmarks/pencil_matrix.py 8000``:
    1.29 s against 42.17 s on 2 cores at 2.0 GHz). Otherwise ``G`` (the LU factors are
    freed on return). Returns the matrix and ``F^-1`` (sparse) if it is ``H``, else None.
    """
    m = E2.shape[0]
    G = np.empty((m, m), order="F") if out is None else out
    Finv = _sparse_inverse(F)
    if Finv is not None:
        for c in range(0, m, chunk):
            G[:, c:c + chunk] = Finv @ E2[:, c:c + chunk]
        return G, Finv
    if sp.issparse(F):
        Fc = F.tocoo()
        G.fill(0.0)
        G[Fc.row, Fc.col] = Fc.data
    else:
        G[...] = F
    if m:
        lu = sla.lu_factor(E2, check_finite=False)
        X = sla.lu_solve(lu, G, check_finite=False, overwrite_b=True)
        if not np.shares_memory(X, G):   # (not expected: G is F-ordered float64)
            G[...] = X
    return G, None


def _geev_lwork(m: int, sym: bool) -> int:
    return max(int(sla.lapack.dgeev_lwork(m, compute_vl=int(not sym), compute_vr=1)[0]), 1) if m else 1


def _geev(G: np.ndarray, sym: bool) -> list:
    """LAPACK ``dgeev`` of the real (m, m) ``G``, overwritten (F-ordered: in place).
    Returns the list ``[wr, wi, vl, vr]`` (``vl`` None when ``sym``), which
    :func:`_pencil_vectors` empties as it uses it."""
    geev, = sla.get_lapack_funcs(("geev",), (G,))
    wr, wi, vl, vr, info = geev(G, compute_vl=int(not sym), compute_vr=1, lwork=_geev_lwork(G.shape[0], sym),
                                overwrite_a=True)
    if info != 0:
        raise np.linalg.LinAlgError(f"dgeev failed (info = {info}) on the damped state matrix of size {G.shape[0]}")
    return [wr, wi, (None if sym else vl), vr]


def _shared_empty(shape: tuple, order: str = "F") -> np.ndarray:
    """An uninitialised float64 array in anonymous shared memory (``MAP_SHARED``): a
    child forked after its creation writes into the parent's pages."""
    import mmap

    n = int(np.prod(shape))
    return np.ndarray(shape, dtype=float, buffer=mmap.mmap(-1, max(8 * n, 8)), order=order)


def _geev_child(G: np.ndarray, sym: bool, w_out: np.ndarray, path_vl: str, path_vr: str) -> None:
    """Forked worker of :func:`_geev_many`: ``dgeev`` of the shared ``G`` on one BLAS
    thread; ``wr, wi, seconds, status`` into the shared ``w_out`` (status 0: done), the
    eigenvectors to the ``.npy`` files ``path_vr`` and ``path_vl``."""
    from threadpoolctl import threadpool_limits

    t0 = time.perf_counter()
    w_out[3, 0] = 1.0
    with threadpool_limits(limits=1):
        wr, wi, vl, vr = _geev(G, sym)
    np.save(path_vr, vr, allow_pickle=False)
    del vr
    if vl is not None:
        np.save(path_vl, vl, allow_pickle=False)
    del vl
    w_out[0], w_out[1] = wr, wi
    w_out[2, 0] = time.perf_counter() - t0
    w_out[3, 0] = 0.0


class _SpilledEig:
    """A worker's ``dgeev`` result: eigenvalues in memory, eigenvectors in ``.npy``
    files until :meth:`load` (which deletes the files)."""

    def __init__(self, wr: np.ndarray, wi: np.ndarray, path_vl: str | None, path_vr: str):
        self.wr, self.wi, self.path_vl, self.path_vr = wr, wi, path_vl, path_vr

    def load(self) -> list:
        import os

        out = [self.wr, self.wi, None, None]
        for j, path in ((2, self.path_vl), (3, self.path_vr)):
            if path is not None:
                out[j] = np.load(path, allow_pickle=False)
                os.remove(path)
        return out


def _geev_many(Gs: list, sym: bool, workers: int = 1, say=lambda line: None, spill_dir: str | None = None) -> list:
    """:func:`_geev` of each matrix of ``Gs``, ``workers`` at a time.

    With ``workers > 1`` the matrices must be in shared memory (:func:`_shared_empty`,
    F-ordered); each wave solves its first matrix in this process and the others in
    forked processes, each on one BLAS thread (``dgeev`` holds the GIL, and its two-
    thread speed-up is well below 2: ``python benchmarks/dampers_classes.py 1500``).
    A worker's eigenvectors are written to ``.npy`` files in ``spill_dir`` (then
    required), so that they do not occupy memory while the others are used. A wave of
    one uses all threads. ``Gs`` is emptied (each matrix is overwritten). Returns per
    matrix, in order, ``[wr, wi, vl, vr]`` or, for a worker's, a :class:`_SpilledEig`.
    """
    import mmap
    import multiprocessing as mp
    import os

    from threadpoolctl import threadpool_limits

    out = []
    n_all = len(Gs)
    while Gs:
        wave = [Gs.pop(0) for _ in range(min(max(workers, 1), len(Gs)))]
        t0 = time.perf_counter()
        if len(wave) == 1:
            out.append(_geev(wave[0], sym))
            say(f"  dgeev of size {wave[0].shape[0]} ({'right' if sym else 'right and left'} vectors): "
                f"{time.perf_counter() - t0:.1f} s")
            continue
        if not all(isinstance(G.base, mmap.mmap) and G.flags.f_contiguous for G in wave[1:]):
            raise ValueError("_geev_many with workers > 1 needs F-ordered matrices in shared memory "
                             "(_shared_empty); a forked worker's writes to private memory would be lost")
        if spill_dir is None or not os.path.isdir(spill_dir):
            raise ValueError(f"_geev_many with workers > 1 needs an existing spill_dir; got {spill_dir!r}")
        children = []
        for G in wave[1:]:
            m = G.shape[0]
            w = _shared_empty((4, m), order="C")
            w[3, 0] = -1.0
            tag = f"{len(out) + len(children) + 1}_{os.getpid()}_{id(G)}"
            paths = (None if sym else os.path.join(spill_dir, f"vl_{tag}.npy"),
                     os.path.join(spill_dir, f"vr_{tag}.npy"))
            proc = mp.get_context("fork").Process(target=_geev_child, args=(G, sym, w, *paths), daemon=True)
            proc.start()
            children.append((G, w, paths, proc))
        try:
            with threadpool_limits(limits=1):
                first = _geev(wave[0], sym)
        except BaseException:
            for *_, proc in children:
                proc.terminate()
            raise
        t_first = time.perf_counter() - t0
        out.append(first)
        lines = [f"size {wave[0].shape[0]} {t_first:.1f} s (here)"]
        for G, w, paths, proc in children:
            proc.join()
            if proc.exitcode != 0 or w[3, 0] != 0.0:
                raise np.linalg.LinAlgError(f"dgeev of size {G.shape[0]} failed in its worker process "
                                            f"(exit code {proc.exitcode}; a failed dgeev raises there)")
            out.append(_SpilledEig(w[0].copy(), w[1].copy(), *paths))
            lines.append(f"size {G.shape[0]} {w[2, 0]:.1f} s (worker)")
        del wave, children, G
        say(f"  dgeev ({'right' if sym else 'right and left'} vectors) of {len(lines)} of {n_all} matrices at once, "
            f"one BLAS thread each: {', '.join(lines)}; {time.perf_counter() - t0:.1f} s in all")
    return out


def _pencil_vectors(E2, F, sym: bool, eig: list, Finv=None, w_max: float | None = None,
                    say=lambda line: None):
    """The eigenvalues and normalised state vectors of :func:`_pencil_modes` from
    ``eig = [wr, wi, vl, vr]`` (:func:`_geev`) of ``G = E2^-1 F`` or, if ``Finv``
    (``F^-1``, sparse, from :func:`_pencil_matrix`) is given, of ``H = F^-1 E2`` (eigenvalues ``mu = 1 / lambda``: a pair's
    ``Im mu > 0`` entry gives ``lambda = 1 / conj(mu)`` with the conjugate vectors).
    The list is emptied, so that ``vl`` and ``vr`` (1 GB each at the thesis size) are
    freed as they are used."""
    health = {}
    inverted = Finv is not None
    wr, wi, vl, vr = eig
    eig.clear()
    t0 = time.perf_counter()
    mu = wr + 1j * wi
    n_pos, n_neg = int(np.count_nonzero(mu.imag > 0)), int(np.count_nonzero(mu.imag < 0))
    if n_pos != n_neg:  # cannot happen with dgeev on a real matrix
        warnings.warn(f"unpaired complex eigenvalues ({n_pos} vs {n_neg})", SpectrumWarning, stacklevel=3)
    if inverted:
        if np.any(mu == 0):
            raise np.linalg.LinAlgError("E2 is singular (an eigenvalue of F^-1 E2 is 0): the damped state "
                                        "problem has an infinite eigenvalue")
        lam = 1.0 / np.conj(mu)          # Im lam >= 0 exactly where Im mu >= 0
    else:
        lam = mu
    keep = mu.imag >= 0
    if w_max is not None:
        keep &= np.abs(lam) <= w_max
    idx = np.flatnonzero(keep)
    idx = idx[np.argsort(np.abs(lam[idx]), kind="stable")]
    lam_all_max = float(np.abs(lam).max(initial=0.0))
    lam_k = lam[idx]
    Xk = _complex_eigvecs(mu, vr, idx)
    del vr
    if inverted:
        np.conj(Xk, out=Xk)
    if sym:
        Xk, max_cluster = _symmetric_normalise(Xk, E2)
        Yk = Xk
        health["max_degenerate_cluster"] = int(max_cluster)
        E2X = _real_times_complex(E2, Xk)
        if inverted:   # the left vector of H is conj(F x): |F x| |x| / |x^T F x|, x^T F x = lambda
            cond = (np.linalg.norm(_real_times_complex(F, Xk), axis=0) * np.linalg.norm(Xk, axis=0)
                    / np.maximum(np.abs(lam_k), np.finfo(float).tiny))
        else:          # the left vector of G is conj(E2 x): |E2 x| |x| / |x^T E2 x|, = |E2 x| |x|
            cond = np.linalg.norm(E2X, axis=0) * np.linalg.norm(Xk, axis=0)
    else:
        P = _complex_eigvecs(mu, vl, idx)
        if not inverted:
            np.conj(P, out=P)     # P^T G = Lambda P^T, so Y = E2^-T P up to scaling (H: P^T H = M P^T, Y = F^-T P)
        del vl
        g_diag = np.einsum("ij,ij->j", P, Xk)
        cond = (np.linalg.norm(P, axis=0) * np.linalg.norm(Xk, axis=0)
                / np.maximum(np.abs(g_diag), np.finfo(float).tiny))
        if inverted:
            Finv_T = Finv.T.tocsr()
            Y0 = np.empty_like(P)
            Y0.real = Finv_T @ np.ascontiguousarray(P.real)
            Y0.imag = Finv_T @ np.ascontiguousarray(P.imag)
            left_route = "F"
        else:
            Y0, left_route = _left_state_vectors(P, E2), "E2"
        del P
        health["left_vectors_from"] = left_route
        E2X = _real_times_complex(E2, Xk)
        Gm = Y0.T @ E2X
        Yk, orth_err, n_linked = _biorthonormalise_left(Y0, Gm) if idx.size else (Y0, 0.0, 0)
        del Y0, Gm
        if orth_err is None:
            orth = Yk.T @ E2X
            orth[np.diag_indices_from(orth)] -= 1.0
            orth_err = float(np.abs(orth).max())
            del orth
        health["orthogonality_error"] = orth_err
        health["biorth_linked_entries"] = n_linked
    health["eigenvalue_condition_max"] = float(cond.max()) if idx.size else 0.0
    if health["eigenvalue_condition_max"] > 1e10:
        warnings.warn(f"an eigenvalue is ill-conditioned (condition number {health['eigenvalue_condition_max']:.3g}):"
                      f" a (nearly) defective, critically damped pencil; results may be inaccurate",
                      SpectrumWarning, stacklevel=3)
    if sym:
        orth = Yk.T @ E2X
        orth[np.diag_indices_from(orth)] -= 1.0
        health["orthogonality_error"] = float(np.abs(orth).max()) if idx.size else 0.0
        del orth
    resid = _real_times_complex(F, Xk)
    resid -= E2X * lam_k
    f_max_abs = float(abs(F).max()) if F.shape[0] else 0.0
    health["eigen_residual_rel"] = (float(np.abs(resid).max() / (f_max_abs * np.abs(Xk).max()))
                                    if idx.size else 0.0)
    del resid, E2X
    real = lam_k.imag == 0
    lam_k = np.where(real, lam_k.real + 0j, lam_k)
    if np.any(lam_k.real > 1e-12 * lam_all_max):
        warnings.warn("eigenvalue with positive real part (unstable) after adding dampers or coupling",
                      SpectrumWarning, stacklevel=3)
    say(f"  normalisation and checks: {time.perf_counter() - t0:.1f} s (orthogonality error "
        f"{health['orthogonality_error']:.2g}, eigenvalue condition <= {health['eigenvalue_condition_max']:.3g})")
    return lam_k, Xk, Yk, np.where(real, 1.0 / np.sqrt(2.0), 1.0), health


def _real_pencil_modes(E2, F, Ur, Wr, sym: bool, w_max: float | None = None):
    """:func:`_pencil_modes` with the displacement shapes ``U_r X``, ``W_r Y`` (real
    eigenvalues stored with the ``1/sqrt(2)`` of :class:`DampedModalSet`). Returns
    ``lam, U, W, health``."""
    lam_k, Xk, Yk, fac, health = _pencil_modes(E2, F, sym, w_max)
    U_new = _real_times_complex(Ur, Xk) * fac
    W_new = None if sym else _real_times_complex(Wr, Yk) * fac
    return lam_k, U_new, W_new, health


def couple_damped(a: DampedModalSet, b: DampedModalSet, Ca, Cb, f_max: float, *,
                  names: tuple[str, str] = ("a", "b"), rank_rtol: float = RANK_RTOL) -> DampedModalSet:
    """Rigidly couple two damped modal sets, ``Ca u_a = Cb u_b`` (thesis Sec. 3.7, last
    paragraph; Sec. 5.4, Figure 5-13: track on ground).

    docs/modal.md: in modal state coordinates the displacement constraint holds for the
    velocities too, so both rows are imposed. Each set is written in its real
    first-order modal form (:func:`_real_state_basis`: ``E s' = F s + W_r^T f``,
    ``u = U_r s``, velocity ``U_r E^-1 F s``); the stacked constraint rows are::

        S_r = [[Ca U_a, -Cb U_b], [Ca U_a G_a, -Cb U_b G_b]],   G = E^-1 F,

    the trial basis ``T_r = null(S_r)`` and the test basis ``T_l = null(S_l)`` (the
    same rows on the left shapes, which carry the constraint forces; ``T_l = T_r``
    when both sets are symmetric: the transpose projection that keeps the
    complex-symmetric structure). ``(T_l^T E T_r, T_l^T F T_r)`` is then solved as
    in :func:`add_dampers`. With every mode of both sets kept this equals the damped
    modes of the directly assembled system (tested). Eigenvalues with a positive real
    part, which the oblique (Petrov-Galerkin) projection of non-symmetric sets can
    produce, are dropped with a :class:`SpectrumWarning` and counted in
    ``health["n_unstable_dropped"]``.

    Parameters
    ----------
    a, b : DampedModalSet
    Ca : (n_c, a.ndof), Cb : (n_c, b.ndof) sparse or dense
        Interface selection / interpolation rows (dimensionless), row for row.
    f_max : float
        Keep coupled modes with natural frequency ``|lambda| / 2 pi <= f_max`` (Hz).
    names : (str, str)
        Group prefixes as in :func:`couple`.

    Returns
    -------
    DampedModalSet
        On the DOFs of a followed by those of b.
    """
    f_max, rank_rtol, Ca, Cb = _pair_inputs(a, b, Ca, Cb, f_max, rank_rtol, names, DampedModalSet)
    sym = a.is_symmetric and b.is_symmetric
    parts = []
    for d in (a, b):
        Ur, Wr, E, F = _real_state_basis(d, np.arange(d.n_modes), d.jordan_shapes, d.jordan_left,
                                         d.jordan_sigma)
        parts.append((Ur, Ur if Wr is None else Wr, E, F, np.linalg.solve(E, F)))
    (Ua, Wa, Ea, Fa, Ga), (Ub, Wb, Eb, Fb, Gb) = parts
    na = Ea.shape[0]
    CUa, CUb = _matmul(Ca, Ua), _matmul(Cb, Ub)
    S_r = np.vstack([np.hstack([CUa, -CUb]), np.hstack([CUa @ Ga, -CUb @ Gb])])
    Tr, rank, s_r = _null_space(S_r, rank_rtol)
    health = {"modes_in": [int(a.n_modes), int(b.n_modes)], "state_size_in": [int(na), int(Eb.shape[0])],
              "n_constraints": int(Ca.shape[0]), "constraint_rank": int(rank), "symmetric": bool(sym)}
    health.update(_sv_health(s_r, rank))
    if sym:
        Tl = Tr
    else:
        CWa, CWb = _matmul(Ca, Wa), _matmul(Cb, Wb)
        S_l = np.vstack([np.hstack([CWa, -CWb]), np.hstack([CWa @ Ga, -CWb @ Gb])])
        Tl, _, s_l = _null_space(S_l, rank_rtol, rank=rank)
        health.update(_sv_health(s_l, rank, prefix="left_"))
    E = sla.block_diag(Ea, Eb)
    F = sla.block_diag(Fa, Fb)
    U = np.vstack([np.hstack([Ua, np.zeros((a.ndof, Eb.shape[0]))]),
                   np.hstack([np.zeros((b.ndof, na)), Ub])])
    W = U if sym else np.vstack([np.hstack([Wa, np.zeros((a.ndof, Eb.shape[0]))]),
                                 np.hstack([np.zeros((b.ndof, na)), Wb])])
    E2, F2 = Tl.T @ E @ Tr, Tl.T @ F @ Tr
    lam, U_new, W_new, h_pencil = _real_pencil_modes(E2, F2, U @ Tr, None if sym else W @ Tl, sym,
                                                     w_max=2.0 * np.pi * f_max)
    health.update(h_pencil)
    # A Petrov-Galerkin projection of a passive non-symmetric system need not stay
    # passive: eigenvalues with Re > 0 are spurious (measured: 2 of 45 on a tiny
    # non-symmetric ground). They are dropped and counted; symmetric sets never have any.
    unstable = lam.real > 1e-9 * max(float(np.abs(lam).max(initial=0.0)), 1.0)
    health["n_unstable_dropped"] = int(unstable.sum())
    health["max_unstable_real_1_s"] = float(lam.real[unstable].max()) if unstable.any() else 0.0
    if unstable.any():
        lam, U_new = lam[~unstable], U_new[:, ~unstable]
        W_new = None if W_new is None else W_new[:, ~unstable]
    health["state_size"] = int(E2.shape[0])
    health["modes_kept"] = int(lam.size)
    health["n_real_eigenvalues"] = int(np.count_nonzero(lam.imag == 0))
    health["constraint_residual_rel"] = (float(np.abs(_matmul(Ca, U_new[:a.ndof]) - _matmul(Cb, U_new[a.ndof:])).max()
                                               / max(np.abs(U_new).max(), 1e-300)) if lam.size else 0.0)
    groups = {f"{names[0]}:{k}": v for k, v in a.groups.items()}
    groups.update({f"{names[1]}:{k}": v + a.ndof for k, v in b.groups.items()})
    mass = (np.concatenate([a.mass_kg, b.mass_kg]) if a.mass_kg is not None and b.mass_kg is not None else None)
    attrs = {"provenance": {"operation": "couple_damped", "f_max_hz": f_max, "names": list(names),
                            "n_constraints": int(Ca.shape[0]), "rank_rtol": rank_rtol,
                            "constraint_fingerprint": _fingerprint(Ca, Cb),
                            "inputs": [a.attrs.get("provenance", {}), b.attrs.get("provenance", {})]},
             "health": health}
    nd = a.ndof + b.ndof
    return DampedModalSet(eigenvalues=lam, shapes=U_new, left_shapes=W_new,
                          coords=np.vstack([a.coords, b.coords]),
                          component=np.concatenate([a.component, b.component]),
                          jordan_shapes=np.zeros((nd, 0)), jordan_left_shapes=None if sym else np.zeros((nd, 0)),
                          jordan_sigma=np.zeros(0), groups=groups, mass_kg=mass, attrs=attrs)


def add_dampers(dms: DampedModalSet, C, c, *, classes=None, dofs=None, progress=None,
                workers: int = 1, mirror=None) -> DampedModalSet:
    """Add viscous dampers from ``C u`` to ground (thesis Sec. 3.9, local absorbing boundary).

    The damping force is ``-C^T diag(c) C u'``: a selection row gives a damper from a
    DOF to ground; a row with +1 and -1 entries gives a damper between two DOFs
    (rail pads). In modal state coordinates the A matrix gains
    ``D = W^T C^T diag(c) C U`` (docs/modal.md: ``(I + D) eta' - Lambda eta = 0`` over all
    modes AND their conjugates, D complex symmetric of rank <= n_d). We solve the
    same problem in the equivalent REAL form (each conjugate pair rotated to real
    coordinates, see :func:`_real_state_basis`) so that LAPACK ``dgeev`` returns real
    (overdamped) eigenvalues exactly real and complex ones in exact conjugate pairs:
    ``F x = lambda (E + D_r) x``, normalised ``y^T (E + D_r) x = 1`` (symmetric case:
    ``y = x``, ``x^T (E + D_r) x = 1``); new shapes ``U_r x``, left ``W_r y``.
    Eigenvalues with ``Im > 0`` are kept (their conjugates are implied), real ones
    are stored as real entries (see :class:`DampedModalSet`).

    Low rank is exploited only to pass through unchanged the modes the dampers do
    not touch (``C u* = 0`` and ``C w* = 0``, e.g. by symmetry), including Jordan
    (rigid) modes, which are first rotated so that untouched combinations separate.
    Touched Jordan modes enter as 2x2 blocks (a damped rigid mode gets eigenvalues
    0 and -c/m). Cost: a dense real eigenproblem of size m = 2 n_touched
    (:func:`_pencil_modes`; ``H = F^-1 E2`` when ``F`` is well conditioned, no
    factorisation of ``E2``), O(m^3) time; ``E2``, ``H`` and ``dgeev``'s two m x m
    eigenvector arrays (4 m^2 * 8 bytes) are held during ``dgeev``. The real bases
    ``U_r``, ``W_r`` are formed only on the damper rows and, in row blocks, on the
    rows kept (``dofs``), never on all DOFs at once.

    Parameters
    ----------
    dms : DampedModalSet
    C : (n_d, dms.ndof) sparse or dense
        Damper DOF map (dimensionless).
    c : array, shape (n_d,)
        Damper coefficients, N s/m, >= 0.
    classes : array of int, shape (dms.n_modes,), optional
        A symmetry-class label per mode (e.g. the mirror parity of
        :func:`railvib.mirror.mode_parity`). The caller asserts that the dampers
        couple no two classes (the mirror maps the weighted rows ``sqrt(c) C`` onto
        themselves, :func:`railvib.mirror.rows_invariant`); each class is then solved
        alone: two problems of half the size cost a quarter of one. Not for sets with
        Jordan (rigid) modes.
    dofs : array of int, optional
        The DOFs the result keeps (sorted, unique; renumbered as in
        :meth:`railvib.modalset.ModalSet.select_dofs`, groups keep their members among
        them). Default: all. A large set's result then need not hold the rows that
        only carried the dampers (e.g. the ground's bottom and far side).
    progress : callable(str), optional
        Receives one line per step of each class (state size, seconds).
    workers : int, default 1
        With ``classes``: the classes' dense ``dgeev`` run this many at once, the
        first in this process and the others in forked processes, one BLAS thread
        each (:func:`_geev_many`). All the classes' state matrices are formed first
        (shared memory); what then waits for its class (a worker's eigenvectors, a
        later class's ``E2``) waits in ``.npy`` files in a temporary directory
        (``TMPDIR``; about 3 m^2 * 8 bytes per class of state size m), so that the
        peak stays that of one class at a time. The result is the same to round-off.
    mirror : (perm, sign), optional
        With ``classes`` of mirror parity (+1 / -1,
        :func:`railvib.ground.y_mirror_classes`): the DOF mirror
        (:func:`railvib.mirror.dof_mirror`), under which a class-``p`` shape obeys
        ``u[perm[d]] = p sign[d] u[d]``. Then one DOF of each mirror pair is used:
        the damper term of ``E2`` from half the dampers (a pair's counted twice), the
        shapes formed on half the kept DOFs and mirrored to the others. Needs dampers
        from single DOFs to ground (selection rows) whose DOFs and coefficients the
        mirror maps onto themselves, and kept DOFs the mirror maps onto themselves
        (checked). The result is the same to round-off.

    Returns
    -------
    DampedModalSet
    """
    _require(dms, DampedModalSet, "dms")
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1; got {workers!r}")
    C = _as_constraint(C, "C", dms.ndof)
    c = np.asarray(c, dtype=float).reshape(-1)
    if c.size != C.shape[0]:
        raise ValueError(f"c must have one coefficient per row of C ({C.shape[0]}); got c.size = {c.size}")
    if not np.all(np.isfinite(c)) or np.any(c < 0):
        bad = c[~np.isfinite(c) | (c < 0)]
        raise ValueError(f"c (damper coefficients, N s/m) must be finite and >= 0; got {bad[:5].tolist()}")
    rows = np.arange(dms.ndof) if dofs is None else _dofs_arg(dofs, dms.ndof)
    if classes is not None:
        labels = _check_classes(classes, dms.n_modes, "classes")
        if dms.n_jordan:
            raise ValueError(f"classes: a damped set with Jordan (rigid) modes cannot be split by class; got "
                             f"n_jordan = {dms.n_jordan} (pass classes=None)")
        groups = [np.flatnonzero(labels == lab) for lab in np.unique(labels)]
        lab_of = [int(lab) for lab in np.unique(labels)]
    else:
        groups = [np.arange(dms.n_modes)]
        lab_of = [0]
    half = None
    if mirror is not None:
        if classes is None:
            raise ValueError("mirror needs classes (the mirror parity of each mode, +1 / -1)")
        _check_parities(labels)
        half = _MirrorHalf(C, c, rows, mirror, dms.ndof)
        ref = _DamperRows(dms, half.C, half.c)
    else:
        ref = _DamperRows(dms, C, c)
    say = progress or (lambda line: None)
    parts = []
    if workers > 1 and len(groups) > 1:   # all state matrices, the dgeev's at once, then each class
        import tempfile

        # what waits for its class (the workers' eigenvectors, the later classes' E2) waits
        # on disk: the peak stays that of one class at a time
        with tempfile.TemporaryDirectory(prefix="railvib-dampers-") as spill:
            preps = []
            for k, cols in enumerate(groups):
                say(f"class {k + 1} of {len(groups)}: {cols.size} modes")
                preps.append(_dampers_state(dms, ref, cols, jordan=False, shared=True, say=say))
                if k and preps[k]["E2"] is not None:
                    path = f"{spill}/E2_{k}.npy"
                    np.save(path, preps[k]["E2"], allow_pickle=False)
                    preps[k]["E2"] = path
            solving = [k for k, p in enumerate(preps) if p["G"] is not None]
            Gs = [preps[k]["G"] for k in solving]
            for p in preps:
                p["G"] = None
            eigs = dict(zip(solving, _geev_many(Gs, dms.is_symmetric, workers, say=say, spill_dir=spill)))
            for k in range(len(preps)):
                say(f"class {k + 1} of {len(groups)}:")
                eig = eigs.pop(k, None)
                parts.append(_dampers_modes(dms, preps[k], eig.load() if isinstance(eig, _SpilledEig) else eig,
                                            rows, say=say, mirror=None if half is None else (half, lab_of[k])))
                preps[k] = eig = None
    else:
        for k, cols in enumerate(groups):
            if len(groups) > 1:
                say(f"class {k + 1} of {len(groups)}: {cols.size} modes")
            prep = _dampers_state(dms, ref, cols, jordan=classes is None, say=say)
            G, prep["G"] = prep["G"], None
            eig = None if G is None else _geev_many([G], dms.is_symmetric, say=say)[0]
            del G
            parts.append(_dampers_modes(dms, prep, eig, rows, say=say,
                                        mirror=None if half is None else (half, lab_of[k])))
            del prep, eig
    health = parts[0]["health"] if classes is None else _merge_class_health(
        {int(lab): p["health"] for lab, p in zip(np.unique(labels), parts)})
    health["dgeev_at_once"] = int(min(workers, len(groups)))
    if half is not None:
        health["mirror_half_dampers"] = int(half.C.shape[0])
        health["mirror_half_rows"] = int(half.row_fill[0].size)
    return _assemble_dampers(dms, parts, rows, C, c, health, n_classes=None if classes is None else len(parts))


def _dofs_arg(dofs, ndof: int) -> np.ndarray:
    idx = np.asarray(dofs)
    if idx.ndim != 1 or not np.issubdtype(idx.dtype, np.integer) or (
            idx.size and (idx.min() < 0 or idx.max() >= ndof or np.any(np.diff(idx) <= 0))):
        shown = idx.reshape(-1)[:6].tolist() if idx.size else []
        raise ValueError(f"dofs must be sorted, unique DOF numbers in [0, {ndof}); got {shown}"
                         f"{' ...' if idx.size > 6 else ''} (shape {idx.shape}, dtype {idx.dtype})")
    return idx.astype(np.int64)


def _abs_max(X: np.ndarray, chunk: int = 2048) -> float:
    """``max |X|`` in row blocks (no temporary of the size of X)."""
    out = 0.0
    for r in range(0, X.shape[0], chunk):
        if X[r:r + chunk].size:
            out = max(out, float(np.abs(X[r:r + chunk]).max()))
    return out


class _DamperRows:
    """The dampers restricted to the DOFs they touch: ``sqrt(c) C`` on those columns, and
    the "untouched" tolerances (zero to round-off relative to the largest possible
    participation; separate scales: entry shapes in m sqrt(s/kg), Jordan shapes in
    m/sqrt(kg))."""

    def __init__(self, dms: DampedModalSet, C, c: np.ndarray):
        Cs = sp.csr_array(C) if not sp.issparse(C) else C
        self.dof = np.unique(Cs.indices[Cs.data != 0]).astype(np.int64)
        self.C_sub = sp.csr_array(Cs[:, self.dof]) if self.dof.size else sp.csr_array((C.shape[0], 0))
        self.sq = np.sqrt(c)[:, None]
        self.C = C
        sqc = np.sqrt(c.max()) if c.size else 0.0
        cnorm = float(abs(Cs).sum(axis=1).max()) if C.shape[0] else 0.0
        tiny = np.finfo(float).tiny
        self.tol_touch = max(1e-12 * sqc * cnorm * _abs_max(dms.shapes), tiny)
        self.tol_jordan = max(1e-12 * sqc * cnorm * (np.abs(dms.jordan_shapes).max() if dms.n_jordan else 0.0),
                              tiny)

    def apply(self, X: np.ndarray, cols) -> np.ndarray:
        """``sqrt(c) C X[:, cols]`` (n_d, len(cols)), reading only the damped rows of X."""
        return self.sq * _matmul(self.C_sub, X[np.ix_(self.dof, cols)])


def _dampers_state(dms: DampedModalSet, ref: _DamperRows, cols: np.ndarray, jordan: bool, shared: bool = False,
                   say=lambda line: None) -> dict:
    """The dampers on the entries ``cols`` of ``dms`` (and its Jordan modes if ``jordan``):
    the touched/untouched split, the Jordan split, the state layout, ``E2`` and
    ``G = E2^-1 F`` (in shared memory if ``shared``, for :func:`_geev_many`); the
    eigen-solve and the shapes follow in :func:`_dampers_modes`."""
    sym = dms.is_symmetric
    sq, C = ref.sq, ref.C
    Bu = ref.apply(dms.shapes, cols)
    Bw = Bu if sym else ref.apply(dms.left_shapes, cols)
    touched = (np.abs(Bu).max(axis=0, initial=0.0) > ref.tol_touch) | (np.abs(Bw).max(axis=0, initial=0.0)
                                                                         > ref.tol_touch)
    entries_t, entries_p = cols[touched], cols[~touched]
    Bu, Bw = Bu[:, touched], (None if sym else Bw[:, touched])

    jU_t, jW_t, js_t = [], [], []
    jU_p, jW_p, js_p = [], [], []
    for sg in (np.unique(dms.jordan_sigma) if jordan else []):
        idx = np.flatnonzero(dms.jordan_sigma == sg)
        PhiJ, PsiJ = dms.jordan_shapes[:, idx], dms.jordan_left[:, idx]
        B = sq * _matmul(C, PhiJ)
        if not sym:
            B = np.vstack([B, sq * _matmul(C, PsiJ)])
        if B.size:   # economy SVD (U would be n_dampers^2), V completed to a square basis
            _, s, vh = sla.svd(B, full_matrices=False)
            if vh.shape[0] < idx.size:
                vh = sla.qr(vh.T, mode="full")[0].T if vh.shape[0] else np.eye(idx.size)
        else:
            s, vh = np.zeros(0), np.eye(idx.size)
        nt = int(np.count_nonzero(s > ref.tol_jordan))
        V = vh.T  # orthogonal: right rotated by V, left by V^-T = V
        for store_U, store_W, store_s, vcols in ((jU_t, jW_t, js_t, V[:, :nt]), (jU_p, jW_p, js_p, V[:, nt:])):
            if vcols.shape[1]:
                store_U.append(PhiJ @ vcols)
                store_W.append(PsiJ @ vcols)
                store_s.append(np.full(vcols.shape[1], sg))

    def _cat(lst, n=dms.ndof):
        return np.hstack(lst) if lst else np.zeros((n, 0))

    JU_t, JW_t = _cat(jU_t), _cat(jW_t)
    Js_t = np.concatenate(js_t) if js_t else np.zeros(0)
    lay = _StateLayout(dms, entries_t, Js_t)
    m = lay.m
    health = {"n_dampers": int(sq.size), "modes_in": int(cols.size), "jordan_in": int(dms.n_jordan if jordan else 0),
              "entries_passed_through": int(entries_p.size), "state_size": int(m)}
    prep = {"lay": lay, "entries_t": entries_t, "JU_t": JU_t, "JW_t": JW_t, "E2": None, "G": None,
            "Finv": None, "health": health}
    if m:
        t0 = time.perf_counter()
        Bur = lay.real(Bu, sq * _matmul(C, JU_t) if Js_t.size else None, "u")
        Bwr = Bur if sym else lay.real(Bw, sq * _matmul(C, JW_t) if Js_t.size else None, "w")
        del Bu, Bw
        E2 = Bwr.T @ Bur
        del Bur, Bwr
        Ec = lay.E.tocoo()
        E2[Ec.row, Ec.col] += Ec.data
        prep["E2"] = E2
        prep["G"], prep["Finv"] = _pencil_matrix(E2, lay.F, out=_shared_empty((m, m)) if shared else None)
        say(f"  state matrix of size {m} ({entries_t.size} touched entries, {entries_p.size} passed through) "
            f"and {'E2^-1 F' if prep['Finv'] is None else 'F^-1 E2'}: {time.perf_counter() - t0:.1f} s")
    else:
        health["orthogonality_error"] = 0.0
    JU_p, JW_p = _cat(jU_p), _cat(jW_p)
    Js_p = np.concatenate(js_p) if js_p else np.zeros(0)
    health.update(n_jordan=int(Js_p.size), n_jordan_touched=int(Js_t.size))
    prep.update(passed=entries_p, JU=JU_p, JW=JW_p, Js=Js_p)
    return prep


def _dampers_modes(dms: DampedModalSet, prep: dict, eig: list | None, rows: np.ndarray,
                   say=lambda line: None, mirror=None) -> dict:
    """:func:`_dampers_state`'s class finished from its ``dgeev`` ``eig`` (None when no
    state is touched): new eigenvalues and shapes on ``rows``. ``prep``'s matrices are
    released."""
    sym = dms.is_symmetric
    lay, health = prep["lay"], prep["health"]
    E2, prep["E2"] = prep["E2"], None
    if isinstance(E2, str):          # spilled by add_dampers(workers > 1)
        E2 = np.load(E2, allow_pickle=False)
    if eig is not None:
        lam_k, Xk, Yk, fac, h_pencil = _pencil_vectors(E2, lay.F, sym, eig, prep["Finv"], say=say)
        del E2
        health.update(h_pencil)
        t0 = time.perf_counter()
        fill = None if mirror is None else mirror[0].fill(rows, mirror[1])
        U_new = _shapes_on_rows(dms.shapes, prep["JU_t"], rows, prep["entries_t"], lay, Xk, "u", fill=fill)
        U_new *= fac
        del Xk
        W_new = None
        if not sym:
            W_new = _shapes_on_rows(dms.left_shapes, prep["JW_t"], rows, prep["entries_t"], lay, Yk, "w", fill=fill)
            W_new *= fac
        del Yk
        say(f"  shapes on {rows.size} DOFs{'' if fill is None else f' ({fill[0].size} formed, the rest mirrored)'}: "
            f"{time.perf_counter() - t0:.1f} s")
    else:
        lam_k = np.zeros(0, complex)
        U_new = np.zeros((rows.size, 0), complex)
        W_new = None if sym else np.zeros((rows.size, 0), complex)
    health["modes_kept"] = int(lam_k.size + prep["passed"].size)
    return {"lam": lam_k, "U": U_new, "W": W_new, "passed": prep["passed"], "JU": prep["JU"], "JW": prep["JW"],
            "Js": prep["Js"], "health": health}


def _shapes_on_rows(S: np.ndarray, SJ: np.ndarray, rows: np.ndarray, entries: np.ndarray, lay: _StateLayout,
                    X: np.ndarray, side: str, chunk: int = 2048, fill=None) -> np.ndarray:
    """``U_r X`` on the DOFs ``rows`` (``U_r`` the real basis of ``lay`` from the entry
    shapes ``S`` and Jordan shapes ``SJ``), formed in row blocks. With ``fill =
    (formed, other, source, factor)`` (positions in ``rows``, :meth:`_MirrorHalf.fill`)
    only the rows ``formed`` are formed; ``out[other] = factor * out[source]``."""
    out = np.empty((rows.size, X.shape[1]), complex)
    Xr, Xi = np.ascontiguousarray(X.real), np.ascontiguousarray(X.imag)   # once, not per row block
    at = np.arange(rows.size) if fill is None else fill[0]
    for r in range(0, at.size, chunk):
        pos = at[r:r + chunk]
        rc = rows[pos]
        B = lay.real(S[np.ix_(rc, entries)], SJ[rc] if SJ.shape[1] else None, side)
        out.real[pos] = B @ Xr
        out.imag[pos] = B @ Xi
    if fill is not None:
        _, other, source, factor = fill
        for r in range(0, other.size, chunk):
            out[other[r:r + chunk]] = factor[r:r + chunk, None] * out[source[r:r + chunk]]
    return out


class _MirrorHalf:
    """The dampers and kept rows of :func:`add_dampers` on one DOF of each mirror pair.

    ``C``, ``c``: the dampers merged per DOF (a DOF's coefficients summed: the same
    damping matrix ``C^T diag(c) C``), those on a DOF ``d <= perm[d]`` kept, a pair's
    coefficient doubled (its partner's term equals its own: ``u[perm d] = p sign[d]
    u[d]``, squared). ``row_fill``: the kept rows formed (``d <= perm[d]``) and the
    others' sources, :func:`_mirror_fill`.
    """

    def __init__(self, C, c: np.ndarray, rows: np.ndarray, mirror, ndof: int):
        perm, sign = (np.asarray(a) for a in mirror)
        if perm.shape != (ndof,) or sign.shape != (ndof,) or not np.array_equal(np.sort(perm), np.arange(ndof)):
            raise ValueError(f"mirror must be (perm, sign), a permutation of the {ndof} DOFs and their signs")
        self.perm, self.sign = perm.astype(np.int64), sign.astype(float)
        Cs = sp.csr_matrix(C)
        Cs.eliminate_zeros()
        if np.any(np.diff(Cs.indptr) != 1) or np.any(Cs.data != 1.0):
            raise ValueError("mirror: the dampers must be selection rows (one DOF to ground per row, entry 1)")
        dof_all = Cs.indices.astype(np.int64)
        dof = np.unique(dof_all)
        c_dof = np.zeros(ndof)
        np.add.at(c_dof, dof_all, c)
        pd = self.perm[dof]
        scale = max(float(c_dof.max(initial=0.0)), np.finfo(float).tiny)
        if not np.array_equal(np.isin(pd, dof), np.ones(dof.size, bool)) or np.abs(
                c_dof[pd] - c_dof[dof]).max(initial=0.0) > 1e-12 * scale:
            raise ValueError("mirror: the dampers' DOFs and coefficients are not mapped onto themselves")
        rep = dof <= pd
        d_rep = dof[rep]
        weight = np.where(d_rep == self.perm[d_rep], 1.0, 2.0)
        self.C = sp.csr_matrix((np.ones(d_rep.size), (np.arange(d_rep.size), d_rep)), shape=(d_rep.size, ndof))
        self.c = c_dof[d_rep] * weight
        self.row_fill = _mirror_fill(rows, (self.perm, self.sign), ndof, "mirror")

    def fill(self, rows: np.ndarray, parity: int):
        """``(formed, other, source, factor)`` for :func:`_shapes_on_rows` for a class of
        mirror parity ``parity``."""
        formed, other, source, sign = self.row_fill
        return formed, other, source, parity * sign


def _assemble_dampers(dms: DampedModalSet, parts: list, rows: np.ndarray, C, c, health: dict,
                      n_classes: int | None) -> DampedModalSet:
    """The parts' new and passed-through entries, ordered by ``|lambda|``, placed in one
    allocation per basis (each part's arrays freed once placed)."""
    sym = dms.is_symmetric
    lam = np.concatenate([np.concatenate([p["lam"], dms.eigenvalues[p["passed"]]]) for p in parts])
    order = np.argsort(np.abs(lam), kind="stable")
    pos = np.empty(lam.size, np.int64)
    pos[order] = np.arange(lam.size)
    U_out = np.empty((rows.size, lam.size), complex)
    W_out = None if sym else np.empty((rows.size, lam.size), complex)
    at = 0
    for p in parts:
        k, kp = p["lam"].size, p["passed"].size
        U_out[:, pos[at:at + k]] = p["U"]
        if not sym:
            W_out[:, pos[at:at + k]] = p["W"]
        p["U"] = p["W"] = None
        if kp:
            U_out[:, pos[at + k:at + k + kp]] = dms.shapes[np.ix_(rows, p["passed"])]
            if not sym:
                W_out[:, pos[at + k:at + k + kp]] = dms.left_shapes[np.ix_(rows, p["passed"])]
        at += k + kp
    JU_p = np.hstack([p["JU"] for p in parts])[rows]
    JW_p = np.hstack([p["JW"] for p in parts])[rows]
    Js_p = np.concatenate([p["Js"] for p in parts])
    health = dict(health, modes_kept=int(lam.size), n_real_eigenvalues=int(np.count_nonzero(lam.imag == 0)))
    if rows.size != dms.ndof:
        health["dofs_kept"] = int(rows.size)
    attrs = {k: v for k, v in dms.attrs.items() if k not in ("provenance", "health")}
    attrs["provenance"] = {"operation": "add_dampers", "n_dampers": int(c.size),
                           "c_sum_N_s_m": float(c.sum()), "c_min_N_s_m": float(c.min()) if c.size else None,
                           "c_max_N_s_m": float(c.max()) if c.size else None,
                           "dampers_fingerprint": _fingerprint(C, c),
                           "input": dms.attrs.get("provenance", {})}
    if n_classes is not None:
        attrs["provenance"]["classes"] = n_classes
    attrs["health"] = health
    fields = dict(coords=dms.coords, component=dms.component, mass_kg=dms.mass_kg, groups=dms.groups)
    if rows.size != dms.ndof:
        fields = subset_dof_fields(fields, rows, dms.ndof)
    return dms.replace(eigenvalues=lam[order], shapes=U_out, left_shapes=W_out,
                       jordan_shapes=JU_p, jordan_left_shapes=None if sym else JW_p, jordan_sigma=Js_p,
                       attrs=attrs, **fields)
