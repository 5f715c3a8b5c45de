"""scale() (thesis Sec. 3.11) against recomputing the scaled assembled system."""

import numpy as np
import pytest

import assembled as A
from railvib import irf, modal


TOL = 1e-10


@pytest.mark.parametrize("nonsym", [False, True])
@pytest.mark.parametrize("a,b", [(2.5, 1.0), (1.0, 0.6), (3.0, 1.7)])
def test_scale_equals_recomputed_system(nonsym, a, b):
    K, M, X, comp, g = A.lattice(2, 1, 1, seed=4)
    if nonsym:
        K = A.diag_similar(K, np.random.default_rng(1).uniform(0.5, 2.0, K.shape[0]))
    ms = A.modal_set(K, M, X, comp)
    sc = modal.scale(ms, E_ratio=a, rho_ratio=b)
    w2, Phi, Psi, _ = A.eig_modes(a * K, b * M)
    err = A.compare(sc, w2, Phi, Psi, f_max=1.01 * sc.freq_hz.max())
    print("scale", nonsym, a, b, err)
    assert err["freq_rel"] < TOL and err["proj_rel"] < TOL and err["stiff_rel"] < TOL
    assert np.allclose(sc.mass_kg, b * ms.mass_kg, rtol=1e-15)
    assert sc.is_symmetric == (not nonsym)
    assert np.abs(sc.left.T @ (b * M) @ sc.shapes - np.eye(sc.n_modes)).max() < 1e-10
    assert sc.attrs["provenance"] == {"operation": "scale", "E_ratio": a, "rho_ratio": b, "input": {}}
    assert ms.freq_hz is not sc.freq_hz and not np.shares_memory(ms.shapes, sc.shapes)


def test_scale_then_damp_is_exact_but_eq172_is_not():
    """docs/modal.md: with fixed beta, zeta_r changes with omega_r, so Eq. 172 is not exact;
    scaling the undamped modes and damping afterwards is."""
    m = np.linspace(1.0, 2.0, 6)
    K, M = A.chain(m, np.linspace(1e3, 2e3, 5), 30.0)
    a, b, beta = 2.0, 0.8, 0.004
    ms = A.modal_set(K, M)
    route = modal.damp(modal.scale(ms, a, b), beta_s=beta)
    direct = modal.damp(A.modal_set(a * K, b * M), beta_s=beta)
    assert A.match_error(A.dms_spectrum(route), A.dms_spectrum(direct)) < TOL
    f = np.array([1.0, 4.0, 9.0])
    H0 = A.direct_receptance(b * M, beta * a * K, a * K, f, np.arange(6), np.arange(6))
    H = irf.receptance(route, np.arange(6), np.arange(6), f)
    assert np.abs(H - H0).max() < 1e-10 * np.abs(H0).max()
    eq172 = np.sqrt(a / b) * modal.damp(ms, beta_s=beta).eigenvalues
    assert A.match_error(eq172, direct.eigenvalues) > 1e-3


def test_scale_commutes_with_couple():
    m = np.linspace(1.0, 2.0, 10)
    k = np.linspace(1e3, 3e3, 9)
    (Ka, Ma), (Kb, Mb), ga, gb = A.split_chain(m, k, 4, frac=0.5, ground=5.0)
    a, b = A.modal_set(Ka, Ma), A.modal_set(Kb, Mb)
    Ca, Cb = A.stacked_constraint(ga, gb)
    f_max = 0.5 * min(a.freq_hz.max(), b.freq_hz.max())
    c1 = modal.scale(modal.couple(a, b, Ca, Cb, f_max), 4.0, 1.0)
    c2 = modal.couple(modal.scale(a, 4.0, 1.0), modal.scale(b, 4.0, 1.0), Ca, Cb, 2 * f_max)
    assert np.allclose(c1.freq_hz, c2.freq_hz, rtol=1e-12)
    assert np.abs(c1.shapes @ c1.shapes.T - c2.shapes @ c2.shapes.T).max() < 1e-12


def test_scale_bad_input():
    ms = A.modal_set(*A.chain(np.ones(3), np.ones(2)))
    for bad in (0.0, -2.0, np.nan, np.inf, None):
        with pytest.raises(ValueError, match="E_ratio"):
            modal.scale(ms, E_ratio=bad)
        with pytest.raises(ValueError, match="rho_ratio"):
            modal.scale(ms, rho_ratio=bad)
