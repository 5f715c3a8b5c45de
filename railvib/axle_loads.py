"""Dynamic axle loads in the frequency domain: the moving-irregularity model.

An independent check of the time-domain passage (:func:`railvib.response.simulate`):
the standard linear model of the dynamic wheel-rail force (Lombaert & Degrande, J.
Sound Vib. 2009; Sheng, Jones & Thompson, J. Sound Vib. 2004, "moving irregularity"
model). One wheel stands on the rail while the unevenness ``r`` moves under it at the
train speed ``v``; the unevenness of wavenumber ``Omega`` (rad/m) excites the angular
frequency ``omega = Omega v``. Linearising the Hertz spring about the static wheel load
``W`` (:func:`railvib.contact.linearised_stiffness`, ``k_c = 1.5 k_H^(2/3) W^(1/3)``),
with z positive downwards as in :mod:`railvib.contact` (compression ``Delta_st +
u_wheel - u_rail - r``; the rail loaded by ``+F``, the wheel by ``-F``):

    u_rail = alpha_r F_d,    u_wheel = -alpha_w F_d,    F_d = k_c (u_wheel - u_rail - r)

    =>  F_d(omega) = -r(omega) / (alpha_r(omega) + alpha_w(omega) + 1 / k_c),

``alpha_r`` the rail receptance of the coupled track-ground under the wheel (modal sum of
the :class:`railvib.system.ModalIRF` plus its static residual of the truncated track
modes), ``alpha_w`` the wheel receptance of the axle's 3-DOF chain (rigid mode
included: ``alpha_w -> infinity`` and ``F_d -> 0`` as ``omega -> 0``). For a random
unevenness of one-sided PSD ``S_r(Omega)`` (m^2/(rad/m), :func:`railvib.unevenness.psd`)
the force PSD is ``S_F(f) = |T(f)|^2 S_r(2 pi f / v) 2 pi / v`` (N^2/Hz) with
``T = F_d / r`` (:func:`force_psd`); for a given unevenness history ``r(t)`` seen by
the wheel, ``F_d(t)`` follows by filtering ``r(t)`` with ``T`` (:func:`dynamic_force`).

What the check leaves out, by construction: the wheel's motion along the model (the
receptance is taken at one position; the Doppler shift, the sleeper and node passing
and the model's fixed ends are not in it), the other wheels on the rail (their forces
through the rail's cross receptances) and the Hertz nonlinearity (valid while
``|F_d| << W``, no contact loss). The time-domain passage keeps all of them, so the two
agree where the linear single-wheel model holds (``tests/test_axle_loads.py``).

Units: SI; frequencies in Hz, receptances in m/N, forces in N.
"""

from __future__ import annotations

import numpy as np

from railvib import contact, unevenness
from railvib._checks import positive

__all__ = ["wheel_receptance", "rail_receptance", "force_transfer", "axle_transfer", "unevenness_psd_hz", "force_psd",
           "dynamic_force", "third_octave_edges_hz", "band_rms", "compare_bands"]


def _freq(freq_hz, name="freq_hz") -> np.ndarray:
    f = np.asarray(freq_hz, float)
    if not np.all(np.isfinite(f)) or np.any(f < 0.0):
        raise ValueError(f"{name} must be finite and >= 0 Hz; got {freq_hz!r}")
    return f


def wheel_receptance(axle, freq_hz) -> np.ndarray:
    """Receptance of the wheel of a half-model axle's 3-DOF chain, m/N.

    ``[(K - omega^2 M + i omega C)^-1]_{wheel, wheel}`` of Eq. (215) (car body - k2, c2 -
    bogie - k1, c1 - wheel, free above): the wheel's displacement per unit force on the
    wheel, both in the same direction, time factor ``e^{i omega t}``.

    Parameters
    ----------
    axle : railvib.vehicle.AxleModel
    freq_hz : (n_f,) array, Hz, > 0 (at 0 Hz the free chain's rigid mode is infinite)

    Returns
    -------
    (n_f,) complex array, m/N
    """
    f = _freq(freq_hz)
    if np.any(f <= 0.0):
        raise ValueError("freq_hz must be > 0 Hz for the wheel receptance (the free chain has a rigid mode)")
    M, C, K = axle.matrices()
    w = 2.0 * np.pi * np.atleast_1d(f)
    D = K[None] - (w ** 2)[:, None, None] * M[None] + 1j * w[:, None, None] * C[None]
    e = np.zeros(3)
    e[2] = 1.0
    out = np.linalg.solve(D, np.broadcast_to(e, (w.size, 3))[..., None])[:, 2, 0]
    return out.reshape(np.shape(f))


def rail_receptance(irf, y_m: float, freq_hz, *, residual: bool = True) -> np.ndarray:
    """Point receptance of the rail of the coupled track-ground at position ``y_m``, m/N.

    From the modal form of :class:`railvib.system.ModalIRF`, ``h(t) = 2 Re sum_r U_r W_r
    e^{lambda_r t}``:

        H(omega) = sum_r [U_r W_r / (i omega - lambda_r) + conj(U_r W_r) / (i omega - conj(lambda_r))]
                   + R,

    for the rail nodes, ``R`` the static residual of the truncated track modes
    (``irf.rail_residual``, the instantaneous flexibility the response adds). A position
    between two rail nodes takes the nodes' linear weights on both sides (load and
    displacement), as :func:`railvib.response.simulate` does.

    Parameters
    ----------
    irf : railvib.system.ModalIRF
    y_m : float, m, strictly inside the rail nodes
    freq_hz : (n_f,) array, Hz
    residual : bool
        Add ``irf.rail_residual`` (if the IRF has one).

    Returns
    -------
    (n_f,) complex array, m/N (downward displacement per downward force)
    """
    f = _freq(freq_hz)
    y_nodes = np.asarray(irf.rail_y_m, float)
    y = float(y_m)
    if not y_nodes[0] < y < y_nodes[-1]:
        raise ValueError(f"y_m = {y_m!r} must lie strictly inside the rail nodes ({y_nodes[0]:g} .. {y_nodes[-1]:g} m)")
    j = int(np.clip(np.searchsorted(y_nodes, y) - 1, 0, y_nodes.size - 2))
    t = (y - y_nodes[j]) / (y_nodes[j + 1] - y_nodes[j])
    wts = np.array([1.0 - t, t])
    nodes = [j, j + 1]
    u = wts @ irf.rail_u[nodes]                      # (n_modes,)
    wv = wts @ irf.rail_w[nodes]
    p = u * wv
    lam = np.asarray(irf.eigenvalues, complex)
    iw = 2j * np.pi * np.atleast_1d(f)[:, None]
    H = (p / (iw - lam) + np.conj(p) / (iw - np.conj(lam))).sum(axis=1)
    if residual and irf.rail_residual is not None:
        R = np.asarray(irf.rail_residual, float)[np.ix_(nodes, nodes)]
        H = H + wts @ R @ wts
    return H.reshape(np.shape(f))


def force_transfer(alpha_rail, alpha_wheel, contact_stiffness_n_m):
    """Dynamic contact force per unit unevenness, ``T = -1 / (alpha_r + alpha_w + 1/k_c)``, N/m.

    Parameters
    ----------
    alpha_rail, alpha_wheel : (n_f,) complex arrays, m/N
        :func:`rail_receptance` and :func:`wheel_receptance` at the same frequencies.
    contact_stiffness_n_m : float, N/m
        Linearised Hertz stiffness at the static wheel load
        (:func:`railvib.contact.linearised_stiffness`).

    Returns
    -------
    (n_f,) complex array, N/m; ``r`` positive down (a dip), ``F`` compressive
    """
    k_c = positive(contact_stiffness_n_m, "contact_stiffness_n_m", "N/m")
    return -1.0 / (np.asarray(alpha_rail) + np.asarray(alpha_wheel) + 1.0 / k_c)


def axle_transfer(irf, axle, y_m: float, freq_hz, k_h: float, *, residual: bool = True) -> np.ndarray:
    """``T(f)`` (N/m) of :func:`force_transfer` for one half-model axle at rail position ``y_m``.

    Parameters
    ----------
    irf : railvib.system.ModalIRF
    axle : railvib.vehicle.AxleModel
        Its static load ``axle.static_load_n`` sets the linearised Hertz stiffness.
    y_m : float, m
    freq_hz : (n_f,) array, Hz, > 0
    k_h : float, N/m^1.5
    residual : bool
        Include the rail's static residual (:func:`rail_receptance`).

    Returns
    -------
    (n_f,) complex array, N/m
    """
    k_c = float(contact.linearised_stiffness(axle.static_load_n, positive(k_h, "k_h", "N/m^1.5")))
    return force_transfer(rail_receptance(irf, y_m, freq_hz, residual=residual), wheel_receptance(axle, freq_hz), k_c)


def unevenness_psd_hz(track_class: int, speed_m_s: float, freq_hz, wavelength_band_m=None) -> np.ndarray:
    """One-sided PSD of the unevenness a wheel sees at ``speed_m_s``, m^2/Hz.

    ``S_r(f) = S(Omega) d Omega / d f = S(2 pi f / v) 2 pi / v`` with ``S`` of
    :func:`railvib.unevenness.psd` (m^2/(rad/m)); zero outside ``wavelength_band_m``
    (``(lambda_min, lambda_max)`` in m, the band the profile is synthesised in).
    """
    v = positive(speed_m_s, "speed_m_s", "m/s")
    f = _freq(freq_hz)
    omega = 2.0 * np.pi * f / v
    s = np.where(omega > 0.0, unevenness.psd(track_class, np.where(omega > 0.0, omega, 1.0)), 0.0) * 2.0 * np.pi / v
    if wavelength_band_m is not None:
        lo, hi = (float(x) for x in wavelength_band_m)
        wl = np.where(f > 0.0, v / np.where(f > 0.0, f, 1.0), np.inf)
        s = np.where((wl >= lo) & (wl <= hi), s, 0.0)
    return s


def force_psd(transfer_n_m, unevenness_psd_m2_hz) -> np.ndarray:
    """One-sided PSD of the dynamic contact force, ``|T|^2 S_r``, N^2/Hz (shapes (n_f,))."""
    return np.abs(np.asarray(transfer_n_m)) ** 2 * np.asarray(unevenness_psd_m2_hz, float)


def dynamic_force(unevenness_m, step_s: float, transfer):
    """Dynamic contact force history of the moving-irregularity model, N.

    The unevenness history ``r(t)`` the wheel sees is filtered with ``T(f)`` by FFT,
    zero-padded to twice its length (no wrap-around of the response into the start).

    Parameters
    ----------
    unevenness_m : (n_t,) array, m, samples at ``k * step_s`` (positive down)
    step_s : float, s
    transfer : callable(freq_hz (n_f,) array) -> (n_f,) complex array, N/m
        ``T(f)`` of :func:`force_transfer` (called at the FFT frequencies; its value at
        0 Hz is replaced by 0: the mean of ``r`` is carried statically).

    Returns
    -------
    (n_t,) array, N (compressive positive, about the static load)
    """
    r = np.asarray(unevenness_m, float)
    if r.ndim != 1:
        raise ValueError(f"unevenness_m must be a 1-D history; got shape {r.shape}")
    dt = positive(step_s, "step_s", "s")
    n = 2 * r.size
    f = np.fft.rfftfreq(n, dt)
    T = np.zeros(f.size, complex)
    T[1:] = transfer(f[1:])
    return np.fft.irfft(np.fft.rfft(r, n) * T, n)[:r.size]


def third_octave_edges_hz(f_low_hz: float, f_high_hz: float) -> np.ndarray:
    """Edges (n_bands, 2) in Hz of the base-10 one-third octave bands whose centres lie
    in ``[f_low_hz, f_high_hz]`` (centres 10^(k/10) Hz, edges x 10^(+-1/20))."""
    lo, hi = positive(f_low_hz, "f_low_hz", "Hz"), positive(f_high_hz, "f_high_hz", "Hz")
    k = np.arange(np.ceil(10 * np.log10(lo) - 1e-9), np.floor(10 * np.log10(hi) + 1e-9) + 1)
    fc = 10.0 ** (k / 10.0)
    return np.stack([fc * 10 ** (-0.05), fc * 10 ** 0.05], axis=1)


def band_rms(signal, step_s: float, edges_hz) -> np.ndarray:
    """RMS of a Hann-windowed signal in frequency bands, N (or the signal's unit).

    The mean is removed, a Hann window applied (power-normalised), and the one-sided
    periodogram summed over the FFT bins inside each band.

    Parameters
    ----------
    signal : (n_t,) array
    step_s : float, s
    edges_hz : (n_bands, 2) array, Hz

    Returns
    -------
    (n_bands,) array
    """
    x = np.asarray(signal, float)
    x = x - x.mean()
    w = np.hanning(x.size)
    w /= np.sqrt(np.mean(w ** 2))
    X = np.fft.rfft(x * w)
    f = np.fft.rfftfreq(x.size, step_s)
    p = 2.0 * np.abs(X) ** 2 / x.size ** 2          # one-sided power per bin (sum = mean square)
    p[0] /= 2.0
    edges = np.asarray(edges_hz, float)
    return np.sqrt(np.array([p[(f >= a) & (f < b)].sum() for a, b in edges]))


def compare_bands(force_time_domain_n, force_frequency_domain_n, step_s: float, edges_hz) -> dict:
    """Band levels of two contact-force histories over the same window and their ratio.

    Parameters
    ----------
    force_time_domain_n, force_frequency_domain_n : (n_t,) arrays, N
        The time-domain passage's dynamic force and :func:`dynamic_force` of the same
        unevenness history, on the same samples.
    step_s : float, s
    edges_hz : (n_bands, 2) array, Hz

    Returns
    -------
    dict
        ``edges_hz`` (n_bands, 2), ``rms_time_domain_n``, ``rms_frequency_domain_n``,
        ``ratio`` (time / frequency domain, each (n_bands,)), ``worst_db`` (the largest
        ``|20 log10 ratio|``), ``rms_ratio_total`` (whole band range).
    """
    a = band_rms(force_time_domain_n, step_s, edges_hz)
    b = band_rms(force_frequency_domain_n, step_s, edges_hz)
    ratio = a / np.where(b > 0.0, b, np.nan)
    return {"edges_hz": np.asarray(edges_hz, float), "rms_time_domain_n": a, "rms_frequency_domain_n": b,
            "ratio": ratio, "worst_db": float(np.nanmax(np.abs(20.0 * np.log10(ratio)))),
            "rms_ratio_total": float(np.sqrt((a ** 2).sum() / (b ** 2).sum()))}
