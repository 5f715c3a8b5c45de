"""damp(), add_dampers() and DampedModalSet against quadratic eigenproblems and direct receptances."""

import h5py
import numpy as np
import pytest
import scipy.linalg as sla

import assembled as A
from railvib import irf, modal, pencil
from railvib.h5io import StageFileError
from railvib.modal import DampedModalSet


TOL = 1e-9
FREQS = np.array([0.37, 2.9, 7.3, 15.1])


def _chain(n=8, ground=20.0, nonsym=False):
    m = np.linspace(1.0, 2.0, n)
    k = np.linspace(1e3, 3e3, n - 1)
    K, M = A.chain(m, k, ground)
    if nonsym:
        K = A.diag_similar(K, np.random.default_rng(4).uniform(0.4, 2.5, n))
    return K, M


def _receptance_error(dms, M, C, K, dofs=None):
    dofs = np.arange(M.shape[0]) if dofs is None else dofs
    H = irf.receptance(dms, dofs, dofs, FREQS)
    H0 = A.direct_receptance(M, C, K, FREQS, dofs, dofs)
    return float(np.abs(H - H0).max() / np.abs(H0).max())


def _complex_state_space_eigenvalues(dms, Cd, c):
    """docs/modal.md form: (I + D) eta' = Lambda eta over all modes and conjugates."""
    lam = np.concatenate([dms.eigenvalues[~dms.is_real], np.conj(dms.eigenvalues[~dms.is_real]),
                          dms.eigenvalues[dms.is_real]])
    U = np.hstack([dms.shapes[:, ~dms.is_real], np.conj(dms.shapes[:, ~dms.is_real]),
                   np.sqrt(2) * dms.shapes[:, dms.is_real]])
    W = np.hstack([dms.left[:, ~dms.is_real], np.conj(dms.left[:, ~dms.is_real]),
                   np.sqrt(2) * dms.left[:, dms.is_real]])
    D = (Cd @ W).T @ np.diag(c) @ (Cd @ U)
    if dms.is_symmetric:
        assert np.abs(D - D.T).max() <= 1e-12 * np.abs(D).max()      # complex symmetric
    return sla.eigvals(np.diag(lam), np.eye(lam.size) + D)


def _real_quadratic_eigenvalues(ms, alpha, beta, Cd, c):
    """docs/modal.md equivalent real form in undamped modal coordinates q (M = I)."""
    w2 = ms.omega_rad_s ** 2
    Cq = np.diag(alpha + beta * w2) + (Cd @ ms.left).T @ np.diag(c) @ (Cd @ ms.shapes)
    return A.companion_eigenvalues(np.eye(w2.size), Cq, np.diag(w2))


# --------------------------------------------------------------------------- damp
@pytest.mark.parametrize("nonsym", [False, True])
def test_damp_equals_quadratic_eigenproblem(nonsym):
    K, M = _chain(nonsym=nonsym)
    ms = A.modal_set(K, M)
    alpha, beta = 0.4, 0.04            # top modes overdamped (zeta = beta omega / 2 > 1)
    dms = modal.damp(ms, beta_s=beta, alpha_1_s=alpha)
    C = alpha * M + beta * K
    err = A.match_error(A.dms_spectrum(dms), A.upper(A.companion_eigenvalues(M, C, K)))
    rec = _receptance_error(dms, M, C, K)
    h = dms.attrs["health"]
    print("damp", nonsym, "eig", err, "receptance", rec, h["n_overdamped_modes"])
    assert h["n_overdamped_modes"] >= 2 and h["n_real_eigenvalues"] == 2 * h["n_overdamped_modes"]
    assert err < TOL and rec < TOL
    assert dms.is_symmetric == (not nonsym)
    assert h["normalisation_error"] < 1e-14
    # Eq. 100 for the oscillatory entries: u* = phi / sqrt(2 i omega_d)
    osc = np.flatnonzero(~dms.is_real)[0]
    r = np.argmin(np.abs(ms.omega_rad_s - np.abs(dms.eigenvalues[osc])))
    assert np.allclose(dms.shapes[:, osc], ms.shapes[:, r] / np.sqrt(2j * dms.eigenvalues[osc].imag))
    zeta = dms.damping_ratio[osc]
    w = ms.omega_rad_s[r]
    assert np.isclose(zeta, alpha / (2 * w) + beta * w / 2, rtol=1e-12)


def test_damp_state_space_normalisation_transpose():
    """psi^T A psi = 1 (transpose, Eq. 53) on the physical state space, psi = [lambda u; u]."""
    K, M = _chain()
    alpha, beta = 0.2, 0.004
    dms = modal.damp(A.modal_set(K, M), beta_s=beta, alpha_1_s=alpha)
    C = alpha * M + beta * K
    Z = np.zeros_like(M)
    Amat = np.block([[Z, M], [M, C]])
    Bmat = np.block([[-M, Z], [Z, K]])
    psi = np.vstack([dms.shapes * dms.eigenvalues, dms.shapes])
    assert np.abs(psi.T @ Amat @ psi - np.eye(dms.n_modes)).max() < 1e-12
    assert np.abs(psi.T @ Bmat @ psi + np.diag(dms.eigenvalues)).max() < 1e-10 * np.abs(dms.eigenvalues).max()


def test_damp_rigid_modes_undamped_part_and_alpha():
    K, M = _chain(ground=None)
    ms = A.modal_set(K, M)
    assert ms.freq_hz[0] == 0.0
    d0 = modal.damp(ms, beta_s=0.01)                 # rigid mode: Jordan pair, h = phi phi t
    assert d0.n_jordan == 1 and d0.jordan_sigma[0] == 0.0
    assert np.allclose(np.abs(d0.jordan_shapes[:, 0]), 1 / np.sqrt(np.trace(M)))
    assert _receptance_error(d0, M, 0.01 * K, K) < TOL
    lam_ref = A.companion_eigenvalues(M, 0.01 * K, K)
    el = np.abs(lam_ref) > 1e-6                    # companion splits the defective zero
    assert A.match_error(d0.eigenvalues, A.upper(lam_ref[el])) < TOL
    d1 = modal.damp(ms, beta_s=0.01, alpha_1_s=0.3)      # rigid mode with alpha: real 0 and -alpha
    assert d1.n_jordan == 0
    real = np.sort(d1.eigenvalues[d1.is_real].real)
    assert np.allclose(real, [-0.3, 0.0], atol=1e-15)
    C = 0.3 * M + 0.01 * K
    assert A.match_error(A.dms_spectrum(d1), A.upper(A.companion_eigenvalues(M, C, K))) < TOL
    assert _receptance_error(d1, M, C, K) < TOL


def test_damp_critical_mode_is_a_jordan_pair():
    w = 2 * np.pi * 3.0
    ms = modal.ModalSet(freq_hz=[3.0, 5.0], shapes=[[0.5, 0.1], [0.2, -0.4]], coords=np.zeros((2, 3)),
                        component=[2, 2])
    dms = modal.damp(ms, beta_s=2.0 / w)              # zeta = 1 exactly for the 3 Hz mode
    assert dms.n_jordan == 1 and np.isclose(dms.jordan_sigma[0], -w)
    assert dms.attrs["health"]["n_jordan"] == 1 and dms.attrs["health"]["n_overdamped_modes"] == 1


# --------------------------------------------------------------------------- add_dampers
def _dampers(n, pairs=False):
    Cd = np.zeros((3, n))
    Cd[0, 0], Cd[1, n // 2], Cd[2, n - 1] = 1.0, 1.0, 1.0
    if pairs:
        Cd[1, n // 2 + 1] = -1.0                   # damper between two DOFs (rail pad)
    return Cd, np.array([80.0, 6.0, 25.0])


@pytest.mark.parametrize("nonsym,pairs", [(False, False), (False, True), (True, False)])
def test_add_dampers_equals_quadratic_eigenproblem(nonsym, pairs):
    K, M = _chain(nonsym=nonsym)
    ms = A.modal_set(K, M)
    alpha, beta = 0.1, 0.002
    dms = modal.damp(ms, beta_s=beta, alpha_1_s=alpha)
    Cd, c = _dampers(8, pairs)
    res = modal.add_dampers(dms, Cd, c)
    C = alpha * M + beta * K + Cd.T @ np.diag(c) @ Cd
    ref = A.upper(A.companion_eigenvalues(M, C, K))
    e_phys = A.match_error(A.dms_spectrum(res), ref)
    e_cplx = A.match_error(A.dms_spectrum(res), A.upper(_complex_state_space_eigenvalues(dms, Cd, c)))
    e_real = A.match_error(A.dms_spectrum(res), A.upper(_real_quadratic_eigenvalues(ms, alpha, beta, Cd, c)))
    rec = _receptance_error(res, M, C, K)
    h = res.attrs["health"]
    print("add_dampers", nonsym, pairs, dict(phys=e_phys, complex_form=e_cplx, real_form=e_real, receptance=rec),
          h["n_real_eigenvalues"], h["orthogonality_error"])
    assert h["n_real_eigenvalues"] >= 1            # the 80 N s/m end damper overdamps a mode
    assert max(e_phys, e_cplx, e_real, rec) < TOL
    assert res.is_symmetric == (not nonsym)
    assert h["orthogonality_error"] < 1e-12


def test_add_dampers_truncated_state_space_and_real_forms_agree():
    """With truncated modes the two forms of docs/modal.md span the same space: equal eigenvalues."""
    K, M = _chain(n=12)
    ms = A.modal_set(K, M).select_modes(np.arange(6))
    dms = modal.damp(ms, beta_s=0.004, alpha_1_s=0.2)
    Cd, c = _dampers(12)
    res = modal.add_dampers(dms, Cd, c)
    e_cplx = A.match_error(A.dms_spectrum(res), A.upper(_complex_state_space_eigenvalues(dms, Cd, c)))
    e_real = A.match_error(A.dms_spectrum(res), A.upper(_real_quadratic_eigenvalues(ms, 0.2, 0.004, Cd, c)))
    print("truncated forms", e_cplx, e_real)
    assert e_cplx < TOL and e_real < TOL


def test_add_dampers_on_rigid_free_chain():
    K, M = _chain(ground=None)
    dms = modal.damp(A.modal_set(K, M), beta_s=0.003)
    assert dms.n_jordan == 1
    Cd = np.zeros((1, 8))
    Cd[0, 0] = 1.0
    res = modal.add_dampers(dms, Cd, [40.0])
    C = 0.003 * K + 40.0 * Cd.T @ Cd
    h = res.attrs["health"]
    assert res.n_jordan == 0 and h["n_jordan_touched"] == 1
    assert np.any(res.eigenvalues == 0.0)               # free drift of the damped rigid body
    assert A.match_error(A.dms_spectrum(res), A.upper(A.companion_eigenvalues(M, C, K))) < TOL
    assert _receptance_error(res, M, C, K) < TOL


def test_add_dampers_lattice_rigid_modes_partly_touched():
    """Free 3-D block, one vertical damper: one rigid combination is damped, five stay Jordan."""
    K, M, X, comp, _ = A.lattice(1, 1, 2, seed=2)
    ms = A.modal_set(K, M, X, comp)
    assert np.count_nonzero(ms.freq_hz == 0) == 6
    dms = modal.damp(ms, beta_s=1e-4)
    Cd = np.zeros((1, ms.ndof))
    Cd[0, 2] = 1.0                                       # u_z of node 0
    res = modal.add_dampers(dms, Cd, [3e3])
    assert res.n_jordan == 5 and res.attrs["health"]["n_jordan_touched"] == 1
    assert np.abs(Cd @ res.jordan_shapes).max() < 1e-12
    C = 1e-4 * K + 3e3 * Cd.T @ Cd
    rec = _receptance_error(res, M, C, K)
    print("lattice rigid partly damped: receptance", rec)
    assert rec < TOL


def test_add_dampers_twice_equals_once_and_zero_is_identity():
    K, M = _chain()
    dms = modal.damp(A.modal_set(K, M), beta_s=0.002, alpha_1_s=0.1)
    Cd, c = _dampers(8)
    once = modal.add_dampers(dms, Cd, c)
    twice = modal.add_dampers(modal.add_dampers(dms, Cd[:1], c[:1]), Cd[1:], c[1:])
    assert A.match_error(A.dms_spectrum(twice), A.dms_spectrum(once)) < TOL
    C = 0.1 * M + 0.002 * K + Cd.T @ np.diag(c) @ Cd
    assert _receptance_error(twice, M, C, K) < TOL
    same = modal.add_dampers(dms, Cd, np.zeros(3))
    assert same.attrs["health"]["entries_passed_through"] == dms.n_modes
    assert np.array_equal(same.eigenvalues, dms.eigenvalues)
    assert _receptance_error(same, M, 0.1 * M + 0.002 * K, K) < TOL


def test_add_dampers_degenerate_eigenvalues():
    """Two identical, unconnected chains with identical dampers: every eigenvalue is double, so
    the transpose normalisation x^T (E + D) x = I must be done per degenerate cluster."""
    K1, M1 = _chain(n=5)
    Z = np.zeros_like(K1)
    K, M = np.block([[K1, Z], [Z, K1]]), np.block([[M1, Z], [Z, M1]])
    dms = modal.damp(A.modal_set(K, M), beta_s=0.002, alpha_1_s=0.1)
    Cd = np.zeros((2, 10))
    Cd[0, 0], Cd[1, 5] = 1.0, 1.0
    res = modal.add_dampers(dms, Cd, [30.0, 30.0])
    C = 0.1 * M + 0.002 * K + 30.0 * Cd.T @ Cd
    h = res.attrs["health"]
    print("degenerate", h["max_degenerate_cluster"], h["orthogonality_error"])
    assert h["max_degenerate_cluster"] == 2 and h["orthogonality_error"] < 1e-10
    assert res.is_symmetric
    assert A.match_error(A.dms_spectrum(res), A.upper(A.companion_eigenvalues(M, C, K))) < TOL
    assert _receptance_error(res, M, C, K) < TOL


@pytest.mark.parametrize("dense_correction", [False, True])
def test_add_dampers_degenerate_eigenvalues_nonsymmetric(dense_correction, monkeypatch):
    """The non-symmetric counterpart: dgeev's left and right vectors of a double eigenvalue
    are not biorthogonal, so the linked pairs are corrected (y^T (E + D) x = I): by a
    sparse solve, or by one dense solve when many entries are linked (forced here)."""
    if dense_correction:
        monkeypatch.setattr(pencil, "BIORTH_SPARSE_MAX", 0.0)
    K1, M1 = _chain(n=5, nonsym=True)
    Z = np.zeros_like(K1)
    K, M = np.block([[K1, Z], [Z, K1]]), np.block([[M1, Z], [Z, M1]])
    dms = modal.damp(A.modal_set(K, M), beta_s=0.002, alpha_1_s=0.1)
    assert not dms.is_symmetric
    Cd = np.zeros((2, 10))
    Cd[0, 0], Cd[1, 5] = 1.0, 1.0
    res = modal.add_dampers(dms, Cd, [30.0, 30.0])
    lam = np.sort_complex(res.eigenvalues)
    assert np.abs(lam[::2] - lam[1::2]).max() < 1e-8 * np.abs(lam).max()     # every eigenvalue double
    C = 0.1 * M + 0.002 * K + 30.0 * Cd.T @ Cd
    h = res.attrs["health"]
    print("degenerate non-symmetric", h["orthogonality_error"], h["eigenvalue_condition_max"],
          h["biorth_linked_entries"])
    assert h["orthogonality_error"] < 1e-10 and 1.0 <= h["eigenvalue_condition_max"] < 1e8
    assert h["biorth_linked_entries"] > 0 and h["left_vectors_from"] == "F"   # the correction ran
    assert A.match_error(A.dms_spectrum(res), A.upper(A.companion_eigenvalues(M, C, K))) < TOL
    assert _receptance_error(res, M, C, K) < TOL


def test_add_dampers_on_some_dofs_equals_the_full_result_there():
    """dofs=: the new shapes formed on the kept rows only (in row blocks) equal the full
    result's rows, Jordan modes and passed-through entries included."""
    K, M, X, comp, _ = A.lattice(1, 1, 2, seed=2)
    dms = modal.damp(A.modal_set(K, M, X, comp), beta_s=1e-4)
    Cd = np.zeros((2, dms.ndof))
    Cd[0, 2], Cd[1, 7] = 1.0, 1.0
    full = modal.add_dampers(dms, Cd, [3e3, 1e3])
    rows = np.arange(1, dms.ndof, 3)
    part = modal.add_dampers(dms, Cd, [3e3, 1e3], dofs=rows)
    assert part.ndof == rows.size and part.attrs["health"]["dofs_kept"] == rows.size
    assert np.array_equal(part.eigenvalues, full.eigenvalues) and part.n_jordan == full.n_jordan
    assert np.abs(part.shapes - full.shapes[rows]).max() <= 1e-14 * np.abs(full.shapes).max()
    assert np.abs(part.jordan_shapes - full.jordan_shapes[rows]).max() <= 1e-14
    with pytest.raises(ValueError, match=r"dofs must be sorted, unique DOF numbers in \[0, 36\); got \[3, 1\]"):
        modal.add_dampers(dms, Cd, [3e3, 1e3], dofs=[3, 1])


def test_add_dampers_nonsymmetric_with_rigid_mode():
    K, M = _chain(ground=None, nonsym=True)
    ms = A.modal_set(K, M)
    dms = modal.damp(ms, beta_s=0.003)
    assert dms.n_jordan == 1 and not dms.is_symmetric
    Cd = np.zeros((1, 8))
    Cd[0, 3] = 1.0
    res = modal.add_dampers(dms, Cd, [20.0])
    C = 0.003 * K + 20.0 * Cd.T @ Cd
    assert res.attrs["health"]["left_vectors_from"] == "E2"    # the damped rigid mode: F singular
    assert A.match_error(A.dms_spectrum(res), A.upper(A.companion_eigenvalues(M, C, K))) < TOL
    assert _receptance_error(res, M, C, K) < TOL


@pytest.mark.parametrize("nonsym", [False, True])
def test_add_dampers_inverse_pencil_equals_the_direct_one(nonsym, monkeypatch):
    """The state problem solved as ``H = F^-1 E2`` (eigenvalues ``1 / lambda``; left
    vectors ``F^-T P``) equals it solved as ``G = E2^-1 F`` (left vectors ``E2^-T P``;
    forced by a zero condition limit), and both the quadratic eigenproblem."""
    K, M = _chain(n=10, nonsym=nonsym)
    dms = modal.damp(A.modal_set(K, M), beta_s=0.002, alpha_1_s=0.1)
    Cd, c = _dampers(10)
    fast = modal.add_dampers(dms, Cd, c)
    monkeypatch.setattr(pencil, "LEFT_FROM_F_MAX_COND", 0.0)
    dense = modal.add_dampers(dms, Cd, c)
    hf, hd = fast.attrs["health"], dense.attrs["health"]
    if nonsym:
        assert (hf["left_vectors_from"], hd["left_vectors_from"]) == ("F", "E2")
        assert hf["orthogonality_error"] < 1e-12 and hf["biorth_linked_entries"] == 0
    assert np.abs(fast.eigenvalues - dense.eigenvalues).max() < 1e-12 * np.abs(dense.eigenvalues).max()
    assert np.array_equal(fast.eigenvalues.imag == 0, dense.eigenvalues.imag == 0)
    for res in (fast, dense):
        C = 0.002 * K + 0.1 * M + Cd.T @ np.diag(c) @ Cd
        assert A.match_error(A.dms_spectrum(res), A.upper(A.companion_eigenvalues(M, C, K))) < TOL
        assert _receptance_error(res, M, C, K) < TOL
    # the same modes: the shapes agree up to each mode's sign
    sgn = np.sign(np.real(np.sum(np.conj(dense.shapes) * fast.shapes, axis=0)))
    assert np.abs(fast.shapes - dense.shapes * sgn).max() < 1e-9 * np.abs(dense.shapes).max()
    if nonsym:
        assert np.abs(fast.left_shapes - dense.left_shapes * sgn).max() < 1e-9 * np.abs(dense.left_shapes).max()


def test_sparse_inverse_of_block_diagonal_modal_F():
    """``F^-1`` in closed form for 1 x 1 and 2 x 2 blocks in any order; None when a
    block is singular or larger than 2 (then ``G = E2^-1 F`` is solved instead)."""
    import scipy.sparse as sp

    F = sp.lil_matrix((7, 7))
    F[0, 0], F[1, 1], F[1, 4], F[4, 1], F[4, 4], F[2, 2] = 2.0, 3.0, 1.0, -2.0, 5.0, -1.0
    F[3, 3], F[3, 6], F[6, 3], F[6, 6], F[5, 5] = 1.0, 2.0, 1.0, 0.5, 4.0
    Finv = pencil.sparse_inverse(F.tocsr())
    assert np.abs(Finv.toarray() @ F.toarray() - np.eye(7)).max() < 1e-15
    assert Finv.nnz == 11
    G = F.copy()
    G[3, 3] = 4.0                        # the block [[4, 2], [1, 0.5]] is singular
    assert pencil.sparse_inverse(G.tocsr()) is None
    G = F.copy()
    G[0, 0] = 0.0
    assert pencil.sparse_inverse(G.tocsr()) is None
    G = F.copy()
    G[2, 5] = 1.0                        # states 0, 2 and 5 in one block of 3
    G[5, 0] = 1.0
    assert pencil.sparse_inverse(G.tocsr()) is None


@pytest.mark.parametrize("sym", [True, False])
def test_geev_many_in_worker_processes_equals_one_at_a_time(sym, tmp_path):
    """``_geev_many`` with 2 workers (the second matrix of each wave in a forked
    process, on shared memory, its vectors spilled to files) gives the
    eigen-decompositions of ``_geev`` on copies; a wave of one (the third) runs here."""
    rng = np.random.default_rng(3)
    mats = [rng.standard_normal((n, n)) for n in (40, 33, 21)]
    if sym:
        mats = [a + a.T for a in mats]
    ref = [pencil.geev(np.asfortranarray(a.copy()), sym) for a in mats]
    shared = []
    for a in mats:
        G = pencil.shared_empty(a.shape)
        G[...] = a
        shared.append(G)
    out = pencil.geev_many(shared, sym, workers=2, spill_dir=str(tmp_path))
    assert shared == [] and len(out) == 3
    assert isinstance(out[1], pencil.SpilledEig) and len(list(tmp_path.iterdir())) == (1 if sym else 2)
    out[1] = out[1].load()
    assert list(tmp_path.iterdir()) == []                 # the files are removed once read
    for a, (wr, wi, vl, vr), (wr0, wi0, vl0, vr0) in zip(mats, out, ref):
        tol = 1e-12 * abs(a).max()
        assert np.allclose(wr, wr0, rtol=0, atol=tol) and np.allclose(wi, wi0, rtol=0, atol=tol)
        assert (vl is None) == sym and np.abs(np.abs(vr) - np.abs(vr0)).max() < 1e-9
        if not sym:
            assert np.abs(np.abs(vl) - np.abs(vl0)).max() < 1e-9
        lam = wr + 1j * wi
        idx = np.flatnonzero(lam.imag >= 0)
        X = pencil.complex_eigvecs(lam, vr, idx)
        assert np.abs(a @ X - X * lam[idx]).max() < 1e-12 * abs(a).max() * a.shape[0]


def test_geev_many_refuses_private_memory_for_workers():
    mats = [np.asfortranarray(np.eye(3)), np.asfortranarray(np.eye(3))]
    with pytest.raises(ValueError, match="needs F-ordered matrices in shared memory"):
        pencil.geev_many(mats, False, workers=2, spill_dir=".")
    mats = [pencil.shared_empty((3, 3)), pencil.shared_empty((3, 3))]
    with pytest.raises(ValueError, match="needs an existing spill_dir; got None"):
        pencil.geev_many(mats, False, workers=2)


def test_geev_many_reports_a_failed_worker(monkeypatch, tmp_path):
    """A dgeev that fails in the worker process is an error here, not a silent result."""
    import os

    parent = os.getpid()
    real = pencil.geev

    def fails_in_child(G, sym):
        if os.getpid() != parent:
            raise np.linalg.LinAlgError("dgeev failed (info = 3)")
        return real(G, sym)

    monkeypatch.setattr(pencil, "geev", fails_in_child)
    mats = []
    for n in (10, 12):
        G = pencil.shared_empty((n, n))
        G[...] = np.random.default_rng(n).standard_normal((n, n))
        mats.append(G)
    with pytest.raises(np.linalg.LinAlgError, match="dgeev of size 12 failed in its worker process"):
        pencil.geev_many(mats, False, workers=2, spill_dir=str(tmp_path))


# --------------------------------------------------------------------------- HDF5, bad input
def test_damped_modal_set_hdf5_roundtrip(tmp_path):
    K, M = _chain(ground=None, nonsym=True)
    ms = A.modal_set(K, M, groups={"rail": [0, 1]})
    res = modal.add_dampers(modal.damp(ms, beta_s=0.05), np.eye(8)[5:6], [3.0])
    assert res.n_jordan == 0
    dms = modal.damp(ms, beta_s=0.05)                      # has a Jordan part and left shapes
    for obj in (dms, res):
        obj.save(tmp_path / "d.h5")
        back = DampedModalSet.load(tmp_path / "d.h5")
        for name in ("eigenvalues", "shapes", "left_shapes", "jordan_shapes", "jordan_left_shapes",
                     "jordan_sigma", "coords", "component", "mass_kg"):
            a, b = getattr(obj, name), getattr(back, name)
            assert (a is None and b is None) or np.array_equal(a, b), name
        assert np.array_equal(back.group("rail"), [0, 1])
        assert back.attrs["provenance"] == obj.attrs["provenance"]
        assert back.attrs["health"] == obj.attrs["health"]
    with h5py.File(tmp_path / "h5py_only.h5", "w") as h5:
        h5["eigenvalues"] = np.zeros(2)
    with pytest.raises(StageFileError, match="not a railvib stage file"):
        DampedModalSet.load(tmp_path / "h5py_only.h5")
    ms.save(tmp_path / "ms.h5")
    with pytest.raises(StageFileError, match="holds kind 'ModalSet'"):
        DampedModalSet.load(tmp_path / "ms.h5")
    (tmp_path / "junk.h5").write_bytes(b"not hdf5 at all")
    with pytest.raises(StageFileError, match="not a readable HDF5"):
        DampedModalSet.load(tmp_path / "junk.h5")


def test_bad_input_raises():
    K, M = _chain()
    ms = A.modal_set(K, M)
    for bad in (-1e-3, np.nan, "x"):
        with pytest.raises(ValueError, match="beta"):
            modal.damp(ms, beta_s=bad)
        with pytest.raises(ValueError, match="alpha"):
            modal.damp(ms, beta_s=0.0, alpha_1_s=bad)
    dms = modal.damp(ms, beta_s=0.002)
    Cd = np.eye(8)[:2]
    with pytest.raises(ValueError, match=r"c \(damper coefficients, N s/m\) must be finite and >= 0; got \[-1.0\]"):
        modal.add_dampers(dms, Cd, [2.0, -1.0])
    with pytest.raises(ValueError, match="c must have one coefficient per row of C"):
        modal.add_dampers(dms, Cd, [2.0])
    with pytest.raises(ValueError, match="C has 7 columns"):
        modal.add_dampers(dms, Cd[:, :7], [1.0, 1.0])
    with pytest.raises(TypeError, match="DampedModalSet"):
        modal.add_dampers(ms, Cd, [1.0, 1.0])
    with pytest.raises(ValueError, match=r"workers must be an integer >= 1; got 0"):
        modal.add_dampers(dms, Cd, [1.0, 1.0], workers=0)
    with pytest.raises(ValueError, match="Im >= 0"):
        DampedModalSet(eigenvalues=[-1 - 1j], shapes=np.ones((1, 1)), coords=np.zeros((1, 3)), component=[0])
    with pytest.raises(TypeError, match="damp"):
        modal.scale(dms, 2.0)
