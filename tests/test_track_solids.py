"""Hexahedral solids (scikit-fem ElementHex1): exact discrete dispersion, O(h^2) convergence.

Run: pytest tests/test_track_solids.py -q -s
"""

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from railvib.track.mesh import structured_block
from railvib.track.solids import solid_matrices
from railvib.track.spec import Material

BALLAST = Material(80e6, 0.35, 2000.0)      # Table 7-1


def _block(nx, ny, nz, size, hw_bottom=None):
    """A box (or, with hw_bottom, a trapezoidal prism) of size (a, b, c) m."""
    a, b, c = size
    hw_b = a if hw_bottom is None else hw_bottom
    p, t, g = structured_block(np.linspace(0, 1, nx + 1), np.linspace(0, b, ny + 1), 0.0, c, nz, a, hw_b, 0)
    return p, t, g


def _solve(k, m, free, n, sigma=-1.0):
    kf, mf = k[free][:, free], m[free][:, free]
    lam = spla.eigsh(kf.tocsc(), k=n, M=mf.tocsc(), sigma=sigma, which="LM", return_eigenvectors=False)
    return np.sort(np.sqrt(np.abs(lam))) / (2 * np.pi)


@pytest.mark.parametrize("wave", ["P", "S"])
def test_confined_column_matches_discrete_dispersion(wave):
    """1-D waves in a column (other components held): FE = exact discrete dispersion.

    Linear elements with consistent mass give, for a fixed-fixed uniform mesh,
    omega_n^2 = (c/h)^2 * 6 (1 - cos(k h)) / (2 + cos(k h)), k = n pi / L, i.e.
    f_h / f = 1 + (k h)^2 / 24 + O(h^4): O(h^2) and from above.
    """
    length, ny = 4.0, 40
    p, t, _ = _block(1, ny, 1, (0.1, length, 0.1))
    k, m = solid_matrices(p, t, BALLAST)
    comp = np.tile([0, 1, 2], p.shape[1])
    node = np.repeat(np.arange(p.shape[1]), 3)
    moving = 1 if wave == "P" else 0
    ends = (np.abs(p[1, node]) < 1e-12) | (np.abs(p[1, node] - length) < 1e-12)
    free = np.flatnonzero((comp == moving) & ~ends)
    f = _solve(k, m, free, 4)
    c = BALLAST.p_wave_speed_m_s if wave == "P" else BALLAST.shear_wave_speed_m_s
    h = length / ny
    kn = np.arange(1, 5) * np.pi / length
    f_disc = c / h * np.sqrt(6 * (1 - np.cos(kn * h)) / (2 + np.cos(kn * h))) / (2 * np.pi)
    f_exact = np.arange(1, 5) * c / (2 * length)
    print(f"{wave}: FE/discrete - 1 = {f / f_disc - 1}, FE/exact - 1 = {f / f_exact - 1}")
    assert np.allclose(f, f_disc, rtol=1e-9)
    assert np.all(f > f_exact) and np.allclose(f / f_exact - 1, (kn * h) ** 2 / 24, rtol=0.02)


def _fit_order(h, f):
    """Least-squares fit f(h) = f0 + C h^p; returns (p, f0)."""
    best = None
    for p in np.linspace(0.5, 4.0, 3501):
        a = np.column_stack([np.ones_like(h), h**p])
        coef, res, *_ = np.linalg.lstsq(a, f, rcond=None)
        r = np.sum((a @ coef - f) ** 2)
        if best is None or r < best[0]:
            best = (r, p, coef[0])
    return best[1], best[2]


@pytest.mark.parametrize("shape", ["box", "trapezoid"])
def test_block_modes_converge_at_second_order(shape):
    """Free-free block, elastic modes 7-10 on 4 meshes: observed order ~2.

    Exactly six rigid-body modes come first. Reference: the extrapolated f0 of
    the fit f = f0 + C h^p. The trapezoid (skewed lateral edges, as in the track
    layers) converges at the same order. (A block CLAMPED on one face converges
    at only ~1.3-1.4: the stress singularity where the clamped face meets a free
    face limits the rate; the same holds for the track's clamped ends.)
    """
    size = (0.5, 1.0, 0.5)
    hw_b = None if shape == "box" else 0.8
    results = []
    ns = (4, 6, 8, 10)
    for n in ns:
        p, t, _ = _block(n, 2 * n, n, size, hw_b)
        k, m = solid_matrices(p, t, BALLAST)
        f = _solve(k, m, np.arange(k.shape[0]), 10, sigma=-(2 * np.pi) ** 2)
        assert np.all(f[:6] < 1e-3 * f[6]), f[:7]
        results.append(f[6:])
    f = np.array(results)
    h = size[2] / np.array(ns)
    for mode in range(4):
        order, f0 = _fit_order(h, f[:, mode])
        order3, _ = _fit_order(h[1:], f[1:, mode])
        err = f[:, mode] / f0 - 1
        print(f"{shape} elastic mode {mode + 1}: f = {np.round(f[:, mode], 3)} Hz (h = {np.round(h, 4)} m), "
              f"fitted order {order:.2f} (3 finest: {order3:.2f}), f0 = {f0:.3f} Hz, rel. errors {np.round(err, 5)}")
        # pre-asymptotic: the fitted order rises towards 2 as the meshes are refined
        assert 1.75 < order < 2.2 and order <= order3 + 0.02, (order, order3)
        assert np.all(np.diff(f[:, mode]) < 0)          # monotone from above (consistent mass)
        assert 0 < err[-1] < 0.02
