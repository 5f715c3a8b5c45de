"""Shift-invert Krylov methods: the k eigenpairs of an operator nearest a shift.

Each method takes ``solve(b, trans)``, which applies ``(A - sigma I)^-1`` (``trans="N"``)
or its transpose (``"T"``) to a vector or a block, and returns the k eigenpairs of
``A`` nearest ``sigma``: ARPACK (:func:`krylov_arpack`), block Arnoldi
(:func:`krylov_block`) and Krylov-Schur (:func:`krylov_schur`), by name in
:data:`KRYLOV`. The spectrum slicer of :mod:`railvib.eigen` runs one per slice and side
(:func:`run_krylov`).
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

log = logging.getLogger(__name__)

__all__ = ["KRYLOV", "run_krylov", "krylov_arpack", "krylov_block", "krylov_schur"]


def krylov_arpack(solve, n: int, sigma: float, k: int, trans: str, tol: float = 1e-10):
    """The k eigenpairs nearest ``sigma`` of the operator whose shift-inverse is ``solve``.

    Shift-invert ARPACK with ``ncv = 1.5 k + 20`` Lanczos vectors: measured on a thesis
    layer-1 class (8,892 DOFs, k = 400, one thread), 17.3 s against 20.0 s with
    ``2 k + 20``: a restart costs fewer solves than the longer orthogonalisation saves.
    """
    op = spla.LinearOperator((n, n), matvec=lambda b: solve(b, trans), dtype=float)
    dummy = spla.LinearOperator((n, n), matvec=lambda b: b, dtype=float)   # only OPinv is used
    ncv = min(n - 1, max(int(1.5 * k) + 20, k + 2))
    v0 = solve(np.ones(n) + np.linspace(0.0, 1.0, n), trans)   # deterministic start, in the operator's range
    lam, vec = spla.eigs(dummy, k=k, sigma=sigma, OPinv=op, which="LM", tol=tol, ncv=ncv, v0=v0)
    return lam, vec


def krylov_block(solve, n: int, sigma: float, k: int, trans: str, tol: float = 1e-10,
                  block: int = 32, seed: int = 0):
    """Block shift-invert Arnoldi: the k eigenpairs nearest ``sigma``.

    ``solve(B, trans)`` applies ``(A - sigma I)^-1`` (or its transpose) to a block
    of ``block`` vectors at once, which is what pays where one solve is a pass over
    dense constraint rows (:func:`railvib.reduce.constrained_modes`): a block costs
    about what one vector costs. The basis is orthogonalised by two passes of block
    classical Gram-Schmidt (BLAS 3). Ritz pairs of the block Hessenberg matrix are
    accepted by their residual ``|H_(j+1,j) s_last| <= tol |theta|``; the basis grows
    until the ``k`` Ritz values of largest ``|theta|`` have all converged, with no
    unconverged one among them. The start block is seeded (``seed``): no hidden
    randomness.
    """
    # a block much wider than k/12 leaves the Krylov polynomial too low a degree
    # (k = 60 with 32-wide blocks: 38 of 60 converged in 416 vectors)
    block = int(max(1, min(block, k // 12, (n - k) // 4)))
    max_dim = int(min(n - block, 5 * k + 4 * block)) // block * block
    if max_dim < k + block:
        raise ValueError(f"block Arnoldi: k = {k} eigenpairs need more than the {n} unknowns allow")
    rng = np.random.default_rng(seed)
    V = np.zeros((n, max_dim + block), order="F")
    H = np.zeros((max_dim + block, max_dim))
    V[:, :block] = np.linalg.qr(solve(rng.standard_normal((n, block)), trans))[0]
    c, next_check = 0, int(1.5 * k)
    while True:
        W = solve(V[:, c:c + block], trans)
        cc = c + block
        for _ in range(2):
            h = V[:, :cc].T @ W
            W -= V[:, :cc] @ h
            H[:cc, c:cc] += h
        Q, R = np.linalg.qr(W)
        small = np.abs(np.diag(R)) <= 1e-13 * max(np.abs(R).max(), 1e-300)
        if np.any(small):       # an invariant subspace was found: continue with fresh directions
            Z = rng.standard_normal((n, int(small.sum())))
            for _ in range(2):
                Z -= V[:, :cc] @ (V[:, :cc].T @ Z)
                Z -= Q[:, ~small] @ (Q[:, ~small].T @ Z)
            Q[:, small] = np.linalg.qr(Z)[0]
            R[small, :] = 0.0
        V[:, cc:cc + block] = Q
        H[cc:cc + block, c:cc] = R
        c = cc
        if c < next_check and c < max_dim:
            continue
        theta, S = sla.eig(H[:c, :c], check_finite=False)
        res = np.linalg.norm(H[c:c + block, c - block:c] @ S[c - block:c, :], axis=0)
        conv = res <= tol * np.abs(theta)
        order = np.argsort(-np.abs(theta), kind="stable")
        bad = np.flatnonzero(~conv[order])
        prefix = int(bad[0]) if bad.size else c
        if prefix >= k:
            sel = order[:k]
            return sigma + 1.0 / theta[sel], V[:, :c] @ S[:, sel]
        if c >= max_dim:
            raise RuntimeError(f"block Arnoldi at sigma = {sigma:.6g}: only {prefix} of {k} eigenpairs "
                               f"converged in {c} basis vectors")
        # the converged prefix grows at least linearly with the basis: aim a little past k
        rate = max(prefix, 1) / c
        next_check = c + max(block, int(min(0.2 * c, 1.05 * (k - prefix) / max(rate, 0.25)) // block * block))


def krylov_schur(solve, n: int, sigma: float, k: int, trans: str, tol: float = 1e-10, max_restarts: int = 200):
    """Shift-invert Krylov-Schur (Stewart 2001): the k eigenpairs nearest ``sigma``.

    The same problem and basis size as :func:`krylov_arpack` (``ncv = 1.5 k + 20``
    Arnoldi vectors, the same deterministic start vector, Ritz pairs accepted when
    their residual ``|b^T s| <= tol |theta|``), written with numpy so that every
    heavy step is a BLAS call that releases the GIL: classical Gram-Schmidt with a
    second pass when the first loses more than 30 % of the norm (DGKS, as ARPACK),
    and a restart that keeps the ``k + (ncv - k) / 4`` wanted Schur vectors by one
    matrix product (BLAS 3) after an ordered real Schur form of the small matrix.
    Slices solved at once (:func:`railvib.eigen.solve_round`) then run their Krylov work in
    parallel, where scipy's ARPACK holds the GIL: measured on the synthetic problem
    of benchmarks/fix_band_thesis.py (23,500 modes, 1,570 rows, 16 slices of k =
    200), one BLAS thread: CPU time / wall time 1.03 with ARPACK.

    The band solver's default (:data:`railvib.bandsolve.BAND_KRYLOV`). A first trial on
    the thesis fixing (2026-12-18) had its runs miss eigenvalues in every slice: the
    batched solves split over two threads called scipy's ``lu_solve``, whose OpenBLAS
    ``getrs`` is not thread-safe (:data:`railvib.bandsolve.GETRS_LOCK`); the slice's
    right/left check caught it (:class:`railvib.eigen.SliceMismatch`; the round then solves the
    slice again by ARPACK).

    Raises RuntimeError if the k wanted pairs have not converged after
    ``max_restarts`` restarts (:func:`run_krylov` then falls back to ARPACK).
    """
    m = int(min(n - 1, max(int(1.5 * k) + 20, k + 2)))
    if k >= m:
        raise ValueError(f"Krylov-Schur: k = {k} eigenpairs need more than the {n} unknowns allow")
    keep = int(min(m - 1, k + (m - k) // 4))
    V = np.zeros((n, m + 1), order="F")
    H = np.zeros((m + 1, m))
    v = solve(np.ones(n) + np.linspace(0.0, 1.0, n), trans)
    V[:, 0] = v / np.linalg.norm(v)
    rng = None
    j0 = 0
    # convergence is checked on the full basis only, as ARPACK does: checked every few
    # steps inside a cycle (from k + (m - k) / 2 vectors), a left run on the thesis fixing
    # stopped with 21 of the k nearest eigenvalues missing from its converged set
    # (2026-12-18; the slice's right/left check caught it)
    for restart in range(max_restarts + 1):
        for j in range(j0, m):
            w = solve(V[:, j], trans)
            Vj = V[:, :j + 1]
            norm0 = np.linalg.norm(w)
            h = Vj.T @ w
            w -= Vj @ h
            nrm = np.linalg.norm(w)
            if nrm < 0.717 * norm0:        # DGKS: one more pass
                h2 = Vj.T @ w
                w -= Vj @ h2
                h += h2
                nrm = np.linalg.norm(w)
            H[:j + 1, j] = h
            if nrm <= 1e-14 * max(norm0, 1e-300):   # invariant subspace: continue with a fresh direction
                rng = rng or np.random.default_rng(j)
                w = rng.standard_normal(n)
                for _ in range(2):
                    w -= Vj @ (Vj.T @ w)
                H[j + 1, j] = 0.0
                V[:, j + 1] = w / np.linalg.norm(w)
            else:
                H[j + 1, j] = nrm
                V[:, j + 1] = w / nrm
        Hm = H[:m, :m]
        b = H[m, :m].copy()
        theta, S = sla.eig(Hm, check_finite=False)
        order = np.argsort(-np.abs(theta), kind="stable")
        res = np.abs(b @ S)
        kk = k
        if theta[order[kk - 1]].imag != 0 and abs(theta[order[kk]] - np.conj(theta[order[kk - 1]])) \
                <= 1e-12 * abs(theta[order[0]]):
            kk += 1                       # the k-th is one of a conjugate pair: return both
        want = order[:kk]
        if np.all(res[want] <= tol * np.abs(theta[want])):
            x = np.empty((n, kk), complex)
            x.real = V[:, :m] @ S[:, want].real
            x.imag = V[:, :m] @ S[:, want].imag
            x /= np.linalg.norm(x, axis=0)
            return sigma + 1.0 / theta[want], x
        if restart == max_restarts:
            break
        mags = np.abs(theta[order])
        p = keep
        p_max = m - max(2, (m - k) // 8)      # every restart adds at least (m - k) / 8 vectors
        for _attempt in range(8):
            while p < p_max and mags[p - 1] - mags[p] <= 1e-10 * mags[p - 1]:   # keep a pair whole
                p += 1
            tau = 0.5 * (mags[p - 1] + mags[p])
            try:   # LAPACK gees refuses a reordering that round-off moved across tau
                T, Z, sdim = sla.schur(Hm, output="real", sort=lambda re, im: re * re + im * im > tau * tau,
                                       check_finite=False)
                break
            except np.linalg.LinAlgError:
                p += 1
        else:
            raise RuntimeError(f"Krylov-Schur at sigma = {sigma:.6g}: the Schur form could not be reordered")
        p = int(sdim)
        V[:, :p] = V[:, :m] @ Z[:, :p]
        V[:, p] = V[:, m]
        H[:] = 0.0
        H[:p, :p] = T[:p, :p]
        H[p, :p] = b @ Z[:, :p]
        j0 = p
    raise RuntimeError(f"Krylov-Schur at sigma = {sigma:.6g}: {k} eigenpairs not converged after "
                       f"{max_restarts} restarts")


KRYLOV = {"arpack": krylov_arpack, "block": krylov_block, "schur": krylov_schur}


def run_krylov(krylov: str, solve, n: int, sigma: float, k: int, trans: str, tol: float):
    """The Krylov method named, falling back to ARPACK (whose restarts converge) when
    block Arnoldi does not converge in its basis."""
    try:
        return KRYLOV[krylov](solve, n, sigma, k, trans, tol)
    except RuntimeError as err:
        if krylov == "arpack":
            raise
        log.warning("%s; ARPACK used for this slice", err)
        return krylov_arpack(solve, n, sigma, k, trans, tol)
