"""Tests of railvib.contact (thesis Sec. 5.2, the reading of Eq. 218 in docs/train_and_rail.md, z down)."""

import numpy as np
import pytest

from railvib import contact as C
from railvib import vehicle as V

W = V.train("thalys").wheel_loads_n[0]  # half-model static wheel load, N
K_H = C.hertz_constant()


def test_hertz_constant_range_and_limits():
    assert 0.9e11 <= K_H <= 1.2e11  # R_wheel = 0.46 m
    e_star = 2.1e11 / (2 * (1 - 0.25**2))
    # circular case (equal crossed radii = sphere on a plane): (4/3) E* sqrt(R)
    assert C.hertz_constant(0.46, 0.46) == pytest.approx(4 / 3 * e_star * np.sqrt(0.46), rel=1e-12)
    # continuous through the circular case and symmetric in the two radii
    assert C.hertz_constant(0.46, 0.46 * (1 + 1e-6)) == pytest.approx(
        C.hertz_constant(0.46, 0.46), rel=1e-5)
    assert C.hertz_constant(0.3, 0.46) == pytest.approx(C.hertz_constant(0.46, 0.3), rel=1e-12)
    # mild ellipticity: close to the equivalent sphere sqrt(R_w R_r) (Johnson 1985, Sec. 4.2)
    assert K_H == pytest.approx(4 / 3 * e_star * (0.46 * 0.3) ** 0.25, rel=0.01)
    # stiffer for the larger modulus, scales with E* exactly
    assert C.hertz_constant(E=4.2e11) == pytest.approx(2 * K_H, rel=1e-12)


def test_static_equilibrium_gives_weight():
    assert C.contact_force(0.0, 0.0, 0.0, W, K_H) == pytest.approx(W, rel=1e-12)
    d = C.static_deflection(W, K_H)
    assert K_H * d**1.5 == pytest.approx(W, rel=1e-12)
    # a rail and wheel moving together (any common z) keep F = W
    u = np.linspace(-1e-3, 1e-3, 7)
    np.testing.assert_allclose(C.contact_force(u, u, 0.0, W, K_H), W, rtol=1e-12)


def test_sign_convention_z_down():
    d = C.static_deflection(W, K_H)
    # wheel pushed down (+z) into the rail: more compression
    assert C.contact_force(0.0, 0.1 * d, 0.0, W, K_H) > W
    # rail moving down away from the wheel: less compression
    assert C.contact_force(0.1 * d, 0.0, 0.0, W, K_H) < W
    # a dip in the running surface (r > 0, downwards) unloads the wheel; a bump loads it
    assert C.contact_force(0.0, 0.0, 0.1 * d, W, K_H) < W
    assert C.contact_force(0.0, 0.0, -0.1 * d, W, K_H) > W


def test_loss_of_contact():
    d = C.static_deflection(W, K_H)
    u_w = np.array([-2 * d, -d, -0.999 * d, 0.0])
    f = C.contact_force(0.0, u_w, 0.0, W, K_H)
    assert f[0] == 0.0 and f[1] == 0.0
    assert 0.0 < f[2] < 1e-3 * W
    assert np.all(f >= 0.0)
    # deep dip: wheel in the air
    assert C.contact_force(0.0, 0.0, 5 * d, W, K_H) == 0.0


def test_linearised_stiffness_vs_finite_difference():
    d = C.static_deflection(W, K_H)
    k_lin = C.linearised_stiffness(W, K_H)
    assert k_lin == pytest.approx(1.5 * K_H * d**0.5, rel=1e-12)
    assert k_lin == pytest.approx(1.5 * K_H ** (2 / 3) * W ** (1 / 3), rel=1e-12)
    h = 1e-4 * d
    fd_wheel = (C.contact_force(0, h, 0, W, K_H) - C.contact_force(0, -h, 0, W, K_H)) / (2 * h)
    fd_rail = (C.contact_force(h, 0, 0, W, K_H) - C.contact_force(-h, 0, 0, W, K_H)) / (2 * h)
    assert fd_wheel == pytest.approx(k_lin, rel=1e-7)
    assert fd_rail == pytest.approx(-k_lin, rel=1e-7)


def test_vectorised_broadcast():
    u_r = np.zeros((3, 1))
    u_w = np.linspace(0, 1e-5, 4)[None, :]
    f = C.contact_force(u_r, u_w, np.zeros(4), np.array([W]), K_H)
    assert f.shape == (3, 4)
    assert np.all(np.diff(f, axis=1) > 0)


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match=r"k_h must be a positive finite number; got 0"):
        C.contact_force(0, 0, 0, W, 0)
    with pytest.raises(ValueError, match=r"W must be finite and >= 0; got -1"):
        C.static_deflection(-1.0, K_H)
    with pytest.raises(ValueError, match=r"wheel_radius_m must be a positive finite number; got -0.46"):
        C.hertz_constant(-0.46)
    with pytest.raises(ValueError, match=r"nu must satisfy 0 <= nu < 0.5; got 0.5"):
        C.hertz_constant(nu=0.5)
