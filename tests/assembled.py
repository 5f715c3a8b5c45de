"""Small directly assembled systems and reference solutions for the modal-toolkit tests.

Everything here is independent of railvib.modal: systems are assembled from
elements, and reference modes come straight from scipy.linalg.eig/eigh of the
assembled (or directly constrained) matrices.

Hooks for the finite-difference code (two FD blocks stacked vs one block):

* with matrices: build the two blocks' (K, M) and the monolithic block's (K, M), with
  for each block the map from its local DOFs to the monolithic DOFs (``glob_a``,
  ``glob_b``; DOFs on the shared face appear in both), then call
  :func:`check_coupling_exact`; it couples the blocks' complete modal sets on the
  shared DOFs and returns the frequency and shape errors against the monolithic
  eigen-solution;
* with modal sets only (``railvib.soil.layer_modes`` of the two blocks and of the
  whole): couple them with :func:`railvib.modal.couple` (``stacked_constraint`` gives
  Ca, Cb from the DOF maps) and call :func:`compare_modal_sets`.
"""

from __future__ import annotations

import contextlib
import ctypes
import itertools

import numpy as np
import scipy.linalg as sla
from scipy.optimize import linear_sum_assignment

from railvib.modalset import ModalSet


def _openblas_handles():
    """(set, get) ctypes functions of every loaded OpenBLAS (numpy's and scipy's wheels each bundle one)."""
    sla.eigh(np.eye(2))  # make sure scipy's OpenBLAS is loaded
    try:
        with open("/proc/self/maps") as fh:
            libs = sorted({ln.split()[-1] for ln in fh
                           if "openblas" in ln.lower() and ln.split()[-1].startswith("/")})
    except OSError:  # pragma: no cover - not Linux
        return []
    out = []
    for path in libs:
        try:
            lib = ctypes.CDLL(path)
        except OSError:  # pragma: no cover
            continue
        for pre in ("scipy_openblas_", "openblas_"):
            for suf in ("64_", ""):
                fs = getattr(lib, f"{pre}set_num_threads{suf}", None)
                fg = getattr(lib, f"{pre}get_num_threads{suf}", None)
                if fs is not None and fg is not None:
                    out.append((fs, fg))
                    break
            else:
                continue
            break
    return out


@contextlib.contextmanager
def blas_threads(n: int = 1):
    """Temporarily run OpenBLAS with n threads (restored afterwards).

    The test matrices are tiny; on the shared 2-core machine multi-threaded OpenBLAS
    spin-waits make them ~100x slower. No-op where the symbols are not found.
    """
    handles = _openblas_handles()
    old = [int(fg()) for _, fg in handles]
    for fs, _ in handles:
        fs(ctypes.c_int(n))
    try:
        yield
    finally:
        for (fs, _), o in zip(handles, old):
            fs(ctypes.c_int(o))


# --------------------------------------------------------------------------- systems
def chain(masses, springs, ground=None):
    """1-D spring-mass chain: mass i (kg), spring i (N/m) between masses i and i+1.

    ``ground`` (N/m, per mass, optional) adds springs to ground. Returns K, M (dense).
    """
    m = np.asarray(masses, float)
    k = np.asarray(springs, float)
    n = m.size
    assert k.size == n - 1
    K = np.zeros((n, n))
    for i, ki in enumerate(k):
        K[i:i + 2, i:i + 2] += ki * np.array([[1.0, -1.0], [-1.0, 1.0]])
    if ground is not None:
        K += np.diag(np.broadcast_to(np.asarray(ground, float), (n,)))
    return K, np.diag(m)


def split_chain(masses, springs, s, frac=0.5, ground=None):
    """Split a chain at mass s: part A = masses 0..s, part B = masses s..n-1.

    Mass s is shared: a fraction ``frac`` goes to A, the rest to B (ground spring
    likewise). Returns (Ka, Ma), (Kb, Mb), glob_a, glob_b (local -> chain DOF).
    """
    m = np.asarray(masses, float).copy()
    n = m.size
    g = np.zeros(n) if ground is None else np.broadcast_to(np.asarray(ground, float), (n,)).copy()
    ma, mb = m[: s + 1].copy(), m[s:].copy()
    ma[-1], mb[0] = frac * m[s], (1 - frac) * m[s]
    ga, gb = g[: s + 1].copy(), g[s:].copy()
    ga[-1], gb[0] = frac * g[s], (1 - frac) * g[s]
    Ka, Ma = chain(ma, springs[:s], ga)
    Kb, Mb = chain(mb, springs[s:], gb)
    return (Ka, Ma), (Kb, Mb), np.arange(s + 1), np.arange(s, n)


def _rigid_modes(X: np.ndarray) -> np.ndarray:
    """Orthonormal rigid-body modes (3 translations, 3 rotations) of nodes X (n, 3); (3n, 6)."""
    n = X.shape[0]
    R = np.zeros((3 * n, 6))
    c = X - X.mean(axis=0)
    for d in range(3):
        R[d::3, d] = 1.0
    R[1::3, 3], R[2::3, 3] = -c[:, 2], c[:, 1]
    R[0::3, 4], R[2::3, 4] = c[:, 2], -c[:, 0]
    R[0::3, 5], R[1::3, 5] = -c[:, 1], c[:, 0]
    q, _ = np.linalg.qr(R)
    return q


def lattice(nx, ny, nz, h=1.0, k=1.0e6, rho=1000.0, seed=0, cells=None, perturb=0.0):
    """3-D truss lattice of cubic cells; each cell connects all 28 pairs of its corners.

    Each cell has its own random stiffness and density factor in [0.7, 1.3] (lifts
    degeneracies). ``perturb > 0`` makes K non-symmetric: each bar measures its
    elongation along its axis e (so all rigid modes stay exact right null vectors)
    but pushes along a tilted direction e' = (e + perturb * r) / |.| (r random), so
    that k_bar = k [e'; -e'] [e; -e]^T, W-AFDA-like (force operator != transpose of
    strain operator).

    Parameters
    ----------
    cells : iterable of (ix, iy, iz), optional
        Subset of cells to assemble (default: all); the random factors depend on the
        cell index only, so parts assembled from complementary subsets sum exactly to
        the whole.

    Returns
    -------
    K, M : dense (3 n_nodes, 3 n_nodes) on the nodes used by the cells
    coords : (3 n_nodes, 3) DOF positions (m); component : (3 n_nodes,)
    glob : (3 n_nodes,) global DOF numbers in the full (nx+1)(ny+1)(nz+1) grid
    """
    all_cells = list(itertools.product(range(nx), range(ny), range(nz)))
    cells = all_cells if cells is None else [tuple(c) for c in cells]
    rng = np.random.default_rng(seed)
    kf = rng.uniform(0.7, 1.3, len(all_cells))
    rf = rng.uniform(0.7, 1.3, len(all_cells))
    tilt = rng.standard_normal((len(all_cells), 28, 3))
    cell_no = {c: i for i, c in enumerate(all_cells)}

    def gnode(ix, iy, iz):
        return (ix * (ny + 1) + iy) * (nz + 1) + iz

    used = sorted({gnode(ix + a, iy + b, iz + c) for (ix, iy, iz) in cells
                   for a, b, c in itertools.product((0, 1), repeat=3)})
    loc = {g: i for i, g in enumerate(used)}
    nn = len(used)
    K = np.zeros((3 * nn, 3 * nn))
    M = np.zeros(3 * nn)
    corners = np.array(list(itertools.product((0, 1), repeat=3)), float)
    for cell in cells:
        ci = cell_no[cell]
        X = (np.array(cell, float) + corners) * h
        ke = np.zeros((24, 24))
        for b, (p, q) in enumerate(itertools.combinations(range(8), 2)):
            d = X[q] - X[p]
            L = np.linalg.norm(d)
            e = d / L
            ef = e + perturb * tilt[ci, b]
            ef /= np.linalg.norm(ef)
            kb = kf[ci] * k * h / L * np.outer(ef, e)
            for (i, j, sgn) in ((p, p, 1), (q, q, 1), (p, q, -1), (q, p, -1)):
                ke[3 * i:3 * i + 3, 3 * j:3 * j + 3] += sgn * kb
        dofs = np.concatenate([3 * loc[gnode(*(np.array(cell) + corners[a].astype(int)))] + np.arange(3)
                               for a in range(8)])
        K[np.ix_(dofs, dofs)] += ke
        M[dofs] += rf[ci] * rho * h ** 3 / 8
    gnodes = np.array(used)
    iz = gnodes % (nz + 1)
    iy = (gnodes // (nz + 1)) % (ny + 1)
    ix = gnodes // ((nz + 1) * (ny + 1))
    node_xyz = np.column_stack([ix, iy, iz]) * h
    coords = np.repeat(node_xyz, 3, axis=0)
    component = np.tile(np.arange(3), nn)
    glob = (3 * np.repeat(gnodes, 3) + component).astype(np.int64)
    return K, np.diag(M), coords, component, glob


def lattice_parts(nx, ny, nz, nxa, **kw):
    """Monolithic lattice and its two parts split at the plane ix = nxa.

    Returns dict with keys "whole", "a", "b", each (K, M, coords, component, glob).
    """
    cells = list(itertools.product(range(nx), range(ny), range(nz)))
    return {"whole": lattice(nx, ny, nz, **kw),
            "a": lattice(nx, ny, nz, cells=[c for c in cells if c[0] < nxa], **kw),
            "b": lattice(nx, ny, nz, cells=[c for c in cells if c[0] >= nxa], **kw)}


def beam(n_el, length, EI, rhoA, first=0):
    """Euler-Bernoulli beam FE (consistent mass), DOFs (w_0, theta_0, w_1, ...).

    Elements ``first .. first + n_el - 1`` of element length ``length`` (m); EI in
    N m^2, rhoA in kg/m. ``component`` labels w as 2 (z) and theta as 1 (a label
    only: the modal toolkit never interprets it).
    Returns K, M, coords, component, glob (global DOF numbers along the full beam).
    """
    le = length
    ke = EI / le ** 3 * np.array([[12, 6 * le, -12, 6 * le], [6 * le, 4 * le ** 2, -6 * le, 2 * le ** 2],
                                  [-12, -6 * le, 12, -6 * le], [6 * le, 2 * le ** 2, -6 * le, 4 * le ** 2]])
    me = rhoA * le / 420 * np.array([[156, 22 * le, 54, -13 * le], [22 * le, 4 * le ** 2, 13 * le, -3 * le ** 2],
                                     [54, 13 * le, 156, -22 * le], [-13 * le, -3 * le ** 2, -22 * le, 4 * le ** 2]])
    nd = 2 * (n_el + 1)
    K, M = np.zeros((nd, nd)), np.zeros((nd, nd))
    for e in range(n_el):
        s = slice(2 * e, 2 * e + 4)
        K[s, s] += ke
        M[s, s] += me
    x = (first + np.repeat(np.arange(n_el + 1), 2)) * le
    coords = np.column_stack([np.zeros(nd), x, np.zeros(nd)])
    component = np.tile([2, 1], n_el + 1)
    glob = 2 * first + np.arange(nd)
    return K, M, coords, component, glob


def diag_similar(K, d):
    """``D K D^-1`` with D = diag(d): non-symmetric, same (real) spectrum as (K, M) for diagonal M."""
    d = np.asarray(d, float)
    return K * d[:, None] / d[None, :]


# --------------------------------------------------------------------------- references
def realify(lam, V):
    """Real eigenvalues and a real basis from scipy.linalg.eig of a REAL matrix.

    dgeev returns real eigenvalues exactly real (real vectors) and complex ones in
    adjacent conjugate pairs; a pair with round-off imaginary part (a split
    degenerate eigenvalue) is replaced by the real basis (Re v, Im v) and its real
    part, which spans the same invariant subspace.
    """
    lam = np.asarray(lam)
    Vr = np.empty(V.shape)
    w = lam.real.copy()
    j = 0
    while j < lam.size:
        if lam[j].imag == 0:
            Vr[:, j] = V[:, j].real
            j += 1
        else:
            Vr[:, j], Vr[:, j + 1] = V[:, j].real, V[:, j].imag
            w[j + 1] = w[j]
            j += 2
    return w, Vr


def eig_modes(K, M, zero_rtol=1e-9):
    """All modes of K phi = w^2 M phi by scipy (eigh if K symmetric, else eig with left vectors).

    Returns w2 (n,) ascending (|w2| <= zero_rtol * max snapped to 0), Phi, Psi
    (Psi is Phi for symmetric K), normalised Psi^T M Phi = I, and max |Im w2|.
    """
    K = np.asarray(K, float)
    M = np.asarray(M, float)
    if np.array_equal(K, K.T):
        w2, Phi = sla.eigh(K, M)
        Psi, imag = Phi, 0.0
    else:
        lam, V = sla.eig(np.linalg.solve(M, K))
        imag = float(np.abs(lam.imag).max())
        w2, V = realify(lam, V)
        order = np.argsort(w2)
        w2, V = w2[order], V[:, order]
        Psi = np.linalg.inv(M @ V).T  # Psi^T M V = I
        Phi = V
    scale = np.abs(w2).max()
    w2 = np.where(np.abs(w2) <= zero_rtol * scale, 0.0, w2)
    return w2, Phi, Psi, imag


def modal_set(K, M, coords=None, component=None, keep=None, groups=None, f_max=None, mass=True):
    """ModalSet of all modes of (K, M) (or those <= f_max) on DOFs ``keep`` (default all)."""
    w2, Phi, Psi, _ = eig_modes(K, M)
    n = K.shape[0]
    sym = Psi is Phi
    if f_max is not None:
        sel = w2 <= (2 * np.pi * f_max) ** 2
        w2, Phi, Psi = w2[sel], Phi[:, sel], Psi[:, sel]
    keep = np.arange(n) if keep is None else np.asarray(keep)
    coords = np.zeros((n, 3)) if coords is None else np.asarray(coords)
    component = np.zeros(n, int) if component is None else np.asarray(component)
    return ModalSet(freq_hz=np.sqrt(np.maximum(w2, 0)) / (2 * np.pi), shapes=Phi[keep],
                    left_shapes=None if sym else Psi[keep], coords=coords[keep],
                    component=component[keep], groups=groups or {},
                    mass_kg=np.diag(M)[keep] if mass else None)


def constrained_reference(K, M, C):
    """Modes of (K, M) under C u = 0 by direct elimination u = N p, N = null(C) (physical DOFs).

    The constraint forces are C^T mu, killed by testing with N (symmetric or not).
    Returns w2, Phi, Psi on the original DOFs with Psi^T M Phi = I.
    """
    N = sla.null_space(np.asarray(C, float))
    Kr, Mr = N.T @ K @ N, N.T @ M @ N
    if np.allclose(K, K.T, rtol=0, atol=0):
        Kr = 0.5 * (Kr + Kr.T)
        w2, X = sla.eigh(Kr, 0.5 * (Mr + Mr.T))
        Y = X
    else:
        lam, X = sla.eig(np.linalg.solve(Mr, Kr))
        assert np.abs(lam.imag).max() <= 1e-9 * np.abs(lam).max(), "reference spectrum is not real"
        w2, X = realify(lam, X)
        order = np.argsort(w2)
        w2, X = w2[order], X[:, order]
        Y = np.linalg.inv(Mr @ X).T
    scale = np.abs(w2).max()
    w2 = np.where(np.abs(w2) <= 1e-9 * scale, 0.0, w2)
    return w2, N @ X, N @ Y


def stacked_constraint(glob_a, glob_b):
    """Selection constraints tying DOFs of a and b with equal global number: Ca, Cb, C=[Ca,-Cb]."""
    ga, gb = np.asarray(glob_a), np.asarray(glob_b)
    shared = np.intersect1d(ga, gb)
    pos_a = {g: i for i, g in enumerate(ga)}
    pos_b = {g: i for i, g in enumerate(gb)}
    Ca = np.zeros((shared.size, ga.size))
    Cb = np.zeros((shared.size, gb.size))
    for r, g in enumerate(shared):
        Ca[r, pos_a[g]] = 1.0
        Cb[r, pos_b[g]] = 1.0
    return Ca, Cb


def stack_map(glob_a, glob_b, n_global):
    """Boolean L (n_a + n_b, n_global): stacked displacement = L @ monolithic displacement."""
    g = np.concatenate([glob_a, glob_b])
    L = np.zeros((g.size, n_global))
    L[np.arange(g.size), g] = 1.0
    return L


def compare(result, w2_ref, Phi_ref, Psi_ref, f_max, rows=None):
    """Errors of a ModalSet against reference modes (on the same DOFs, or rows of them).

    Returns dict: n (modes compared), n_ref, freq_rel (max |f - f_ref| / f_ref over
    elastic modes), freq_abs_rigid (Hz), proj_rel and stiff_rel: relative max
    errors of Phi Psi^T and Phi Lambda Psi^T (invariant under rotations inside
    degenerate eigenspaces).
    """
    sel = w2_ref <= (2 * np.pi * f_max) ** 2
    w2r, Pr, Qr = w2_ref[sel], Phi_ref[:, sel], Psi_ref[:, sel]
    if rows is not None:
        Pr, Qr = Pr[rows], Qr[rows]
    fr = np.sqrt(np.maximum(w2r, 0)) / (2 * np.pi)
    out = {"n": result.n_modes, "n_ref": fr.size}
    if result.n_modes != fr.size:
        out.update(freq_rel=np.inf, proj_rel=np.inf, stiff_rel=np.inf, freq_abs_rigid=np.inf)
        return out
    f = result.freq_hz
    el = fr > 1e-6 * fr.max()
    out["freq_rel"] = float(np.max(np.abs(f[el] - fr[el]) / fr[el])) if el.any() else 0.0
    out["freq_abs_rigid"] = float(np.max(np.abs(f[~el]))) if (~el).any() else 0.0
    P = result.shapes @ result.left.T
    P0 = Pr @ Qr.T
    out["proj_rel"] = float(np.abs(P - P0).max() / np.abs(P0).max())
    w2 = (2 * np.pi * f) ** 2
    S = (result.shapes * w2) @ result.left.T
    S0 = (Pr * w2r) @ Qr.T
    out["stiff_rel"] = float(np.abs(S - S0).max() / np.abs(S0).max())
    return out


def check_coupling_exact(Ka, Ma, glob_a, Kb, Mb, glob_b, K, M, f_max, coords=None, component=None):
    """FD hook: couple the complete modal sets of two blocks on their shared global DOFs.

    Parameters
    ----------
    Ka, Ma, Kb, Mb : the blocks' matrices on their local DOFs
    glob_a, glob_b : local -> monolithic DOF numbers (shared face DOFs in both)
    K, M : the monolithic block
    f_max : Hz, below the top of both blocks' spectra / 1.1

    Returns
    -------
    (coupled ModalSet, errors dict from :func:`compare`)
    """
    from railvib.modal import couple

    a = modal_set(Ka, Ma)
    b = modal_set(Kb, Mb)
    Ca, Cb = stacked_constraint(glob_a, glob_b)
    res = couple(a, b, Ca, Cb, f_max)
    w2, Phi, Psi, _ = eig_modes(K, M)
    L = stack_map(glob_a, glob_b, K.shape[0])
    return res, compare(res, w2, L @ Phi, L @ Psi, f_max)


def compare_modal_sets(result, reference, rows, f_max):
    """FD hook (modal sets only): errors of ``result`` against a monolithic ``reference`` ModalSet.

    ``rows[i]`` is the reference DOF that result DOF i sits on (for two blocks coupled
    on a shared face, both copies of a face DOF map to the same reference DOF). Use
    complete modal sets of small blocks for an exact check; with truncated sets the
    errors measure convergence instead. Returns the dict of :func:`compare`.
    """
    rows = np.asarray(rows)
    w2 = (2 * np.pi * reference.freq_hz) ** 2
    return compare(result, w2, reference.shapes[rows], reference.left[rows], f_max)


# --------------------------------------------------------------------------- damped references
def companion_eigenvalues(M, C, K):
    """Eigenvalues of M u'' + C u' + K u = 0 by the companion linearisation (2n)."""
    n = M.shape[0]
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    return sla.eigvals(A)


def direct_receptance(M, C, K, freq_hz, out, inp):
    """(K - w^2 M + i w C)^-1 restricted to (out, inp), shape (n_out, n_in, n_f)."""
    H = []
    for f in np.atleast_1d(freq_hz):
        w = 2 * np.pi * f
        H.append(np.linalg.inv(K - w * w * M + 1j * w * C)[np.ix_(out, inp)])
    return np.moveaxis(np.array(H), 0, -1)


def dms_spectrum(dms):
    """All state-space eigenvalues of a DampedModalSet with Im >= 0: entries + Jordan roots twice."""
    return np.concatenate([dms.eigenvalues, dms.jordan_sigma, dms.jordan_sigma]).astype(complex)


def match_error(lam, lam_ref):
    """Max relative distance after optimal one-to-one matching (lam_ref the upper half-plane set)."""
    lam, lam_ref = np.asarray(lam), np.asarray(lam_ref)
    assert lam.size == lam_ref.size, (lam.size, lam_ref.size)
    if lam.size == 0:
        return 0.0
    cost = np.abs(lam[:, None] - lam_ref[None, :])
    r, c = linear_sum_assignment(cost)
    scale = np.maximum(np.abs(lam_ref[c]), 1e-3 * np.abs(lam_ref).max())
    return float(np.max(cost[r, c] / scale))


def upper(lam, tol=1e-9):
    """Eigenvalues with Im >= -tol * max|lam| (one of each conjugate pair, all real ones)."""
    lam = np.asarray(lam)
    s = np.abs(lam).max()
    keep = lam.imag >= -tol * s
    out = lam[keep].copy()
    out[np.abs(out.imag) <= tol * s] = out[np.abs(out.imag) <= tol * s].real
    return out
