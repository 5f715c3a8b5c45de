"""Checks of the Lamb's-problem reference (railvib.lamb) against answers it does not use:

1. Pekeris' step response (nu = 1/4): zero before the P arrival, Boussinesq's static
   value after the Rayleigh arrival, continuous at P and S, singular at the Rayleigh
   arrival whose time is the one of ``railvib.material.rayleigh_speed_ratio`` (a bisection
   of the Rayleigh equation); its closed-form time integral (used by the convolutions) against
   adaptive quadrature of the step response;
2. the wavenumber integral: the static limit (Boussinesq) for nu = 0.25 and 0.35, a
   brute-force real-axis quadrature of the same integral with damping, the Rayleigh
   pole at omega / V_R (nu = 0.25, 0.4);
3. the two methods against each other in the time domain (nu = 1/4): a 12 Hz Ricker
   force at 3, 6 and 9 m (velocity), and a smooth step (displacement), whose late
   value is Boussinesq's for nu = 0.25 and 0.35;
4. bad input: ValueError naming the argument and the value.

Measured figures are in the assert messages and the comments next to the tolerances.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.special import j0

from railvib import lamb
from railvib.material import Material, rayleigh_speed_ratio

E, NU, RHO = 150e6, 0.25, 2000.0
VS = Material(E, NU, RHO).shear_wave_speed_m_s  # 173.2 m/s
MU = RHO * VS * VS                              # 60 MPa
R = np.array([3.0, 6.0, 9.0])
P = 1000.0                                      # N


def _boussinesq(r, nu=NU, mu=MU, force=1.0):
    return force * (1.0 - nu) / (2.0 * np.pi * mu * np.asarray(r))


def _peak(t, v):
    """Time and value of the largest |v| sample, refined by a parabola through 3 samples."""
    i = int(np.argmax(np.abs(v)))
    y0, y1, y2 = v[i - 1], v[i], v[i + 1]
    d = 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2)
    return t[i] + d * (t[1] - t[0]), y1 - 0.25 * (y0 - y2) * d


def test_material_helpers():
    assert VS == pytest.approx(math.sqrt(E / (2 * (1 + NU) * RHO)), rel=1e-14)
    t_p, t_s, t_r = lamb.arrival_times(R, VS, NU)
    assert np.allclose(t_s / t_p, math.sqrt(3.0), rtol=1e-14)       # nu = 1/4: V_P = sqrt3 V_S
    assert np.allclose(t_r, R / (VS * rayleigh_speed_ratio(NU)), rtol=1e-14)


# ----------------------------------------------------------------------------------------
# 1. Pekeris
# ----------------------------------------------------------------------------------------

def test_pekeris_step_response_zero_before_p_and_boussinesq_after_rayleigh():
    t_p, t_s, t_r = lamb.arrival_times(R, VS, NU)
    # Pekeris' Rayleigh root gamma^2 = (3 + sqrt3)/4 and the bisection of railvib.material agree
    gamma = math.sqrt((3.0 + math.sqrt(3.0)) / 4.0)
    assert rayleigh_speed_ratio(NU) == pytest.approx(1.0 / gamma, rel=1e-12)
    t = np.linspace(0.0, 0.2, 20001)
    u = lamb.pekeris_step_displacement(R, t, VS, RHO, force_n=P)
    assert u.shape == (R.size, t.size)
    static = _boussinesq(R, force=P)
    for i in range(R.size):
        before = t < t_p[i]
        after = t >= t_r[i]
        assert before.sum() > 10 and after.sum() > 10
        assert np.all(u[i, before] == 0.0)
        err = np.abs(u[i, after] / static[i] - 1.0).max()
        assert err < 1e-10, err
        assert np.all(np.isfinite(u[i]))
    # continuous at the P and S arrivals, singular (towards -inf, against the load) at R
    tau = lambda x: np.array([x]) * R[0] / VS  # noqa: E731
    u_at = lambda x: lamb.pekeris_step_displacement(R[0], tau(x), VS, RHO)[0, 0] / _boussinesq(R[0])  # noqa: E731
    tp, tr = 1.0 / math.sqrt(3.0), gamma
    assert abs(u_at(tp * (1 + 1e-12))) < 1e-9
    assert abs(u_at(1.0 - 1e-13) - u_at(1.0 + 1e-13)) < 1e-9
    assert u_at(tr * (1 - 1e-8)) < -1000.0          # measured -3.5e3
    assert u_at(0.5 * (tp + 1.0)) < 0.0 and u_at(0.5 * (1.0 + tr)) < 0.0


def test_pekeris_ramp_response_against_quadrature_of_the_step_response():
    """The convolutions use the closed-form time integral of the step response; a force
    rising linearly from a sample on is exactly piecewise linear, so with
    ``oversample=1`` the displacement equals rate * int_0^t u_step, here by quad."""
    r, dt, rate = 6.0, 1e-3, 2e4                     # N/s
    t = np.arange(0.0, 0.08, dt)
    t_on = 5 * dt
    force = rate * np.maximum(t - t_on, 0.0)
    u = lamb.pekeris_surface_displacement(r, t, force, VS, RHO, oversample=1)[0]
    # the step response in tau = t V_S / r, the public function times pi mu r
    step = lambda x: lamb.pekeris_step_displacement(r, x * r / VS, VS, RHO)[0, 0] * np.pi * MU * r  # noqa: E731
    arrivals = (1.0 / math.sqrt(3.0), 1.0, math.sqrt((3.0 + math.sqrt(3.0)) / 4.0))
    tau = (t - t_on) * VS / r
    ref = np.zeros(t.size)
    for j, x in enumerate(tau):
        pieces = [p for p in arrivals if p < x] + [x]
        for lo, hi in zip(pieces[:-1], pieces[1:]):
            if lo == 1.0 and hi <= arrivals[2]:
                # S to Rayleigh: (gamma - tau)^-1/2; tau = gamma - s^2 makes it smooth
                g = arrivals[2]
                ref[j] += quad(lambda s: 2.0 * s * step(g - s * s), math.sqrt(g - hi), math.sqrt(g - lo),
                               epsabs=1e-14, epsrel=1e-11)[0]
            else:
                ref[j] += quad(step, lo, hi, limit=200, epsabs=1e-14, epsrel=1e-11)[0]
    ref *= rate * (r / VS) / (np.pi * MU * r)
    err = np.abs(u - ref).max() / np.abs(ref).max()
    print(f"ramp response against quad: {err:.1e}")
    assert err < 1e-9, err                           # measured 2e-13


# ----------------------------------------------------------------------------------------
# 2. the wavenumber integral
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("nu", [0.25, 0.35])
def test_green_static_limit_is_boussinesq(nu):
    r = np.array([2.0, 10.0])
    f_hz = 0.01                                       # k_s r <= 3.6e-3
    assert 2 * np.pi * f_hz * r.max() / VS < 4e-3
    g = lamb.surface_vertical_green(r, [0.0, 2 * np.pi * f_hz], VS, nu, RHO)
    static = _boussinesq(r, nu)
    assert np.allclose(g[:, 0], static, rtol=1e-13, atol=0.0)            # omega = 0: exact
    rel = np.abs(g[:, 1] / static - 1.0)
    assert np.all(rel < 0.01), rel                    # measured 9e-4 at 2 m, 4.5e-3 at 10 m
    # ... which is the radiation (imaginary) part, ~1.24 k_s r; the real part is
    # Boussinesq's to O((k_s r)^2)
    assert np.all(np.abs(g[:, 1].real / static - 1.0) < 1e-4)             # measured 4e-7, 1e-5
    # the imaginary part at low frequency is the same at every distance (radiation)
    assert g[0, 1].imag == pytest.approx(g[1, 1].imag, rel=1e-4)          # measured 3e-6


def _brute_green(r, omega, nu, zeta, n=600_001):
    """The same integral on the real k axis, trapezoidal rule, with hysteretic damping."""
    mu = MU * (1 + 2j * zeta)
    ks = omega / (VS * np.sqrt(1 + 2j * zeta))
    kp = ks * math.sqrt((1 - 2 * nu) / (2 * (1 - nu)))
    k = np.linspace(0.0, 40.0 * abs(ks) + 200.0 / r, n)
    na, nb = np.sqrt(k * k - kp * kp), np.sqrt(k * k - ks * ks)
    g = ks * ks * na * k / ((2 * k * k - ks * ks) ** 2 - 4 * k * k * na * nb) + (1 - nu)
    return -(np.trapezoid(g * j0(k * r), k) - (1 - nu) / r) / (2 * np.pi * mu)


@pytest.mark.parametrize("nu", [0.25, 0.4])
def test_green_against_real_axis_quadrature_with_damping(nu):
    """The contour integral against a brute-force real-axis one (2 % damping smooths the
    pole and the branch points), 5 and 40 Hz at 3 and 9 m."""
    omega = 2 * np.pi * np.array([5.0, 40.0])
    g = lamb.surface_vertical_green(R[[0, 2]], omega, VS, nu, RHO, damping_ratio=0.02)
    ref = np.array([[_brute_green(r, w, nu, 0.02) for w in omega] for r in R[[0, 2]]])
    err = np.abs(g - ref) / np.abs(ref)
    assert err.max() < 1e-4, err                     # measured 2e-7 to 4.5e-6 (the brute force's error)


@pytest.mark.parametrize("nu", [0.25, 0.4])
def test_rayleigh_pole_at_omega_over_vr(nu):
    omega = 2 * np.pi * 10.0
    ks = omega / VS
    vr = VS * rayleigh_speed_ratio(nu)
    F = lambda k: lamb.rayleigh_function(k, omega, VS, nu)  # noqa: E731
    lo, hi = ks * (1 + 1e-9), 2.0 * ks
    assert F(lo).real * F(hi).real < 0               # one real root between k_s and 2 k_s
    k_root = brentq(lambda k: F(k).real, lo, hi, xtol=1e-14 * ks, rtol=1e-15)
    assert k_root == pytest.approx(omega / vr, rel=1e-9)
    assert abs(F(omega / vr)) < 1e-9 * ks ** 4
    # the integrand's own denominator: real and without other zero on (k_s, 20 k_s)
    k = np.linspace(lo, 20 * ks, 20001)
    vals = F(k)
    assert np.all(vals.imag == 0.0)
    assert np.count_nonzero(np.diff(np.sign(vals.real))) == 1
    # the cancellation-free form used for |k| > 2 k_s equals the textbook one
    k3 = 3.0 * ks
    kp = ks * math.sqrt((1 - 2 * nu) / (2 * (1 - nu)))
    direct = (2 * k3 ** 2 - ks ** 2) ** 2 - 4 * k3 ** 2 * math.sqrt(k3 ** 2 - kp ** 2) * math.sqrt(k3 ** 2 - ks ** 2)
    assert F(k3).real == pytest.approx(direct, rel=1e-10)
    # damping moves the pole below the real axis (e^{i omega t}): F has a zero near
    # omega / V_R* with Im < 0; Newton's method from the undamped root
    zeta = 0.01
    k = complex(k_root)
    for _ in range(30):
        d = 1e-7 * abs(k)
        fd = lamb.rayleigh_function([k, k + d], omega, VS, nu, damping_ratio=zeta)
        k -= fd[0] / ((fd[1] - fd[0]) / d)
    assert k == pytest.approx(omega / (vr * np.sqrt(1 + 2j * zeta)), rel=1e-8)
    assert k.imag < 0


def test_green_converged_in_its_contour(monkeypatch):
    """Lengthening the contour (kappa_max 6 -> 18 |k_s r| + 30) and refining it (8 -> 16
    nodes per panel) changes nothing: the subtracted large-wavenumber terms (to
    kappa^-4) leave a remainder that is negligible beyond kappa_max."""
    omega = 2 * np.pi * np.array([1.0, 20.0, 60.0, 150.0]) - 3j          # |k_s r| to 49
    g = lamb.surface_vertical_green(R, omega, VS, 0.3, RHO)
    monkeypatch.setattr(lamb, "_KAPPA_FACTOR", 18.0)
    monkeypatch.setattr(lamb, "_PATH_GL", 16)
    ref = lamb.surface_vertical_green(R, omega, VS, 0.3, RHO)
    err = (np.abs(g - ref) / np.abs(ref)).max(axis=0)
    # measured 3e-13, 1.3e-11, 3.9e-9, 5.6e-7 at k_s r = 0.36, 6.5, 20, 49 (9 m); with c_2
    # 3 % off, 6e-8 and 4e-7 at 6.5 and 20
    assert np.all(err < [1e-10, 1e-9, 2e-8, 2e-6]), err


def test_green_cost():
    t0 = time.perf_counter()
    w = 2 * np.pi * np.linspace(0.0, 60.0, 1000) - 5j
    g = lamb.surface_vertical_green(R, w, VS, NU, RHO)
    seconds = time.perf_counter() - t0
    assert g.shape == (3, 1000) and np.all(np.isfinite(g))
    assert seconds < 30.0, seconds                   # measured 1.2-3 s on a busy 2-core machine


# ----------------------------------------------------------------------------------------
# 3. the two methods in the time domain
# ----------------------------------------------------------------------------------------

FC = 12.0
DT = 2e-4
T_END = 0.4
T0 = 2.0 / FC              # the wavelet is 5e-16 of its peak at t = 0


@pytest.fixture(scope="module")
def ricker_responses():
    t = np.arange(0.0, T_END, DT)
    force = lamb.ricker(t, FC, T0, amplitude_n=P)
    c0 = time.perf_counter()
    v_int = lamb.surface_vertical_velocity(R, t, force, VS, NU, RHO)
    c1 = time.perf_counter()
    v_pek = lamb.pekeris_surface_velocity(R, t, force, VS, RHO)
    c2 = time.perf_counter()
    v_pek1 = lamb.pekeris_surface_velocity(R, t, force, VS, RHO, oversample=1)
    return dict(t=t, force=force, v_int=v_int, v_pek=v_pek, v_pek1=v_pek1,
                seconds_int=c1 - c0, seconds_pek=c2 - c1)


def test_ricker_velocity_pekeris_against_wavenumber_integral(ricker_responses):
    a = ricker_responses
    t, vi, vp = a["t"], a["v_int"], a["v_pek"]
    assert vi.shape == vp.shape == (R.size, t.size)
    lines = []
    for i, r in enumerate(R):
        ti, ai = _peak(t, vi[i])
        tp, ap = _peak(t, vp[i])
        wave = np.abs(vi[i] - vp[i]).max() / abs(ap)
        wave1 = np.abs(vi[i] - a["v_pek1"][i]).max() / abs(ap)
        lines.append(f"r = {r:g} m: peak {ai:.6e} / {ap:.6e} m/s ({ai / ap - 1:+.2e}), at "
                     f"{1e3 * ti:.4f} / {1e3 * tp:.4f} ms ({ti - tp:+.2e} s, "
                     f"{(ti - tp) / (tp - T0):+.2e} of the travel time); max |difference| "
                     f"{wave:.1e} of the peak ({wave1:.1e} with oversample=1)")
        assert np.sign(ai) == np.sign(ap)
        assert abs(ai / ap - 1) < 0.02, lines[-1]
        assert abs(ti - tp) < 0.01 * tp, lines[-1]
        assert abs(ti - tp) < 0.01 * (tp - T0), lines[-1]
        assert wave < 1e-4, lines[-1]
    msg = "; ".join(lines) + (f" (integral {a['seconds_int']:.2f} s, Pekeris {a['seconds_pek']:.3f} s)")
    print(msg)
    # measured: peaks within 1.3e-5, times within 4e-8 s, waveforms within 1.3e-5 of the
    # peak (1.8e-5 to 4.3e-4 with oversample=1)


def test_ricker_velocity_is_quiet_before_the_p_wave(ricker_responses):
    a = ricker_responses
    t, vi = a["t"], a["v_int"]
    t_p, _, _ = lamb.arrival_times(R, VS, NU)
    for i in range(R.size):
        quiet = t < t_p[i] + T0 - 1.8 / FC          # the force is < 1e-13 of its peak there
        assert np.abs(vi[i, quiet]).max() < 1e-6 * np.abs(vi[i]).max()      # measured 3e-8


@pytest.mark.parametrize("nu", [0.25, 0.35])
def test_smooth_step_displacement_tends_to_boussinesq(nu):
    t = np.arange(0.0, 0.3, DT)
    force = P * 0.5 * (1.0 + np.tanh((t - 0.05) / 0.005))
    u = lamb.surface_vertical_displacement(R, t, force, VS, nu, RHO)
    static = _boussinesq(R, nu, force=P)
    late = np.abs(u[:, -1] / static - 1.0)
    assert np.all(late < 1e-4), late                 # measured 3e-6 to 7e-6
    # causal: nothing before the P wave of the (10^-9 of the step at t = 0) force
    t_p, _, _ = lamb.arrival_times(R, VS, nu)
    early = t < 0.01
    assert np.abs(u[:, early]).max() < 1e-4 * static.min()      # measured 5e-6
    if nu == 0.25:
        up = lamb.pekeris_surface_displacement(R, t, force, VS, RHO)
        err = np.abs(u - up).max(axis=1) / static
        assert np.all(err < 1e-4), err               # measured 2e-5 to 2.8e-5 (4e-4 to 6e-4 with oversample=1)


# ----------------------------------------------------------------------------------------
# 4. bad input
# ----------------------------------------------------------------------------------------

def test_bad_input_names_the_argument_and_the_value():
    t = np.arange(0.0, 0.1, 1e-3)
    f = lamb.ricker(t, 20.0, 0.05)
    with pytest.raises(ValueError, match=r"r_m .*-1\.5"):
        lamb.surface_vertical_velocity([3.0, -1.5], t, f, VS, NU, RHO)
    with pytest.raises(ValueError, match=r"nu .*0\.5"):
        lamb.surface_vertical_velocity(3.0, t, f, VS, 0.5, RHO)
    with pytest.raises(ValueError, match=r"shear_wave_speed_m_s .*-200"):
        lamb.pekeris_surface_velocity(3.0, t, f, -200.0, RHO)
    with pytest.raises(ValueError, match=r"density_kg_m3 .*'heavy'"):
        lamb.surface_vertical_green(3.0, 1.0, VS, NU, "heavy")
    with pytest.raises(ValueError, match=r"omega_rad_s .*\(1\+2j\)"):
        lamb.surface_vertical_green(3.0, [1.0, 1 + 2j], VS, NU, RHO)
    with pytest.raises(ValueError, match=r"damping_ratio .*-0\.1"):
        lamb.surface_vertical_green(3.0, 1.0, VS, NU, RHO, damping_ratio=-0.1)
    with pytest.raises(ValueError, match=r"f_max_hz .*Nyquist.*2000"):
        lamb.surface_vertical_velocity(3.0, t, f, VS, NU, RHO, f_max_hz=2000.0)
    with pytest.raises(ValueError, match=r"t_s must be uniform"):
        lamb.surface_vertical_velocity(3.0, t ** 1.5, f, VS, NU, RHO)
    with pytest.raises(ValueError, match=r"force_n .*\(100,\).*\(99,\)"):
        lamb.pekeris_surface_displacement(3.0, t, f[:-1], VS, RHO)
    with pytest.raises(ValueError, match=r"oversample .*0"):
        lamb.pekeris_surface_velocity(3.0, t, f, VS, RHO, oversample=0)
    with pytest.raises(ValueError, match=r"f_c_hz .*-12"):
        lamb.ricker(t, -12.0, 0.05)
    with pytest.raises(ValueError, match=r"youngs_modulus_pa .*0"):
        Material(0.0, NU, RHO)
