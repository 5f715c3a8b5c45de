"""The 4th-order staggered SBP operators (railvib.sbp) and the energy-form elastic
operator built on them (railvib.fdgrid, scheme "sbp4"): the summation-by-parts
identity, the order of every row, the quadratures, Newton's third law, momentum,
reciprocity and the Rayleigh-Ritz box modes."""
import math

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from railvib import fdgrid, sbp
from railvib.material import Material
from railvib.soil import face_groups, face_operator, grid_band, layer_modes
from reference.ritz_block import ritz_block_modes


@pytest.mark.parametrize("n", [8, 9, 13, 40])
def test_summation_by_parts_identity_holds_to_round_off(n):
    qp, qm, hp, hm = sbp.q_matrices(n)
    boundary = np.zeros_like(qp)
    boundary[0, 0], boundary[n, n + 1] = -1.0, 1.0
    assert np.abs(qp + qm.T - boundary).max() < 1e-13
    assert hp.min() > 0.3 and hm.min() > 0.3          # positive norms (0.366 at the ends)


@pytest.mark.parametrize("n, h", [(12, 0.25), (17, 1.3)])
def test_every_row_is_second_order_and_the_interior_fourth(n, h):
    op = sbp.operators(n, h)
    xp, xm = op.nodes_m, op.centres_m
    for k in range(4):
        d_p = op.d_nodes_to_centres @ xp ** k - (k * xm ** (k - 1) if k else 0 * xm)
        d_m = op.d_centres_to_nodes @ xm ** k - (k * xp ** (k - 1) if k else 0 * xp)
        scale = max(1.0, (n * h) ** (k - 1))
        if k <= 2:       # the closures are exact for quadratics
            assert np.abs(d_p).max() < 1e-10 * scale and np.abs(d_m).max() < 1e-10 * scale
        else:            # the interior stencil is exact for cubics, the closures are not
            assert np.abs(d_p[5:-5]).max() < 1e-9 * scale and np.abs(d_m[4:-4]).max() < 1e-9 * scale
            assert np.abs(d_p).max() > 1e-3 * h ** 2


def test_quadratures_integrate_cubics_exactly():
    n, h = 11, 0.7
    op = sbp.operators(n, h)
    length = n * h
    for k in range(4):
        exact = length ** (k + 1) / (k + 1)
        assert op.h_nodes_m @ op.nodes_m ** k == pytest.approx(exact, rel=1e-13)
        assert op.h_centres_m @ op.centres_m ** k == pytest.approx(exact, rel=1e-13)


def test_too_few_cells_and_bad_spacing_are_refused():
    with pytest.raises(ValueError, match="at least 8 cells; got 7"):
        sbp.operators(7, 1.0)
    with pytest.raises(ValueError, match="positive length in m; got -1"):
        sbp.operators(9, -1.0)
    with pytest.raises(ValueError, match="fd_scheme must be one of"):
        fdgrid.Grid.from_size((9.0, 9.0, 9.0), (1.0, 1.0, 1.0), scheme="sbp2")
    with pytest.raises(ValueError, match="gives 6 cells in z; the sbp4 closures need at least 8"):
        fdgrid.Grid.from_size((9.0, 9.0, 6.0), (1.0, 1.0, 1.0), scheme="sbp4")


# ----------------------------------------------------------------- the elastic operator
E, NU, RHO = 150e6, 0.25, 2000.0


@pytest.fixture(scope="module")
def block():
    """The free 12 x 10 x 8 m block of issue 19 at 1 m cells."""
    grid = fdgrid.Grid.from_size((12.0, 10.0, 8.0), (1.0, 1.0, 1.0), scheme="sbp4")
    k, m = fdgrid.system_matrices(grid, Material(E, NU, RHO))
    return grid, k, m


def test_stiffness_is_symmetric_and_obeys_newtons_third_law(block):
    grid, k, m = block
    kmax = abs(k).max()
    assert abs(k - k.T).max() <= 1e-14 * kmax
    xyz, comp = grid.coords()
    x, y, z = xyz.T
    rigid = [(comp == c).astype(float) for c in range(3)]
    rigid += [np.where(comp == 1, -z, 0) + np.where(comp == 2, y, 0),      # rotations about x, y, z
              np.where(comp == 0, z, 0) + np.where(comp == 2, -x, 0),
              np.where(comp == 0, -y, 0) + np.where(comp == 1, x, 0)]
    for t in rigid:
        scale = kmax * np.abs(t).max()
        assert np.abs(k @ t).max() < 1e-12 * scale          # a rigid motion costs no force
        assert np.abs(t @ k).max() < 1e-12 * scale          # internal forces sum to zero force and moment
    for c in range(3):
        assert m[comp == c].sum() == pytest.approx(RHO * 12 * 10 * 8, rel=1e-13)


def test_a_unit_impulse_anywhere_gives_unit_momentum(block):
    """Momentum from the rigid modes' right and left vectors, as issue 19 measured it:
    p_c(j) = sum_r (t_c^T M phi_r) psi_r[j] for a unit impulse at DOF j, on face, edge,
    corner and interior DOFs alike (W-AFDA: 0.40-0.96 on surface nodes)."""
    grid, k, m = block
    phi, psi = grid_band(grid, k, m, lam_max=1.0)      # the rigid modes, right and left
    assert phi.shape[1] == 6                  # exactly the six rigid motions below 1 rad^2/s^2
    _, comp = grid.coords()
    for c in range(3):
        t = (comp == c).astype(float)
        p = (t @ (m[:, None] * phi)) @ psi.T          # momentum in c from an impulse at each DOF
        np.testing.assert_allclose(p[comp == c], 1.0, atol=1e-10)
        np.testing.assert_allclose(p[comp != c], 0.0, atol=1e-10)


def test_face_dofs_are_grid_dofs_with_their_mass(block):
    grid, k, m = block
    e, coords, comp, virtual, face = face_operator(grid)
    assert not virtual.any()
    assert np.all(np.diff(e.indptr) == 1) and np.all(e.data == 1.0)     # unit selectors
    groups = face_groups(grid, coords, face)
    # every component on every face, edges shared by the faces that meet there
    for name, idx in groups.items():
        assert set(np.unique(comp[idx])) == {0, 1, 2}, name
    corner = np.flatnonzero(np.all(np.abs(coords) < 1e-12, axis=1))
    assert corner.size == 0 or all(j in groups["face_x0"] and j in groups["face_y0"] and j in groups["face_z0"]
                                   for j in corner)


def test_receptance_between_two_points_is_reciprocal():
    grid = fdgrid.Grid.from_size((9.0, 8.0, 8.0), (1.0, 1.0, 1.0), scheme="sbp4")
    k, m = fdgrid.system_matrices(grid, Material(E, NU, RHO))
    xyz, comp = grid.coords()
    omega = 2 * math.pi * 7.0
    c_damp = 1e-4 * k                          # stiffness-proportional damping
    dyn = (k + 1j * omega * c_damp - omega ** 2 * sp.diags(m)).tocsc()
    surf = np.flatnonzero((np.abs(xyz[:, 2]) < 1e-12) & (comp == 2))
    a, b = surf[3], surf[-7]
    face_pt = np.flatnonzero((np.abs(xyz[:, 0]) < 1e-12) & (comp == 1))[5]
    lu = spla.splu(dyn)
    for i, j in ((a, b), (a, face_pt)):
        fi = np.zeros(grid.ndof, complex)
        fi[i] = 1
        fj = np.zeros(grid.ndof, complex)
        fj[j] = 1
        h_ji = lu.solve(fi)[j]
        h_ij = lu.solve(fj)[i]
        assert abs(h_ij - h_ji) < 1e-10 * abs(h_ij)


SIZE = (3.0, 3.5, 3.0)


@pytest.fixture(scope="module")
def ritz_cube():
    return ritz_block_modes(SIZE, 200e6, 0.3, 2000.0, n_modes=40, order=(14, 14, 14))


def test_box_modes_match_rayleigh_ritz_within_half_a_percent(ritz_cube):
    """At 10 cells (>= 10 points per S wavelength for these modes) every one of the
    lowest 30 elastic modes is within 0.5 % (measured 0.36 %; W-AFDA 0.10 %)."""
    h = 0.3
    fd = layer_modes(size_m=SIZE, spacing_m=(h, h, h), material=Material(200e6, 0.3, 2000.0),
                     f_max_hz=1.02 * ritz_cube.freq_hz[35], scheme="sbp4")
    assert fd.attrs["health"]["rigid_modes"] == 6
    assert fd.left_shapes is None and fd.is_symmetric       # stored once: left = right
    ref = ritz_cube.freq_hz[6:36]
    rel = np.abs(fd.freq_hz[6:36] - ref) / ref
    assert rel.max() < 0.005, rel.max()


def test_box_modes_converge_at_the_observed_order(ritz_cube):
    """rms error of the lowest 30 elastic modes at 8, 10, 12 cells: measured 5.6e-3,
    1.5e-3, 5.5e-4 (observed order about 5.4; the 2nd-order closures do not limit the
    eigenvalues' rate)."""
    ref = ritz_cube.freq_hz[6:36]
    hs, errs = [], []
    for n in (8, 10, 12):
        h = 3.0 / n
        fd = layer_modes(size_m=SIZE, spacing_m=(h, h, h), material=Material(200e6, 0.3, 2000.0),
                         f_max_hz=1.05 * ritz_cube.freq_hz[35], scheme="sbp4")
        hs.append(h)
        errs.append(np.sqrt(np.mean(((fd.freq_hz[6:36] - ref) / ref) ** 2)))
    order = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert 3.5 < order < 7.5, (order, errs)
    assert errs[-1] < errs[0] / 5


@pytest.mark.parametrize("method", ["dense", "slices"])
def test_symmetric_band_solver_finds_exactly_the_band(method):
    """eigen.band_modes_symmetric on a sparse symmetric matrix with a known spectrum
    (an orthogonally transformed diagonal): every eigenvalue <= lam_max, orthonormal
    vectors, residuals at round-off, both for the dense and the sliced path."""
    from railvib import eigen

    rng = np.random.default_rng(7)
    n = 400
    lam = np.sort(rng.uniform(0.0, 100.0, n))
    lap = sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csr")
    a = (lap @ lap.T + sp.diags(lam)).tocsr()                  # symmetric, sparse
    exact = np.linalg.eigvalsh(a.toarray())
    lam_max = float(np.quantile(exact, 0.3))
    band = eigen.band_modes_symmetric(a, lam_max, method=method, slice_modes=40)
    want = exact[exact <= lam_max]
    assert band.eigenvalues.size == want.size
    np.testing.assert_allclose(band.eigenvalues, want, rtol=1e-9, atol=1e-9)
    assert band.health["biorth_error"] < 1e-10
    assert np.abs(a @ band.right - band.right * band.eigenvalues).max() < 1e-8
