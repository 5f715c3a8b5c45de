"""Independent checks of the ground chain (thesis Sec. 5.4): layers stacked by modal
coupling, boundaries fixed, Rayleigh damping and Lysmer absorbing dampers added.

Every check compares the modal chain (``railvib.soil.layer_modes`` ->
``railvib.ground`` -> ``railvib.modal``) with an answer it does not use:

1. stacking: one finite-difference block of the combined height (a different
   discretisation at the interface, so the agreement is measured, not exact) and, with
   all modes kept, the two FD blocks constrained directly on the grid (exact);
2. fixing: the FD block with the fixed grid DOFs deleted from its matrices (normal
   DOFs are real grid DOFs) and, for the tangential face values (extrapolated by
   Eq. 214, not grid DOFs), the FD block constrained directly through the same
   extrapolation; exact with all modes, converging with the retained band;
3. absorbing boundaries: the same block without dampers (decay), the Rayleigh wave
   speed (``Material.rayleigh_wave_speed_m_s``, checked against the Rayleigh cubic in
   test_material.py) and
   Lamb's exact half-space solution (a wavenumber integral, checked against Boussinesq)
   for the arrival at 10 m; Lysmer coefficients against face totals rho V A_face.

BLAS runs on one thread (shared 2-core machine). Measured figures are in the assert
messages and in the comments next to the tolerances.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.signal import hilbert

from railvib import eigen, fdgrid, ground, irf, mirror, modal
from railvib.material import Material, rayleigh_speed_ratio
from railvib.modal import SpectrumWarning
from railvib.soil import face_operator, layer_modes

E, NU, RHO = 200e6, 0.3, 2000.0


def _freq(w2):
    return np.sqrt(np.maximum(np.asarray(w2, float), 0.0)) / (2 * np.pi)


def _rel(f, f_ref):
    return (np.asarray(f) - np.asarray(f_ref)) / np.asarray(f_ref)


def _table(f, f_ref):
    return "\n".join(f"  {i:2d}: {a:9.4f} Hz vs {b:9.4f} Hz ({100 * (a - b) / b:+.3f} %)"
                     for i, (a, b) in enumerate(zip(f, f_ref)))


def _grid_and_kept(size, spacing):
    """FD grid, its matrices and the kept-DOF map, independent of the modal chain."""
    grid = fdgrid.Grid.from_size(size, spacing)
    k, m = fdgrid.system_matrices(grid, Material(E, NU, RHO))
    e_op, coords, comp, virtual, face = face_operator(grid)
    return grid, k, m, e_op, coords, comp, virtual, face


def _gap_count(f, lo, hi):
    """Number of modes below the largest relative gap of f among modes lo..hi."""
    f = np.asarray(f)
    j = lo + int(np.argmax(f[lo + 1:hi + 1] / f[lo:hi]))
    return j + 1


def _constrained_fd(K, M, C):
    """Modes of the FD matrices (K, M) under C u = 0 by direct elimination u = N p,
    N = null(C), tested with N (the constraint forces are C^T mu).

    Returns the eigenvalues omega^2 (complex, ascending by real part) and the right and
    left grid shapes (complex, ``Psi^T M Phi = I``). The top of the constrained W-AFDA
    spectrum has complex pairs; the compared low modes are checked to be real.
    """
    import scipy.linalg as sla

    N = sla.null_space(np.asarray(C, float))
    Kr, Mr = N.T @ K @ N, N.T @ M @ N
    lam, V = sla.eig(Kr, Mr)
    order = np.argsort(lam.real, kind="stable")
    lam, V = lam[order], V[:, order]
    Wt = np.linalg.inv(Mr @ V)                   # rows: left vectors with W^T Mr V = I
    return lam, N @ V, N @ Wt.T


def _compare_on_kept(result, w2_ref, phi_ref, psi_ref, e_rows, n):
    """Max relative frequency error (elastic modes) and error of the projector
    sum_r phi_r psi_r^T (invariant inside degenerate clusters) of the lowest n modes;
    the reference grid shapes are mapped to the kept DOFs by ``e_rows``."""
    assert np.abs(w2_ref[:n].imag).max() <= 1e-9 * np.abs(w2_ref).max(), w2_ref[:n]
    f_ref = _freq(w2_ref[:n].real)
    f = result.freq_hz[:n]
    el = f_ref > 1e-3 * f_ref.max()
    freq_err = float(np.max(np.abs(f[el] - f_ref[el]) / f_ref[el]))
    P = result.shapes[:, :n] @ result.left[:, :n].T
    P0 = (e_rows @ phi_ref[:, :n]) @ (e_rows @ psi_ref[:, :n]).T
    assert np.abs(P0.imag).max() < 1e-8 * np.abs(P0).max()
    return freq_err, float(np.abs(P - P0.real).max() / np.abs(P0).max())


# ====================================================================== 1. stacking
# Two 2.4 x 3.2 x 1 m layers on the thesis' 8 cells per layer thickness (hz = 0.125 m,
# in-plane 0.4 m), against one 2.4 x 3.2 x 2 m block on the same grid (16 cells).
PLAN = (2.4, 3.2)
LAYER_T = 1.0
STACK_SPACING = (0.4, 0.4, 0.125)
N_COMPARE = 15
BANDS = (300.0, 450.0)          # retained band of each layer, Hz (488 and 734 modes of 1312)
F_COUPLED = 80.0                # coupled modes kept, Hz (the 15th elastic mode is at 62.5 Hz)


@pytest.fixture(scope="module")
def stack():
    whole = layer_modes(size_m=(*PLAN, 2 * LAYER_T), spacing_m=STACK_SPACING, material=Material(E, NU, RHO),
                        f_max_hz=90.0)
    layer = layer_modes(size_m=(*PLAN, LAYER_T), spacing_m=STACK_SPACING, material=Material(E, NU, RHO),
                        f_max_hz=max(BANDS))
    upper = ground.place_layer(layer, 0.0, "L1")
    lower = ground.place_layer(layer, LAYER_T, "L2")
    Ca, Cb = ground.interface_constraints(upper, lower)
    coupled = {}
    for band in BANDS:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            t0 = time.perf_counter()
            res = modal.couple(upper.below(band), lower.below(band), Ca, Cb, F_COUPLED, names=("L1", "L2"))
            seconds = time.perf_counter() - t0
        coupled[band] = dict(ms=res, warnings=[w for w in caught if issubclass(w.category, SpectrumWarning)],
                             modes_in=upper.below(band).n_modes, seconds=seconds)
    return dict(whole=whole, upper=upper, lower=lower, Ca=Ca, Cb=Cb, coupled=coupled)


def test_interface_constraints_pair_equal_points_and_components(stack):
    up, lo, Ca, Cb = stack["upper"], stack["lower"], stack["Ca"], stack["Cb"]
    nx, ny = 6, 8
    # w at cell centres, u at (x nodes, y centres), v at (x centres, y nodes)
    assert Ca.shape[0] == nx * ny + (nx + 1) * ny + nx * (ny + 1) == 158
    ia, ib = Ca.indices, Cb.indices
    assert np.all(np.diff(Ca.indptr) == 1) and np.all(np.diff(Cb.indptr) == 1)
    np.testing.assert_allclose(up.coords[ia], lo.coords[ib], atol=1e-9)
    assert np.array_equal(up.component[ia], lo.component[ib])
    assert np.allclose(up.coords[ia, 2], LAYER_T) and set(ia) <= set(up.group("L1:face_z1"))
    assert set(ib) <= set(lo.group("L2:face_z0"))
    # a reduced point set (Sec. 3.10, lattice of 0.8 m = 2 cells): fewer rows, a subset, same pairing
    Ca2, Cb2 = ground.interface_constraints(up, lo, spacing_m=2 * STACK_SPACING[0])
    assert 0 < Ca2.shape[0] < Ca.shape[0] / 2 and set(Ca2.indices) <= set(ia)
    np.testing.assert_allclose(up.coords[Ca2.indices], lo.coords[Cb2.indices], atol=1e-9)


def test_stacked_layers_match_one_block_of_the_combined_height(stack):
    whole = stack["whole"].freq_hz[6:6 + N_COMPARE]
    band = max(BANDS)
    c = stack["coupled"][band]
    got = c["ms"].freq_hz[6:6 + N_COMPARE]
    assert got.size == N_COMPARE
    rel = _rel(got, whole)
    rms = float(np.sqrt(np.mean(rel ** 2)))
    msg = (f"layers kept to {band} Hz ({c['modes_in']} modes each), 158 interface constraints; "
           f"max |rel| {np.abs(rel).max():.4f}, rms {rms:.4f}\n{_table(got, whole)}")
    # Measured: max 2.46 %, rms 1.2 %. With ALL 1312 modes of each layer the max is 2.15 %
    # (the interface floor at 8 cells per layer: two free-surface W-AFDA closures glued
    # by displacement constraints vs one interior stencil; 4.3 % at 5 cells, 2.2 % at 8).
    assert np.abs(rel).max() < 0.035, msg
    assert rms < 0.02, msg
    assert not c["warnings"], [str(w.message) for w in c["warnings"]]


def test_stacking_converges_with_the_retained_band(stack):
    whole = stack["whole"].freq_hz[6:6 + N_COMPARE]
    errs = {}
    for band in BANDS:
        got = stack["coupled"][band]["ms"].freq_hz[6:6 + N_COMPARE]
        rel = _rel(got, whole)
        errs[band] = (float(np.abs(rel).max()), float(np.sqrt(np.mean(rel ** 2))))
    lo, hi = (errs[b] for b in BANDS)
    msg = f"(max, rms) relative error by band: {errs}"
    # measured: 300 Hz (488 modes): (4.75 %, 2.2 %); 450 Hz (734 modes): (2.46 %, 1.2 %)
    assert hi[0] < 0.75 * lo[0], msg
    assert hi[1] < 0.75 * lo[1], msg


def test_stacked_ground_has_six_rigid_modes(stack):
    for band, c in stack["coupled"].items():
        ms = c["ms"]
        n_rigid = int(np.count_nonzero(ms.freq_hz == 0.0))
        assert n_rigid == 6, (band, ms.freq_hz[:8])
        assert ms.attrs["health"]["n_rigid"] == 6
        assert ms.freq_hz[6] > 20.0, (band, ms.freq_hz[:8])
        # interface rows: both copies of an interface DOF move alike
        up_rows = stack["Ca"].indices
        lo_rows = stack["upper"].ndof + stack["Cb"].indices
        d = ms.shapes[up_rows] - ms.shapes[lo_rows]
        assert np.abs(d).max() < 1e-8 * np.abs(ms.shapes).max()


def test_stacking_with_all_modes_equals_the_directly_constrained_fd_blocks():
    """Exact limit: with every mode of both blocks kept, couple() must reproduce the two FD
    blocks tied on the grid (u_top-block(face) = u_bottom-block(face) through the kept-DOF
    map, constraint forces C^T mu), solved by direct elimination."""
    size, spacing = (2.0, 2.0, 1.0), (0.4, 0.4, 0.2)
    grid, k, m, e_op, coords, comp, _, face = _grid_and_kept(size, spacing)
    layer = layer_modes(size_m=size, spacing_m=spacing, material=Material(E, NU, RHO), f_max_hz=1e5)
    assert layer.n_modes == grid.ndof  # every mode
    assert np.allclose(layer.coords, coords) and np.array_equal(layer.component, comp)
    up = ground.place_layer(layer, 0.0, "L1")
    lo = ground.place_layer(layer, size[2], "L2")
    Ca, Cb = ground.interface_constraints(up, lo)
    f_cut = 160.0
    res = modal.couple(up, lo, Ca, Cb, f_cut, names=("L1", "L2"))
    # independent pairing: the bottom-face rows of the top block's kept-DOF map (face 5,
    # z = lz) with the top-face rows of the bottom block's (face 4, z = 0) at the same (x, y)
    # and component (side-face rows on the interface edges are not constrained)
    bot = np.flatnonzero((face == 5) & np.isclose(coords[:, 2], size[2]))
    top = np.flatnonzero((face == 4) & np.isclose(coords[:, 2], 0.0))
    assert bot.size == top.size
    key = {(round(coords[i, 0] / 1e-6), round(coords[i, 1] / 1e-6), int(comp[i])): i for i in top}
    pairs = [(i, key[(round(coords[i, 0] / 1e-6), round(coords[i, 1] / 1e-6), int(comp[i]))]) for i in bot]
    assert len(pairs) == Ca.shape[0]
    ia, ib = np.array(pairs).T
    e = e_op.toarray()
    C = np.hstack([e[ia], -e[ib]])
    K = sp.block_diag([k, k]).toarray()
    M = np.diag(np.concatenate([m, m]))
    w2, phi, psi = _constrained_fd(K, M, C)
    n = _gap_count(_freq(w2.real), 20, min(res.n_modes - 2, 40))
    assert res.n_modes >= n
    e_stack = sp.block_diag([e_op, e_op]).toarray()
    freq_err, proj_err = _compare_on_kept(res, w2, phi, psi, e_stack, n)
    assert np.count_nonzero(res.freq_hz == 0.0) == 6
    assert freq_err < 1e-7, (freq_err, _table(res.freq_hz[6:n], _freq(w2[6:n].real)))
    assert proj_err < 1e-6, proj_err


# ====================================================================== 2. fixing
FIX_SIZE, FIX_SPACING = (1.2, 1.6, 1.0), (0.2, 0.2, 0.2)   # 6 x 8 x 5 cells, 838 DOFs
FIX_BANDS = (450.0, 700.0)      # truncated bands: 406 and 638 of the 838 modes
N_FIX = 12


@pytest.fixture(scope="module")
def block():
    grid, k, m, e_op, coords, comp, virtual, _ = _grid_and_kept(FIX_SIZE, FIX_SPACING)
    full = layer_modes(size_m=FIX_SIZE, spacing_m=FIX_SPACING, material=Material(E, NU, RHO), f_max_hz=1e5)
    assert full.n_modes == grid.ndof
    return dict(grid=grid, k=k, m=m, e_op=e_op, coords=coords, comp=comp, virtual=virtual, full=full)


def _fixed_in_bands(full, C):
    """(band, ``modal.fix`` of ``full`` below it) for each of FIX_BANDS, one at a time;
    asserts that none warns of a truncated spectrum (SpectrumWarning)."""
    for band in FIX_BANDS:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            got = modal.fix(full.below(band), C, 250.0)
        assert not [w for w in caught if issubclass(w.category, SpectrumWarning)], band
        yield band, got


def _x0_normal(ms):
    """Rows fixing the real (grid) normal DOFs u_x on x = 0: the symmetry plane."""
    virtual = np.zeros(ms.ndof, bool)
    virtual[ms.group("virtual")] = True
    idx = np.flatnonzero((ms.component == 0) & np.isclose(ms.coords[:, 0], 0.0) & ~virtual)
    return modal.selection_matrix(ms.ndof, idx)


def test_symmetry_plane_fixing_equals_deleting_the_grid_dofs(block):
    """u_x = 0 on x = 0 involves only real grid DOFs: fix() must match the FD block with
    those rows and columns deleted, solved by eigen.dense_band (exact with all modes, and
    converging with the retained band)."""
    grid, k, m = block["grid"], block["k"], block["m"]
    xyz, comp = grid.coords()
    keep = ~((comp == 0) & np.isclose(xyz[:, 0], 0.0))
    assert grid.ndof - keep.sum() == grid.cells[1] * grid.cells[2]
    kr = k[keep][:, keep]
    a = (sp.diags(1.0 / m[keep]) @ kr).toarray()
    ref = eigen.dense_band(a, (2 * np.pi * 300.0) ** 2)
    f_ref = _freq(ref.eigenvalues)
    assert ref.health["max_rel_imag"] < 1e-10
    # the symmetry plane leaves 3 rigid modes (y, z translation, rotation about x)
    assert np.count_nonzero(f_ref < 1e-3) == 3
    full = block["full"]
    C = _x0_normal(full)
    assert C.shape[0] == grid.cells[1] * grid.cells[2]
    exact = modal.fix(full, C, 250.0)
    n = _gap_count(f_ref, N_FIX + 3, N_FIX + 10)
    assert np.count_nonzero(exact.freq_hz == 0.0) == 3
    # reference right shapes x and left y (y^T M^-1 K = lam y^T): psi = M^-1 y, psi^T M phi = I
    phi = np.zeros((grid.ndof, ref.eigenvalues.size))
    psi = np.zeros_like(phi)
    phi[keep], psi[keep] = ref.right, ref.left / m[keep][:, None]
    freq_err, proj_err = _compare_on_kept(exact, ref.eigenvalues.astype(complex), phi, psi,
                                          block["e_op"].toarray(), n)
    assert freq_err < 1e-8, _table(exact.freq_hz[3:n], f_ref[3:n])
    assert proj_err < 1e-6, proj_err
    n = N_FIX + 3
    errs = []
    for band, got in _fixed_in_bands(full, C):
        errs.append(float(np.abs(_rel(got.freq_hz[3:n], f_ref[3:n])).max()))
        assert np.count_nonzero(got.freq_hz == 0.0) == 3
    msg = f"max rel error of the lowest {N_FIX} elastic modes by band {dict(zip(FIX_BANDS, errs))}"
    # measured: 450 Hz (406 of 838 modes, 40 constraints): 4.5 %; 700 Hz (638 modes): 2.4 %
    assert errs[1] < 0.7 * errs[0], msg
    assert errs[1] < 0.05, msg


def test_fixing_constraints_select_the_sec_5_4_dofs(block):
    full = block["full"]
    C = ground.fixing_constraints(full, size_y_m=FIX_SIZE[1])
    x, y = full.coords[:, 0], full.coords[:, 1]
    expect = np.flatnonzero(np.isclose(y, 0.0) | np.isclose(y, FIX_SIZE[1]) |
                            (np.isclose(x, 0.0) & (full.component == 0)))
    assert np.array_equal(np.sort(C.indices), expect)
    assert np.all(np.diff(C.indptr) == 1) and np.all(C.data == 1.0)
    # every component of both y-end faces is fixed
    for g in ("face_y0", "face_y1"):
        assert set(full.group(g)) <= set(C.indices)


def test_sec_5_4_fixing_removes_every_rigid_mode_and_matches_the_constrained_block(block):
    """y-ends fixed (all three components; the tangential ones are the extrapolated face
    values, so the reference constrains them through the same extrapolation E on the grid:
    C E u = 0, direct elimination) and u_x = 0 on x = 0."""
    full, e_op, k, m = block["full"], block["e_op"], block["k"], block["m"]
    C = ground.fixing_constraints(full, size_y_m=FIX_SIZE[1])
    Cg = (C @ e_op).toarray()
    w2, phi, psi = _constrained_fd(k.toarray(), np.diag(m), Cg)
    f_ref = _freq(w2.real)
    n = _gap_count(f_ref, N_FIX, N_FIX + 8)
    assert f_ref[0] > 50.0, f_ref[:4]      # no rigid mode left in the reference
    exact = modal.fix(full, C, 250.0)
    assert exact.attrs["health"]["n_rigid"] == 0
    assert exact.freq_hz[0] > 50.0, exact.freq_hz[:4]
    freq_err, proj_err = _compare_on_kept(exact, w2, phi, psi, e_op.toarray(), n)
    assert freq_err < 1e-8, _table(exact.freq_hz[:n], f_ref[:n])
    assert proj_err < 1e-6, proj_err
    errs = []
    for band, got in _fixed_in_bands(full, C):
        assert np.count_nonzero(got.freq_hz == 0.0) == 0
        assert got.freq_hz[0] > 0.9 * f_ref[0], (band, got.freq_hz[:3], f_ref[:3])
        errs.append(float(np.abs(_rel(got.freq_hz[:N_FIX], f_ref[:N_FIX])).max()))
    msg = f"max rel error of the lowest {N_FIX} modes by band {dict(zip(FIX_BANDS, errs))}"
    # measured: 450 Hz (406 of 838 modes, 302 constraints): 19 %; 700 Hz (638 modes): 4.5 %
    assert errs[1] < 0.5 * errs[0], msg
    assert errs[1] < 0.08, msg


# ====================================================================== 3. absorbing boundary
def _lame(E, nu):
    """Lame constants (lambda, mu) in Pa, written out here (independent of railvib.material)."""
    return E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))


def test_boundary_dampers_give_lysmer_coefficients_over_the_absorbing_faces(stack):
    """On the stacked two-layer ground: dampers exactly on the far side of both layers and
    the bottom of the lower one; per face and component the coefficients add up to
    rho V A_face (V_P normal, V_S tangential), whatever the point layout."""
    ms = stack["coupled"][BANDS[0]]["ms"]
    mats = [("L1", ground.SoilLayer(LAYER_T, Material(100e6, 0.3, 1800.0))),
            ("L2", ground.SoilLayer(LAYER_T, Material(300e6, 0.25, 2100.0)))]
    lx, ly = PLAN
    C, c = ground.boundary_dampers(ms, mats, size_x_m=lx, size_y_m=ly, spacing_xy_m=STACK_SPACING[0],
                                   nz_cells=round(LAYER_T / STACK_SPACING[2]))
    assert C.shape == (c.size, ms.ndof) and np.all(np.diff(C.indptr) == 1) and np.all(C.data == 1.0)
    idx = C.indices
    assert np.unique(idx).size == idx.size
    expect = np.concatenate([ms.group("L1:face_x1"), ms.group("L2:face_x1"), ms.group("L2:face_z1")])
    assert np.array_equal(np.sort(idx), np.sort(expect))
    assert np.all(c > 0)
    comp, z = ms.component[idx], ms.coords[idx, 2]
    for name, layer in mats:
        mat = layer.material
        lam, mu = _lame(mat.youngs_modulus_pa, mat.poisson_ratio)
        vp, vs = math.sqrt((lam + 2 * mu) / mat.density_kg_m3), math.sqrt(mu / mat.density_kg_m3)
        in_layer = np.isin(idx, ms.group(f"{name}:face_x1"))
        for cc in range(3):
            v = vp if cc == 0 else vs
            got = c[in_layer & (comp == cc)].sum()
            assert got == pytest.approx(mat.density_kg_m3 * v * ly * LAYER_T, rel=1e-12), (name, cc)
    bottom = np.isin(idx, ms.group("L2:face_z1"))
    assert np.allclose(z[bottom], 2 * LAYER_T)
    mat = mats[1][1].material
    lam, mu = _lame(mat.youngs_modulus_pa, mat.poisson_ratio)
    for cc in range(3):
        v = math.sqrt((lam + 2 * mu) / mat.density_kg_m3) if cc == 2 else math.sqrt(mu / mat.density_kg_m3)
        assert c[bottom & (comp == cc)].sum() == pytest.approx(mat.density_kg_m3 * v * lx * ly, rel=1e-12)


# A homogeneous ground on the thesis' chain (Sec. 5.4): free top; the x = 0 symmetry plane
# (u_x = 0, shear free); Lysmer dampers on the bottom and the far side x = L_x
# (boundary_dampers), and on both y-faces (same formula, built here: free or fixed y-ends
# would send the wave back into the 10 m receiver's window); Rayleigh damping.
#
# The symmetry plane is made exactly, not with fix(): the block is built twice as wide,
# [0, 2 L_x], with its source on the mid-plane x = L_x, and only its x-symmetric modes are
# kept (each symmetry class of layer_modes is pure). Those are exactly the modes of the half
# model with u_x = 0 on the plane; a vertical load on the plane excites no antisymmetric
# mode, and the dampers, placed symmetrically (far sides x = 0 and x = 2 L_x), couple none
# to the symmetric ones. fix() with truncated free-interface modes would need several times
# more modes than constraints to converge (test 2), beyond this test's budget.
#
# E = 50 MPa: V_S = 98.1 m/s, V_P = 183.5 m/s, V_R = 90.9 m/s. Mesh 2/3 m: 5.9 points per S
# wavelength at 25 Hz, the top of the Ricker pulse used (10 Hz; its spectrum is 3 % of its
# peak at 25 Hz); modes kept to 32 Hz. The 10 m receiver is 1.1 Rayleigh wavelengths (at
# 10 Hz) from the source: the near field of Lamb's problem is not negligible there.
W_E, W_NU, W_RHO = 50e6, 0.3, 2000.0
W_H = 2.0 / 3.0
W_CELLS = (39, 19, 8)          # 26 x 12.7 x 5.3 m: half width L_x = 13 m beyond the plane; odd nx, ny
W_SIZE = tuple(n * W_H for n in W_CELLS)
W_FMAX = 32.0
W_BETA = 2e-4                  # s (zeta = 0.6 % at 10 Hz)
# A token mass-proportional part (zeta = 8e-6 at 10 Hz) turns the 3 rigid modes into
# overdamped entries instead of Jordan pairs: add_dampers' Jordan branch takes a full SVD
# of a (2 n_dampers x n_rigid) matrix (U is 10,426^2 doubles = 0.9 GB here), which would
# put this test above 2 GB (reported to the lead; railvib/modal.py is not ours to change).
W_ALPHA = 1e-3                 # 1/s
RICKER_FC = 10.0
T_END, DT = 0.8, 1e-3
R_RECEIVERS = (4.0, 6.0, 8.0, 10.0)


def _ricker(t, fc, t0):
    a = (np.pi * fc * (t - t0)) ** 2
    return (1 - 2 * a) * np.exp(-a)


def _lysmer_face(ms, group, axis, bounds, spacing, mat):
    """rho V_P A normal, rho V_S A tangential on one face (the formula of Sec. 3.9-3.10)."""
    idx = ms.group(group)
    area = ground.tributary_area(ms.coords[idx], axis, bounds, spacing)
    c = np.where(ms.component[idx] == axis, mat.density_kg_m3 * mat.p_wave_speed_m_s,
                 mat.density_kg_m3 * mat.shear_wave_speed_m_s) * area
    return modal.selection_matrix(ms.ndof, idx), c


def _x_parity(ms, lx):
    """Parity of each mode under the mirror x -> lx - x (u_x changes sign)."""
    perm, sign = mirror.dof_mirror(ms.coords, ms.component, 0, lx / 2)
    phi = ms.shapes
    return np.einsum("ir,ir->r", phi, sign[:, None] * phi[perm]) / np.einsum("ir,ir->r", phi, phi)


@pytest.fixture(scope="module")
def absorbing():
    t0, c0 = time.perf_counter(), time.process_time()
    lx, ly, lz = W_SIZE
    full = layer_modes(size_m=W_SIZE, spacing_m=(W_H, W_H, W_H), material=Material(W_E, W_NU, W_RHO), f_max_hz=W_FMAX,
                       solver=dict(method="slices", slice_modes=150))
    parity = _x_parity(full, lx)
    ms = ground.place_layer(full.select_modes(np.flatnonzero(parity > 0)), 0.0, "soil")
    h_used = ms.attrs["health"]["spacing_used_m"]
    mat = Material(W_E, W_NU, W_RHO)
    C, c = ground.boundary_dampers(ms, [("soil", ground.SoilLayer(lz, mat))], size_x_m=lx, size_y_m=ly,
                                   spacing_xy_m=h_used[0],
                                   nz_cells=W_CELLS[2])
    bounds = ((0.0, lx), (0.0, ly), (0.0, lz))
    parts = [(C, c), _lysmer_face(ms, "soil:face_x0", 0, bounds, (h_used[1], h_used[2]), mat)]
    parts += [_lysmer_face(ms, g, 1, bounds, (h_used[0], h_used[2]), mat) for g in ("soil:face_y0", "soil:face_y1")]
    C_all = sp.vstack([p[0] for p in parts]).tocsr()
    c_all = np.concatenate([p[1] for p in parts])
    dms = modal.damp(ms, beta_s=W_BETA, alpha_1_s=W_ALPHA)
    damped = modal.add_dampers(dms, C_all, c_all)
    # source: the surface w node on the symmetry plane x = lx/2, at y = ly/2
    src, d_src = ground.surface_points(ms, [[lx / 2, ly / 2]], components=(2,))
    xs = ms.coords[src[0, 0], :2]
    r_want = np.asarray(R_RECEIVERS)
    rec, _ = ground.surface_points(ms, np.column_stack([xs[0] + r_want, np.full(r_want.size, xs[1])]),
                                   components=(2,))
    r = np.linalg.norm(ms.coords[rec[:, 0], :2] - xs, axis=1)
    t = np.arange(0.0, T_END, DT)
    t0_pulse = 1.2 / RICKER_FC
    pulse = _ricker(t, RICKER_FC, t0_pulse)
    out = dict(parity=parity, n_full=full.n_modes, ms=ms, damped=damped, mat=mat, d_src=float(d_src.max()),
               r=r, t=t, t0_pulse=t0_pulse, n_dampers=c_all.size)
    for key, dm in (("v", damped), ("v_no_dampers", dms)):
        h = irf.velocity_impulse_response(dm, rec[:, 0], src[:, 0], t)[:, 0, :]
        out[key] = np.array([np.convolve(hi, pulse)[:t.size] * DT for hi in h])   # m/s for a 1 N peak pulse
    out["seconds"] = time.perf_counter() - t0
    out["cpu_seconds"] = time.process_time() - c0
    return out


def _rms(v, t, lo, hi):
    sel = (t >= lo) & (t < hi)
    return float(np.sqrt(np.mean(v[sel] ** 2)))


def test_symmetric_half_of_the_block(absorbing):
    a = absorbing
    p = a["parity"]
    assert np.all(np.abs(np.abs(p) - 1.0) < 1e-6), np.abs(np.abs(p) - 1).max()   # pure classes
    assert 0.4 * a["n_full"] < a["ms"].n_modes < 0.6 * a["n_full"]
    # the half model keeps the rigid modes compatible with u_x = 0: y, z translation, x rotation
    assert np.count_nonzero(a["ms"].freq_hz == 0.0) == 3
    assert a["d_src"] < 1e-9 and np.allclose(a["r"], R_RECEIVERS, atol=0.34)


def test_absorbing_boundaries_make_the_response_decay(absorbing):
    """The surface response at the four receivers (4 to 10 m) decays once the direct pulse
    has passed, instead of ringing as the same block without dampers does."""
    a = absorbing
    t, v, v0, r = a["t"], a["v"], a["v_no_dampers"], a["r"]
    vr = a["mat"].rayleigh_wave_speed_m_s
    t_pass = a["t0_pulse"] + r.max() / vr + 2.0 / RICKER_FC   # the direct pulse has passed 10 m
    t_late = 0.5
    assert t_late > t_pass

    def energy(x, lo, hi):
        sel = (t >= lo) & (t < hi)
        return float(np.sum(x[:, sel] ** 2) * DT)

    early, late = energy(v, 0.0, t_pass), energy(v, t_late, T_END)
    early0, late0 = energy(v0, 0.0, t_pass), energy(v0, t_late, T_END)
    rms10 = _rms(v[-1], t, t_late, T_END) / _rms(v[-1], t, 0.0, t_pass)
    msg = (f"energy of v_z summed over r = {np.round(r, 2).tolist()} m: early (t < {t_pass:.3f} s) "
           f"{early:.3e}, late ({t_late}-{T_END} s) {late:.3e} m^2/s, late/early {late / early:.2e}; "
           f"without dampers late/early {late0 / early0:.2e}; late energy with/without dampers "
           f"{late / late0:.2e}; RMS late/early at 10 m {rms10:.3f} "
           f"(fixture {a['seconds']:.1f} s wall, {a['cpu_seconds']:.1f} s CPU)")
    # measured: late/early 1.5e-3, without dampers 1.6, with/without 6.5e-4; RMS ratio at 10 m 0.10
    assert late < 0.02 * early, msg
    assert late < 0.01 * late0, msg
    assert late0 > 0.5 * early0, msg              # without dampers the block rings
    assert rms10 < 0.2, msg
    lam = a["damped"].eigenvalues                 # stable, and every mode reached by a damper
    assert np.all(lam.real <= 1e-9 * np.abs(lam).max())
    assert a["damped"].attrs["health"]["entries_passed_through"] == 0


def _lamb_surface_uz(r, freq_hz, E, nu, rho, beta, n_k=20000, k_top=25.0):
    """Exact vertical surface displacement (m per N, e^{i w t}, z down) at distance r of a
    vertical point force on a homogeneous half space (Lamb 1904), with the Kelvin-Voigt
    damping of Rayleigh's beta (moduli times 1 + i w beta): the wavenumber integral

        u_z = -1 / (2 pi mu) int_0^inf k_s^2 nu_a k / R(k) J0(k r) dk,
        R = (2 k^2 - k_s^2)^2 - 4 k^2 nu_a nu_b,  nu_a,b = sqrt(k^2 - k_p,s^2),

    with its large-k limit -(1 - nu) subtracted and added back analytically
    (int J0(k r) dk = 1/r), so that omega -> 0 gives Boussinesq's (1 - nu) / (2 pi mu r).
    """
    from scipy.special import j0

    lam, mu = _lame(E, nu)
    out = np.zeros(np.size(freq_hz), complex)
    for i, f in enumerate(np.atleast_1d(freq_hz)):
        w = 2 * np.pi * f
        s = 1 + 1j * w * beta
        ks, kp = w / np.sqrt(mu * s / rho), w / np.sqrt((lam + 2 * mu) * s / rho)
        k = np.linspace(0.0, k_top * abs(ks) + 40.0 / r, n_k)
        na, nb = np.sqrt(k * k - kp * kp + 0j), np.sqrt(k * k - ks * ks + 0j)
        na, nb = np.where(na.real < 0, -na, na), np.where(nb.real < 0, -nb, nb)
        R = (2 * k * k - ks * ks) ** 2 - 4 * k * k * na * nb
        g = np.empty(k.size, complex)
        g[1:] = ks * ks * na[1:] * k[1:] / R[1:] + (1 - nu)
        g[0] = g[1]
        out[i] = -(np.trapezoid(g * j0(k * r), k) - (1 - nu) / r) / (2 * np.pi * mu * s)
    return out


def _lamb_velocity(r, t, pulse):
    """Exact half-space vertical surface velocity (m/s) for the force history ``pulse`` (N)."""
    n = 4 * t.size
    f = np.fft.rfftfreq(n, DT)
    sel = (f > 0) & (f < 4.5 * RICKER_FC)          # the Ricker pulse is < 1e-6 of its peak above
    U = np.zeros(f.size, complex)
    U[sel] = _lamb_surface_uz(r, f[sel], W_E, W_NU, W_RHO, W_BETA)
    return np.fft.irfft(2j * np.pi * f * U * np.fft.rfft(pulse, n), n)[:t.size]


def test_lamb_reference_reduces_to_boussinesq_and_to_the_rayleigh_wave():
    lam, mu = _lame(W_E, W_NU)
    for r in (4.0, 10.0):
        static = _lamb_surface_uz(r, [1e-4], W_E, W_NU, W_RHO, 0.0)[0]
        assert static.real == pytest.approx((1 - W_NU) / (2 * np.pi * mu * r), rel=1e-3)
    # far away the envelope of the exact solution travels at rayleigh_wave_speed
    vr = math.sqrt(mu / W_RHO) * rayleigh_speed_ratio(W_NU)
    t = np.arange(0.0, 0.8, DT)
    t0 = 1.2 / RICKER_FC
    v = _lamb_velocity(40.0, t, _ricker(t, RICKER_FC, t0))
    t_env = t[np.argmax(np.abs(hilbert(v)))] - t0
    assert abs(t_env / (40.0 / vr) - 1) < 0.01, (t_env, 40.0 / vr)


def test_surface_wave_arrives_at_the_rayleigh_wave_speed(absorbing):
    """Arrival at 10 m = the peak of the Hilbert envelope of the band-limited vertical
    velocity, less the pulse delay (the largest lobe itself is not a robust pick: a
    Rayleigh pulse carries a constant phase shift, and its two largest lobes are nearly
    equal). At 10 m = 1.1 Rayleigh wavelengths Lamb's exact half-space solution for the same
    pulse and damping has its envelope peak 3.7 % after r / V_R (near field; 0.3 % at 40 m),
    so the model is checked against both."""
    a = absorbing
    t, v, r = a["t"], a["v"], a["r"]
    vr = a["mat"].rayleigh_wave_speed_m_s
    i10 = int(np.argmax(r))
    t_exp = r[i10] / vr
    t_peak = t[np.argmax(np.abs(v[i10]))] - a["t0_pulse"]
    t_env = t[np.argmax(np.abs(hilbert(v[i10])))] - a["t0_pulse"]
    exact = _lamb_velocity(r[i10], t, _ricker(t, RICKER_FC, a["t0_pulse"]))
    t_env_exact = t[np.argmax(np.abs(hilbert(exact)))] - a["t0_pulse"]
    corr = float(v[i10] @ exact / np.sqrt((v[i10] @ v[i10]) * (exact @ exact)))
    amp = float(np.abs(v[i10]).max() / np.abs(exact).max())
    msg = (f"V_R = {vr:.2f} m/s, r = {r[i10]:.2f} m, r/V_R = {1e3 * t_exp:.1f} ms: envelope peak "
           f"{1e3 * t_env:.1f} ms ({100 * (t_env / t_exp - 1):+.1f} %); exact half space "
           f"{1e3 * t_env_exact:.1f} ms ({100 * (t_env_exact / t_exp - 1):+.1f} %); largest |v_z| lobe "
           f"{1e3 * t_peak:.1f} ms ({100 * (t_peak / t_exp - 1):+.1f} %); waveform correlation with the exact "
           f"solution {corr:.3f}, peak ratio {amp:.2f}")
    # measured: envelope 115 ms (+4.6 %), exact 114 ms (+3.7 %), lobe 128 ms (+16.4 %),
    # correlation 0.81, peak ratio 0.49 (the 5.3 m deep block loses the deep part of the
    # wave through its bottom dampers: 0.75 at 4 m)
    assert abs(t_env - t_env_exact) < 0.05 * t_exp, msg
    assert abs(t_env / t_exp - 1) < 0.07, msg
    assert corr > 0.7, msg


def test_boundary_dampers_with_unequal_plan_spacings():
    """The grid rounds x and y separately (the thesis' 25 x 50.05 m at 0.65 m gives
    hx = 0.658 m, hy = 0.650 m): the tributary areas must use each. Here hx = 0.4 m,
    hy = 2.2 / 6 = 0.367 m; the face totals are rho V L_a L_b exactly."""
    size = (2.0, 2.2, 1.0)
    ms = ground.place_layer(layer_modes(size_m=size, spacing_m=(0.4, 0.4, 0.2), material=Material(E, NU, RHO),
                                        f_max_hz=1.0), 0.0, "L1")
    hx, hy, _ = ms.attrs["health"]["spacing_used_m"]
    assert hx == pytest.approx(0.4) and hy == pytest.approx(2.2 / 6)
    mat = Material(80e6, 0.3, 1900.0)
    C, c = ground.boundary_dampers(ms, [("L1", ground.SoilLayer(size[2], mat))], size_x_m=size[0], size_y_m=size[1],
                                   spacing_xy_m=(hx, hy), nz_cells=5)
    idx, comp = C.indices, ms.component[C.indices]
    rho, vp, vs = mat.density_kg_m3, mat.p_wave_speed_m_s, mat.shear_wave_speed_m_s
    bottom = np.isin(idx, ms.group("L1:face_z1"))
    for cc in range(3):
        assert c[bottom & (comp == cc)].sum() == pytest.approx(rho * (vp if cc == 2 else vs) * size[0] * size[1])
        assert c[~bottom & (comp == cc)].sum() == pytest.approx(rho * (vp if cc == 0 else vs) * size[1] * size[2])


@pytest.mark.filterwarnings("ignore::railvib.modal.SpectrumWarning")   # one negative eigenvalue at this band
def test_fixed_ground_on_the_chain_dofs_equals_the_full_result_there(stack, tmp_path):
    """dofs="chain" forms the shapes only on the surface, far side and bottom, the DOFs
    the later stages read; there they equal the full result's, and the groups the
    absorbing stage and the receivers use are the same points."""
    layers = [stack["upper"].below(300.0), stack["lower"].below(300.0)]
    kw = dict(size_y_m=PLAN[1], f_max_hz=F_COUPLED, constraint_spacing_m=0.8)
    full = ground.fixed_ground(layers, **kw)
    chain = ground.fixed_ground(layers, dofs="chain", **kw)
    keep = ground.chain_dofs(layers)
    assert chain.ndof == keep.size < 0.7 * full.ndof
    assert chain.attrs["health"]["dofs_kept"] == keep.size
    assert np.array_equal(chain.freq_hz, full.freq_hz)
    assert np.allclose(chain.shapes, full.shapes[keep], rtol=0, atol=1e-12 * np.abs(full.shapes).max())
    assert np.allclose(chain.left, full.left[keep], rtol=0, atol=1e-12 * np.abs(full.left).max())
    for name in ("L1:face_x1", "L2:face_x1", "L2:face_z1"):
        assert np.array_equal(chain.coords[chain.group(name)], full.coords[full.group(name)]), name
    top = full.group("face_z0")
    top = top[np.abs(full.coords[top, 2]) < 1e-9]
    top_c = chain.group("face_z0")
    top_c = top_c[np.abs(chain.coords[top_c, 2]) < 1e-9]
    assert np.array_equal(chain.coords[top_c], full.coords[top])
    assert np.array_equal(chain.select_dofs(np.arange(5)).coords, chain.coords[:5])
    # the fix_ground rule's way: read the layers' shapes on the rows fixing_dofs names
    paths = [tmp_path / f"layer{k}.h5" for k in range(len(layers))]
    for ms, path in zip(layers, paths):
        ms.save(path)
    skeletons = [modal.ModalSet.load(path, modes=False) for path in paths]
    assert all(sk.n_modes == 0 and sk.ndof == ms.ndof for sk, ms in zip(skeletons, layers))
    rows = ground.fixing_dofs(skeletons, size_y_m=PLAN[1], constraint_spacing_m=0.8)
    assert sum(r.size for r in rows) < 0.8 * full.ndof
    read = [modal.ModalSet.load(path, dofs=r) for path, r in zip(paths, rows)]
    assert np.array_equal(read[0].shapes, layers[0].shapes[rows[0]])
    part = ground.fixed_ground(read, dofs="chain", **kw)
    assert part.ndof == chain.ndof and np.array_equal(part.coords, chain.coords)
    assert part.attrs["health"]["constraint_rank"] == chain.attrs["health"]["constraint_rank"]
    assert np.abs(part.freq_hz - chain.freq_hz).max() < 1e-9 * chain.freq_hz.max()
    X = np.random.default_rng(2).standard_normal((chain.ndof, 3))
    proj = lambda ms: ms.shapes @ (ms.left.T @ X)  # noqa: E731
    assert np.linalg.norm(proj(part) - proj(chain)) < 1e-8 * np.linalg.norm(proj(chain))
    with pytest.raises(ValueError, match="dofs must be 'all' or 'chain'; got 'surface'"):
        ground.fixed_ground(layers, dofs="surface", **kw)
    with pytest.raises(ValueError, match=r"DOF index must be sorted, unique and in \[0, "):
        chain.select_dofs(np.array([3, 1]))


def test_coupled_ground_on_the_chain_dofs_equals_the_full_result_there(stack, tmp_path):
    """The couple_ground rule's way: the layers read on the rows coupling_dofs names and
    coupled with dofs="chain" give the full coupling's modes on the chain DOFs."""
    layers = [stack["upper"].below(300.0), stack["lower"].below(300.0)]
    kw = dict(f_max_hz=F_COUPLED, constraint_spacing_m=0.8)
    full = ground.couple_layers(layers, **kw)
    keep = ground.chain_dofs(layers)
    paths = [tmp_path / f"layer{k}.h5" for k in range(len(layers))]
    for ms, path in zip(layers, paths):
        ms.save(path)
    skeletons = [modal.ModalSet.load(path, modes=False) for path in paths]
    rows = ground.coupling_dofs(skeletons, constraint_spacing_m=0.8)
    assert sum(r.size for r in rows) < 0.8 * full.ndof
    fix_rows = ground.fixing_dofs(skeletons, size_y_m=PLAN[1], constraint_spacing_m=0.8)
    assert all(np.isin(r, f).all() for r, f in zip(rows, fix_rows))
    read = [modal.ModalSet.load(path, dofs=r) for path, r in zip(paths, rows)]
    part = ground.couple_layers(read, dofs="chain", **kw)
    assert part.ndof == keep.size and np.array_equal(part.coords, full.coords[keep])
    assert part.attrs["health"]["constraint_rank"] == full.attrs["health"]["constraint_rank"]
    assert part.n_modes == full.n_modes
    assert np.abs(part.freq_hz - full.freq_hz).max() < 1e-9 * full.freq_hz.max()
    X = np.random.default_rng(3).standard_normal((keep.size, 3))
    proj = lambda ms, rows: ms.shapes[rows] @ (ms.left[rows].T @ X)  # noqa: E731
    every = np.arange(keep.size)
    assert np.linalg.norm(proj(part, every) - proj(full, keep)) < 1e-8 * np.linalg.norm(proj(full, keep))
    with pytest.raises(ValueError, match="dofs must be 'all' or 'chain'; got 'surface'"):
        ground.couple_layers(layers, dofs="surface", **kw)
