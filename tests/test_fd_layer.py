"""Free-free soil layer modes by the W-AFDA finite differences (railvib.soil, Ch. 4),
checked against an independent Rayleigh-Ritz (Legendre) reference."""
import functools
import math

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from railvib import eigen, fdgrid, krylov
from railvib.material import Material
from railvib.soil import layer_modes
from reference.ritz_block import ritz_block_modes

E, NU, RHO = 200e6, 0.3, 2000.0
VS = math.sqrt(E / (2 * (1 + NU) * RHO))


def test_thesis_layer_size_is_reproduced():
    """docs/wafda.md: 25 x 50.05 x 3 m at 0.65 m, 8 cells in z -> 74,070 DOFs."""
    grid = fdgrid.Grid.from_size((25.0, 50.05, 3.0), (0.65, 0.65, 3.0 / 8))
    assert grid.cells == (38, 77, 8)
    assert grid.ndof == 74070
    assert grid.spacing[0] == pytest.approx(25.0 / 38)


def test_rigid_fields_carry_no_force_and_mass_is_the_block_mass():
    grid = fdgrid.Grid.from_size((3.0, 4.0, 2.0), (0.5, 0.5, 0.4))
    k, m = fdgrid.system_matrices(grid, Material(E, NU, RHO))
    xyz, comp = grid.coords()
    x, y, z = xyz.T
    fields = [comp == 0, comp == 1, comp == 2,
              np.where(comp == 0, z, 0) - np.where(comp == 2, x, 0),
              np.where(comp == 1, z, 0) - np.where(comp == 2, y, 0),
              np.where(comp == 0, y, 0) - np.where(comp == 1, x, 0)]
    scale = abs(k).max() * 4.0
    for f in fields:
        assert np.abs(k @ f.astype(float)).max() < 1e-12 * scale
    for c in range(3):
        assert m[comp == c].sum() == pytest.approx(RHO * 24.0)
    # the operator is genuinely non-symmetric (0.53 at thesis size, docs/wafda.md)
    assert fdgrid.asymmetry(k, m) > 0.1


def test_symmetry_classes_partition_and_commute():
    grid = fdgrid.Grid.from_size((3.0, 3.5, 2.0), (0.5, 0.5, 0.4))  # odd and even cell counts
    k, _ = fdgrid.system_matrices(grid, Material(E, NU, RHO))
    classes = fdgrid.symmetry_classes(grid)
    q_all = sp.hstack([q for _, q in classes]).tocsc()
    assert q_all.shape == (grid.ndof, grid.ndof)
    np.testing.assert_allclose((q_all.T @ q_all).toarray(), np.eye(grid.ndof), atol=1e-14)
    for _, q in classes:  # each class subspace is invariant under K
        kc = q.T @ k @ q
        assert sp.linalg.norm(k @ q - q @ kc) < 1e-12 * sp.linalg.norm(k)


@pytest.fixture(scope="module")
def small_block():
    return layer_modes(size_m=(3.0, 4.0, 2.0), spacing_m=(0.5, 0.5, 0.4), material=Material(E, NU, RHO), f_max_hz=70.0)


def test_six_rigid_modes_and_real_positive_elastic_band(small_block):
    ms = small_block
    h = ms.attrs["health"]
    assert h["rigid_modes"] == 6
    assert np.all(ms.freq_hz[:6] == 0.0)
    assert ms.freq_hz[6] > 10.0
    assert np.all(np.diff(ms.freq_hz) >= 0)
    assert h["max_rel_imag"] < 1e-10
    assert h["biorth_error"] < 1e-10


def test_symmetry_split_and_slicing_agree_with_one_dense_solve(small_block):
    full = layer_modes(size_m=(3.0, 4.0, 2.0), spacing_m=(0.5, 0.5, 0.4), material=Material(E, NU, RHO), f_max_hz=70.0,
                       symmetry=False)
    sliced = layer_modes(size_m=(3.0, 4.0, 2.0), spacing_m=(0.5, 0.5, 0.4), material=Material(E, NU, RHO),
                         f_max_hz=70.0, solver=dict(method="slices", slice_modes=12))
    for other in (full, sliced):
        assert other.n_modes == small_block.n_modes
        np.testing.assert_allclose(other.freq_hz, small_block.freq_hz, rtol=1e-9, atol=1e-6)
    # the same displacement/force pairing: sum_r phi_r psi_r^T over the elastic,
    # non-degenerate modes is independent of each mode's scaling
    f = small_block.freq_hz
    iso = np.flatnonzero((f > 0) & (np.abs(np.diff(np.r_[0, f])) > 1e-6 * f)
                         & (np.abs(np.diff(np.r_[f, np.inf])) > 1e-6 * f))
    for other in (full, sliced):
        for r in iso[:10]:
            np.testing.assert_allclose(np.outer(other.shapes[:, r], other.left[:, r]),
                                       np.outer(small_block.shapes[:, r], small_block.left[:, r]),
                                       atol=1e-8 * np.abs(np.outer(small_block.shapes[:, r],
                                                                   small_block.left[:, r])).max())


def test_classes_in_worker_processes_equal_the_sequential_solve(small_block):
    """solver workers = 2: the 8 classes in two processes, merged in one allocation
    (soil.place_columns); the same modes as in sequence, bit for bit in the frequencies."""
    par = layer_modes(size_m=(3.0, 4.0, 2.0), spacing_m=(0.5, 0.5, 0.4), material=Material(E, NU, RHO), f_max_hz=70.0,
                      solver=dict(workers=2))
    assert np.array_equal(par.freq_hz, small_block.freq_hz)
    assert np.abs(par.shapes - small_block.shapes).max() <= 1e-12 * np.abs(small_block.shapes).max()
    assert np.abs(par.left - small_block.left).max() <= 1e-12 * np.abs(small_block.left).max()


def test_left_and_right_vectors_are_biorthonormal_on_the_full_grid():
    grid = fdgrid.Grid.from_size((3.0, 4.0, 2.0), (0.5, 0.5, 0.4))
    k, m = fdgrid.system_matrices(grid, Material(E, NU, RHO))
    lam_max = (2 * np.pi * 70.0) ** 2
    band = eigen.dense_band((sp.diags(1 / m) @ k).toarray(), lam_max)
    phi, psi = band.right, band.left / m[:, None]          # psi^T M phi = I
    gram = psi.T @ (m[:, None] * phi)
    assert np.abs(gram - np.eye(phi.shape[1])).max() < 1e-10
    np.testing.assert_allclose(psi.T @ (k @ phi), np.diag(band.eigenvalues),
                               atol=1e-8 * lam_max)
    # right vectors alone are NOT M-orthogonal: the left vectors are needed
    phin = phi / np.sqrt(np.einsum("ij,ij->j", phi, m[:, None] * phi))
    cos = np.abs(phin.T @ (m[:, None] * phin)) - np.eye(phi.shape[1])
    assert cos.max() > 1e-3


def test_sliced_band_misses_nothing_on_a_matrix_with_known_spectrum():
    rng = np.random.default_rng(7)
    n = 300
    lam = np.sort(rng.uniform(0.0, 100.0, n))
    lam[:3] = 0.0
    s = np.eye(n) + 0.3 * rng.standard_normal((n, n)) / np.sqrt(n)
    a = sp.csr_matrix(s @ np.diag(lam) @ np.linalg.inv(s))
    band = eigen.sliced_band(a, 60.0, slice_modes=25)
    want = lam[lam <= 60.0]
    assert band.eigenvalues.size == want.size
    np.testing.assert_allclose(band.eigenvalues, want, atol=1e-8)
    assert band.health["slices"] > 1
    # the left vectors are those of A^T (not a copy of the right ones)
    lam_k = band.eigenvalues
    assert np.abs(band.left.T @ a.toarray() - lam_k[:, None] * band.left.T).max() < 1e-8 * np.abs(band.left).max() * 100
    assert np.abs(a.toarray() @ band.right - band.right * lam_k).max() < 1e-8 * np.abs(band.right).max() * 100
    np.testing.assert_allclose(band.left.T @ band.right, np.eye(lam_k.size), atol=1e-9)


# (size, spacing): a brick, a near-cube and a plate with the thesis' 8 cells through
# its thickness
ASPECTS = [((4.0, 6.0, 2.0), (1 / 3, 1 / 3, 1 / 3)), ((3.0, 3.5, 3.0), (0.5, 0.5, 0.5)),
           ((4.5, 6.0, 1.5), (0.25, 0.25, 0.1875))]


@pytest.mark.parametrize("size, spacing", ASPECTS)
def test_frequencies_match_rayleigh_ritz_within_one_percent(size, spacing):
    h = max(spacing)
    f_max = 1.05 * VS / (8 * h)           # every mode here has >= ~8 points per S wavelength
    fd = layer_modes(size_m=size, spacing_m=spacing, material=Material(E, NU, RHO), f_max_hz=f_max)
    ritz = ritz_block_modes(size, E, NU, RHO, f_max=1.3 * f_max, order=(14, 14, 12))
    ref = ritz.freq_hz[6:]
    got = fd.freq_hz[6:]
    resolved = ref <= VS / (8 * h)
    n = int(resolved.sum())
    assert n >= 15
    assert got.size >= n
    rel = np.abs(got[:n] - ref[:n]) / ref[:n]
    assert rel.max() < 0.01, rel


def test_error_falls_at_fourth_order():
    size = (4.0, 6.0, 2.0)
    ritz = ritz_block_modes(size, E, NU, RHO, n_modes=30, order=(14, 16, 10))
    ref = ritz.freq_hz[6:18]
    hs, errs = [], []
    for n_z in (5, 6, 7):
        h = size[2] / n_z
        fd = layer_modes(size_m=size, spacing_m=(h, h, h), material=Material(E, NU, RHO), f_max_hz=1.2 * ref[-1])
        errs.append(np.sqrt(np.mean(((fd.freq_hz[6:18] - ref) / ref) ** 2)))
        hs.append(h)
    order = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert 3.3 < order < 5.0, (order, errs)


def test_mode_shapes_match_ritz_mac():
    size = (4.0, 6.0, 2.0)
    h = 1 / 3
    fd = layer_modes(size_m=size, spacing_m=(h, h, h), material=Material(E, NU, RHO), f_max_hz=60.0)
    ritz = ritz_block_modes(size, E, NU, RHO, f_max=70.0, order=(14, 16, 10))
    n = 20
    ref_shapes = np.vstack([ritz.displacement(fd.coords[fd.component == c], c, modes=np.arange(6, 6 + n))
                            for c in range(3)])
    order = np.concatenate([np.flatnonzero(fd.component == c) for c in range(3)])
    fd_shapes = fd.shapes[order][:, 6:6 + n]
    # pair modes by frequency; skip pairs that are (nearly) degenerate
    f = ritz.freq_hz[6:6 + n]
    gap = np.minimum(np.abs(np.diff(np.r_[-np.inf, f])), np.abs(np.diff(np.r_[f, np.inf]))) / f
    for j in np.flatnonzero(gap > 0.01):
        a, b = fd_shapes[:, j], ref_shapes[:, j]
        mac = (a @ b) ** 2 / ((a @ a) * (b @ b))
        assert mac > 0.99, (j, mac)


@pytest.mark.parametrize("kwargs, match", [
    (dict(material=(-1.0, NU, RHO)), r"youngs_modulus_pa = -1\.0 is outside the allowed range \(0, inf\)"),
    (dict(material=(E, 0.5, RHO)), r"poisson_ratio = 0\.5 is outside the allowed range \(-1, 0\.5\)"),
    (dict(material=(E, NU, 0.0)), r"density_kg_m3 = 0\.0 is outside the allowed range"),
    (dict(f_max_hz=float("nan")), "f_max_hz must be positive"),
    (dict(spacing_m=(0.5, 0.5, 1.0)), "needs at least 5|at least 5"),
    (dict(solver=dict(method="magic")), "solver method"),
    (dict(solver=dict(tolerance=1)), "unknown solver option"),
])
def test_bad_input_is_refused_before_work(kwargs, match):
    args = dict(size_m=(3.0, 4.0, 2.0), spacing_m=(0.5, 0.5, 0.4), material=(E, NU, RHO), f_max_hz=50.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        layer_modes(**dict(args, material=Material(*args["material"])))


def test_face_groups_and_virtual_tangential_dofs(small_block):
    ms = small_block
    lx, ly, lz = 3.0, 4.0, 2.0
    for name, axis, val in (("face_x0", 0, 0), ("face_x1", 0, lx), ("face_y0", 1, 0),
                            ("face_y1", 1, ly), ("face_z0", 2, 0), ("face_z1", 2, lz)):
        idx = ms.group(name)
        np.testing.assert_allclose(ms.coords[idx, axis], val)
        assert set(ms.component[idx]) == {0, 1, 2}
        normal = idx[ms.component[idx] == axis]
        assert not np.isin(normal, ms.group("virtual")).any()
        assert np.all(ms.mass_kg[normal] > 0)
    # a rigid translation in x is reproduced exactly on the virtual (extrapolated) DOFs
    rigid = ms.shapes[:, :6]
    coef, *_ = np.linalg.lstsq(rigid[ms.component != 0], np.zeros((ms.component != 0).sum()), rcond=None)
    tx = rigid @ np.linalg.lstsq(rigid, (ms.component == 0).astype(float), rcond=None)[0]
    np.testing.assert_allclose(tx, (ms.component == 0).astype(float), atol=1e-9)


def _known_spectrum(lam: np.ndarray, seed: int = 7) -> sp.csr_matrix:
    rng = np.random.default_rng(seed)
    n = lam.size
    s = np.eye(n) + 0.3 * rng.standard_normal((n, n)) / np.sqrt(n)
    return sp.csr_matrix(s @ np.diag(lam) @ np.linalg.inv(s))


def test_sliced_band_fills_a_gap_when_the_density_grows_faster_than_predicted():
    # density ~ lam^2, far steeper than the sqrt(lam) law the planner extrapolates
    lam = 100.0 * np.linspace(0.0, 1.0, 300) ** (1 / 3)
    lam[:3] = 0.0
    lines = []
    band = eigen.sliced_band(_known_spectrum(lam), 95.0, slice_modes=25, progress=lines.append)
    assert any("gap is filled first" in line for line in lines)
    assert any("slice kept beyond the gap" in line for line in lines)
    want = lam[lam <= 95.0]
    assert band.eigenvalues.size == want.size
    np.testing.assert_allclose(band.eigenvalues, want, atol=1e-8)
    assert band.health["overlap_checked"] > 0
    assert band.health["overlap_mismatch"] == 0


def test_slice_planner_sizes_the_last_slice_to_what_is_left():
    # 1 eigenvalue per unit lam at lam0 = 100: 20 are left below the band's end
    sigma, k = eigen.plan_slice(covered=100.0, target=120.0, density=1.0, lam0=100.0, k_max=400)
    assert sigma == pytest.approx(110.0)
    need = 20 * np.sqrt(1.2)
    assert 1.3 * need < k < 1.3 * need + 30
    # a full slice: k_max eigenvalues, overlapping the covered range by 15 % of its radius
    sigma, k = eigen.plan_slice(covered=100.0, target=10_000.0, density=1.0, lam0=100.0, k_max=400)
    r = (sigma - 100.0) / 0.85
    assert k == 400
    assert 2 * r * np.sqrt(sigma / 100.0) == pytest.approx(400, rel=1e-3)


def test_krylov_schur_slices_find_the_band_and_restart():
    """Krylov-Schur slices (k = 60 of 400, so every slice restarts) find exactly the
    known band with bi-orthonormal left and right vectors, as ARPACK's do."""
    rng = np.random.default_rng(12)
    lam = np.sort(rng.uniform(0.0, 100.0, 400))
    lam[:3] = 0.0
    a = _known_spectrum(lam, seed=12)
    band = eigen.sliced_band(a, 70.0, slice_modes=60, krylov="schur")
    want = lam[lam <= 70.0]
    assert band.eigenvalues.size == want.size and band.health["slices"] > 1
    np.testing.assert_allclose(band.eigenvalues, want, atol=1e-8)
    assert band.health["overlap_mismatch"] == 0
    dense = a.toarray()
    assert np.abs(dense @ band.right - band.right * band.eigenvalues).max() < 1e-7 * np.abs(band.right).max()
    assert np.abs(band.left.T @ dense - band.eigenvalues[:, None] * band.left.T).max() < 1e-7 * np.abs(band.left).max()
    np.testing.assert_allclose(band.left.T @ band.right, np.eye(want.size), atol=1e-9)


def test_krylov_schur_returns_conjugate_pairs_whole_and_reports_non_convergence(monkeypatch):
    """On a real matrix with complex pairs the k nearest eigenvalues come with both
    members of a pair, each with its eigenvector; with no restart allowed a slice that
    needs one raises, and the slice driver falls back to ARPACK."""
    rng = np.random.default_rng(5)
    n = 300
    blocks = [np.array([[a, b], [-b, a]]) for a, b in zip(rng.uniform(1, 10, n // 4), rng.uniform(0.01, 0.5, n // 4))]
    d = sla.block_diag(*blocks, np.diag(rng.uniform(1, 10, n - 2 * (n // 4))))
    s = np.eye(n) + 0.1 * rng.standard_normal((n, n)) / np.sqrt(n)
    a = s @ d @ np.linalg.inv(s)
    sigma = 5.0
    lu = sla.lu_factor(a - sigma * np.eye(n))

    def solve(b, trans):
        return sla.lu_solve(lu, b, trans=0 if trans == "N" else 1)

    ev = np.linalg.eigvals(a)
    near = ev[np.argsort(np.abs(ev - sigma))]
    for k in (20, 21, 40):
        lam, x = krylov.krylov_schur(solve, n, sigma, k, "N", 1e-11)
        assert lam.size in (k, k + 1)
        cplx = lam[np.abs(lam.imag) > 1e-8]
        assert all(np.min(np.abs(lam - c.conjugate())) < 1e-8 for c in cplx)   # pairs whole
        np.testing.assert_allclose(np.sort_complex(lam), np.sort_complex(near[:lam.size]), atol=1e-8)
        assert np.abs(a @ x - x * lam).max() < 1e-8
    with pytest.raises(RuntimeError, match="not converged after 0 restarts"):
        krylov.krylov_schur(solve, n, sigma, 40, "N", 1e-11, max_restarts=0)
    monkeypatch.setitem(krylov.KRYLOV, "schur", functools.partial(krylov.krylov_schur, max_restarts=0))
    lam, x = krylov.run_krylov("schur", solve, n, sigma, 40, "N", 1e-11)   # ARPACK takes over
    np.testing.assert_allclose(np.sort_complex(lam), np.sort_complex(near[:lam.size]), atol=1e-8)


def test_block_krylov_slices_find_the_same_band_as_arpack():
    rng = np.random.default_rng(11)
    lam = np.sort(rng.uniform(0.0, 100.0, 400))
    lam[:3] = 0.0
    a = _known_spectrum(lam, seed=11)
    ref = eigen.sliced_band(a, 70.0, slice_modes=60)
    band = eigen.sliced_band(a, 70.0, slice_modes=60, krylov="block")
    want = lam[lam <= 70.0]
    assert band.eigenvalues.size == ref.eigenvalues.size == want.size
    np.testing.assert_allclose(band.eigenvalues, want, atol=1e-8)
    assert band.health["slices"] > 1 and band.health["overlap_mismatch"] == 0
    dense = a.toarray()
    assert np.abs(dense @ band.right - band.right * band.eigenvalues).max() < 1e-7 * np.abs(band.right).max()
    assert np.abs(band.left.T @ dense - band.eigenvalues[:, None] * band.left.T).max() < 1e-7 * np.abs(band.left).max()
    np.testing.assert_allclose(band.left.T @ band.right, np.eye(want.size), atol=1e-9)
    with pytest.raises(ValueError, match="krylov must be one of"):
        eigen.sliced_band(a, 70.0, krylov="lanczos")
    for bad in (0, -5, 2.5, True):
        with pytest.raises(ValueError, match=r"slice_modes \(eigenvalues per slice\) must be a positive integer"):
            eigen.sliced_band(a, 70.0, slice_modes=bad)
    with pytest.raises(ValueError, match="lam_max"):
        eigen.sliced_band(a, np.inf)
