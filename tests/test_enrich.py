"""Residual-flexibility enrichment of the layer modes (railvib.enrich).

The key checks compare fixing and coupling of modal sets with the SAME constraints
imposed directly on the finite-difference blocks: the constrained K, M (constraint
rows ``C_sel @ E_face`` on the face operator) solved as a Lagrange-multiplier bordered
system by sparse shift-invert Arnoldi. That reference shares nothing with the modal
code but the FD matrices and the face operator.
"""

import math
import warnings

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from railvib import fdgrid, ground, modal, soil
from railvib.enrich import Enrichment, load_points
from railvib.material import Material
from railvib.soil import layer_modes

SIZE, SPACING = (6.0, 5.0, 2.0), (0.5, 0.5, 0.4)   # 12 x 10 x 5 cells, 1,488 DOFs
E, NU, RHO = 100e6, 0.3, 2000.0
F_MAX = 80.0           # layer band, Hz
F_CUT = 64.0           # fixing / coupling keeps modes below this (band margin 1.25)
CS = 1.0               # constraint lattice spacing, m
N_CMP = 10             # lowest constrained modes compared


def _direct_constrained(k, m, c_full, n_modes, n_rigid=0, sigma=-(2 * math.pi * 1.0) ** 2):
    """Lowest ``n_modes`` elastic frequencies (Hz) of K u = w^2 M u + C^T mu, C u = 0.

    The bordered (Lagrange-multiplier) pencil ``([[K, C^T], [C, 0]], [[M, 0], [0, 0]])``
    by shift-invert Arnoldi on a sparse LU; the multiplier rows give infinite
    eigenvalues, which shift-invert maps to 0; the start vector is purified by three
    applications of the operator (their Jordan chains). Checked on the stacked blocks
    below against a dense null-space solve: 4e-6 (the dense values' rounding).
    """
    nc = c_full.shape[0]
    c_full = c_full * abs(k).max()   # scaled like K: unscaled, the saddle-point LU loses ~1e-3
    a = sp.bmat([[k, c_full.T], [c_full, None]]).tocsc()
    b = sp.diags(np.concatenate([m, np.zeros(nc)])).tocsc()
    lu = spla.splu((a - sigma * b).tocsc())
    apply = lambda x: lu.solve(b @ x)  # noqa: E731
    op = spla.LinearOperator(a.shape, matvec=apply, dtype=float)
    v0 = apply(apply(apply(np.random.default_rng(0).standard_normal(a.shape[0]))))
    nu_, _ = spla.eigs(op, k=n_modes + n_rigid + 6, which="LM", tol=1e-13, v0=v0)
    lam = sigma + 1.0 / nu_
    elastic = lam.real > 1e-2 * abs(sigma)     # drop the rigid cluster (f < 0.1 Hz)
    assert np.count_nonzero(~elastic) >= n_rigid
    lam = lam[elastic]
    lam = lam[np.argsort(lam.real)][:n_modes]
    assert np.abs(lam.imag).max() < 1e-8 * np.abs(lam).max()
    return np.sqrt(np.clip(lam.real, 0, None)) / (2 * math.pi)


def _fd(size, e=E):
    grid = fdgrid.Grid.from_size(size, SPACING)
    k, m = fdgrid.system_matrices(grid, Material(e, NU, RHO))
    return k, m, soil.face_operator(grid)[0]


@pytest.fixture(scope="module")
def block():
    plain = soil.layer_modes(size_m=SIZE, spacing_m=SPACING, material=Material(E, NU, RHO), f_max_hz=F_MAX)
    enr = layer_modes(size_m=SIZE, spacing_m=SPACING, material=Material(E, NU, RHO), f_max_hz=F_MAX,
                      enrichment=Enrichment(constraint_spacing_m=CS))
    return plain, enr


def test_classes_in_worker_processes_equal_the_sequential_solve(block):
    """solver workers = 2: the classes (band and enrichment) run in two processes; the
    result is the sequential one (same arithmetic, one BLAS thread each)."""
    _, enr = block
    lines = []
    par = layer_modes(size_m=SIZE, spacing_m=SPACING, material=Material(E, NU, RHO), f_max_hz=F_MAX,
                      enrichment=Enrichment(constraint_spacing_m=CS), solver={"workers": 2}, progress=lines.append)
    assert np.array_equal(par.freq_hz, enr.freq_hz)
    assert np.abs(par.shapes - enr.shapes).max() <= 1e-12 * np.abs(enr.shapes).max()
    assert np.abs(par.left_shapes - enr.left_shapes).max() <= 1e-12 * np.abs(enr.left_shapes).max()
    assert par.attrs["enrichment"] == enr.attrs["enrichment"]
    assert sum(line.startswith("class ") and "enrichment Ritz pairs" in line for line in lines) == 8


def test_band_modes_are_reproduced(block):
    plain, enr = block
    h = enr.attrs["health"]
    assert h["n_band"] == plain.n_modes
    assert h["n_enrichment"] > 0 and h["n_load_points"] > 0
    assert h["enrichment_min_freq_hz"] > F_MAX
    # identical band: same frequencies (and shapes) below f_max
    np.testing.assert_array_equal(enr.below(F_MAX).freq_hz, plain.freq_hz)
    np.testing.assert_array_equal(enr.shapes[:, :plain.n_modes], plain.shapes)
    np.testing.assert_array_equal(enr.left_shapes[:, :plain.n_modes], plain.left_shapes)
    # the same DOFs as layer_modes
    np.testing.assert_array_equal(enr.coords, plain.coords)
    np.testing.assert_array_equal(enr.component, plain.component)
    np.testing.assert_array_equal(enr.mass_kg, plain.mass_kg)
    assert set(enr.groups) == set(plain.groups)
    for g in plain.groups:
        np.testing.assert_array_equal(enr.groups[g], plain.groups[g])
    assert enr.attrs["provenance"]["enrichment"]["constraint_spacing_m"] == CS
    assert enr.attrs["enrichment"]["mode_index"] == list(range(plain.n_modes, enr.n_modes))


def test_bi_orthonormal_real_spectrum(block):
    _, enr = block
    h = enr.attrs["health"]
    assert np.all(np.isfinite(enr.freq_hz)) and np.all(np.diff(enr.freq_hz) >= 0)
    assert h["rigid_modes"] == 6
    assert h["enrichment_biorth_error"] < 1e-8
    assert h["band_enrichment_coupling_rel"] < 1e-8
    assert h["enrichment_max_rel_imag"] < 0.05        # skew part of complex pairs (reported)


def test_static_flexibility_at_the_load_points_is_exact(block):
    """sum_r phi_r psi_r^T / (w_r^2 - s) over all modes = E (K - s M)^-1 E_sel^T.

    The reference is one sparse solve on the full grid (no symmetry classes); the
    band modes alone miss most of it. Exact in the Ritz subspace; the residual 3e-4 is
    the skew part of the complex enrichment pairs discarded by ``realify``
    (``complex_pairs="drop"`` gives 8 %).
    """
    plain, enr = block
    s = enr.attrs["health"]["shift_rad2_s2"]
    k, m, e_face = _fd(SIZE)
    grid = fdgrid.Grid.from_size(SIZE, SPACING)
    _, xyz, comp, _, face = soil.face_operator(grid)
    sel = load_points(face, xyz, comp, CS)[::7]
    ref = e_face @ spla.splu(sp.csc_matrix(k - s * sp.diags(m))).solve(e_face[sel].T.toarray())

    def modal_flex(ms):
        w2 = ms.omega_rad_s ** 2
        return ms.shapes @ (ms.left_shapes[sel].T / (w2 - s)[:, None])

    scale = np.abs(ref).max()
    err_enr = np.abs(modal_flex(enr) - ref).max() / scale
    err_plain = np.abs(modal_flex(plain) - ref).max() / scale
    assert err_enr < 2e-3 and err_plain > 0.3, (err_enr, err_plain)   # measured 3e-4, 0.82


def test_fixing_converges_with_enrichment(block):
    plain, enr = block
    k, m, e_face = _fd(SIZE)
    c_sel = ground.fixing_constraints(plain, size_y_m=SIZE[1], spacing_m=CS)
    f_ref = _direct_constrained(k, m, (c_sel @ e_face).tocsr(), N_CMP)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", modal.TruncationWarning)
        warnings.simplefilter("ignore", modal.SpectrumWarning)   # complex pairs near F_CUT
        f_plain = modal.fix(plain, c_sel, F_CUT).freq_hz
        f_enr = modal.fix(enr, c_sel, F_CUT).freq_hz
    assert f_enr.size >= N_CMP
    err_enr = float(np.abs(f_enr[:N_CMP] / f_ref - 1).max())
    n = min(N_CMP, f_plain.size)
    err_plain = float(np.abs(f_plain[:n] / f_ref[:n] - 1).max())
    msg = (f"{c_sel.shape[0]} constraints; lowest {N_CMP} fixed modes: direct {np.round(f_ref, 3)}, "
           f"enriched {np.round(f_enr[:N_CMP], 3)} (max err {err_enr:.2e}), plain "
           f"{np.round(f_plain[:n], 3)} (max err {err_plain:.2e})")
    print(msg)
    assert err_enr < 1e-3, msg
    assert err_plain > 0.2, msg


def test_coupling_converges_with_enrichment():
    lower_size, e_lower = (6.0, 5.0, 2.0), 2 * E
    sets = {}
    for kind in ("plain", "enriched"):
        if kind == "plain":
            up = soil.layer_modes(size_m=SIZE, spacing_m=SPACING, material=Material(E, NU, RHO), f_max_hz=F_MAX)
            lo = soil.layer_modes(size_m=lower_size, spacing_m=SPACING, material=Material(e_lower, NU, RHO),
                                  f_max_hz=F_MAX * 1.2)
        else:
            up = layer_modes(size_m=SIZE, spacing_m=SPACING, material=Material(E, NU, RHO), f_max_hz=F_MAX,
                             enrichment=Enrichment(constraint_spacing_m=CS))
            lo = layer_modes(size_m=lower_size, spacing_m=SPACING, material=Material(e_lower, NU, RHO),
                             f_max_hz=F_MAX * 1.2, enrichment=Enrichment(constraint_spacing_m=CS))
        up = ground.place_layer(up, 0.0, "layer_1")
        lo = ground.place_layer(lo, SIZE[2], "layer_2")
        ca, cb = ground.interface_constraints(up, lo, spacing_m=CS)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", modal.SpectrumWarning)   # complex pairs near F_CUT
            sets[kind] = (modal.couple(up, lo, ca, cb, F_CUT).freq_hz, ca, cb)
    _, ca, cb = sets["plain"]
    k1, m1, e1 = _fd(SIZE)
    k2, m2, e2 = _fd(lower_size, e_lower)
    k = sp.block_diag([k1, k2], format="csr")
    m = np.concatenate([m1, m2])
    c_full = sp.hstack([ca @ e1, -(cb @ e2)], format="csr")
    n = 6 + N_CMP   # six rigid modes of the free stack, then the elastic ones
    f_ref = _direct_constrained(k, m, c_full, N_CMP, n_rigid=6)
    errs = {}
    for kind, (f, _, _) in sets.items():
        assert np.all(f[:6] < 1e-3 * F_CUT)
        errs[kind] = float(np.abs(f[6:n] / f_ref - 1).max())
    msg = (f"{ca.shape[0]} interface constraints; elastic coupled modes: direct {np.round(f_ref, 3)}, "
           f"enriched {np.round(sets['enriched'][0][6:n], 3)} (max err {errs['enriched']:.2e}), plain "
           f"{np.round(sets['plain'][0][6:n], 3)} (max err {errs['plain']:.2e})")
    print(msg)
    assert errs["enriched"] < 1e-3, msg
    assert errs["plain"] > 0.03, msg


def test_load_points_contain_the_chains_constraint_points(block):
    plain, _ = block
    grid = fdgrid.Grid.from_size(SIZE, SPACING)
    _, xyz, comp, _, face = soil.face_operator(grid)
    sel = load_points(face, xyz, comp, CS)
    fixed = ground.fixing_constraints(plain, size_y_m=SIZE[1], spacing_m=CS).indices
    assert np.isin(fixed, sel).all()
    below = ground.place_layer(plain, SIZE[2], "b")
    ca, _ = ground.interface_constraints(plain, below, spacing_m=CS)
    assert np.isin(ca.indices, sel).all()


@pytest.mark.parametrize("bad", [dict(constraint_spacing_m=0.0), dict(constraint_spacing_m=float("nan")),
                                 dict(constraint_spacing_m="x"), dict(shift_hz=float("inf")),
                                 dict(complex_pairs="keep"), dict(solver=dict(nope=1))])
def test_bad_input_is_rejected(bad):
    kw = dict(constraint_spacing_m=CS)
    kw.update(bad)
    solver = kw.pop("solver", None)
    with pytest.raises(ValueError):
        layer_modes(size_m=SIZE, spacing_m=SPACING, material=Material(E, NU, RHO), f_max_hz=F_MAX,
                    enrichment=Enrichment(**kw), solver=solver)


def test_load_basis_spans_the_class_loads():
    """The load basis from the loads' non-zero class rows spans the same space as the
    SVD of the whole class-load block (its orthogonal projector equals the reference's),
    for sparse and dense loads; no load on a class gives an empty basis."""
    from railvib.enrich import RANK_RTOL, column_basis, load_basis

    grid = fdgrid.Grid.from_size(SIZE, SPACING)
    e_op, kept_xyz, kept_comp, _, face = soil.face_operator(grid)
    f_full = e_op[load_points(face, kept_xyz, kept_comp, CS)].T.tocsc()
    for _, q in fdgrid.symmetry_classes(grid):
        ref, _ = column_basis(np.asarray((q.T @ f_full).todense()), None, RANK_RTOL)
        for loads in (f_full, f_full.toarray()):
            basis = load_basis(q, loads)
            assert basis.shape == ref.shape
            np.testing.assert_allclose(basis.T @ basis, np.eye(basis.shape[1]), atol=1e-12)
            np.testing.assert_allclose(basis @ basis.T, ref @ ref.T, atol=1e-12)
    assert load_basis(q, sp.csc_matrix(f_full.shape)).shape == (q.shape[1], 0)
