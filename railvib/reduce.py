"""Constrained reduction of undamped modal sets: scale, couple, fix and join.

Implements thesis Ch. 3 (Secs. 3.7-3.8, 3.10-3.11) as read in docs/modal.md (left
shapes of a non-symmetric operator: docs/wafda.md). Every operation takes modal sets
and returns a NEW object; nothing is modified in place.

Coordinates and conventions
---------------------------
A :class:`~railvib.modalset.ModalSet` holds right shapes ``Phi`` and (for a
non-symmetric operator) left shapes ``Psi`` with ``Psi^T M Phi = I`` and
``Psi^T K Phi = Lambda = diag(omega^2)``; the modal equations are
``q'' + Lambda q = Psi^T F``, ``u = Phi q``.

Constraints (``couple``, ``fix``, ``join``)
    A linear constraint ``C u = 0`` on the kept DOFs becomes ``S q = 0`` with
    ``S = C Phi``. We never partition ``S`` (the ``S_d^-1`` of Eq. 144 is fragile,
    Sec. 3.10); instead the admissible modal coordinates are ``q = T p`` with
    ``T`` an orthonormal basis of ``null(S)`` from an SVD. The rank enforced is
    the number of singular values ``s_i > rank_rtol * s_max`` (default
    :data:`railvib.constraint.RANK_RTOL` = 1e-9: far above round-off of redundant
    constraints, ~1e-16 * n, and far below any constraint that still carries
    information; the ratios found are reported in ``attrs["health"]``).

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
    of ``C Psi``. Large problems are solved for their band only
    (:mod:`railvib.bandsolve`).

Scaling: dense ``couple``/``fix`` cost O(n^3) time and ~3 n^2 * 8 bytes for n
retained input modes.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from railvib._checks import instance_of, positive
from railvib.bandsolve import bordered_band
from railvib.constraint import (RANK_RTOL, as_constraint, check_classes, fingerprint, matmul, merge_class_health,
                                null_space, pair_inputs, row_basis, sv_health)
from railvib.mirror import check_parities, class_rows, mirror_fill, row_mirror
from railvib.modalset import DampedModalSet, ModalSet, SpectrumWarning, TruncationWarning, dof_subset, subset_groups

__all__ = ["scale", "couple", "fix", "join", "constrained_modes", "constrained_by_class", "BAND_MARGIN",
           "ZERO_RTOL", "IMAG_RTOL", "REALIFY_WARN_RTOL", "DENSE_REDUCED_LIMIT"]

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


def _warn_band(ms: ModalSet, f_max: float, name: str) -> float:
    top = float(ms.freq_hz.max()) if ms.n_modes else 0.0
    if top < BAND_MARGIN * f_max:
        warnings.warn(
            f"{name}: highest retained input mode {top:.6g} Hz < {BAND_MARGIN} * f_max = "
            f"{BAND_MARGIN * f_max:.6g} Hz; modal truncation will bias the result near f_max",
            TruncationWarning, stacklevel=3)
    return top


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


def _weighted_gram(L: np.ndarray, w: np.ndarray, X: np.ndarray, chunk: int = 512) -> np.ndarray:
    """``L^T diag(w) X`` in column chunks (no temporary of the size of ``X``)."""
    out = np.empty((L.shape[1], X.shape[1]))
    for c in range(0, X.shape[1], chunk):
        out[:, c:c + chunk] = L.T @ (w[:, None] * X[:, c:c + chunk])
    return out


#: Reduced problems with more input modes than this (and a band well inside the
#: spectrum) are solved by :func:`bordered_band` instead of a dense ``dgeev``.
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


def constrained_modes(omega2, S_r, S_l, w2_max, rank_rtol, complex_pairs: str = "realify",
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
        "band": :func:`bordered_band` (shift-invert Arnoldi on the bordered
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
        R_r, rank, s_r = row_basis(S_r, rank_rtol)
        health["constraint_rank"] = int(rank)
        health.update(sv_health(s_r, rank))
        if S_l is None:
            R_l, s_l = R_r, s_r
        else:
            R_l, _, s_l = row_basis(S_l, rank_rtol, rank=rank)
            health.update(sv_health(s_l, rank, prefix="left_"))
            left_rank = int(np.count_nonzero(s_l > rank_rtol * s_l[0])) if s_l.size and s_l[0] > 0 else 0
            health["left_constraint_rank"] = left_rank
        k0 = n_band_in + 20   # constrained eigenvalues interlace above the free ones
        band, h_band = bordered_band(omega2, R_r, R_l, w2_max, k0, S_l is None, say=progress)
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
        Tr, rank, s_r_full = null_space(S_r, rank_rtol)
        health["constraint_rank"] = int(rank)
        health.update(sv_health(s_r_full, rank))
        if S_l is not None:
            Tl, _, s_l = null_space(S_l, rank_rtol, rank=rank)
            health.update(sv_health(s_l, rank, prefix="left_"))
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
    """Finish :func:`constrained_modes` from sliced right/left eigenpairs (non-symmetric).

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




def constrained_by_class(omega2, S_r, S_l, w2_max, rank_rtol, complex_pairs, method, progress, labels,
                          form=None, rows_of=None):
    """:func:`constrained_modes` per symmetry class, merged (ascending eigenvalues).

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
        w2_c, Qr_c, Ql_c, h_c = constrained_modes(omega2[idx], sub(S_r), None if S_l is None else sub(S_l),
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
    return w2[order], Qr, Ql, merge_class_health(per_class)


def _stacked_shapes(bases: list, rows: list, mode_off: np.ndarray, idx: np.ndarray, Q: np.ndarray,
                    chunk: int = 2048, fill=None) -> np.ndarray:
    """``Phi_stacked[keep, idx] @ Q`` for block-diagonal stacked sets: set i's shapes
    ``bases[i]`` on its kept rows ``rows[i]``, its modes ``mode_off[i]:mode_off[i+1]``.
    Formed in row blocks; the result is (sum of rows, Q.shape[1]). With ``fill`` (per
    set ``(formed, other, source, factor)``, positions in ``rows[i]``,
    :func:`mirror_fill` times the class parity) only the rows ``formed`` are formed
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
    instance_of(ms, ModalSet, "ms")
    a = positive(E_ratio, "E_ratio", "(dimensionless)")
    b = positive(rho_ratio, "rho_ratio", "(dimensionless)")
    sb = np.sqrt(b)
    attrs = ms.derived_attrs({"operation": "scale", "E_ratio": a, "rho_ratio": b, "input": ms.provenance},
                             dict(ms.attrs.get("health", {}), modes_kept=int(ms.n_modes)))
    return ms.replace(freq_hz=ms.freq_hz * np.sqrt(a / b), shapes=ms.shapes / sb,
                      left_shapes=None if ms.left_shapes is None else ms.left_shapes / sb,
                      mass_kg=None if ms.mass_kg is None else ms.mass_kg * b, attrs=attrs)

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
        See :func:`constrained_modes` ("realify" complex pairs of the reduced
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
    f_max, rank_rtol, Ca, Cb = pair_inputs(a, b, Ca, Cb, f_max, rank_rtol, names, ModalSet)
    top_a = _warn_band(a, f_max, "couple: a")
    top_b = _warn_band(b, f_max, "couple: b")

    na = a.n_modes
    omega2 = np.concatenate([a.omega_rad_s ** 2, b.omega_rad_s ** 2])
    S_r = np.hstack([matmul(Ca, a.shapes), -matmul(Cb, b.shapes)])
    symmetric = a.is_symmetric and b.is_symmetric
    S_l = None if symmetric else np.hstack([matmul(Ca, a.left), -matmul(Cb, b.left)])
    w2max = (2.0 * np.pi * f_max) ** 2
    w2, Qr, Ql, health = constrained_modes(omega2, S_r, S_l, w2max, rank_rtol, complex_pairs, method, progress)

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
                            "constraint_fingerprint": fingerprint(Ca, Cb),
                            "inputs": [a.provenance, b.provenance]},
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
        Constraint rows; a selection matrix (see :func:`railvib.constraint.selection_matrix`) fixes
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
    instance_of(ms, ModalSet, "ms")
    f_max = positive(f_max, "f_max", "Hz")
    rank_rtol = positive(rank_rtol, "rank_rtol", "(relative)")
    C = as_constraint(C, "C", ms.ndof)
    top = _warn_band(ms, f_max, "fix")
    omega2 = ms.omega_rad_s ** 2
    S_r = matmul(C, ms.shapes)
    S_l = None if ms.is_symmetric else matmul(C, ms.left_shapes)
    w2, Qr, Ql, health = constrained_modes(omega2, S_r, S_l, (2.0 * np.pi * f_max) ** 2, rank_rtol,
                                            complex_pairs, method, progress)
    health.update(max_input_freq_hz=top, symmetric=bool(ms.is_symmetric))
    attrs = ms.derived_attrs({"operation": "fix", "f_max_hz": f_max, "n_constraints": int(C.shape[0]),
                              "rank_rtol": rank_rtol, "constraint_fingerprint": fingerprint(C),
                              "input": ms.provenance}, health)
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
        instance_of(ms, ModalSet, f"sets[{i}]")
    names = list(names) if names is not None else [f"s{i}" for i in range(len(sets))]
    if (len(names) != len(sets) or len(set(names)) != len(names)
            or not all(isinstance(x, str) and x and "/" not in x and ":" not in x for x in names)):
        raise ValueError(f"names must be {len(sets)} distinct non-empty strings without '/' or ':'; got {names!r}")
    f_max = positive(f_max, "f_max", "Hz")
    rank_rtol = positive(rank_rtol, "rank_rtol", "(relative)")
    ndofs = [ms.ndof for ms in sets]
    offsets = np.concatenate([[0], np.cumsum(ndofs)]).astype(int)
    C = as_constraint(C, "C", int(offsets[-1]))
    tops = [_warn_band(ms, f_max, f"join: {nm}") for ms, nm in zip(sets, names)]
    symmetric = all(ms.is_symmetric for ms in sets)
    C = sp.csc_matrix(C) if sp.issparse(C) else np.asarray(C)
    blocks = [C[:, offsets[i]:offsets[i + 1]] for i in range(len(sets))]
    S_r = np.hstack([matmul(b, ms.shapes) for b, ms in zip(blocks, sets)])
    S_l = None if symmetric else np.hstack([matmul(b, ms.left) for b, ms in zip(blocks, sets)])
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
        lab = check_parities(check_classes(classes, omega2.size, "classes"))
        fills = [mirror_fill(r, mp, ms.ndof, f"mirror[{i}]") for i, (r, mp, ms) in enumerate(zip(rows, mirror, sets))]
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
        w2, Qr, Ql, health = constrained_modes(omega2, S_r, S_l, (2.0 * np.pi * f_max) ** 2, rank_rtol,
                                                complex_pairs, method, progress)
        every = np.arange(omega2.size)
        shapes = form(every, Qr, "r")
        left = None if symmetric else form(every, Ql, "l")
    else:
        labels = check_classes(classes, omega2.size, "classes")
        w2, shapes, left, health = constrained_by_class(omega2, S_r, S_l, (2.0 * np.pi * f_max) ** 2, rank_rtol,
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
                            "complex_pairs": complex_pairs, "constraint_fingerprint": fingerprint(C),
                            "inputs": [ms.provenance for ms in sets]},
             "health": health}
    return ModalSet(freq_hz=_freq_from_w2(w2), shapes=shapes, left_shapes=left,
                    coords=np.vstack([ms.coords for ms in sets])[keep],
                    component=np.concatenate([ms.component for ms in sets])[keep],
                    groups=groups, mass_kg=mass, attrs=attrs)


