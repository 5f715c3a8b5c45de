"""railvib.material.Material: the derived constants and wave speeds against closed forms
written out here, and its checks (ValueError naming the field, the value and the range).

Closed forms: mu = E / (2 (1 + nu)), lambda = E nu / ((1 + nu)(1 - 2 nu)),
V_S = sqrt(mu / rho), V_P = sqrt((lambda + 2 mu) / rho) (thesis Eqs. 3-5); the Rayleigh
speed (Eq. 6) from the Rayleigh cubic in xi = (V_R / V_S)^2,
xi^3 - 8 xi^2 + (24 - 16 / a2) xi - 16 (1 - 1 / a2) = 0, a2 = (V_P / V_S)^2, and for
nu = 1/4 Pekeris' xi = 2 - 2 / sqrt(3) (V_R = 0.9194 V_S).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from railvib.material import Material, rayleigh_speed_ratio


def test_lame_constants_and_wave_speeds_against_closed_forms():
    e, nu, rho = 150e6, 0.3, 1900.0
    mat = Material(e, nu, rho)
    mu = e / (2 * (1 + nu))
    lam = e * nu / ((1 + nu) * (1 - 2 * nu))
    assert mat.lame == pytest.approx((lam, mu), rel=1e-15)
    assert mat.shear_modulus_pa == pytest.approx(57.692e6, rel=1e-4)
    assert mat.shear_wave_speed_m_s == pytest.approx(math.sqrt(mu / rho), rel=1e-14)
    assert mat.shear_wave_speed_m_s == pytest.approx(174.25, rel=1e-4)
    assert mat.p_wave_speed_m_s == pytest.approx(math.sqrt((lam + 2 * mu) / rho), rel=1e-14)
    # nu = 0.3: V_P / V_S = sqrt(2 (1 - nu) / (1 - 2 nu)) = sqrt(3.5)
    assert mat.p_wave_speed_m_s / mat.shear_wave_speed_m_s == pytest.approx(math.sqrt(3.5), rel=1e-14)
    # Sec. 4.6 block: E = 200 MPa, nu = 0.3, rho = 2000 -> 196.1 m/s
    assert Material(2.0e8, 0.3, 2000.0).shear_wave_speed_m_s == pytest.approx(196.116, rel=1e-5)
    assert Material(1.0, 0.0, 0.5).shear_wave_speed_m_s == pytest.approx(1.0, rel=1e-15)


def test_rayleigh_speed_is_pekeris_for_a_quarter():
    mat = Material(150e6, 0.25, 2000.0)
    assert rayleigh_speed_ratio(0.25) == pytest.approx(math.sqrt(2 - 2 / math.sqrt(3)), rel=1e-12)
    assert rayleigh_speed_ratio(0.25) == pytest.approx(0.9194, abs=5e-5)
    assert mat.rayleigh_wave_speed_m_s == pytest.approx(0.919402 * mat.shear_wave_speed_m_s, rel=1e-6)
    assert mat.p_wave_speed_m_s == pytest.approx(math.sqrt(3) * mat.shear_wave_speed_m_s, rel=1e-14)


@pytest.mark.parametrize("nu", [-0.5, 0.0, 0.2, 0.3, 0.35, 0.45, 0.49])
def test_rayleigh_speed_solves_the_rayleigh_cubic(nu):
    a2 = 2 * (1 - nu) / (1 - 2 * nu)
    roots = np.roots([1.0, -8.0, 24.0 - 16.0 / a2, -16.0 * (1.0 - 1.0 / a2)])
    xi = [r.real for r in roots if abs(r.imag) < 1e-12 and 0 < r.real < 1]
    assert len(xi) == 1
    mat = Material(100e6, nu, 1800.0)
    assert mat.rayleigh_wave_speed_m_s == pytest.approx(mat.shear_wave_speed_m_s * math.sqrt(xi[0]), rel=1e-9)
    # slower than S, and within 1.4 % of Viktorov's approximation (0.862 + 1.14 nu) / (1 + nu)
    # for nu >= 0 (measured: 1.40 % at nu = 0, 0.07 % at 0.49)
    assert rayleigh_speed_ratio(nu) < 1
    if nu >= 0:
        assert rayleigh_speed_ratio(nu) == pytest.approx((0.862 + 1.14 * nu) / (1 + nu), rel=1.5e-2)


def test_rayleigh_damping_ratio():
    mat = Material(100e6, 0.3, 2000.0, alpha_1_s=0.5, beta_s=4e-4)
    f = 10.0
    w = 2 * math.pi * f
    assert mat.damping_ratio(f) == pytest.approx(0.5 / (2 * w) + 4e-4 * w / 2, rel=1e-15)
    # the minimum sqrt(alpha beta) is at omega = sqrt(alpha / beta)
    f_min = math.sqrt(0.5 / 4e-4) / (2 * math.pi)
    assert mat.damping_ratio(f_min) == pytest.approx(math.sqrt(0.5 * 4e-4), rel=1e-12)
    assert Material(100e6, 0.3, 2000.0).damping_ratio(f) == 0.0
    with pytest.raises(ValueError, match=r"freq_hz must be positive and finite; got 0"):
        mat.damping_ratio(0)


def test_values_become_floats_and_scaling_keeps_nu_and_damping():
    mat = Material(150000000, 0.3, 2000, beta_s=1e-3)
    assert all(type(v) is float for v in mat.as_dict().values())
    assert mat == Material(1.5e8, 0.3, 2000.0, 0.0, 1e-3)
    soft = mat.scaled(youngs_modulus_ratio=0.5, density_ratio=2.0)
    assert soft == Material(0.75e8, 0.3, 4000.0, 0.0, 1e-3)
    assert soft.shear_wave_speed_m_s == pytest.approx(0.5 * mat.shear_wave_speed_m_s, rel=1e-14)
    assert Material.from_mapping(dict(youngs_modulus_pa=1e8, poisson_ratio=0.25, density_kg_m3=1800.0,
                                      thickness_m=3.0)) == Material(1e8, 0.25, 1800.0)


@pytest.mark.parametrize("args, match", [
    ((0.0, 0.3, 2000.0), r"youngs_modulus_pa = 0\.0 is outside the allowed range \(0, inf\) \(Pa\)"),
    ((-1e8, 0.3, 2000.0), r"youngs_modulus_pa = -100000000\.0 is outside"),
    ((float("inf"), 0.3, 2000.0), r"youngs_modulus_pa = inf is outside"),
    (("1.0e9", 0.3, 2000.0), r"youngs_modulus_pa = '1\.0e9' is not a number; allowed: a number in \(0, inf\)"),
    ((np.float64(-2.0), 0.3, 2000.0), r"youngs_modulus_pa = .*-2\.0.* is outside"),
    ((1e8, 0.5, 2000.0), r"poisson_ratio = 0\.5 is outside the allowed range \(-1, 0\.5\) \(-\)"),
    ((1e8, -1.0, 2000.0), r"poisson_ratio = -1\.0 is outside the allowed range \(-1, 0\.5\)"),
    ((1e8, True, 2000.0), r"poisson_ratio = True is not a number"),
    ((1e8, 0.3, 0.0), r"density_kg_m3 = 0\.0 is outside the allowed range \(0, inf\) \(kg/m\^3\)"),
    ((1e8, 0.3, float("nan")), r"density_kg_m3 = nan is outside"),
    ((1e8, 0.3, 2000.0, -0.1), r"alpha_1_s = -0\.1 is outside the allowed range \[0, inf\) \(1/s\)"),
    ((1e8, 0.3, 2000.0, 0.0, -1e-4), r"beta_s = -0\.0001 is outside the allowed range \[0, inf\) \(s\)"),
])
def test_bad_values_are_refused_naming_field_value_and_range(args, match):
    with pytest.raises(ValueError, match=r"^Material " + match):
        Material(*args)


def test_rayleigh_speed_ratio_refuses_nu_out_of_range():
    with pytest.raises(ValueError, match=r"poisson_ratio = 0\.5 is outside the allowed range \(-1, 0\.5\)"):
        rayleigh_speed_ratio(0.5)
