"""The damped state-space pencil in modal coordinates and its dense eigen-solution.

A :class:`~railvib.modalset.DampedModalSet`'s entries and Jordan modes are written in
a REAL first-order modal form ``E s' = F s + W_r^T f``, ``u = U_r s``
(:class:`StateLayout`, :func:`real_state_basis`): each conjugate pair rotated to real
coordinates, so that LAPACK ``dgeev`` returns real (overdamped) eigenvalues exactly
real and complex ones in exact conjugate pairs. Coupling and dampers change ``E`` and
``F`` (:mod:`railvib.damped`); the pencil ``F x = lambda E2 x`` is then solved here:
its standard matrix (:func:`pencil_matrix`), ``dgeev`` (:func:`geev`, several at once
in forked processes by :func:`geev_many`) and the normalised state vectors
(:func:`pencil_vectors`), or all three at once (:func:`pencil_modes`).

Scaling: a dense real eigenproblem of size m = 2 n (n damped entries), O(m^3) time
and ~6 m^2 * 8 bytes.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from railvib.modalset import DampedModalSet, SpectrumWarning

__all__ = ["StateLayout", "real_state_basis", "real_times_complex", "complex_eigvecs", "pencil_modes",
           "pencil_matrix", "pencil_vectors", "real_pencil_modes", "sparse_inverse", "geev", "geev_many",
           "shared_empty", "SpilledEig", "LEFT_FROM_F_MAX_COND", "BIORTH_LINK_TOL", "BIORTH_SPARSE_MAX"]


def _real_phase(v: np.ndarray) -> complex:
    """Unit complex p such that v * p is real (for v real up to one complex factor)."""
    if v.size == 0:
        return 1.0 + 0j
    z = v.reshape(-1)[np.argmax(np.abs(v))]
    return np.conj(z) / abs(z) if z != 0 else 1.0 + 0j


class StateLayout:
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


def real_state_basis(dms: DampedModalSet, entries: np.ndarray, jordan_U, jordan_W, jordan_sigma):
    """Real first-order modal form of the given entries and Jordan modes (:class:`StateLayout`).

    Returns ``Ur (ndof, m)``, ``Wr (ndof, m)`` (None if symmetric), ``E (m, m)``,
    ``F (m, m)`` (dense) with the modal equations ``E s' = F s + Wr^T f``, ``u = Ur s``.
    """
    lay = StateLayout(dms, entries, np.asarray(jordan_sigma, float))
    Ur = lay.real(dms.shapes[:, entries], jordan_U, "u")
    Wr = None if dms.is_symmetric else lay.real(dms.left[:, entries], jordan_W, "w")
    return Ur, Wr, lay.E.toarray(), lay.F.toarray()


def real_times_complex(A, Z: np.ndarray) -> np.ndarray:
    """``A @ Z`` for real ``A`` (dense or sparse) and complex ``Z`` as two real products
    (numpy would promote a dense ``A`` to complex: twice the memory, four times the work)."""
    out = np.empty((A.shape[0], Z.shape[1]), complex)
    out.real = A @ np.ascontiguousarray(Z.real)
    out.imag = A @ np.ascontiguousarray(Z.imag)
    return out


def complex_eigvecs(w: np.ndarray, v: np.ndarray, idx: np.ndarray) -> np.ndarray:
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
    G = X.T @ real_times_complex(E, X)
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
#: (:func:`pencil_matrix`).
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
    ``F`` is singular or ill-conditioned (:func:`pencil_matrix`; else ``H = F^-1 E2``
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


def pencil_modes(E2, F, sym: bool, w_max: float | None = None, say=lambda line: None):
    """Damped modes of the real first-order modal form ``E2 s' = F s + Wr^T f``, in
    modal state coordinates.

    Real ``dgeev`` of ``H = F^-1 E2`` (eigenvalues ``1 / lambda``; ``F`` block
    diagonal, :func:`pencil_matrix`), or of ``G = E2^-1 F`` when ``F`` is singular or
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

    The three steps are also used apart (:func:`railvib.damped.add_dampers` solves the classes'
    ``dgeev`` at once in :func:`geev_many`): :func:`pencil_matrix`, :func:`geev`,
    :func:`pencil_vectors`.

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
    G, Finv = pencil_matrix(E2, F)
    eig = geev_many([G], sym, say=say)[0]
    del G
    return pencil_vectors(E2, F, sym, eig, Finv, w_max, say)


def sparse_inverse(F):
    """``F^-1`` (sparse, CSR) of the sparse block-diagonal modal ``F``
    (:class:`StateLayout`: blocks of 1 and 2 states) if its 1-norm condition number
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


def pencil_matrix(E2, F, out: np.ndarray | None = None, chunk: int = 1024) -> tuple:
    """The standard matrix of the pencil ``F x = lambda E2 x``, Fortran order, written
    into ``out`` if given (an F-ordered float array, e.g. shared with a forked worker,
    :func:`shared_empty`).

    ``H = F^-1 E2`` (eigenvalues ``1 / lambda``, the same right vectors) when ``F`` is
    sparse and well conditioned (:func:`sparse_inverse`): ``F`` is block diagonal, so
    that costs O(m^2), where ``G = E2^-1 F`` costs an LU factorisation and m
    triangular solves, 2.7 m^3 flops (``python benchmarks/pencil_matrix.py 8000``:
    1.29 s against 42.17 s on 2 cores at 2.0 GHz). Otherwise ``G`` (the LU factors are
    freed on return). Returns the matrix and ``F^-1`` (sparse) if it is ``H``, else None.
    """
    m = E2.shape[0]
    G = np.empty((m, m), order="F") if out is None else out
    Finv = sparse_inverse(F)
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


def geev(G: np.ndarray, sym: bool) -> list:
    """LAPACK ``dgeev`` of the real (m, m) ``G``, overwritten (F-ordered: in place).
    Returns the list ``[wr, wi, vl, vr]`` (``vl`` None when ``sym``), which
    :func:`pencil_vectors` empties as it uses it."""
    dgeev, = sla.get_lapack_funcs(("geev",), (G,))
    wr, wi, vl, vr, info = dgeev(G, compute_vl=int(not sym), compute_vr=1, lwork=_geev_lwork(G.shape[0], sym),
                                 overwrite_a=True)
    if info != 0:
        raise np.linalg.LinAlgError(f"dgeev failed (info = {info}) on the damped state matrix of size {G.shape[0]}")
    return [wr, wi, (None if sym else vl), vr]


def shared_empty(shape: tuple, order: str = "F") -> np.ndarray:
    """An uninitialised float64 array in anonymous shared memory (``MAP_SHARED``): a
    child forked after its creation writes into the parent's pages."""
    import mmap

    n = int(np.prod(shape))
    return np.ndarray(shape, dtype=float, buffer=mmap.mmap(-1, max(8 * n, 8)), order=order)


def _geev_child(G: np.ndarray, sym: bool, w_out: np.ndarray, path_vl: str, path_vr: str) -> None:
    """Forked worker of :func:`geev_many`: ``dgeev`` of the shared ``G`` on one BLAS
    thread; ``wr, wi, seconds, status`` into the shared ``w_out`` (status 0: done), the
    eigenvectors to the ``.npy`` files ``path_vr`` and ``path_vl``."""
    from threadpoolctl import threadpool_limits

    t0 = time.perf_counter()
    w_out[3, 0] = 1.0
    with threadpool_limits(limits=1):
        wr, wi, vl, vr = geev(G, sym)
    np.save(path_vr, vr, allow_pickle=False)
    del vr
    if vl is not None:
        np.save(path_vl, vl, allow_pickle=False)
    del vl
    w_out[0], w_out[1] = wr, wi
    w_out[2, 0] = time.perf_counter() - t0
    w_out[3, 0] = 0.0


class SpilledEig:
    """A worker's ``dgeev`` result: eigenvalues in memory, eigenvectors in ``.npy``
    files until :meth:`load` (which deletes the files)."""

    def __init__(self, wr: np.ndarray, wi: np.ndarray, path_vl: str | None, path_vr: str):
        self.wr, self.wi, self.path_vl, self.path_vr = wr, wi, path_vl, path_vr

    def load(self) -> list:
        """``[wr, wi, vl, vr]`` as :func:`geev` returns it (the files are deleted)."""
        import os

        out = [self.wr, self.wi, None, None]
        for j, path in ((2, self.path_vl), (3, self.path_vr)):
            if path is not None:
                out[j] = np.load(path, allow_pickle=False)
                os.remove(path)
        return out


#: The largest dense eigenproblem measured: both absorbing-boundary classes of the thesis
#: ground at once, one thread each, right and left vectors, the larger of size 11,392 in
#: 1,116 s (benchmarks/README.md, 2026-12-21): the log's estimate of a dgeev's duration.
GEEV_SIZE_THESIS, GEEV_SECONDS_THESIS = 11392, 1116.0


def _fmt_minutes(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 600 else f"{seconds / 60:.0f} min"


def geev_many(Gs: list, sym: bool, workers: int = 1, say=lambda line: None, spill_dir: str | None = None) -> list:
    """:func:`geev` of each matrix of ``Gs``, ``workers`` at a time.

    With ``workers > 1`` the matrices must be in shared memory (:func:`shared_empty`,
    F-ordered); each wave solves its first matrix in this process and the others in
    forked processes, each on one BLAS thread (``dgeev`` holds the GIL, and its two-
    thread speed-up is well below 2: ``python benchmarks/dampers_classes.py 1500``).
    A worker's eigenvectors are written to ``.npy`` files in ``spill_dir`` (then
    required), so that they do not occupy memory while the others are used. A wave of
    one uses all threads. ``Gs`` is emptied (each matrix is overwritten). Returns per
    matrix, in order, ``[wr, wi, vl, vr]`` or, for a worker's, a :class:`SpilledEig`.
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
        m_max = max(G.shape[0] for G in wave)
        say(f"  dgeev of size {', '.join(str(G.shape[0]) for G in wave)} started: expected about "
            f"{_fmt_minutes(GEEV_SECONDS_THESIS * (m_max / GEEV_SIZE_THESIS) ** 3)} (one thread each; the "
            f"thesis run's {GEEV_SECONDS_THESIS:.0f} s at {GEEV_SIZE_THESIS}, scaled as size^3)")
        if len(wave) == 1:
            out.append(geev(wave[0], sym))
            say(f"  dgeev of size {wave[0].shape[0]} ({'right' if sym else 'right and left'} vectors): "
                f"{time.perf_counter() - t0:.1f} s")
            continue
        if not all(isinstance(G.base, mmap.mmap) and G.flags.f_contiguous for G in wave[1:]):
            raise ValueError("geev_many with workers > 1 needs F-ordered matrices in shared memory "
                             "(shared_empty); a forked worker's writes to private memory would be lost")
        if spill_dir is None or not os.path.isdir(spill_dir):
            raise ValueError(f"geev_many with workers > 1 needs an existing spill_dir; got {spill_dir!r}")
        children = []
        for G in wave[1:]:
            m = G.shape[0]
            w = shared_empty((4, m), order="C")
            w[3, 0] = -1.0
            tag = f"{len(out) + len(children) + 1}_{os.getpid()}_{id(G)}"
            paths = (None if sym else os.path.join(spill_dir, f"vl_{tag}.npy"),
                     os.path.join(spill_dir, f"vr_{tag}.npy"))
            proc = mp.get_context("fork").Process(target=_geev_child, args=(G, sym, w, *paths), daemon=True)
            proc.start()
            children.append((G, w, paths, proc))
        try:
            with threadpool_limits(limits=1):
                first = geev(wave[0], sym)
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
            out.append(SpilledEig(w[0].copy(), w[1].copy(), *paths))
            lines.append(f"size {G.shape[0]} {w[2, 0]:.1f} s (worker)")
        del wave, children, G
        say(f"  dgeev ({'right' if sym else 'right and left'} vectors) of {len(lines)} of {n_all} matrices at once, "
            f"one BLAS thread each: {', '.join(lines)}; {time.perf_counter() - t0:.1f} s in all")
    return out


def pencil_vectors(E2, F, sym: bool, eig: list, Finv=None, w_max: float | None = None,
                    say=lambda line: None):
    """The eigenvalues and normalised state vectors of :func:`pencil_modes` from
    ``eig = [wr, wi, vl, vr]`` (:func:`geev`) of ``G = E2^-1 F`` or, if ``Finv``
    (``F^-1``, sparse, from :func:`pencil_matrix`) is given, of ``H = F^-1 E2``
    (eigenvalues ``mu = 1 / lambda``: a pair's ``Im mu > 0`` entry gives
    ``lambda = 1 / conj(mu)`` with the conjugate vectors).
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
    Xk = complex_eigvecs(mu, vr, idx)
    del vr
    if inverted:
        np.conj(Xk, out=Xk)
    if sym:
        Xk, max_cluster = _symmetric_normalise(Xk, E2)
        Yk = Xk
        health["max_degenerate_cluster"] = int(max_cluster)
        E2X = real_times_complex(E2, Xk)
        if inverted:   # the left vector of H is conj(F x): |F x| |x| / |x^T F x|, x^T F x = lambda
            cond = (np.linalg.norm(real_times_complex(F, Xk), axis=0) * np.linalg.norm(Xk, axis=0)
                    / np.maximum(np.abs(lam_k), np.finfo(float).tiny))
        else:          # the left vector of G is conj(E2 x): |E2 x| |x| / |x^T E2 x|, = |E2 x| |x|
            cond = np.linalg.norm(E2X, axis=0) * np.linalg.norm(Xk, axis=0)
    else:
        P = complex_eigvecs(mu, vl, idx)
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
        E2X = real_times_complex(E2, Xk)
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
    resid = real_times_complex(F, Xk)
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


def real_pencil_modes(E2, F, Ur, Wr, sym: bool, w_max: float | None = None):
    """:func:`pencil_modes` with the displacement shapes ``U_r X``, ``W_r Y`` (real
    eigenvalues stored with the ``1/sqrt(2)`` of :class:`DampedModalSet`). Returns
    ``lam, U, W, health``."""
    lam_k, Xk, Yk, fac, health = pencil_modes(E2, F, sym, w_max)
    U_new = real_times_complex(Ur, Xk) * fac
    W_new = None if sym else real_times_complex(Wr, Yk) * fac
    return lam_k, U_new, W_new, health
