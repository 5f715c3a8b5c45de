"""railvib.statics: the full models' static flexibility and the rail's static correction.

Each piece against an independent answer: the banded last-block inverse against a
sparse LU solve, the joined layers against the single block they equal, the dual
assembly of two flexibilities against the directly assembled (merged) stiffness, the
damped modal sum against ``K^-1`` when no mode is cut, and the corrected IRF's static
rail flexibility against the full one.
"""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from railvib import statics
from railvib.material import Material
from railvib.modalset import ModalSet
from railvib.rayleigh import damp
from railvib.system import ModalIRF

SOIL = Material(youngs_modulus_pa=1.5e8, poisson_ratio=0.3, density_kg_m3=2000.0)


def _block(size, spacing, depth=0.0, material=SOIL):
    return dict(size_m=size, spacing_m=spacing, offset_m=(0.0, 0.0, depth), material=material, held=True)


def _spd(n, seed):
    rng = np.random.default_rng(seed)
    a = sp.random(n, n, density=0.05, random_state=rng)
    return (a @ a.T + sp.identity(n) * n * 0.05).tocsr()


def test_last_band_ordering_is_a_permutation_ending_with_the_asked_dofs():
    K = _spd(120, 0)
    last = np.array([7, 3, 50])
    p = statics.last_band_ordering(K, last)
    assert np.array_equal(np.sort(p), np.arange(120))
    assert np.array_equal(p[-3:], last)
    with pytest.raises(ValueError, match="distinct DOF indices"):
        statics.last_band_ordering(K, np.array([3, 3]))


def test_flexibility_at_equals_a_sparse_lu_solve():
    K = _spd(300, 1)
    dofs = np.array([5, 17, 120, 299, 0])
    G, health = statics.flexibility_at(K, dofs)
    rhs = np.zeros((300, dofs.size))
    rhs[dofs, np.arange(dofs.size)] = 1.0
    ref = spla.splu(K.tocsc()).solve(rhs)[dofs]
    np.testing.assert_allclose(G, ref, rtol=1e-10, atol=1e-14 * np.abs(ref).max())
    assert health["n_asked"] == 5 and health["bandwidth"] > 0


def test_flexibility_at_refuses_a_singular_stiffness():
    """A free spring chain (no DOF held: a rigid mode) is refused, as is a stiffness
    whose graph does not reach every DOF from the ones asked for."""
    K = sp.diags([-np.ones(5), np.r_[1.0, 2 * np.ones(4), 1.0], -np.ones(5)], [-1, 0, 1]).tocsr()
    with pytest.raises(ValueError, match="not positive definite"):
        statics.flexibility_at(K, np.array([0, 1]))
    with pytest.raises(ValueError, match="not connected"):
        statics.flexibility_at(sp.identity(4, format="csr"), np.array([0, 1]))


def test_two_joined_layers_equal_the_single_block():
    """Two held layers of one material joined at every coincident DOF discretise the
    single block of their total thickness (same cells): the same surface flexibility up
    to the SBP closures at the joined faces, which differ from the single block's
    interior stencil at 4th order (measured: 1.8e-5 of the largest entry)."""
    split = [_block((8.0, 8.0, 2.0), (1.0, 1.0, 0.25)), _block((8.0, 8.0, 2.0), (1.0, 1.0, 0.25), depth=2.0)]
    whole = [_block((8.0, 8.0, 4.0), (1.0, 1.0, 0.25))]
    a = statics.ground_static_flexibility(split, track_half_width_m=2.0)
    b = statics.ground_static_flexibility(whole, track_half_width_m=2.0)
    assert a["coords"].shape == b["coords"].shape
    ka = np.lexsort((a["component"], a["coords"][:, 1], a["coords"][:, 0]))
    kb = np.lexsort((b["component"], b["coords"][:, 1], b["coords"][:, 0]))
    np.testing.assert_allclose(a["coords"][ka], b["coords"][kb], atol=1e-9)
    Ga = a["flexibility_m_n"][np.ix_(ka, ka)]
    Gb = b["flexibility_m_n"][np.ix_(kb, kb)]
    np.testing.assert_allclose(Ga, Gb, rtol=0, atol=1e-4 * np.abs(Gb).max())
    assert np.abs(Ga - Gb).max() > 1e-9 * np.abs(Gb).max()   # two discretisations, not one matrix
    # the surface point flexibility is positive and a stiffer soil halves it
    stiff = [dict(blk, material=Material(youngs_modulus_pa=3.0e8, poisson_ratio=0.3, density_kg_m3=2000.0))
             for blk in whole]
    c = statics.ground_static_flexibility(stiff, track_half_width_m=2.0)
    assert np.all(np.diag(Gb) > 0)
    np.testing.assert_allclose(c["flexibility_m_n"][np.ix_(kb, kb)], 0.5 * Gb, rtol=1e-9, atol=1e-9 * np.abs(Gb).max())


def test_dual_assembly_equals_the_merged_stiffness():
    """A 'track' and a 'ground' (random SPD stiffnesses) tied at shared DOFs: the dual
    assembly of their flexibilities equals the inverse of the merged stiffness."""
    nt, ng, nc = 40, 60, 6
    Kt, Kg = _spd(nt, 2).toarray(), _spd(ng, 3).toarray()
    tie_t, tie_g = np.arange(nt - nc, nt), np.arange(nc)          # track DOFs tied to ground DOFs
    rail = np.arange(5)
    # merged: ground DOFs 0..nc-1 are the track's last nc DOFs
    n = nt + ng - nc
    K = np.zeros((n, n))
    K[:nt, :nt] += Kt
    glob = np.concatenate([tie_t, np.arange(nt, n)])
    K[np.ix_(glob, glob)] += Kg
    ref = np.linalg.inv(K)[np.ix_(rail, rail)]
    Ft, Fg = np.linalg.inv(Kt), np.linalg.inv(Kg)
    F = statics.couple_flexibilities(Ft[np.ix_(rail, rail)], Ft[np.ix_(rail, tie_t)], Ft[np.ix_(tie_t, tie_t)],
                                     Fg[np.ix_(tie_g, tie_g)])
    np.testing.assert_allclose(F, ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())


def _small_modes(n=30, seed=4):
    rng = np.random.default_rng(seed)
    K = _spd(n, seed).toarray()
    m = rng.uniform(1.0, 3.0, n)
    w2, v = np.linalg.eigh(K / np.sqrt(np.outer(m, m)))
    phi = v / np.sqrt(m)[:, None]
    ms = ModalSet(freq_hz=np.sqrt(w2) / (2 * np.pi), shapes=phi, coords=np.zeros((n, 3)),
                  component=np.full(n, 2), groups={"rail": np.arange(n)}, mass_kg=m)
    return ms, K


@pytest.mark.parametrize("beta_s", [0.0, 4e-3, 0.05])
def test_complete_damped_modes_carry_the_whole_static_flexibility(beta_s):
    """2 Re sum u w / (-lambda) over every damped mode is K^-1 (underdamped and, at the
    largest beta, overdamped modes): the convention of the IRFs' modal sums."""
    ms, K = _small_modes()
    d = damp(ms, beta_s=beta_s)
    F = statics.modal_static_flexibility(d.eigenvalues, d.shapes, d.left)
    np.testing.assert_allclose(F, np.linalg.inv(K), rtol=1e-8, atol=1e-10 * np.abs(np.linalg.inv(K)).max())


def test_static_correction_restores_the_full_rail_flexibility():
    """An IRF cut to its lowest modes, corrected with the full flexibility: its static
    rail flexibility (modal sum plus residual) is the full one, and the residual is
    positive semi-definite."""
    ms, K = _small_modes()
    d = damp(ms.below(float(np.sort(ms.freq_hz)[10])), beta_s=4e-3)
    y = np.linspace(0.0, 29.0, 30)
    irf = ModalIRF(eigenvalues=d.eigenvalues, rail_u=d.shapes, rail_w=d.left, rail_y_m=y,
                   receiver_u=np.zeros((1, 3, d.n_modes), complex), receiver_xy_m=np.zeros((1, 2)))
    F_full = np.linalg.inv(K)
    out = statics.with_static_correction(irf, F_full, y)
    total = statics.modal_static_flexibility(out.eigenvalues, out.rail_u, out.rail_w) + out.rail_residual
    np.testing.assert_allclose(total, F_full, rtol=1e-10, atol=1e-12 * np.abs(F_full).max())
    h = out.attrs["health"]
    assert h["rail_static_residual_min_eigenvalue_m_n"] > -1e-9 * h["rail_static_residual_max_eigenvalue_m_n"]
    with pytest.raises(ValueError, match="do not match"):
        statics.with_static_correction(irf, F_full[:-1, :-1], y[:-1])


def test_a_residual_with_negative_eigenvalues_is_made_positive_semidefinite():
    """Where the cut modes carry more flexibility than the full model (a soft track tied
    at a lattice), the residual's negative part is removed and reported."""
    ms, K = _small_modes()
    F_full = np.linalg.inv(K)
    phi = ms.shapes[:, :10]
    F_modal = 1.5 * (phi / (2 * np.pi * ms.freq_hz[:10]) ** 2) @ phi.T   # modes too soft by half
    y = np.linspace(0.0, 29.0, 30)
    R, health = statics.static_correction(F_full, F_modal, y)
    assert health["residual_min_eigenvalue_m_n"] < 0.0
    assert health["residual_clipped_fraction"] > 0.0
    assert np.linalg.eigvalsh(R).min() > -1e-12 * np.abs(R).max()
    # the clipped part is the nearest PSD matrix: it differs from F_full - F_modal only
    # in the negative eigen-directions
    ev, vec = np.linalg.eigh(F_full - F_modal)
    np.testing.assert_allclose(R @ vec[:, ev > 0], (F_full - F_modal) @ vec[:, ev > 0], atol=1e-9 * np.abs(R).max())
    # a PSD residual is left as it is
    R2, h2 = statics.static_correction(F_full, 0.5 * F_modal, y)
    assert h2["residual_clipped_fraction"] < 1e-9
    np.testing.assert_allclose(R2, F_full - 0.5 * F_modal, atol=1e-12 * np.abs(R2).max())


def test_nearest_psd_reports_the_eigenvalues_and_what_it_removed():
    """statics.nearest_psd (shared by the rail's static correction and the residual
    ties): a positive definite matrix comes back unchanged with its own extreme
    eigenvalues; an indefinite one loses exactly its negative part."""
    rng = np.random.default_rng(8)
    Q, _ = np.linalg.qr(rng.standard_normal((6, 6)))
    ev = np.array([1e-9, 2e-9, 3e-9, 4e-9, 5e-9, 6e-9])
    A = (Q * ev) @ Q.T
    kept, lo, hi, clipped = statics.nearest_psd(A)
    np.testing.assert_allclose(kept, 0.5 * (A + A.T), rtol=0, atol=1e-24)
    assert lo == pytest.approx(1e-9, rel=1e-6) and hi == pytest.approx(6e-9, rel=1e-6) and clipped == 0.0
    ev[0] = -2e-9
    kept, lo, hi, clipped = statics.nearest_psd((Q * ev) @ Q.T)
    np.testing.assert_allclose(kept, (Q * np.maximum(ev, 0)) @ Q.T, rtol=0, atol=1e-22)
    assert lo == pytest.approx(-2e-9, rel=1e-6) and clipped > 0
