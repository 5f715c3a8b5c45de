"""Tests pinning the Rayleigh-Ritz free-free block reference (tests/reference/ritz_block.py).

The reference is what the finite-difference soil blocks are checked against, so
it is itself checked here against closed forms (exact Lame modes, Love rod,
Saint-Venant torsion), against independent quadrature of its own mode shapes,
and for the Ritz properties (upper bounds, nested convergence, symmetry).
"""

import numpy as np
import pytest
import scipy.special
from numpy.polynomial import legendre as npleg

from reference.ritz_block import (MAX_CLASS_DOF, basis_degrees, edge_integrals,
                                  legendre_integrals, normalised_legendre, ritz_block_modes)

# The 1 m x 2 m x 0.5 m block of the project brief.
SIZE = (1.0, 2.0, 0.5)
E_PA, NU, RHO = 200e6, 0.3, 2000.0
SHEAR_PA = E_PA / (2.0 * (1.0 + NU))
C_SHEAR = np.sqrt(SHEAR_PA / RHO)  # shear-wave speed, m/s
C_BAR = np.sqrt(E_PA / RHO)  # bar-wave speed, m/s

# Nested per-direction orders for the convergence study; the last two are compared.
CONVERGENCE_ORDERS = [(6, 8, 4), (8, 12, 6), (10, 14, 8), (12, 18, 10), (14, 20, 10)]
N_COMPARED = 36  # 6 rigid + 30 elastic modes


def gauss_grid(size, n_per_dir):
    """Tensor Gauss-Legendre points (npts, 3) in m and weights (npts,) in m^3."""
    pts, wts = [], []
    for length, n in zip(size, n_per_dir):
        xi, w = npleg.leggauss(n)
        pts.append(0.5 * length * (xi + 1.0))
        wts.append(0.5 * length * w)
    grid = np.stack(np.meshgrid(*pts, indexing="ij"), axis=-1).reshape(-1, 3)
    weight = np.einsum("i,j,k->ijk", *wts).reshape(-1)
    return grid, weight


def all_components(modes, points, which=None):
    """Displacements (3, npts, n) of the modes ``which`` at ``points``."""
    return np.stack([modes.displacement(points, c, which) for c in range(3)])


@pytest.fixture(scope="module")
def convergence_runs():
    return [ritz_block_modes(SIZE, E_PA, NU, RHO, n_modes=N_COMPARED, order=o)
            for o in CONVERGENCE_ORDERS]


@pytest.fixture(scope="module")
def small_block():
    """A modest, partly converged solve used for shape/bookkeeping checks."""
    return ritz_block_modes(SIZE, E_PA, NU, RHO, n_modes=40, order=(8, 10, 6))


# ---------------------------------------------------------------- 1-D building blocks
def test_normalised_legendre_matches_scipy():
    xi = np.linspace(-1.0, 1.0, 41)
    values = normalised_legendre(xi, 20)
    for p in range(21):
        expected = np.sqrt(p + 0.5) * scipy.special.eval_legendre(p, xi)
        np.testing.assert_allclose(values[:, p], expected, rtol=0, atol=1e-12 * np.sqrt(p + 0.5))


def test_closed_form_integrals_match_gauss_quadrature():
    max_degree = 20
    xi, w = npleg.leggauss(max_degree + 2)  # exact up to degree 2 * max_degree + 3
    scale = np.sqrt(np.arange(max_degree + 1) + 0.5)
    val = np.stack([npleg.Legendre.basis(p)(xi) for p in range(max_degree + 1)], axis=1) * scale
    der = np.stack([npleg.Legendre.basis(p).deriv()(xi) for p in range(max_degree + 1)],
                   axis=1) * scale
    mass, d_first, d_both = legendre_integrals(max_degree)
    np.testing.assert_allclose(mass, (val * w[:, None]).T @ val, atol=1e-12)
    np.testing.assert_allclose(d_first, (der * w[:, None]).T @ val, atol=1e-10)
    np.testing.assert_allclose(d_both, (der * w[:, None]).T @ der, rtol=1e-12, atol=1e-9)


def test_edge_integrals_scale_with_length():
    unit, long = edge_integrals(1.0, 6), edge_integrals(4.0, 6)
    np.testing.assert_allclose(long[(0, 0)], unit[(0, 0)])
    np.testing.assert_allclose(long[(1, 0)], unit[(1, 0)] / 4.0)
    np.testing.assert_allclose(long[(0, 1)], long[(1, 0)].T)
    np.testing.assert_allclose(long[(1, 1)], unit[(1, 1)] / 16.0)


def test_basis_sizes():
    assert basis_degrees((3, 4, 5), "tensor").shape == (4 * 5 * 6, 3)
    assert basis_degrees((9, 9, 9), "total").shape[0] == scipy.special.comb(12, 3, exact=True)
    aniso = basis_degrees((4, 8, 2), "total")
    assert np.all(aniso[:, 0] / 4 + aniso[:, 1] / 8 + aniso[:, 2] / 2 <= 1 + 1e-12)
    assert {(4, 0, 0), (0, 8, 0), (0, 0, 2), (2, 4, 0)} <= set(map(tuple, aniso))


# ---------------------------------------------------------------- spectrum
def test_exactly_six_rigid_body_modes(convergence_runs):
    for modes in convergence_runs:
        first_elastic = modes.freq_hz[6]
        rigid = np.abs(modes.freq_hz) < 1e-4 * first_elastic
        assert rigid.sum() == 6 and rigid[:6].all()
        assert np.all(np.isfinite(modes.freq_hz)) and np.all(modes.freq_hz[6:] > 0)
        # translations x, y, z are classes 1, 2, 4; rotations about z, y, x are 3, 5, 6
        assert sorted(modes.parity_class[:6]) == [1, 2, 3, 4, 5, 6]
        assert np.all(np.diff(modes.freq_hz) >= 0)


def test_rigid_body_shapes_are_rigid_motions_of_unit_mass(small_block):
    rng = np.random.default_rng(1)
    pts = rng.random((50, 3)) * SIZE
    u = all_components(small_block, pts, np.arange(6))  # (3, npts, 6)
    rel = pts - 0.5 * np.asarray(SIZE)
    # u = t + w x r  ->  linear in the 6 unknowns (t, w)
    design = np.zeros((3, pts.shape[0], 6))
    design[0, :, 0] = design[1, :, 1] = design[2, :, 2] = 1.0
    design[0, :, 4], design[0, :, 5] = rel[:, 2], -rel[:, 1]
    design[1, :, 3], design[1, :, 5] = -rel[:, 2], rel[:, 0]
    design[2, :, 3], design[2, :, 4] = rel[:, 1], -rel[:, 0]
    design = design.reshape(-1, 6)
    for j in range(6):
        rhs = u[:, :, j].reshape(-1)
        fit = np.linalg.lstsq(design, rhs, rcond=None)[0]
        assert np.linalg.norm(design @ fit - rhs) < 1e-8 * np.linalg.norm(rhs)
    mass_kg = RHO * np.prod(SIZE)
    for j in np.flatnonzero(np.isin(small_block.parity_class[:6], [1, 2, 4])):
        direction = {1: 0, 2: 1, 4: 2}[small_block.parity_class[j]]
        np.testing.assert_allclose(np.abs(u[direction, :, j]), 1.0 / np.sqrt(mass_kg), rtol=1e-8)


def test_frequencies_decrease_monotonically_with_order(convergence_runs):
    for coarse, fine in zip(convergence_runs[:-1], convergence_runs[1:]):
        assert np.all(fine.freq_hz[6:] <= coarse.freq_hz[6:] * (1 + 1e-12))
    # the strict decrease shows the study is not trivially converged at the coarsest order
    assert convergence_runs[0].freq_hz[N_COMPARED - 1] > convergence_runs[-1].freq_hz[N_COMPARED - 1] * 1.001


def test_total_degree_basis_also_decreases_monotonically():
    freqs = [ritz_block_modes(SIZE, E_PA, NU, RHO, n_modes=26, order=n, truncation="total").freq_hz
             for n in (6, 8, 10, 12)]
    for coarse, fine in zip(freqs[:-1], freqs[1:]):
        assert np.all(fine[6:] <= coarse[6:] * (1 + 1e-12))


def test_lowest_thirty_elastic_modes_converge(convergence_runs):
    change = np.abs(convergence_runs[-1].freq_hz[6:] / convergence_runs[-2].freq_hz[6:] - 1)
    assert change.size == 30
    assert change.max() < 1e-6
    # and the classes of the converged modes agree between the two orders
    np.testing.assert_array_equal(np.sort(convergence_runs[-1].parity_class[6:]),
                                  np.sort(convergence_runs[-2].parity_class[6:]))


# ---------------------------------------------------------------- closed forms
def lame_mode(points, lx):
    """Exact free-free Lame mode of a block with ly/lx integer: (3, npts), unit amplitude."""
    k = np.pi / lx
    x, y = points[:, 0], points[:, 1]
    return np.stack([np.cos(k * x) * np.sin(k * y), -np.sin(k * x) * np.cos(k * y),
                     np.zeros_like(x)])


def test_cube_lame_modes_are_exact():
    # u = (cos kx sin ky, -sin kx cos ky, 0), k = pi/a, is traction free on every
    # face of a cube, at omega = sqrt(2) k c_s; three of them (xy, yz, zx planes).
    a = 0.8
    modes = ritz_block_modes((a, a, a), E_PA, NU, RHO, n_modes=30, order=10)
    f_lame = C_SHEAR / (np.sqrt(2.0) * a)
    hit = np.abs(modes.freq_hz / f_lame - 1) < 1e-9
    assert hit.sum() == 3
    assert np.all(modes.parity_class[hit] == 0)


def test_lame_mode_of_brief_block_frequency_and_shape():
    modes = ritz_block_modes(SIZE, E_PA, NU, RHO, n_modes=30, order=(12, 16, 8))
    f_lame = C_SHEAR / (np.sqrt(2.0) * SIZE[0])  # k = pi/lx = 2 pi/ly
    j = int(np.argmin(np.abs(modes.freq_hz - f_lame)))
    assert abs(modes.freq_hz[j] / f_lame - 1) < 1e-9
    assert modes.parity_class[j] == 2
    # the neighbours are well separated, so the shape is unique up to sign
    assert min(abs(modes.freq_hz[j - 1] / f_lame - 1), abs(modes.freq_hz[j + 1] / f_lame - 1)) > 1e-3
    pts, _ = gauss_grid(SIZE, (7, 9, 5))
    amplitude = np.sqrt(2.0 / (RHO * np.prod(SIZE)))  # mass-normalises the exact field
    exact = amplitude * lame_mode(pts, SIZE[0])
    ritz = all_components(modes, pts, [j])[:, :, 0]
    sign = np.sign(np.sum(exact * ritz))
    assert np.max(np.abs(sign * ritz - exact)) < 1e-7 * amplitude


@pytest.fixture(scope="module")
def slender_bar():
    """Square 1 m x 1 m section, 20 m long, along z (aspect 1:1:20)."""
    return ritz_block_modes((1.0, 1.0, 20.0), E_PA, NU, RHO, n_modes=24, order=(8, 8, 28))


def test_slender_bar_first_longitudinal_mode(slender_bar):
    a, length = 1.0, 20.0
    f_elementary = C_BAR / (2.0 * length)
    # Rayleigh-Love rod: omega = c k (1 - nu^2 k^2 r_p^2 / 2), r_p^2 = a^2/6 (square)
    k = np.pi / length
    f_love = f_elementary * (1.0 - NU**2 * k**2 * a**2 / 12.0)
    f_ritz = slender_bar.freq_hz[slender_bar.parity_class == 0][0]  # class 0: no rigid modes
    assert abs(f_ritz / f_elementary - 1) < 1e-2  # the brief's 1 % check
    assert f_ritz < f_elementary  # lateral inertia lowers it ...
    assert abs(f_ritz / f_love - 1) < 2e-5  # ... by the Love amount (1.85e-4); rest is O((ka)^4)


def test_slender_bar_first_torsional_mode(slender_bar):
    a, length = 1.0, 20.0
    odd = np.arange(1, 400, 2)
    beta = (1.0 - 192.0 / np.pi**5 * np.sum(np.tanh(odd * np.pi / 2) / odd**5)) / 3.0
    assert abs(beta - 0.1406) < 1e-4  # Saint-Venant torsion constant J = beta a^4
    polar = a**4 / 6.0
    f_torsion = np.sqrt(SHEAR_PA * beta * a**4 / (RHO * polar)) / (2.0 * length)
    f_ritz = slender_bar.freq_hz[slender_bar.parity_class == 7][0]
    assert abs(f_ritz / f_torsion - 1) < 1e-4


# ---------------------------------------------------------------- shapes
@pytest.mark.parametrize("size", [SIZE, (0.7, 1.3, 0.4)])
def test_mass_normalisation_and_orthogonality_by_quadrature(size):
    modes = ritz_block_modes(size, E_PA, NU, RHO, n_modes=40, order=(8, 10, 6))
    # the shapes are polynomials of degree <= order per direction: order+2 Gauss
    # points per direction integrate u.u exactly
    pts, wts = gauss_grid(size, [o + 2 for o in modes.order])
    u = all_components(modes, pts)  # (3, npts, n)
    gram = RHO * np.einsum("cpi,p,cpj->ij", u, wts, u)
    np.testing.assert_allclose(np.diag(gram), 1.0, atol=1e-10)
    np.testing.assert_allclose(gram, np.eye(modes.n_modes), atol=1e-10)
    same_class = np.flatnonzero(modes.parity_class == modes.parity_class[8])
    assert same_class.size >= 3  # orthogonality within a class is exercised too


def test_mode_shapes_have_their_class_symmetry(small_block):
    rng = np.random.default_rng(7)
    pts = rng.random((30, 3)) * SIZE
    u = all_components(small_block, pts)
    for d in range(3):
        mirrored = pts.copy()
        mirrored[:, d] = SIZE[d] - mirrored[:, d]
        u_mirror = all_components(small_block, mirrored)
        antisym = (small_block.parity_class >> d) & 1  # (n,)
        for i in range(3):
            # symmetric mode: R u(R x) = u(x), i.e. u_d flips sign, others keep it
            sign = (-1.0) ** antisym * (-1.0 if i == d else 1.0)
            np.testing.assert_allclose(u_mirror[i], u[i] * sign, atol=1e-10 * np.abs(u).max())


def test_displacement_of_selected_modes_matches_all(small_block):
    pts = np.array([[0.1, 0.2, 0.3], [1.0, 2.0, 0.5], [0.0, 0.0, 0.0]])
    full = small_block.displacement(pts, 2)
    assert full.shape == (3, small_block.n_modes)
    assert np.all(np.abs(full[:, 6:]).max(axis=0) > 0)
    np.testing.assert_allclose(small_block.displacement(pts, 2, [21, 9]), full[:, [21, 9]],
                               rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(small_block.displacement(pts, 2, [-1]), full[:, [-1]],
                               rtol=1e-13, atol=1e-16)


# ---------------------------------------------------------------- invariances and selection
def test_axis_permutation_and_scaling_invariance():
    base = ritz_block_modes(SIZE, E_PA, NU, RHO, n_modes=30, order=(8, 10, 6)).freq_hz
    # cyclic relabelling of the axes (x, y, z) -> (z, x, y) gives the same spectrum
    permuted = ritz_block_modes((SIZE[2], SIZE[0], SIZE[1]), E_PA, NU, RHO, n_modes=30,
                                order=(6, 8, 10)).freq_hz
    np.testing.assert_allclose(permuted[6:], base[6:], rtol=1e-11)
    # f scales as sqrt(E/rho)/L
    scaled = ritz_block_modes(2.0 * np.asarray(SIZE), 4.0 * E_PA, NU, RHO, n_modes=30,
                              order=(8, 10, 6)).freq_hz
    np.testing.assert_allclose(scaled[6:], base[6:], rtol=1e-11)


def test_f_max_and_n_modes_select_the_lowest_modes():
    everything = ritz_block_modes(SIZE, E_PA, NU, RHO, order=6)
    assert everything.n_modes == everything.n_basis
    below = ritz_block_modes(SIZE, E_PA, NU, RHO, f_max=150.0, order=6)
    expected = everything.freq_hz[everything.freq_hz <= 150.0]
    assert below.n_modes == expected.size > 10
    np.testing.assert_allclose(below.freq_hz, expected, rtol=1e-10, atol=1e-3)
    lowest = ritz_block_modes(SIZE, E_PA, NU, RHO, n_modes=15, order=6)
    np.testing.assert_allclose(lowest.freq_hz[6:], everything.freq_hz[6:15], rtol=1e-10)
    both = ritz_block_modes(SIZE, E_PA, NU, RHO, f_max=150.0, n_modes=8, order=6)
    assert both.n_modes == 8
    np.testing.assert_allclose(both.freq_hz[6:], expected[6:8], rtol=1e-10)


def test_results_are_read_only(small_block):
    with pytest.raises(ValueError, match="read-only"):
        small_block.freq_hz[0] = 1.0
    with pytest.raises(AttributeError):
        small_block.order = (1, 1, 1)


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs, message", [
    (dict(nu=0.5), "nu must satisfy"),
    (dict(nu=0.7), "nu must satisfy"),
    (dict(nu=-1.0), "nu must satisfy"),
    (dict(size=(1.0, 0.0, 1.0)), "size must hold three positive"),
    (dict(size=(1.0, -2.0, 1.0)), "size must hold three positive"),
    (dict(size=(1.0, 2.0)), "size must be"),
    (dict(E=0.0), "E must be positive"),
    (dict(rho=-1.0), "rho must be positive"),
    (dict(rho=float("nan")), "rho must be positive"),
    (dict(order=0), "order must be >= 1"),
    (dict(order=(4, 4)), "order must be an int or a tuple"),
    (dict(order=2.5), "order must be an int or a tuple"),
    (dict(truncation="cubic"), "truncation must be one of"),
    (dict(f_max=-10.0), "f_max must be positive"),
    (dict(n_modes=0), "n_modes must be a positive int"),
    (dict(order=(40, 40, 40)), "MAX_CLASS_DOF"),
])
def test_bad_input_is_rejected(kwargs, message):
    args = dict(size=SIZE, E=E_PA, nu=NU, rho=RHO, order=4) | kwargs
    with pytest.raises(ValueError, match=message):
        ritz_block_modes(**args)


def test_max_class_dof_guard_is_not_hit_by_sensible_orders():
    assert basis_degrees((16, 28, 6), "tensor").shape[0] * 3 / 8 < MAX_CLASS_DOF


def test_bad_displacement_requests_are_rejected(small_block):
    with pytest.raises(ValueError, match="inside the block"):
        small_block.displacement([[0.5, 2.1, 0.2]], 0)
    with pytest.raises(ValueError, match="shape"):
        small_block.displacement([0.5, 1.0, 0.2], 0)
    with pytest.raises(ValueError, match="component must be"):
        small_block.displacement([[0.5, 1.0, 0.2]], 3)
    with pytest.raises(ValueError, match="out of range"):
        small_block.displacement([[0.5, 1.0, 0.2]], 0, [small_block.n_modes])
