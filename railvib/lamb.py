"""Lamb's problem: the vertical surface response of a homogeneous elastic half space to a
vertical point force on its surface; an independent reference for the ground models.

Two solutions that share no numerical code (only argument checks and the material):

1. **Pekeris' closed form** (Pekeris 1955) for Poisson's ratio 1/4 (lambda = mu,
   V_P = sqrt(3) V_S): the step response :func:`pekeris_step_displacement`, and the
   responses to a sampled force history (:func:`pekeris_surface_displacement`,
   :func:`pekeris_surface_velocity`) by convolution with the step response integrated
   analytically over each sample interval.
2. **The wavenumber integral** (Lamb 1904; Kausel 2006) for any Poisson's ratio:
   the frequency-domain Green's function :func:`surface_vertical_green`, evaluated on a
   contour in the first quadrant of the complex wavenumber plane, and the time-domain
   responses to a sampled force history (:func:`surface_vertical_velocity`,
   :func:`surface_vertical_displacement`) by FFT with a complex frequency (the
   exponential window method), which keeps them causal and undamped.

Conventions (the whole module)
------------------------------
* SI units: N, m, s, Pa, kg/m^3, rad/s.
* z points down into the half space; the force acts at the origin of the surface
  z = 0 in +z (downwards, into the solid), and u_z, v_z are **positive downwards, in the
  direction of the load**. The static (Boussinesq) displacement is then positive:
  ``u_z = P (1 - nu) / (2 pi mu r)`` (Boussinesq 1885; Johnson 1985, Sec. 3.2).
* Frequency domain: time factor ``e^{+i omega t}`` (numpy's FFT sign), so that a causal
  signal has a transform analytic for ``Im(omega) < 0``; outgoing waves are
  ``H0^(2)(k r) e^{i omega t}``, and material damping makes the moduli
  ``mu (1 + 2 i zeta)``.
* A force history is given on a uniform time grid ``t``; it is zero before ``t[0]``
  and the responses are given at the same instants (only ``t - t[0]`` matters).

References
----------
Boussinesq, J. (1885) *Application des potentiels a l'etude de l'equilibre et du
mouvement des solides elastiques*. Gauthier-Villars, Paris.
Rayleigh, Lord (1885) On waves propagated along the plane surface of an elastic solid.
*Proc. London Math. Soc.* s1-17, 4-11.
Lamb, H. (1904) On the propagation of tremors over the surface of an elastic solid.
*Phil. Trans. R. Soc. A* 203, 1-42.
Pekeris, C. L. (1955) The seismic surface pulse. *Proc. Natl. Acad. Sci. USA* 41(7),
469-480.
Johnson, K. L. (1985) *Contact Mechanics*. Cambridge University Press, Sec. 3.2.
Kausel, E. (2006) *Fundamental Solutions in Elastodynamics: a Compendium*. Cambridge
University Press (Lamb's problem, wavenumber integrals of the half space).
Kausel, E. (2012) Lamb's problem at its simplest. *Proc. R. Soc. A* 469, 20120462.
Kausel, E., Roesset, J. M. (1992) Frequency domain analysis of undamped systems.
*J. Eng. Mech.* 118(4), 721-734 (the complex-frequency / exponential window method).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.fft
import scipy.interpolate
import scipy.signal
import scipy.special

from railvib._checks import nonnegative, positive
from railvib.material import rayleigh_speed_ratio

__all__ = [
    "arrival_times",
    "ricker",
    "rayleigh_function",
    "surface_vertical_green",
    "surface_vertical_velocity",
    "surface_vertical_displacement",
    "pekeris_step_displacement",
    "pekeris_surface_velocity",
    "pekeris_surface_displacement",
    "PEKERIS_NU",
]

#: Poisson's ratio of Pekeris' closed form (lambda = mu).
PEKERIS_NU = 0.25

# --- Pekeris' constants (nu = 1/4), in tau = t V_S / r ---------------------------------
# The rationalised Rayleigh equation for nu = 1/4 has the roots 1/4, (3 - sqrt3)/4 and
# (3 + sqrt3)/4 in (V_S / c)^2; the last is the Rayleigh wave: tau_R^2 = (3 + sqrt3)/4.
_SQ3 = math.sqrt(3.0)
_TAU_P = 1.0 / _SQ3                       # P arrival (V_P = sqrt(3) V_S)
_TAU_R2 = (3.0 + _SQ3) / 4.0
_TAU_R = math.sqrt(_TAU_R2)               # Rayleigh arrival, V_R / V_S = 0.91940
_B2 = (3.0 - _SQ3) / 4.0
_B = math.sqrt(_B2)
_C1 = math.sqrt(3.0 * _SQ3 + 5.0)
_C2 = math.sqrt(3.0 * _SQ3 - 5.0)

# --- the contour of the wavenumber integral (dimensionless kappa = k r) --------------
_PATH_HEIGHT = 1.0          # height of the contour above the real kappa axis
_PATH_GL = 8                # Gauss-Legendre nodes per panel of length h
_PATH_GL_ORIGIN = 12        # ... per panel of the first leg, graded geometrically to 0
_PATH_GRADING = 24          # (panels [2^-j-1, 2^-j] (1 + i) h, j < 24)
_KAPPA_FACTOR = 6.0         # the contour ends at kappa_max = 6 max|k_s r| + 30
_KAPPA_MIN = 30.0
_CHUNK = 1 << 20            # complex kernel values evaluated at once

# --- the FFT synthesis ----------------------------------------------------------------
_PAD = 4                    # FFT length >= 4 n_t
_ALIAS = 1e-6               # exp(-eps T_fft): weight of the wrapped-around response
_SPECTRUM_TOL = 1e-6        # frequencies where |s F| < tol max|s F| are left out


# ======================================================================================
# arrivals, the Ricker wavelet
# ======================================================================================

def arrival_times(r_m, shear_wave_speed_m_s: float, nu: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arrival times in s of the P, S and Rayleigh waves along the surface.

    Parameters
    ----------
    r_m : float or array, shape (n_r,), m
        Distances from the load.
    shear_wave_speed_m_s : m/s
    nu : Poisson's ratio

    Returns
    -------
    t_p, t_s, t_r : arrays, shape (n_r,), s
        ``r / V_P``, ``r / V_S``, ``r / V_R`` (``V_R / V_S`` from
        :func:`railvib.material.rayleigh_speed_ratio`).
    """
    r = _distances(r_m)
    vs = positive(shear_wave_speed_m_s, "shear_wave_speed_m_s", "m/s")
    nu = _poisson(nu)
    vp = vs * _vp_over_vs(nu)
    return r / vp, r / vs, r / (vs * rayleigh_speed_ratio(nu))


def ricker(t_s, f_c_hz: float, t0_s: float, amplitude_n: float = 1.0) -> np.ndarray:
    """Ricker wavelet ``A (1 - 2 a) exp(-a)``, ``a = (pi f_c (t - t0))^2``.

    Parameters
    ----------
    t_s : array, shape (n_t,), s
    f_c_hz : Hz
        Central (peak-spectrum) frequency; the amplitude spectrum is
        ``~ f^2 exp(-f^2 / f_c^2)``, below 1e-8 of its peak above 5 f_c.
    t0_s : s
        Time of the central peak. A wavelet cut at the start of a record jumps there by
        ``(1 - 2 a) exp(-a)``: 1e-3 of its peak for ``t0 = t[0] + 1 / f_c``, 1e-8 for
        ``1.5 / f_c``, 5e-16 for ``2 / f_c``; the jump is broadband, and the Rayleigh
        arrival of its response is singular (see :func:`surface_vertical_velocity`).
    amplitude_n : N
        Peak value (at ``t0``).

    Returns
    -------
    array, shape (n_t,), N
    """
    t = np.asarray(t_s, dtype=float)
    fc = positive(f_c_hz, "f_c_hz", "Hz")
    try:
        t0 = float(t0_s)
    except (TypeError, ValueError):
        t0 = float("nan")
    if not np.isfinite(t0):
        raise ValueError(f"t0_s must be a finite number in s; got {t0_s!r}")
    a = (np.pi * fc * (t - t0)) ** 2
    return float(amplitude_n) * (1.0 - 2.0 * a) * np.exp(-a)


# ======================================================================================
# the wavenumber integral
# ======================================================================================

def rayleigh_function(k_rad_m, omega_rad_s, shear_wave_speed_m_s: float, nu: float, *,
                      damping_ratio: float = 0.0) -> np.ndarray:
    """Rayleigh's denominator ``F(k) = (2 k^2 - k_s^2)^2 - 4 k^2 nu_a nu_b`` in 1/m^4.

    ``nu_a = sqrt(k^2 - k_p^2)``, ``nu_b = sqrt(k^2 - k_s^2)`` on the principal branch
    (Re >= 0: waves decaying or radiating into z > 0 for ``e^{i omega t}``),
    ``k_s = omega / V_S*``, ``k_p = omega / V_P*``, ``V* = V sqrt(1 + 2 i zeta)``.
    Undamped and for real ``omega``, its only real zeros are ``k = +-omega / V_R``
    (Rayleigh 1885).

    Parameters
    ----------
    k_rad_m : array, rad/m
        Horizontal wavenumbers (broadcast against ``omega_rad_s``).
    omega_rad_s : array, rad/s
    shear_wave_speed_m_s : m/s
    nu : Poisson's ratio
    damping_ratio : -
        Hysteretic damping ratio zeta of both wave types.

    Returns
    -------
    complex array, broadcast shape of ``k_rad_m`` and ``omega_rad_s``, 1/m^4
    """
    vs = positive(shear_wave_speed_m_s, "shear_wave_speed_m_s", "m/s")
    nu = _poisson(nu)
    zeta = _damping(damping_ratio)
    k = np.asarray(k_rad_m, dtype=complex)
    w = np.asarray(omega_rad_s, dtype=complex)
    vs_c = vs * np.sqrt(1.0 + 2.0j * zeta)
    ks2 = (w / vs_c) ** 2
    kp2 = ks2 / _vp_over_vs(nu) ** 2
    k2 = k * k
    return _rayleigh(k2, ks2, kp2, np.sqrt(k2 - kp2), np.sqrt(k2 - ks2))


def surface_vertical_green(r_m, omega_rad_s, shear_wave_speed_m_s: float, nu: float, density_kg_m3: float, *,
                           damping_ratio: float = 0.0) -> np.ndarray:
    """Vertical surface displacement per unit vertical point force, frequency domain.

    The wavenumber integral of Lamb (1904), in the form of Kausel (2006)::

        u_z(r, omega) = -1 / (2 pi mu) int_0^inf k_s^2 nu_a k J0(k r) / F(k) dk

    (m/N, ``e^{i omega t}``, positive downwards = in the direction of the load; ``F`` is
    :func:`rayleigh_function`). In ``kappa = k r`` the integrand is ``g(kappa) J0(kappa)``
    with ``g = -(1 - nu) + c_2 / kappa^2 + c_4 / kappa^4 + O(kappa^-6)``; these terms are
    subtracted (the last two as ``kappa (kappa^2 + c^2)^{-3/2}`` and
    ``kappa (kappa^2 + c^2)^{-5/2}``, c = max(|k_s r|, 1)) and added back in closed form
    (``int J0 = 1``, ``int kappa J0 (kappa^2 + c^2)^{-3/2} = e^{-c} / c``,
    ``int kappa J0 (kappa^2 + c^2)^{-5/2} = (1 + c) e^{-c} / (3 c^3)``), so that the
    remainder decays as ``kappa^-6``, and the static limit is Boussinesq's
    ``(1 - nu) / (2 pi mu r)`` exactly. The remainder is integrated along a contour in
    the first quadrant of the complex kappa plane (0 -> (1 + i) h -> kappa_max + i h ->
    kappa_max, h = 1, kappa_max = 6 max|k_s r| + 30; composite Gauss-Legendre, graded
    towards 0): there the principal branches are analytic and F has no zero, and the
    branch points and the Rayleigh pole (on or below the real axis) are at least h from
    the path. So real frequencies without damping are handled too (the outgoing,
    limiting-absorption solution), as are complex frequencies ``Im(omega) <= 0``.

    Parameters
    ----------
    r_m : float or array, shape (n_r,), m
        Distances from the load, > 0.
    omega_rad_s : float or array, shape (n_w,), rad/s
        Circular frequencies, ``Re >= 0`` and ``Im <= 0`` (complex frequencies of the
        exponential window method).
    shear_wave_speed_m_s : m/s
    nu : Poisson's ratio, -1 < nu < 0.5
    density_kg_m3 : kg/m^3
    damping_ratio : -
        Hysteretic damping ratio zeta (moduli times ``1 + 2 i zeta``, for ``Re omega >= 0``).

    Returns
    -------
    complex array, shape (n_r, n_w), m/N

    Notes
    -----
    Accuracy, measured (tests/test_lamb.py): against the same integral on a 3 times
    longer contour with 16 instead of 8 nodes per panel, 3e-13, 1e-11, 4e-9 and 6e-7 at
    ``|k_s r|`` = 0.4, 6.5, 20 and 49; against a brute-force real-axis quadrature with 2 %
    damping, 2e-7 to 5e-6 (the brute force's own error). ``omega = 0`` without damping
    gives Boussinesq's value exactly; at low frequency ``Re(u) - u_static`` is
    ``O((k_s r)^2)`` and ``Im(u)`` is proportional to omega and independent of r.
    Cost: ~8 kappa_max + 300 complex kernel values per distance and frequency
    (~0.4 us each): 1-2 s for 3 distances and 1000 frequencies up to ``|k_s r|`` = 20.
    """
    r = _distances(r_m)
    w = np.atleast_1d(np.asarray(omega_rad_s, dtype=complex))
    if w.ndim != 1:
        raise ValueError(f"omega_rad_s must be a scalar or 1-D array; got shape {w.shape}")
    bad = ~np.isfinite(w) | (w.real < 0) | (w.imag > 0)
    if bad.any():
        raise ValueError(f"omega_rad_s must be finite with Re >= 0 and Im <= 0 rad/s; got "
                         f"{w[bad][0]!r}")
    vs = positive(shear_wave_speed_m_s, "shear_wave_speed_m_s", "m/s")
    nu = _poisson(nu)
    rho = positive(density_kg_m3, "density_kg_m3", "kg/m^3")
    zeta = _damping(damping_ratio)
    mu_c = rho * vs * vs * (1.0 + 2.0j * zeta)
    vs_c = vs * np.sqrt(1.0 + 2.0j * zeta)
    q = 1.0 / _vp_over_vs(nu) ** 2                    # (k_p / k_s)^2, real
    # s kappa nu_a / F = -(1 - nu) + c2_hat s / kappa^2 + c4_hat s^2 / kappa^4 + O(kappa^-6)
    # (series in 1 / kappa, s = (k_s r)^2, q = (k_p / k_s)^2; -(1 - nu) = 1 / (2 (q - 1)))
    c2_hat = -(3.0 * q * q - 4.0 * q + 3.0) / (8.0 * (q - 1.0) ** 2)
    c4_hat = -(q ** 4 + 2.0 * q ** 3 - 18.0 * q * q + 22.0 * q - 11.0) / (32.0 * (q - 1.0) ** 3)
    out = np.empty((r.size, w.size), dtype=complex)
    for i, ri in enumerate(r):
        a_s = w * ri / vs_c                           # k_s r, shape (n_w,)
        kappa, weight = _contour(float(np.abs(a_s).max()))
        wj0 = weight * scipy.special.jv(0, kappa)
        integral = np.empty(w.size, dtype=complex)
        chunk = max(1, _CHUNK // kappa.size)
        for lo in range(0, w.size, chunk):
            s = (a_s[lo:lo + chunk] ** 2)[:, None]    # (k_s r)^2, shape (n, 1)
            c = np.maximum(np.abs(a_s[lo:lo + chunk]), 1.0)[:, None]
            c2 = c2_hat * s
            # c2 kappa (kappa^2 + c^2)^{-3/2} = c2 / kappa^2 - 3/2 c^2 c2 / kappa^4 + ...
            d4 = c4_hat * s * s + 1.5 * c * c * c2
            rho2 = kappa * kappa + c * c
            with np.errstate(invalid="ignore", divide="ignore"):
                g = (_kernel(kappa, s, q * s) + (1.0 - nu)
                     - kappa * (c2 + d4 / rho2) / (rho2 * np.sqrt(rho2)))
            g = np.where(s == 0.0, 0.0, g)            # the static case: g = 0 exactly
            back = c2 * np.exp(-c) / c + d4 * (1.0 + c) * np.exp(-c) / (3.0 * c ** 3)
            integral[lo:lo + chunk] = g @ wj0 - (1.0 - nu) + back[:, 0]
        out[i] = -integral / (2.0 * np.pi * mu_c * ri)
    return out


def surface_vertical_velocity(r_m, t_s, force_n, shear_wave_speed_m_s: float, nu: float, density_kg_m3: float, *,
                              damping_ratio: float = 0.0, f_max_hz: float | None = None) -> np.ndarray:
    """Vertical surface velocity in m/s for a vertical point force history, any nu.

    :func:`surface_vertical_green` times ``i omega`` times the force spectrum, back to
    time by inverse FFT, at complex frequencies ``omega - i eps`` (exponential window,
    Kausel & Roesset 1992): the force is multiplied by ``exp(-eps (t - t[0]))`` before the
    FFT and the response by ``exp(+eps (t - t[0]))`` after it. Without material damping
    the result is the undamped, causal response to the band-limited force: the complex
    frequency adds no damping, it only moves the Rayleigh pole off the real axis. The
    FFT period ``T`` is >= 4 times the record, ``eps = ln(1e6) / T``: the response that
    wraps around is weighted by 1e-6 (and record-length errors by at most
    ``exp(eps t) <= 32``). After the record the force is held at its last value, so that
    a force ending non-zero (a step) adds no jump to the spectrum.

    Parameters
    ----------
    r_m : float or array, shape (n_r,), m
        Distances from the load, > 0.
    t_s : array, shape (n_t,), s
        Uniform, increasing time grid of the force and the response.
    force_n : array, shape (n_t,), N
        Vertical force history (downwards positive), zero before ``t[0]``. It is taken
        as band-limited (its samples are its Nyquist-rate description).
    shear_wave_speed_m_s : m/s
    nu : Poisson's ratio, -1 < nu < 0.5
    density_kg_m3 : kg/m^3
    damping_ratio : -
        Hysteretic damping ratio zeta of both wave types (default 0). Hysteretic damping
        is slightly non-causal; leave it 0 for comparisons before any reflection.
    f_max_hz : Hz, optional
        Highest frequency evaluated; the spectrum is cut there (a hard cut, so choose it
        where the force spectrum is negligible, or low-pass the force). Default: the
        highest frequency where ``|omega F(omega - i eps)|`` is at least 1e-6 of its
        maximum (a Ricker wavelet: ~4.4 f_c). A force that jumps at ``t[0]`` (e.g. a Ricker
        wavelet with ``t0 < t[0] + 1.5 / f_c``) or has a kink is broadband, and then the
        default goes up to the Nyquist frequency, at a cost growing as ``f_max^2``.

    Returns
    -------
    array, shape (n_r, n_t), m/s
        ``v_z(r_i, t_n)``, positive downwards (in the direction of the load).

    Notes
    -----
    Accuracy: for nu = 1/4 it agrees with :func:`pekeris_surface_velocity` (a different
    method) to 1e-6 of the peak for a 12 Hz Ricker pulse at 3-9 m when the latter is
    converged (``oversample=32``, 0.1 ms). Before the P arrival the response is ~3e-8 of
    its peak (the wrapped-around part and the spectrum left out).
    Cost: ``n_r`` x (frequencies up to ``f_max``) x (8 kappa_max + 300) complex kernel
    values, kappa_max = 6 max|k_s r| + 30: e.g. 0.3 s for 3 distances to 9 m and a
    12 Hz Ricker pulse in 2000 samples of 0.2 ms (f_max = 52 Hz, 84 frequencies).
    """
    return _synthesise(r_m, t_s, force_n, shear_wave_speed_m_s, nu, density_kg_m3, damping_ratio, f_max_hz, 1)


def surface_vertical_displacement(r_m, t_s, force_n, shear_wave_speed_m_s: float, nu: float, density_kg_m3: float, *,
                                  damping_ratio: float = 0.0, f_max_hz: float | None = None) -> np.ndarray:
    """Vertical surface displacement in m for a vertical point force history, any nu.

    As :func:`surface_vertical_velocity` without the factor ``i omega``. A force that
    does not return to zero leaves the static displacement, which the method carries
    exactly (the zero frequency is evaluated at ``-i eps``).

    Returns
    -------
    array, shape (n_r, n_t), m
        ``u_z(r_i, t_n)``, positive downwards (in the direction of the load).
    """
    return _synthesise(r_m, t_s, force_n, shear_wave_speed_m_s, nu, density_kg_m3, damping_ratio, f_max_hz, 0)


def _synthesise(r_m, t_s, force_n, shear_wave_speed_m_s, nu, density_kg_m3, damping_ratio, f_max_hz, order):
    r = _distances(r_m)
    t, dt = _time_grid(t_s)
    f = _force(force_n, t)
    vs = positive(shear_wave_speed_m_s, "shear_wave_speed_m_s", "m/s")
    n = t.size
    n_fft = scipy.fft.next_fast_len(_PAD * n, real=True)
    period = n_fft * dt
    eps = math.log(1.0 / _ALIAS) / period
    tt = t - t[0]
    # the force is held at its last value after the record (a causal choice that leaves the
    # record unchanged): zero padding would put a jump there whose band-limited (sinc)
    # ringing reaches back into the record
    held = np.full(n_fft, f[-1])
    held[:n] = f
    spec = scipy.fft.rfft(held * np.exp(-eps * dt * np.arange(n_fft)), n_fft) * dt   # F(omega - i eps), N s
    omega = 2.0 * np.pi * scipy.fft.rfftfreq(n_fft, dt) - 1j * eps
    weight = np.abs(spec) * np.abs(omega) ** order
    if f_max_hz is None:
        big = np.flatnonzero(weight > _SPECTRUM_TOL * weight.max()) if weight.max() > 0 else np.array([0])
        n_keep = int(big[-1]) + 1
    else:
        fmax = positive(f_max_hz, "f_max_hz", "Hz")
        nyquist = 0.5 / dt
        if fmax > nyquist * (1 + 1e-12):
            raise ValueError(f"f_max_hz must not exceed the Nyquist frequency {nyquist:g} Hz of t_s; "
                             f"got {f_max_hz!r}")
        n_keep = min(int(np.floor(fmax * period + 1e-9)) + 1, omega.size)
    green = surface_vertical_green(r, omega[:n_keep], vs, nu, density_kg_m3, damping_ratio=damping_ratio)
    full = np.zeros((r.size, omega.size), dtype=complex)
    full[:, :n_keep] = green * spec[:n_keep] * (1j * omega[:n_keep]) ** order
    out = scipy.fft.irfft(full, n_fft, axis=1)[:, :n] / dt
    return out * np.exp(eps * tt)


def _kernel(kappa, s, p):
    """``s kappa nu_a / F`` in kappa = k r: s = (k_s r)^2, p = (k_p r)^2."""
    k2 = kappa * kappa
    na = np.sqrt(k2 - p)
    return s * kappa * na / _rayleigh(k2, s, p, na, np.sqrt(k2 - s))


def _rayleigh(k2, s, p, na, nb):
    """F = (2 k^2 - s)^2 - 4 k^2 nu_a nu_b without the cancellation of its two terms at
    large k (both ~4 k^4, F ~ 2 k^2 (p - s)): for |k^2| > 4 |s| it is evaluated as
    ``P(k^2) / ((2 k^2 - s)^2 + 4 k^2 nu_a nu_b)``, P the rationalised (cubic) Rayleigh
    polynomial; the denominator vanishes only at the spurious roots of P, all at
    ``|k^2| <= 2.1 |s|`` for -1 < nu < 0.5."""
    plus = (2.0 * k2 - s) ** 2
    prod = 4.0 * k2 * na * nb
    poly = ((16.0 * (p - s) * k2 + 8.0 * s * (3.0 * s - 2.0 * p)) * k2 - 8.0 * s ** 3) * k2 + s ** 4
    with np.errstate(invalid="ignore", divide="ignore"):
        rational = poly / (plus + prod)
    return np.where(np.abs(k2) > 4.0 * np.abs(s), rational, plus - prod)


def _gauss(n):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def _contour(a_max: float):
    """Nodes (complex kappa) and weights (d kappa) of the contour, for |k_s r| <= a_max."""
    h = _PATH_HEIGHT
    kappa_max = _KAPPA_FACTOR * a_max + _KAPPA_MIN
    nodes, weights = [], []

    def leg(z0, z1, n=_PATH_GL):
        x, wx = _gauss(n)
        nodes.append(z0 + (z1 - z0) * x)
        weights.append((z1 - z0) * wx)

    corner = (1.0 + 1.0j) * h
    edges = np.concatenate([[0.0], 2.0 ** -np.arange(_PATH_GRADING, 0, -1.0), [1.0]])
    for lo, hi in zip(edges[:-1], edges[1:]):
        leg(lo * corner, hi * corner, _PATH_GL_ORIGIN)
    n_flat = int(math.ceil((kappa_max - h) / h))
    xs = np.linspace(h, kappa_max, n_flat + 1)
    for lo, hi in zip(xs[:-1], xs[1:]):
        leg(lo + 1.0j * h, hi + 1.0j * h)
    leg(kappa_max + 1.0j * h, kappa_max + 0.0j)
    return np.concatenate(nodes), np.concatenate(weights)


# ======================================================================================
# Pekeris' closed form (nu = 1/4)
# ======================================================================================

def pekeris_step_displacement(r_m, t_s, shear_wave_speed_m_s: float, density_kg_m3: float,
                              force_n: float = 1.0) -> np.ndarray:
    """Vertical surface displacement under a suddenly applied point force ``P H(t)``,
    Poisson's ratio 1/4 (Pekeris 1955).

    With ``tau = t V_S / r`` (P at ``1/sqrt3``, S at 1, Rayleigh at
    ``gamma = sqrt((3 + sqrt3)/4) = 1.08766``) and ``mu = rho V_S^2``::

        u_z = 0                                                         tau < 1/sqrt3
        u_z = P / (32 pi mu r) [6 - sqrt3 / sqrt(tau^2 - 1/4)
                                  + sqrt(3 sqrt3 - 5) / sqrt(tau^2 - (3 - sqrt3)/4)
                                  - sqrt(3 sqrt3 + 5) / sqrt(gamma^2 - tau^2)]     1/sqrt3 < tau < 1
        u_z = P / (16 pi mu r) [6 - sqrt(3 sqrt3 + 5) / sqrt(gamma^2 - tau^2)]      1 < tau < gamma
        u_z = 3 P / (8 pi mu r)                                         tau >= gamma

    (1/4, (3 - sqrt3)/4 and gamma^2 are the roots of the rationalised Rayleigh equation
    in ``(V_S/c)^2``.) Positive downwards, in the direction of the load: the surface
    first moves slightly against the load, goes to -infinity (an integrable
    ``(gamma - tau)^-1/2`` singularity) at the Rayleigh arrival and then stays at
    Boussinesq's static value ``P (1 - nu) / (2 pi mu r) = 3 P / (8 pi mu r)``. The
    function is continuous at the P and S arrivals, and right-continuous at the
    Rayleigh arrival (the static value at ``tau = gamma``). The load acts from t = 0.

    Parameters
    ----------
    r_m : float or array, shape (n_r,), m
    t_s : float or array, shape (n_t,), s
        Times after the load is applied (any values; 0 for t < r / V_P).
    shear_wave_speed_m_s : m/s
    density_kg_m3 : kg/m^3
    force_n : N
        Magnitude P of the step.

    Returns
    -------
    array, shape (n_r, n_t), m
    """
    r = _distances(r_m)
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    if t.ndim != 1 or not np.all(np.isfinite(t)):
        raise ValueError(f"t_s must be a finite scalar or 1-D array in s; got {t_s!r}")
    vs = positive(shear_wave_speed_m_s, "shear_wave_speed_m_s", "m/s")
    rho = positive(density_kg_m3, "density_kg_m3", "kg/m^3")
    mu = rho * vs * vs
    tau = vs * t[None, :] / r[:, None]
    return float(force_n) * _pekeris_w(tau) / (np.pi * mu * r[:, None])


def pekeris_surface_displacement(r_m, t_s, force_n, shear_wave_speed_m_s: float, density_kg_m3: float, *,
                                 oversample: int = 8) -> np.ndarray:
    """Vertical surface displacement in m for a force history, nu = 1/4 (Pekeris 1955).

    The force between its samples is the cubic spline through ``(t[0] - dt, 0)`` and the
    samples, sampled ``oversample`` times finer (``h = dt / oversample``) and linear
    between those points. For that piecewise-linear force the displacement is exact:
    ``u(t_n) = sum_m (F_m - F_{m-1}) K_{n-m+1}``, ``K_j`` the mean of
    :func:`pekeris_step_displacement` over ``[(j - 1) h, j h]`` from its closed-form time
    integral, so that the Rayleigh singularity is integrated exactly. The response is
    returned at the original samples.

    Because the step response is singular, the error of the linear interpolation
    converges only as ~``h^1.5``: for a smooth step (tanh, 5 ms) sampled at 0.2 ms at
    3-9 m, it differs from :func:`surface_vertical_displacement` by 2e-5 to 3e-5 of the
    static value with the default ``oversample=8``, 4e-4 to 6e-4 with 1
    (tests/test_lamb.py).

    Parameters
    ----------
    r_m : float or array, shape (n_r,), m
    t_s : array, shape (n_t,), s
        Uniform, increasing time grid.
    force_n : array, shape (n_t,), N
        Vertical force history, downwards positive, zero before ``t[0]``.
    shear_wave_speed_m_s : m/s
    density_kg_m3 : kg/m^3
    oversample : int >= 1
        Refinement of the time grid for the convolution (1: the samples, linearly
        interpolated).

    Returns
    -------
    array, shape (n_r, n_t), m, positive downwards.
    """
    return _pekeris_convolve(r_m, t_s, force_n, shear_wave_speed_m_s, density_kg_m3, 0, oversample)


def pekeris_surface_velocity(r_m, t_s, force_n, shear_wave_speed_m_s: float, density_kg_m3: float, *,
                             oversample: int = 8) -> np.ndarray:
    """Vertical surface velocity in m/s for a force history, nu = 1/4 (Pekeris 1955).

    For the force of :func:`pekeris_surface_displacement` (spline, then linear on the
    grid ``h = dt / oversample``), the exact mean velocity over ``[t_n - h/2, t_n + h/2]``,
    ``(u(t_n + h/2) - u(t_n - h/2)) / h``: the convolution of the force increments with
    second differences of the closed-form time integral of the step response. For a
    12 Hz Ricker pulse sampled at 0.2 ms at 3-9 m it agrees with
    :func:`surface_vertical_velocity` to 1.4e-6 to 1.3e-5 of the peak (2e-5 to 4e-4 with
    ``oversample=1``; 1e-6 with ``oversample=32`` at 0.1 ms).

    Parameters
    ----------
    as :func:`pekeris_surface_displacement`.

    Returns
    -------
    array, shape (n_r, n_t), m/s, positive downwards.
    """
    return _pekeris_convolve(r_m, t_s, force_n, shear_wave_speed_m_s, density_kg_m3, 1, oversample)


def _pekeris_convolve(r_m, t_s, force_n, shear_wave_speed_m_s, density_kg_m3, order, oversample):
    r = _distances(r_m)
    t, dt = _time_grid(t_s)
    f = _force(force_n, t)
    vs = positive(shear_wave_speed_m_s, "shear_wave_speed_m_s", "m/s")
    rho = positive(density_kg_m3, "density_kg_m3", "kg/m^3")
    m = _oversample(oversample)
    mu = rho * vs * vs
    if m > 1:
        # the cubic spline through (t[0] - dt, 0) and the samples, on a grid m times finer
        spline = scipy.interpolate.CubicSpline(np.concatenate([[t[0] - dt], t]), np.concatenate([[0.0], f]))
        f = spline(t[0] + dt / m * np.arange((t.size - 1) * m + 1))
        dt = dt / m
    n = f.size
    d = np.diff(f, prepend=0.0)                               # F_q - F_{q-1}
    j = np.arange(n + 1, dtype=float)
    out = np.empty((r.size, n))
    for i, ri in enumerate(r):
        scale = ri / vs                                       # s per unit tau
        ramp = lambda tt: _pekeris_ramp(tt / scale) * scale / (np.pi * mu * ri)  # noqa: E731  m s / N
        if order == 0:
            kern = (ramp(j * dt) - ramp((j - 1) * dt)) / dt
        else:
            kern = (ramp((j + 0.5) * dt) - 2.0 * ramp((j - 0.5) * dt) + ramp((j - 1.5) * dt)) / dt ** 2
            kern[(j - 1.5) * dt >= _TAU_R * scale] = 0.0     # ramp linear there: exact zeros
        out[i] = scipy.signal.fftconvolve(d, kern)[1:n + 1]
    return out[:, ::m]


def _pekeris_w(tau):
    """Dimensionless step response ``pi mu r u_z / P`` of tau = t V_S / r."""
    tau = np.asarray(tau, dtype=float)
    w = np.zeros_like(tau)
    ps = (tau > _TAU_P) & (tau < 1.0)
    sr = (tau >= 1.0) & (tau < _TAU_R)
    t1, t2 = tau[ps], tau[sr]
    w[ps] = (6.0 - _SQ3 / np.sqrt(t1 * t1 - 0.25) + _C2 / np.sqrt(t1 * t1 - _B2)
             - _C1 / np.sqrt(_TAU_R2 - t1 * t1)) / 32.0
    w[sr] = (6.0 - _C1 / np.sqrt(_TAU_R2 - t2 * t2)) / 16.0
    w[tau >= _TAU_R] = 3.0 / 8.0
    return w


def _ramp_ps(tau):
    """int_{1/sqrt3}^tau w, for 1/sqrt3 <= tau <= 1."""
    return (6.0 * (tau - _TAU_P)
            - _SQ3 * (np.arccosh(2.0 * tau) - np.arccosh(2.0 * _TAU_P))
            + _C2 * (np.arccosh(tau / _B) - np.arccosh(_TAU_P / _B))
            - _C1 * (np.arcsin(tau / _TAU_R) - np.arcsin(_TAU_P / _TAU_R))) / 32.0


def _ramp_sr(tau):
    """int_1^tau w, for 1 <= tau <= gamma."""
    return (6.0 * (tau - 1.0) - _C1 * (np.arcsin(np.minimum(tau / _TAU_R, 1.0)) - np.arcsin(1.0 / _TAU_R))) / 16.0


_W_S = float(_ramp_ps(1.0))
_W_R = _W_S + float(_ramp_sr(_TAU_R))


def _pekeris_ramp(tau):
    """Dimensionless time integral of the step response, ``int_0^tau w(tau') dtau'``."""
    tau = np.asarray(tau, dtype=float)
    out = np.zeros_like(tau)
    ps = (tau > _TAU_P) & (tau <= 1.0)
    sr = (tau > 1.0) & (tau <= _TAU_R)
    late = tau > _TAU_R
    out[ps] = _ramp_ps(tau[ps])
    out[sr] = _W_S + _ramp_sr(tau[sr])
    out[late] = _W_R + 3.0 / 8.0 * (tau[late] - _TAU_R)
    return out


# ======================================================================================
# argument checks
# ======================================================================================

def _poisson(nu) -> float:
    try:
        x = float(nu)
    except (TypeError, ValueError):
        x = float("nan")
    if not (-1.0 < x < 0.5):
        raise ValueError(f"nu (Poisson's ratio) must be in (-1, 0.5); got {nu!r}")
    return x


def _damping(zeta) -> float:
    x = nonnegative(zeta, "damping_ratio", "-")
    if x >= 0.5:
        raise ValueError(f"damping_ratio must be < 0.5; got {zeta!r}")
    return x


def _oversample(m) -> int:
    if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 1:
        raise ValueError(f"oversample must be an integer >= 1; got {m!r}")
    return int(m)


def _vp_over_vs(nu: float) -> float:
    return math.sqrt(2.0 * (1.0 - nu) / (1.0 - 2.0 * nu))


def _distances(r_m) -> np.ndarray:
    r = np.atleast_1d(np.asarray(r_m, dtype=float))
    if r.ndim != 1 or r.size == 0 or not np.all(np.isfinite(r)) or np.any(r <= 0):
        raise ValueError(f"r_m must be positive finite distances in m (a scalar or 1-D array); got {r_m!r}")
    return r


def _time_grid(t_s) -> tuple[np.ndarray, float]:
    t = np.asarray(t_s, dtype=float)
    if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)):
        raise ValueError(f"t_s must be a finite 1-D time grid in s with >= 2 samples; got shape "
                         f"{t.shape}: {t_s!r}")
    dt = (t[-1] - t[0]) / (t.size - 1)
    step = np.diff(t)
    if dt <= 0 or np.max(np.abs(step - dt)) > 1e-6 * dt:
        raise ValueError(f"t_s must be uniform and increasing; got steps from {step.min()!r} to "
                         f"{step.max()!r} s")
    return t, float(dt)


def _force(force_n, t) -> np.ndarray:
    f = np.asarray(force_n, dtype=float)
    if f.shape != t.shape or not np.all(np.isfinite(f)):
        raise ValueError(f"force_n must be finite with the shape {t.shape} of t_s; got shape {f.shape}")
    return f
