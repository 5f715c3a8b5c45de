"""couple() and fix() against directly assembled / directly constrained systems."""

import re
import warnings

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

import assembled as A
from railvib import bandsolve, constraint, modal, reduce
from railvib.modal import SpectrumWarning, TruncationWarning
from railvib.modalset import ModalSet


TOL = 1e-8


def _f_top(*sets):
    return min(s.freq_hz.max() for s in sets) / (modal.BAND_MARGIN * (1 + 1e-9))


def _node_block_similar(K, glob, seed=3):
    """P K P^-1 with P = blockdiag of per-(global)-node random 3x3 matrices (lattice DOF order)."""
    nodes = glob[::3] // 3
    P = np.zeros_like(K)
    for i, g in enumerate(nodes):
        r = np.random.default_rng([seed, int(g)])
        P[3 * i:3 * i + 3, 3 * i:3 * i + 3] = np.eye(3) + 0.6 * r.standard_normal((3, 3))
    return P @ K @ np.linalg.inv(P)


def _lattice(kind="sym", tilt=0.0, nx=3, nxa=2, seed=1):
    parts = A.lattice_parts(nx, 2, 2, nxa, seed=seed, perturb=tilt)
    if kind == "diag":
        n = 3 * (nx + 1) * 9
        d = np.random.default_rng(5).uniform(0.4, 2.5, n)
        parts = {k: (A.diag_similar(v[0], d[v[4]]),) + v[1:] for k, v in parts.items()}
    elif kind == "block":
        parts = {k: (_node_block_similar(v[0], v[4]),) + v[1:] for k, v in parts.items()}
    return parts


def _couple_parts(parts, f_max=None, keep_a=None, keep_b=None, **kw):
    Ka, Ma, Xa, ca, ga = parts["a"]
    Kb, Mb, Xb, cb, gb = parts["b"]
    a = A.modal_set(Ka, Ma, Xa, ca, keep=keep_a, groups={"face": np.arange(3)})
    b = A.modal_set(Kb, Mb, Xb, cb, keep=keep_b, groups={"face": np.arange(3), "top": [4]})
    ga_k = ga if keep_a is None else ga[keep_a]
    gb_k = gb if keep_b is None else gb[keep_b]
    Ca, Cb = A.stacked_constraint(ga_k, gb_k)
    f_max = _f_top(a, b) if f_max is None else f_max
    return a, b, modal.couple(a, b, Ca, Cb, f_max, **kw), f_max


def _reference(parts, keep_a=None, keep_b=None):
    K, M, _, _, g = parts["whole"]
    ga, gb = parts["a"][4], parts["b"][4]
    pos = {v: i for i, v in enumerate(g)}
    L = A.stack_map([pos[v] for v in ga], [pos[v] for v in gb], K.shape[0])
    w2, Phi, Psi, imag = A.eig_modes(K, M)
    Phi, Psi = L @ Phi, L @ Psi
    if keep_a is not None:
        rows = np.concatenate([keep_a, ga.size + np.asarray(keep_b)])
        Phi, Psi = Phi[rows], Psi[rows]
    return w2, Phi, Psi, imag


# --------------------------------------------------------------------------- chain
@pytest.mark.parametrize("ground", [None, 50.0])
def test_chain_split_and_recoupled_equals_monolithic(ground):
    m = np.linspace(1.0, 2.0, 12)
    k = np.linspace(1e3, 3e3, 11)
    K, M = A.chain(m, k, ground)
    (Ka, Ma), (Kb, Mb), ga, gb = A.split_chain(m, k, 5, frac=0.3, ground=ground)
    a, b = A.modal_set(Ka, Ma), A.modal_set(Kb, Mb)
    Ca, Cb = A.stacked_constraint(ga, gb)
    f_max = _f_top(a, b)
    res = modal.couple(a, b, Ca, Cb, f_max)
    w2, Phi, Psi, _ = A.eig_modes(K, M)
    L = A.stack_map(ga, gb, m.size)
    err = A.compare(res, w2, L @ Phi, L @ Psi, f_max)
    print("chain", ground, err)
    assert err["n"] == err["n_ref"] > 5
    assert err["freq_rel"] < TOL and err["proj_rel"] < TOL and err["stiff_rel"] < TOL
    assert err["freq_abs_rigid"] == 0.0
    assert res.is_symmetric
    # mass normalisation over the full (stacked) model, both copies of the shared mass move alike
    Mst = np.block([[Ma, np.zeros((6, 7))], [np.zeros((7, 6)), Mb]])
    assert np.abs(res.shapes.T @ Mst @ res.shapes - np.eye(res.n_modes)).max() < 1e-12
    assert np.allclose(res.shapes[5], res.shapes[6], rtol=0, atol=1e-12)
    h = res.attrs["health"]
    assert h["constraint_rank"] == 1 and h["n_rigid"] == (1 if ground is None else 0)


def test_chain_convergence_with_retained_band():
    """Rayleigh-Ritz on nested admissible spaces: errors of the lowest coupled modes decrease."""
    n = 41
    rng = np.random.default_rng(0)
    m = rng.uniform(1.0, 2.0, n)
    k = rng.uniform(1e3, 3e3, n - 1)
    K, M = A.chain(m, k, ground=np.r_[200.0, np.zeros(n - 1)])
    (Ka, Ma), (Kb, Mb), ga, gb = A.split_chain(m, k, 20, frac=0.5, ground=np.r_[200.0, np.zeros(n - 1)])
    a_all, b_all = A.modal_set(Ka, Ma), A.modal_set(Kb, Mb)
    Ca, Cb = A.stacked_constraint(ga, gb)
    w2, _, _, _ = A.eig_modes(K, M)
    f_ref = np.sqrt(w2[:6]) / (2 * np.pi)
    f_max = 2.0 * f_ref[5]
    rows = []
    for nk in (6, 8, 10, 13, 16, 21):
        a, b = a_all.select_modes(np.arange(nk)), b_all.select_modes(np.arange(nk))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TruncationWarning)
            res = modal.couple(a, b, Ca, Cb, f_max)
        f = res.freq_hz[:6]
        assert f.size == 6
        assert np.all(f >= f_ref * (1 - 1e-12))            # upper bounds (Rayleigh-Ritz)
        rows.append((nk, float(np.max((f - f_ref) / f_ref))))
    errs = np.array([e for _, e in rows])
    print("\nretained modes per side -> max rel. error of the 6 lowest coupled frequencies")
    for nk, e in rows:
        print(f"  {nk:3d}  {e:.3e}")
    nks = np.array([r[0] for r in rows[:-1]], float)
    slope = np.polyfit(np.log(nks), np.log(errs[:-1]), 1)[0]
    print(f"  fitted error ~ n^{slope:.2f} (truncated cases)")
    assert np.all(np.diff(errs) <= 1e-13)                   # monotone
    assert errs[0] > 1e-4 and errs[-1] < 1e-10              # truncation matters, complete set exact
    assert slope < -1.0


# --------------------------------------------------------------------------- lattices and beams
def test_lattice_couple_equals_monolithic():
    parts = _lattice("sym")
    a, b, res, f_max = _couple_parts(parts)
    w2, Phi, Psi, _ = _reference(parts)
    err = A.compare(res, w2, Phi, Psi, f_max)
    print("lattice sym", err, res.attrs["health"]["constraint_rank"])
    assert err["n"] == err["n_ref"] and res.attrs["health"]["n_rigid"] == 6
    assert err["freq_rel"] < TOL and err["proj_rel"] < TOL and err["stiff_rel"] < TOL
    h = res.attrs["health"]
    assert h["constraint_rank"] == 27 and h["orthogonality_error"] < 1e-12
    assert res.is_symmetric


def test_lattice_couple_on_kept_subset():
    """Modal sets on a subset of kept DOFs (interface plus every 4th DOF) couple exactly too."""
    parts = _lattice("sym")
    ga, gb = parts["a"][4], parts["b"][4]
    shared = np.intersect1d(ga, gb)
    keep_a = np.union1d(np.flatnonzero(np.isin(ga, shared)), np.arange(0, ga.size, 4))
    keep_b = np.union1d(np.flatnonzero(np.isin(gb, shared)), np.arange(1, gb.size, 4))
    a, b, res, f_max = _couple_parts(parts, keep_a=keep_a, keep_b=keep_b)
    assert res.ndof == keep_a.size + keep_b.size
    w2, Phi, Psi, _ = _reference(parts, keep_a, keep_b)
    err = A.compare(res, w2, Phi, Psi, f_max)
    assert err["freq_rel"] < TOL and err["proj_rel"] < TOL


def test_lattice_couple_interpolated_interface():
    """Sec. 3.10: fewer constraints at interpolated points (averages of neighbouring nodes)."""
    parts = _lattice("sym")
    Ka, Ma, Xa, ca, ga = parts["a"]
    Kb, Mb, Xb, cb, gb = parts["b"]
    a, b = A.modal_set(Ka, Ma, Xa, ca), A.modal_set(Kb, Mb, Xb, cb)
    Sa, Sb = A.stacked_constraint(ga, gb)          # 27 point constraints (9 nodes x 3)
    W = np.zeros((12, 27))                         # 4 interpolation points x 3 directions
    quads = [(0, 1, 3, 4), (1, 2, 4, 5), (3, 4, 6, 7), (4, 5, 7, 8)]
    for p, q in enumerate(quads):
        for d in range(3):
            W[3 * p + d, [3 * n + d for n in q]] = 0.25
    Ca, Cb = W @ Sa, W @ Sb
    f_max = _f_top(a, b)
    res = modal.couple(a, b, Ca, Cb, f_max)
    Kst = np.block([[Ka, np.zeros((Ka.shape[0], Kb.shape[0]))], [np.zeros((Kb.shape[0], Ka.shape[0])), Kb]])
    Mst = np.block([[Ma, np.zeros((Ka.shape[0], Kb.shape[0]))], [np.zeros((Kb.shape[0], Ka.shape[0])), Mb]])
    w2, Phi, Psi = A.constrained_reference(Kst, Mst, np.hstack([Ca, -Cb]))
    err = A.compare(res, w2, Phi, Psi, f_max)
    print("interpolated interface", err)
    assert res.attrs["health"]["constraint_rank"] == 12
    assert err["freq_rel"] < TOL and err["proj_rel"] < TOL and err["stiff_rel"] < TOL


def test_beams_coupled_at_a_joint_equal_one_beam():
    """Consistent-mass Euler-Bernoulli beams, w and theta coupled: not a lumped-mass case."""
    Ka, Ma, Xa, ca, ga = A.beam(4, 0.5, 2e4, 30.0, first=0)
    Kb, Mb, Xb, cb, gb = A.beam(3, 0.5, 2e4, 30.0, first=4)
    K, M, _, _, _ = A.beam(7, 0.5, 2e4, 30.0, first=0)
    a, b = A.modal_set(Ka, Ma, Xa, ca, mass=False), A.modal_set(Kb, Mb, Xb, cb, mass=False)
    Ca, Cb = A.stacked_constraint(ga, gb)
    f_max = _f_top(a, b)
    res = modal.couple(a, b, Ca, Cb, f_max)
    w2, Phi, Psi, _ = A.eig_modes(K, M)
    err = A.compare(res, w2, A.stack_map(ga, gb, K.shape[0]) @ Phi, A.stack_map(ga, gb, K.shape[0]) @ Psi, f_max)
    print("beams", err)
    assert err["n"] == err["n_ref"] and res.attrs["health"]["n_rigid"] == 2
    assert err["freq_rel"] < TOL and err["proj_rel"] < TOL and res.mass_kg is None


def test_fd_hook_helper():
    """The hook the FD blocks will use: check_coupling_exact on two lattice blocks."""
    parts = _lattice("sym")
    K, M, _, _, g = parts["whole"]
    pos = {v: i for i, v in enumerate(g)}
    (Ka, Ma, _, _, ga), (Kb, Mb, _, _, gb) = parts["a"], parts["b"]
    f_max = 0.8 * _f_top(A.modal_set(Ka, Ma), A.modal_set(Kb, Mb))
    res, err = A.check_coupling_exact(Ka, Ma, np.array([pos[v] for v in ga]), Kb, Mb,
                                      np.array([pos[v] for v in gb]), K, M, f_max)
    assert err["freq_rel"] < TOL and err["proj_rel"] < TOL
    whole = A.modal_set(K, M)                                  # modal-set-only hook
    err2 = A.compare_modal_sets(res, whole, np.concatenate([[pos[v] for v in ga], [pos[v] for v in gb]]),
                                f_max)
    assert err2["freq_rel"] < TOL and err2["proj_rel"] < TOL


# --------------------------------------------------------------------------- non-symmetric
@pytest.mark.parametrize("kind", ["diag", "block"])
def test_nonsymmetric_lattice_couple_equals_monolithic(kind):
    parts = _lattice(kind)
    a, b, res, f_max = _couple_parts(parts)
    assert not a.is_symmetric and not b.is_symmetric
    w2, Phi, Psi, imag = _reference(parts)
    assert imag < 1e-9 * np.abs(w2).max()
    err = A.compare(res, w2, Phi, Psi, f_max)
    h = res.attrs["health"]
    print(kind, err, {k: h[k] for k in ("max_abs_imag_omega2", "orthogonality_error", "cond_eigenvectors_1")})
    # right shapes are genuinely not M-orthogonal
    Mst = np.diag(np.concatenate([np.diag(parts["a"][1]), np.diag(parts["b"][1])]))
    G = res.shapes.T @ Mst @ res.shapes
    assert np.abs(G - np.diag(np.diag(G))).max() > 0.05 * np.abs(np.diag(G)).max()
    assert not res.is_symmetric and h["n_rigid"] == 6
    assert err["n"] == err["n_ref"]
    assert err["freq_rel"] < TOL and err["proj_rel"] < TOL and err["stiff_rel"] < TOL
    # bi-orthonormality and stiffness on the physical stacked model
    Kst = np.zeros_like(Mst)
    na = parts["a"][0].shape[0]
    Kst[:na, :na], Kst[na:, na:] = parts["a"][0], parts["b"][0]
    w2r = (2 * np.pi * res.freq_hz) ** 2
    assert np.abs(res.left.T @ Mst @ res.shapes - np.eye(res.n_modes)).max() < 1e-9
    assert np.abs(res.left.T @ Kst @ res.shapes - np.diag(w2r)).max() < 1e-9 * w2r.max()
    assert h["max_abs_imag_omega2"] < 1e-6 * w2r.max()


def test_nonsymmetric_chain_couple_equals_monolithic():
    m = np.linspace(1.0, 2.0, 10)
    k = np.linspace(1e3, 3e3, 9)
    d = np.random.default_rng(2).uniform(0.3, 3.0, 10)
    K, M = A.chain(m, k, 10.0)
    (Ka, Ma), (Kb, Mb), ga, gb = A.split_chain(m, k, 4, frac=0.6, ground=10.0)
    a = A.modal_set(A.diag_similar(Ka, d[ga]), Ma)
    b = A.modal_set(A.diag_similar(Kb, d[gb]), Mb)
    Ca, Cb = A.stacked_constraint(ga, gb)
    f_max = _f_top(a, b)
    res = modal.couple(a, b, Ca, Cb, f_max)
    w2, Phi, Psi, _ = A.eig_modes(A.diag_similar(K, d), M)
    L = A.stack_map(ga, gb, 10)
    err = A.compare(res, w2, L @ Phi, L @ Psi, f_max)
    assert err["freq_rel"] < TOL and err["proj_rel"] < TOL


def test_mixed_symmetric_and_nonsymmetric_parts():
    """a symmetric (D = 1 on all its nodes), b non-symmetric: result non-symmetric, exact."""
    parts = A.lattice_parts(3, 2, 2, 2, seed=1)
    n = 3 * 4 * 9
    d = np.random.default_rng(7).uniform(0.4, 2.5, n)
    d[parts["a"][4]] = 1.0
    parts = {k: (A.diag_similar(v[0], d[v[4]]),) + v[1:] for k, v in parts.items()}
    a, b, res, f_max = _couple_parts(parts)
    assert a.is_symmetric and not b.is_symmetric and not res.is_symmetric
    w2, Phi, Psi, _ = _reference(parts)
    err = A.compare(res, w2, Phi, Psi, f_max)
    assert err["freq_rel"] < TOL and err["proj_rel"] < TOL


def _assert_real_modes_match(res, w2_all, Phi, Psi, f_max, step=5):
    """res holds exactly the real modes of a (partly complex) reference spectrum w2_all."""
    scale = np.abs(w2_all).max()
    band = w2_all.real <= (2 * np.pi * f_max) ** 2
    real = (np.abs(w2_all.imag) <= 1e-9 * scale) & band
    n_cplx = int(np.count_nonzero(~real & band))
    assert n_cplx >= 2
    assert res.n_modes == int(real.sum())
    assert res.attrs["health"]["n_complex_dropped"] == n_cplx
    w2r = w2_all.real[real]
    order = np.argsort(w2r)
    w2r, Phi, Psi = w2r[order], Phi[:, real][:, order], Psi[:, real][:, order]
    w2r = np.where(np.abs(w2r) < 1e-9 * scale, 0, w2r)
    w2 = (2 * np.pi * res.freq_hz) ** 2
    el = w2r > 0
    assert np.max(np.abs(w2[el] - w2r[el]) / w2r[el]) < TOL
    worst = 0.0
    for r in np.flatnonzero(el)[::step]:          # rank-one phi psi^T per real elastic mode
        P0, P1 = np.outer(Phi[:, r], Psi[:, r]), np.outer(res.shapes[:, r], res.left[:, r])
        worst = max(worst, np.abs(P1 - P0).max() / np.abs(P0).max())
    assert worst < 1e-7
    return n_cplx, worst


def _eig_complex(K, M, N=None):
    """All eigenpairs (complex allowed) of K x = w2 M x, optionally on u = N p (test with N)."""
    if N is not None:
        K, M = N.T @ K @ N, N.T @ M @ N
    lam, X = sla.eig(np.linalg.solve(M, K))
    Y = np.linalg.inv(M @ X).T
    if N is not None:
        X, Y = N @ X, N @ Y
    return lam, X, Y


def test_fix_dense_constraint_nonsymmetric_keeps_exactly_the_real_modes():
    """Dense (interpolating) C on a diagonally-similar K: the constrained spectrum has complex pairs."""
    K, M, ms, C = _fix_case("diag", "interp")
    with pytest.warns(SpectrumWarning, match="complex"):
        res = modal.fix(ms, C, 0.8 * ms.freq_hz.max() / modal.BAND_MARGIN, complex_pairs="drop")
    lam, X, Y = _eig_complex(K, M, sla.null_space(C))
    n_cplx, worst = _assert_real_modes_match(res, lam, X, Y, 0.8 * ms.freq_hz.max() / modal.BAND_MARGIN)
    print("fix dense C, non-symmetric: complex dropped", n_cplx, "worst rank-one error", worst)


def test_generic_nonsymmetric_keeps_exactly_the_real_modes():
    """Tilted bars (W-AFDA-like): the assembled spectrum has a few complex pairs. The
    coupled set must contain exactly the real modes of the monolithic system (none
    invented, none lost) and warn about the complex ones."""
    parts = _lattice("sym", tilt=0.01)
    for key in ("a", "b"):
        _, _, _, imag = A.eig_modes(*parts[key][:2])
        assert imag < 1e-10 * 1e8
    with pytest.warns(SpectrumWarning, match="complex"):
        a, b, res, f_max = _couple_parts(parts, complex_pairs="drop")
    K, M, _, _, g = parts["whole"]
    lam, X, Y = _eig_complex(K, M)
    pos = {v: i for i, v in enumerate(g)}
    L = A.stack_map([pos[v] for v in parts["a"][4]], [pos[v] for v in parts["b"][4]], K.shape[0])
    n_cplx, worst = _assert_real_modes_match(res, lam, L @ X, L @ Y, f_max)
    print("tilted bars: complex dropped", n_cplx, "worst rank-one error", worst)


# --------------------------------------------------------------------------- fix
def _fix_case(kind, which):
    K, M, X, comp, g = _lattice(kind)["whole"]
    ms = A.modal_set(K, M, X, comp)
    x0 = np.flatnonzero(X[:, 0] == 0.0)
    if which == "face":          # fixed face: all components at x = 0
        C = modal.selection_matrix(ms.ndof, x0)
    elif which == "symmetry":    # symmetry plane: only u_x = 0 at x = 0
        C = modal.selection_matrix(ms.ndof, x0[comp[x0] == 0])
    else:                        # interpolated points on the face (averages), dense C
        z = x0[comp[x0] == 2]
        C = np.zeros((4, ms.ndof))
        for r in range(4):
            C[r, z[r:r + 3]] = [0.25, 0.5, 0.25]
    return K, M, ms, C


@pytest.mark.parametrize("kind,which", [("sym", "face"), ("sym", "symmetry"), ("sym", "interp"),
                                        ("diag", "face"), ("diag", "symmetry"), ("block", "face")])
def test_fix_equals_directly_constrained(kind, which):
    K, M, ms, C = _fix_case(kind, which)
    Cd = C.toarray() if hasattr(C, "toarray") else C
    w2, Phi, Psi = A.constrained_reference(K, M, Cd)
    f_max = 0.8 * ms.freq_hz.max() / modal.BAND_MARGIN
    res = modal.fix(ms, C, f_max)
    err = A.compare(res, w2, Phi, Psi, f_max)
    print(kind, which, err, res.attrs["health"]["constraint_rank"])
    assert err["n"] == err["n_ref"]
    assert err["freq_rel"] < TOL and err["proj_rel"] < TOL and err["stiff_rel"] < TOL
    assert res.is_symmetric == (kind == "sym")
    assert np.abs(Cd @ res.shapes).max() < 1e-10 * np.abs(res.shapes).max()
    assert res.attrs["health"]["n_rigid"] == (0 if which == "face" else
                                              {"symmetry": 3, "interp": 4}[which])  # Ty,Tz,Rx | Tx,Ty,Ry,Rz


def test_fix_redundant_constraints_enforce_the_true_rank():
    K, M, ms, C = _fix_case("sym", "face")
    Cd = C.toarray()
    Cr = np.vstack([Cd, Cd[:5], 0.3 * Cd[6] - 2.0 * Cd[7]])     # 6 redundant rows
    f_max = 0.8 * ms.freq_hz.max() / modal.BAND_MARGIN
    r1, r2 = modal.fix(ms, C, f_max), modal.fix(ms, Cr, f_max)
    h = r2.attrs["health"]
    print("redundant", {k: h[k] for k in ("n_constraints", "constraint_rank", "sv_ratio_min_enforced",
                                          "sv_ratio_max_dropped")})
    assert h["n_constraints"] == Cd.shape[0] + 6 and h["constraint_rank"] == Cd.shape[0]
    assert h["sv_ratio_max_dropped"] < 1e-14 and h["sv_ratio_min_enforced"] > 1e-6
    assert np.allclose(r1.freq_hz, r2.freq_hz, rtol=1e-10)


def test_fix_then_couple_and_truncation_warning():
    K, M, ms, C = _fix_case("sym", "face")
    with pytest.warns(TruncationWarning, match="f_max"):
        modal.fix(ms, C, ms.freq_hz.max())
    with warnings.catch_warnings():
        warnings.simplefilter("error", TruncationWarning)
        modal.fix(ms, C, ms.freq_hz.max() / 1.2)


def test_couple_truncation_warning_names_the_input():
    m = np.linspace(1.0, 2.0, 8)
    (Ka, Ma), (Kb, Mb), ga, gb = A.split_chain(m, np.full(7, 1e3), 3)
    a, b = A.modal_set(Ka, Ma), A.modal_set(Kb, Mb)
    Ca, Cb = A.stacked_constraint(ga, gb)
    with pytest.warns(TruncationWarning, match="couple: b"):
        modal.couple(a.select_modes(np.arange(a.n_modes)), b.select_modes([0, 1]), Ca, Cb,
                     0.9 * a.freq_hz.max() / modal.BAND_MARGIN)


def test_metadata_groups_provenance_and_roundtrip(tmp_path):
    parts = _lattice("diag")
    a, b, res, f_max = _couple_parts(parts)
    snap = [x.copy() for x in (a.shapes, a.left_shapes, b.shapes, b.left_shapes, a.freq_hz)]
    res2 = modal.couple(a, b, *A.stacked_constraint(parts["a"][4], parts["b"][4]), f_max)
    for before, after in zip(snap, (a.shapes, a.left_shapes, b.shapes, b.left_shapes, a.freq_hz)):
        assert np.array_equal(before, after)                     # inputs untouched
    assert not np.shares_memory(res2.shapes, a.shapes) and np.array_equal(res2.freq_hz, res.freq_hz)
    na = a.ndof
    assert np.array_equal(res.coords, np.vstack([a.coords, b.coords]))
    assert np.array_equal(res.component, np.concatenate([a.component, b.component]))
    assert np.array_equal(res.mass_kg, np.concatenate([a.mass_kg, b.mass_kg]))
    assert np.array_equal(res.group("a:face"), np.arange(3))
    assert np.array_equal(res.group("b:top"), [na + 4])
    assert np.array_equal(res.group("face"), np.r_[0, 1, 2, na, na + 1, na + 2])
    assert np.array_equal(res.group("top"), [na + 4])
    prov, h = res.attrs["provenance"], res.attrs["health"]
    assert prov["operation"] == "couple" and prov["f_max_hz"] == f_max
    for key in ("modes_kept", "constraint_rank", "orthogonality_error", "max_abs_imag_omega2",
                "n_complex_dropped", "sv_ratio_min_enforced"):
        assert key in h
    res.save(tmp_path / "c.h5")
    back = ModalSet.load(tmp_path / "c.h5")
    assert np.array_equal(back.left_shapes, res.left_shapes)
    assert back.attrs["health"]["modes_kept"] == res.n_modes
    fixed = modal.fix(res, modal.selection_matrix(res.ndof, res.group("face")), f_max / 2)
    assert fixed.groups.keys() == res.groups.keys()
    assert fixed.attrs["provenance"]["input"]["operation"] == "couple"


def test_bad_input_raises_before_work():
    m = np.ones(4)
    K, M = A.chain(m, np.ones(3) * 1e3)
    a = A.modal_set(K, M)
    C = np.eye(4)[:1]
    with pytest.raises(ValueError, match=r"Ca has 3 columns .* ndof = 4"):
        modal.couple(a, a, C[:, :3], C, 10.0)
    with pytest.raises(ValueError, match="Cb"):
        modal.couple(a, a, C, np.ones((1, 5)), 10.0)
    with pytest.raises(ValueError, match="same number of rows"):
        modal.couple(a, a, C, np.eye(4)[:2], 10.0)
    for bad in (0.0, -1.0, np.nan, np.inf, "x"):
        with pytest.raises(ValueError, match="f_max"):
            modal.couple(a, a, C, C, bad)
        with pytest.raises(ValueError, match="f_max"):
            modal.fix(a, C, bad)
    with pytest.raises(ValueError, match=r"C has 5 columns"):
        modal.fix(a, np.ones((2, 5)), 10.0)
    with pytest.raises(ValueError, match="names"):
        modal.couple(a, a, C, C, 10.0, names=("a", "a"))
    with pytest.raises(ValueError, match="names"):
        modal.couple(a, a, C, C, 10.0, names=("a/x", "b"))
    with pytest.raises(ValueError, match="rank_rtol"):
        modal.fix(a, C, 10.0, rank_rtol=-1)
    with pytest.raises(ValueError, match="non-finite"):
        modal.fix(a, np.full((1, 4), np.nan), 10.0)
    with pytest.raises(TypeError, match="ModalSet"):
        modal.fix(K, C, 10.0)


# --------------------------------------------------------------------------- complex pairs, band solver, join
def test_realify_keeps_the_complex_pairs_as_real_pairs():
    """Default complex_pairs="realify": the real modes are those of "drop", and each
    in-band complex pair a +- ib of the reduced problem is kept as two modes at a."""
    K, M, ms, C = _fix_case("diag", "interp")
    f_max = 0.8 * ms.freq_hz.max() / modal.BAND_MARGIN
    with pytest.warns(SpectrumWarning, match="complex"):
        dropped = modal.fix(ms, C, f_max, complex_pairs="drop")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpectrumWarning)
        kept = modal.fix(ms, C, f_max)
    lam, _, _ = _eig_complex(K, M, sla.null_space(C))
    scale = np.abs(lam).max()
    band = lam.real <= (2 * np.pi * f_max) ** 2
    cplx = band & (np.abs(lam.imag) > 1e-9 * scale)
    h = kept.attrs["health"]
    assert h["n_complex_realified"] == int(cplx.sum()) >= 2 and h["n_complex_dropped"] == 0
    assert kept.n_modes == dropped.n_modes + int(cplx.sum())
    w2 = np.sort((2 * np.pi * kept.freq_hz) ** 2)
    ref = np.sort(np.where(np.abs(lam.real[band]) < 1e-9 * scale, 0.0, lam.real[band]))
    assert np.allclose(w2, ref, rtol=1e-8, atol=1e-8 * scale)
    assert np.abs(kept.left.T @ (M @ kept.shapes) - np.eye(kept.n_modes)).max() < 1e-8
    assert h["max_rel_imag_realified"] == pytest.approx(
        np.max(np.abs(lam.imag[cplx]) / np.abs(lam.real[cplx])), rel=1e-6)


def _random_modal_problem(n=2400, n_c=300, seed=3, skew=0.0):
    rng = np.random.default_rng(seed)
    omega2 = np.sort(rng.uniform(0.0, 1.0, n) ** 1.5) * (2 * np.pi * 100.0) ** 2
    omega2[:6] = 0.0
    S_r = rng.standard_normal((n_c, n)) / np.sqrt(1.0 + omega2 / omega2.max() * 50)
    S_l = None if skew == 0 else S_r + skew * rng.standard_normal((n_c, n)) / np.sqrt(1.0 + omega2 / omega2.max() * 50)
    return omega2, S_r, S_l


@pytest.mark.parametrize("skew", [0.0, 0.05])
def test_band_solver_equals_dense(skew):
    """The bordered shift-invert band solver gives the dense null-space result (same
    eigenvalues, same rank-one modal terms) on a problem with 2,400 modes, 300
    constraints and ~250 constrained modes in the band."""
    omega2, S_r, S_l = _random_modal_problem(skew=skew)
    w2_max = (2 * np.pi * 25.0) ** 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpectrumWarning)
        wd, Qd, Ld, hd = reduce.constrained_modes(omega2, S_r, S_l, w2_max, modal.RANK_RTOL, method="dense")
        wb, Qb, Lb, hb = reduce.constrained_modes(omega2, S_r, S_l, w2_max, modal.RANK_RTOL, method="band")
    assert wd.size == wb.size > 100
    assert hb["band_solver"].startswith("bordered") and hb["constraint_rank"] == hd["constraint_rank"] == 300
    el = wd > 0
    assert np.max(np.abs(wb[el] - wd[el]) / wd[el]) < 1e-9
    Ld = Qd if Ld is None else Ld
    Lb = Qb if Lb is None else Lb
    P_d, P_b = Qd[:, el] @ Ld[:, el].T, Qb[:, el] @ Lb[:, el].T   # spectral projector of the band
    assert np.abs(P_b - P_d).max() / np.abs(P_d).max() < 1e-8
    assert hb["orthogonality_error"] < 1e-10 and np.abs(S_r @ Qb).max() < 1e-10 * np.abs(S_r).max()


@pytest.mark.parametrize("skew, krylov", [(0.0, "arpack"), (0.05, "arpack"), (0.05, "block"), (0.05, "schur")])
def test_band_solver_in_several_slices_equals_dense(skew, krylov, monkeypatch):
    """With at most 60 eigenvalues per slice the band (~250 modes) takes several
    slices; the result is the dense one and every overlap agrees."""
    omega2, S_r, S_l = _random_modal_problem(skew=skew)
    w2_max = (2 * np.pi * 25.0) ** 2
    monkeypatch.setattr(bandsolve, "BAND_SLICE_MODES", 60)
    monkeypatch.setattr(bandsolve, "BAND_KRYLOV", krylov)
    lines = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpectrumWarning)
        wd, Qd, Ld, hd = reduce.constrained_modes(omega2, S_r, S_l, w2_max, modal.RANK_RTOL, method="dense")
        wb, Qb, Lb, hb = reduce.constrained_modes(omega2, S_r, S_l, w2_max, modal.RANK_RTOL, method="band",
                                                  progress=lines.append)
    assert hb["band_solver_slices"] >= 4 and hb["band_solver_overlap_checked"] > 0
    assert hb["band_solver_overlap_mismatch"] == 0
    # one numbered line per slice ("slice kept beyond the gap" re-reports one of them)
    assert sum(re.search(r"band solver: slice \d+:", line) is not None for line in lines) == hb["band_solver_slices"]
    _assert_same_band((wd, Qd, Ld), (wb, Qb, Lb))
    assert hb["orthogonality_error"] < 1e-10


def _assert_same_band(ref, got):
    """Same eigenvalues (1e-9) and spectral projector of the elastic band (1e-8)."""
    (w_ref, Q_ref, L_ref), (w_got, Q_got, L_got) = ref, got
    assert w_ref.size == w_got.size
    el = w_ref > 0
    assert np.max(np.abs(w_got[el] - w_ref[el]) / w_ref[el]) < 1e-9
    L_ref = Q_ref if L_ref is None else L_ref
    L_got = Q_got if L_got is None else L_got
    P_ref, P_got = Q_ref[:, el] @ L_ref[:, el].T, Q_got[:, el] @ L_got[:, el].T
    assert np.abs(P_got - P_ref).max() / np.abs(P_ref).max() < 1e-8


def test_join_equals_couple_then_fix():
    """join([a, b], [coupling rows; fixing rows]) equals couple (all modes kept) then fix."""
    parts = _lattice("diag")
    Ka, Ma, Xa, ca, ga = parts["a"]
    Kb, Mb, Xb, cb, gb = parts["b"]
    a = A.modal_set(Ka, Ma, Xa, ca, groups={"face": np.arange(3)})
    b = A.modal_set(Kb, Mb, Xb, cb, groups={"face": np.arange(3)})
    Ca, Cb = A.stacked_constraint(ga, gb)
    f_all = 2 * max(a.freq_hz.max(), b.freq_hz.max())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        coupled = modal.couple(a, b, Ca, Cb, f_all)
    fixrows = modal.selection_matrix(coupled.ndof, [a.ndof + b.ndof - 1, a.ndof + b.ndof - 2])
    f_max = 0.5 * min(a.freq_hz.max(), b.freq_hz.max())
    stepwise = modal.fix(coupled, fixrows, f_max)
    C = sp.vstack([sp.hstack([sp.csr_matrix(Ca), -sp.csr_matrix(Cb)]), sp.csr_matrix(fixrows)])
    joined = modal.join([a, b], C, f_max, names=["a", "b"])
    assert joined.n_modes == stepwise.n_modes > 3
    el = stepwise.freq_hz > 1e-6
    assert np.max(np.abs(joined.freq_hz[el] - stepwise.freq_hz[el]) / stepwise.freq_hz[el]) < 1e-9
    P0 = stepwise.shapes[:, el] @ stepwise.left[:, el].T
    P1 = joined.shapes[:, el] @ joined.left[:, el].T
    assert np.abs(P1 - P0).max() / np.abs(P0).max() < 1e-8
    assert np.array_equal(joined.group("face"), coupled.group("face"))
    with pytest.raises(ValueError, match="names must be 2 distinct"):
        modal.join([a, b], C, f_max, names=["a", "a"])
    with pytest.raises(ValueError, match="columns but the modal set has ndof"):
        modal.join([a, b], C[:, :-1], f_max)


def test_band_slice_size_grows_with_the_problem_and_is_clipped():
    k = [bandsolve.band_slice_modes(n, r) for n, r in ((3_000, 400), (7_500, 1_000), (15_000, 2_000), (60_000, 8_000))]
    assert k[0] == bandsolve.BAND_SLICE_MODES_MIN
    assert k == sorted(k) and k[1] > k[0]
    assert k[-1] == bandsolve.BAND_SLICE_MODES


def _band_both_ways(omega2, S_r, S_l, w2_max, monkeypatch, concurrent, krylov="arpack"):
    monkeypatch.setattr(bandsolve, "BAND_SLICE_MODES", 60)
    monkeypatch.setattr(bandsolve, "BAND_CONCURRENT", concurrent)
    monkeypatch.setattr(bandsolve, "BAND_KRYLOV", krylov)
    lines = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpectrumWarning)
        out = reduce.constrained_modes(omega2, S_r, S_l, w2_max, modal.RANK_RTOL, method="band",
                                       progress=lines.append)
    return out, lines


@pytest.mark.parametrize("skew, krylov", [(0.0, "arpack"), (0.05, "arpack"), (0.05, "schur")])
def test_concurrent_slices_equal_sequential(skew, krylov, monkeypatch):
    """Slices solved four at a time, their bordered solves batched, give the band of
    slices solved one after another (and of the dense solver): same eigenvalues, same
    spectral projector, no overlap mismatch, in fewer rounds than slices. With the
    Krylov-Schur runs the round limits BLAS to one thread and restores it after."""
    from threadpoolctl import threadpool_info

    omega2, S_r, S_l = _random_modal_problem(skew=skew)
    w2_max = (2 * np.pi * 25.0) ** 2
    blas_before = [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]
    (w1, Q1, L1, h1), _ = _band_both_ways(omega2, S_r, S_l, w2_max, monkeypatch, 1, krylov)
    (w4, Q4, L4, h4), lines = _band_both_ways(omega2, S_r, S_l, w2_max, monkeypatch, 4, krylov)
    assert [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"] == blas_before
    assert h4["band_solver_concurrent"] == 4 and h1["band_solver_concurrent"] == 1
    assert h4["band_solver_rounds"] < h4["band_solver_slices"] and h4["band_solver_slices"] >= 4
    assert h4["band_solver_overlap_mismatch"] == 0 and h4["band_solver_overlap_checked"] > 0
    assert sum(re.search(r"band solver: slice \d+:", line) is not None for line in lines) == h4["band_solver_slices"]
    assert any("slices at once" in line for line in lines)
    assert w1.size > 100
    _assert_same_band((w1, Q1, L1), (w4, Q4, L4))
    assert h4["orthogonality_error"] < 1e-10


def test_batched_bordered_solves_equal_single_solves():
    """factor.many(shifts) solves a mixed batch (plain and transposed, vectors and a
    block, two shifts) as the single solves do, to round-off."""
    omega2, S_r, S_l = _random_modal_problem(n=600, n_c=80, skew=0.05)
    R_r = np.linalg.qr(S_r.T)[0].T
    R_l = np.linalg.qr(S_l.T)[0].T
    factor = bandsolve.BorderedFactor(omega2, R_r, R_l)
    rng = np.random.default_rng(0)
    shifts = [1.0e3, 5.0e4]
    items = [(0, rng.standard_normal(600), "N"), (1, rng.standard_normal(600), "T"),
             (1, rng.standard_normal((600, 3)), "N"), (0, rng.standard_normal(600), "T")]
    batched = factor.many(shifts)(items)
    for (slot, b, trans), x in zip(items, batched):
        single = factor(shifts[slot])(b, trans)
        assert x.shape == b.shape
        assert np.abs(x - single).max() <= 1e-12 * np.abs(single).max()


def test_batched_solves_from_two_threads_equal_sequential():
    """The Krylov-Schur rounds run halves of a batch in two threads on one BLAS thread.
    scipy's bundled OpenBLAS getrs gives wrong results when called so (bandsolve.GETRS_LOCK):
    the solves from two threads at once must equal the sequential ones, every time."""
    from concurrent.futures import ThreadPoolExecutor

    from threadpoolctl import threadpool_limits

    rng = np.random.default_rng(3)
    n, r = 2500, 1200
    omega2 = np.sort(rng.uniform(0.0, 1.0e6, n))
    R_r = np.linalg.qr(rng.standard_normal((n, r)))[0].T
    R_l = np.linalg.qr(R_r.T + 0.05 * rng.standard_normal((n, r)))[0].T
    solve_many = bandsolve.BorderedFactor(omega2, R_r, R_l).many([2.0e5, 6.0e5])
    halves = [[(0, rng.standard_normal((n, 3)), "N"), (1, rng.standard_normal((n, 2)), "N")],
              [(0, rng.standard_normal((n, 3)), "T"), (1, rng.standard_normal(n), "T")]]
    reference = [solve_many(h) for h in halves]
    wrong = 0
    with threadpool_limits(limits=1, user_api="blas"), ThreadPoolExecutor(2) as pool:
        for _ in range(40):
            for got, ref in zip(pool.map(solve_many, halves), reference):
                wrong += sum(int(np.abs(x - y).max() > 1e-12 * np.abs(y).max()) for x, y in zip(got, ref))
    assert wrong == 0


def test_concurrent_slices_survive_a_wrong_density_estimate():
    """A counting estimate that puts every eigenvalue at one point leaves gaps between
    the planned slices; later rounds fill them and the band is still the dense one."""
    from railvib import eigen

    omega2, S_r, S_l = _random_modal_problem(skew=0.05)
    w2_max = (2 * np.pi * 25.0) ** 2
    R_r, _, _ = constraint.row_basis(S_r, modal.RANK_RTOL)
    R_l, _, _ = constraint.row_basis(S_l, modal.RANK_RTOL, rank=R_r.shape[0])
    scale = float(omega2.max())
    lines = []
    band = eigen.sliced_spectrum(bandsolve.BorderedFactor(omega2, R_r, R_l), omega2.size, w2_max, scale,
                                 slice_modes=60, tol=1e-11, lam_start=-0.01 * w2_max, concurrent=4,
                                 counting=lambda lam: 0.0 if lam < 0.8 * w2_max else float(omega2.size),
                                 progress=lines.append)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpectrumWarning)
        wd, _, _, _ = reduce.constrained_modes(omega2, S_r, S_l, w2_max, modal.RANK_RTOL, method="dense")
    assert band.health["overlap_mismatch"] == 0 and band.health["rounds"] >= 3
    assert band.eigenvalues.size == wd.size
    el = wd > 0
    assert np.max(np.abs(band.eigenvalues[el] - wd[el]) / wd[el]) < 1e-9


def test_a_round_takes_the_tail_that_finishes_the_band():
    from railvib import eigen

    plans = [(float(i), 10) for i in range(5)]
    assert eigen.round_plans(plans, 4, 0.25) == plans                   # 5 <= 1.25 x 4: one round
    assert eigen.round_plans(plans + [(5.0, 10)], 4, 0.25) == plans[:4]  # 6 slices: 4 now, 2 later
    assert eigen.round_plans(plans[:3], 4, 0.25) == plans[:3]
    assert eigen.round_plans(plans[:2], 1, 0.25) == plans[:1]
    assert eigen.round_plans(plans, 4) == plans[:4]                     # the default: no folding


def test_a_round_folds_the_tail_when_asked(monkeypatch):
    """BAND_FOLD_TAIL set at run time takes effect: one round fewer, the same band."""

    omega2, S_r, S_l = _random_modal_problem(skew=0.05)
    w2_max = (2 * np.pi * 25.0) ** 2
    (w0, Q0, L0, h0), _ = _band_both_ways(omega2, S_r, S_l, w2_max, monkeypatch, 4)
    monkeypatch.setattr(bandsolve, "BAND_FOLD_TAIL", 0.5)
    (w1, Q1, L1, h1), _ = _band_both_ways(omega2, S_r, S_l, w2_max, monkeypatch, 4)
    assert (h0["band_solver_rounds"], h1["band_solver_rounds"]) == (3, 2)    # the last round folded in
    assert h1["band_solver_overlap_mismatch"] == 0
    _assert_same_band((w0, Q0, L0), (w1, Q1, L1))


def test_concurrent_slices_need_a_batched_factor():
    from railvib import eigen

    with pytest.raises(ValueError, match="concurrent .slices solved at once. must be a positive integer; got 0"):
        eigen.sliced_spectrum(lambda sigma: None, 100, 1.0, 1.0, concurrent=0)
    with pytest.raises(ValueError, match="concurrent > 1 needs a factor with a many"):
        eigen.sliced_spectrum(lambda sigma: None, 100, 1.0, 1.0, concurrent=2)


def test_an_error_in_a_batched_solve_reaches_the_caller():
    """An exception raised by the batched solve stops every slice of the round and is
    raised by sliced_spectrum, instead of leaving threads waiting."""
    from railvib import eigen

    class Broken:
        def __call__(self, sigma):
            raise AssertionError("not used")

        def many(self, shifts):
            def solve_many(items):
                raise FloatingPointError("singular Schur complement")
            return solve_many

    with pytest.raises(FloatingPointError, match="singular Schur complement"):
        eigen.sliced_spectrum(Broken(), 200, 1.0, 1.0, slice_modes=10, concurrent=3)


def test_a_slice_whose_left_run_misses_eigenvalues_is_solved_again_by_arpack(monkeypatch):
    """If a slice's right and left Krylov-Schur runs disagree (here the left run is made
    to lose its three nearest eigenpairs), the round solves that slice again by ARPACK
    and the band is still the dense one."""
    from railvib.krylov import KRYLOV, krylov_schur

    real = krylov_schur

    def lossy(solve, n, sigma, k, trans, tol=1e-10, **kw):
        lam, vec = real(solve, n, sigma, k, trans, tol, **kw)
        if trans == "T":
            keep = np.argsort(np.abs(lam - sigma))[3:]
            lam, vec = lam[keep], vec[:, keep]
        return lam, vec

    monkeypatch.setitem(KRYLOV, "schur", lossy)
    omega2, S_r, S_l = _random_modal_problem(skew=0.05)
    w2_max = (2 * np.pi * 25.0) ** 2
    (w4, Q4, L4, h4), lines = _band_both_ways(omega2, S_r, S_l, w2_max, monkeypatch, 4, "schur")
    assert any("solved again by ARPACK" in line for line in lines)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpectrumWarning)
        wd, Qd, Ld, _ = reduce.constrained_modes(omega2, S_r, S_l, w2_max, modal.RANK_RTOL, method="dense")
    _assert_same_band((wd, Qd, Ld), (w4, Q4, L4))
