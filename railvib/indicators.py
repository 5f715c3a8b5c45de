"""Vibration indicators of thesis Sec. 2.5: PPV, KB_F(t), KB_F,max, VdB, band levels.

All inputs are particle-velocity histories ``v`` in m/s, sampled uniformly at ``sampling_rate_hz``
Hz, as a 1-D array of shape ``(n_t,)`` or a stack of shape ``(..., n_t)`` (time on the
last axis; every leading index is an independent signal, e.g. a receiver).

Standards and conventions
-------------------------
- PPV, Eq. (12): ``max |v(t)|`` as used for building damage (ISO 4866).
- KB_F(t), Eqs. (9)-(10), DIN 4150-2:1999 "Erschuetterungen im Bauwesen, Teil 2:
  Einwirkungen auf Menschen in Gebaeuden": the velocity is weighted by the first-order
  high-pass ``|H(f)| = 1 / sqrt(1 + (f0/f)^2)``, ``f0 = 5.6 Hz``, giving KB(t), and then
  passed through the exponential running RMS with time constant ``tau = 0.125 s``
  ("fast"). KB_F,max, Eq. (11), is the maximum of KB_F(t). KB values are quoted by
  DIN 4150-2 in mm/s; this module keeps m/s.
- VdB (L_v), Eq. (13): ``20 log10(v_w / v_ref)`` with ``v_w`` the maximum running RMS
  velocity. The thesis states neither the reference nor the averaging time; the
  defaults follow the US FTA "Transit Noise and Vibration Impact Assessment Manual"
  (FTA Report No. 0123, 2018, Sec. 5): ``v_ref = 1 micro-inch/s = 2.54e-8 m/s`` and a
  1 s RMS averaging time. Note that ISO 1683 uses ``v_ref = 1e-9 m/s`` instead
  (levels 28.1 dB higher).
- One-third-octave bands: IEC 61260-1:2014, base-10 system. The exact midband
  frequencies are ``f_m = 1000 Hz * G^(x/3)`` with ``G = 10^(3/10)``, ``x`` an integer
  (``x = -30`` is 1 Hz), i.e. ``f_m = 1000 * 10^((n - 30)/10)`` with the ANSI/IEC band
  number ``n``; the band edges are ``f_m * G^(+-1/6) = f_m * 10^(+-1/20)``. Bands are
  labelled with the nominal frequencies of IEC 61260-1 Annex E (1, 1.25, 1.6, 2, ...).

Discretisation (documented choices)
-----------------------------------
- The 5.6 Hz high-pass ``H(s) = s / (s + w0)`` is discretised by the bilinear
  transform with frequency pre-warping at ``f0``, so the digital filter matches the
  analogue magnitude exactly at DC, at ``f0`` (-3 dB) and at Nyquist; below ``sampling_rate_hz/10``
  the magnitude error is below 0.02 dB (see :func:`kb_highpass_response`).
- The running RMS is computed with the exact solution of Eq. (9) for a squared
  signal that is piecewise linear between samples (first-order hold):
  ``y[n] = a y[n-1] + b0 x[n] + b1 x[n-1]``, ``a = exp(-dt/tau)``,
  ``b0 = 1 - (tau/dt)(1 - a)``, ``b1 = (tau/dt)(1 - a) - a``, with ``x = KB^2``,
  ``y = KB_F^2`` and ``y = 0`` before the first sample (the integral of Eq. (9)
  starts at t = 0). This is exact, not an approximation of the convolution.
- Band levels are computed by FFT band integration: the one-sided power spectrum
  of the whole record is summed over the FFT bins whose frequency lies in
  ``[f_lower, f_upper)`` (Parseval), i.e. ideal rectangular band filters, giving the
  band RMS (equivalent level) over the record. This is not an IEC class-1 filter
  bank; the record must be long enough for the lowest band to hold FFT bins.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railvib._checks import positive
from scipy import signal

__all__ = [
    "KB_F0_HZ",
    "KB_TAU_S",
    "FTA_V_REF_M_S",
    "ppv",
    "kb_weighting",
    "kb_highpass_coefficients",
    "kb_highpass_response",
    "kb_weighted",
    "running_rms",
    "kb_f",
    "kb_f_max",
    "vdb",
    "ThirdOctaveLevels",
    "third_octave_bands",
    "third_octave_levels",
    "velocity_spectrum",
]

KB_F0_HZ = 5.6
"""Corner frequency of the DIN 4150-2 KB high-pass, Hz."""
KB_TAU_S = 0.125
"""DIN 4150-2 "fast" time constant of the running RMS, s."""
FTA_V_REF_M_S = 2.54e-8
"""US FTA reference velocity, 1 micro-inch/s in m/s."""

_G10 = 10.0 ** 0.3  # IEC 61260-1 octave ratio, base-10 system
_NOMINAL_THIRD_OCTAVE_HZ = (  # IEC 61260-1 Annex E nominal midband frequencies
    1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0)


# ---------------------------------------------------------------- validation
def _as_signal(v, name: str = "v", min_samples: int = 1) -> np.ndarray:
    arr = np.asarray(v, dtype=float)
    if arr.ndim == 0:
        raise ValueError(f"{name} must be an array with time on the last axis; got a scalar {arr!r}")
    if arr.shape[-1] < min_samples:
        raise ValueError(f"{name} needs at least {min_samples} samples on its last axis; "
                         f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains non-finite values (nan or inf)")
    return arr


_check_positive = positive  # shared check (railvib._checks)


# ---------------------------------------------------------------- PPV
def ppv(v) -> np.ndarray | float:
    """Peak particle velocity, thesis Eq. (12): ``max |v(t)|`` (ISO 4866 usage).

    Parameters
    ----------
    v : array_like, shape (..., n_t)
        Velocity history in m/s.

    Returns
    -------
    float or ndarray, shape (...)
        PPV in m/s.
    """
    arr = _as_signal(v)
    out = np.max(np.abs(arr), axis=-1)
    return float(out) if out.ndim == 0 else out


# ---------------------------------------------------------------- KB weighting
def kb_weighting(freq_hz, f0_hz: float = KB_F0_HZ) -> np.ndarray:
    """Closed-form DIN 4150-2 KB weighting magnitude, thesis Eq. (10).

    ``|H(f)| = 1 / sqrt(1 + (f0/f)^2)``, the magnitude of the first-order high-pass
    ``H(s) = s / (s + 2 pi f0)``.

    Parameters
    ----------
    freq_hz : array_like
        Frequencies in Hz (>= 0; 0 gives 0).
    f0_hz : float
        Corner frequency in Hz, default 5.6 Hz.

    Returns
    -------
    ndarray
        Dimensionless magnitude, same shape as ``freq_hz``.
    """
    f = np.abs(np.asarray(freq_hz, dtype=float))
    f0 = _check_positive(f0_hz, "f0_hz")
    return f / np.sqrt(f * f + f0 * f0)


def kb_highpass_coefficients(sampling_rate_hz: float,
                             f0_hz: float = KB_F0_HZ) -> tuple[np.ndarray, np.ndarray]:
    """Digital coefficients ``(b, a)`` of the KB high-pass at sampling rate ``sampling_rate_hz``.

    Bilinear transform of ``H(s) = s / (s + w0)`` pre-warped at ``f0``:
    with ``K = tan(pi f0 / sampling_rate_hz)``, ``b = [1, -1] / (1 + K)``,
    ``a = [1, (K - 1)/(K + 1)]``.

    Parameters
    ----------
    sampling_rate_hz : float
        Sampling rate in Hz; must exceed ``2 f0``.
    f0_hz : float
        Corner frequency in Hz.
    """
    sampling_rate_hz = _check_positive(sampling_rate_hz, "sampling_rate_hz")
    f0 = _check_positive(f0_hz, "f0_hz")
    if sampling_rate_hz <= 2.0 * f0:
        raise ValueError(f"sampling_rate_hz must exceed twice the KB corner frequency ({2 * f0} Hz); "
                         f"got sampling_rate_hz={sampling_rate_hz}")
    k = np.tan(np.pi * f0 / sampling_rate_hz)
    b = np.array([1.0, -1.0]) / (1.0 + k)
    a = np.array([1.0, (k - 1.0) / (k + 1.0)])
    return b, a


def kb_highpass_response(freq_hz, sampling_rate_hz: float, f0_hz: float = KB_F0_HZ) -> np.ndarray:
    """Complex frequency response of the digital KB high-pass used by :func:`kb_weighted`.

    Parameters
    ----------
    freq_hz : array_like
        Frequencies in Hz, ``0 <= f <= sampling_rate_hz/2``.
    sampling_rate_hz : float
        Sampling rate in Hz.

    Returns
    -------
    ndarray of complex
        ``H(exp(i 2 pi f / sampling_rate_hz))``; its magnitude approximates :func:`kb_weighting`.
    """
    b, a = kb_highpass_coefficients(sampling_rate_hz, f0_hz)
    f = np.asarray(freq_hz, dtype=float)
    _, h = signal.freqz(b, a, worN=np.atleast_1d(f).ravel(), fs=sampling_rate_hz)
    return h.reshape(f.shape)


def kb_weighted(v, sampling_rate_hz: float, f0_hz: float = KB_F0_HZ) -> np.ndarray:
    """KB(t): the velocity weighted by the DIN 4150-2 high-pass (thesis Eq. 10).

    Parameters
    ----------
    v : array_like, shape (..., n_t)
        Velocity in m/s.
    sampling_rate_hz : float
        Sampling rate in Hz.

    Returns
    -------
    ndarray, shape (..., n_t)
        Weighted velocity KB(t) in m/s (the filter starts from rest at t = 0).
    """
    arr = _as_signal(v, min_samples=2)
    b, a = kb_highpass_coefficients(sampling_rate_hz, f0_hz)
    return signal.lfilter(b, a, arr, axis=-1)


def running_rms(x, sampling_rate_hz: float, tau_s: float) -> np.ndarray:
    """Exponential running RMS, thesis Eq. (9): ``sqrt((1/tau) int_0^t x^2 e^{-(t-s)/tau} ds)``.

    Exact for ``x^2`` piecewise linear between samples (see the module docstring).

    Parameters
    ----------
    x : array_like, shape (..., n_t)
        Signal (e.g. KB(t) in m/s).
    sampling_rate_hz : float
        Sampling rate in Hz.
    tau_s : float
        Time constant in s.

    Returns
    -------
    ndarray, shape (..., n_t)
        Running RMS in the unit of ``x``; 0 at t = 0.
    """
    arr = _as_signal(x, name="x", min_samples=2)
    sampling_rate_hz = _check_positive(sampling_rate_hz, "sampling_rate_hz")
    tau = _check_positive(tau_s, "tau_s")
    dt = 1.0 / sampling_rate_hz
    a = np.exp(-dt / tau)
    g = (tau / dt) * (-np.expm1(-dt / tau))  # (tau/dt)(1 - a), accurate for dt << tau
    b0, b1 = 1.0 - g, g - a
    sq = arr * arr
    # Eq. (9) gives y(0) = 0 exactly: start the (transposed direct form) filter with
    # the state that cancels b0 x[0] at n = 0; then y[1] = b0 x[1] + b1 x[0], etc.
    zi = -b0 * sq[..., :1]
    y, _ = signal.lfilter([b0, b1], [1.0, -a], sq, axis=-1, zi=zi)
    return np.sqrt(np.maximum(y, 0.0))


def kb_f(v, sampling_rate_hz: float, tau_s: float = KB_TAU_S, f0_hz: float = KB_F0_HZ) -> np.ndarray:
    """KB_F(t) history of DIN 4150-2 (thesis Eqs. 9-10).

    Parameters
    ----------
    v : array_like, shape (..., n_t)
        Velocity in m/s, sampled at ``sampling_rate_hz``; at least 2 samples.
    sampling_rate_hz : float
        Sampling rate in Hz (> 2 f0).
    tau_s : float
        Running-RMS time constant in s, default 0.125 s ("fast").
    f0_hz : float
        High-pass corner in Hz, default 5.6 Hz.

    Returns
    -------
    ndarray, shape (..., n_t)
        KB_F(t) in m/s (DIN 4150-2 quotes it in mm/s: multiply by 1e3).

    Raises
    ------
    ValueError
        For ``sampling_rate_hz <= 0`` (or ``<= 2 f0``), fewer than 2 samples or non-finite
        data.
    """
    return running_rms(kb_weighted(v, sampling_rate_hz, f0_hz), sampling_rate_hz, tau_s)


def kb_f_max(v, sampling_rate_hz: float, tau_s: float = KB_TAU_S, f0_hz: float = KB_F0_HZ):
    """KB_F,max = max_t KB_F(t), thesis Eq. (11), in m/s; shape (...) or float.

    For a steady sinusoid of amplitude ``a`` at ``f`` the exponential RMS ripples at
    ``2f``; its maximum is ``a |H(f)| / sqrt(2) * sqrt(1 + 1/sqrt(1 + (4 pi f tau)^2))``,
    which tends to ``a |H(f)| / sqrt(2)`` at high ``f`` (within 1 % above 32 Hz).
    """
    out = np.max(kb_f(v, sampling_rate_hz, tau_s, f0_hz), axis=-1)
    return float(out) if out.ndim == 0 else out


# ---------------------------------------------------------------- VdB
def vdb(v, sampling_rate_hz: float, v_ref: float = FTA_V_REF_M_S, averaging_s: float = 1.0,
        averaging: str = "exponential"):
    """Maximum running-RMS velocity level L_v (VdB), thesis Eq. (13).

    ``L_v = 20 log10(v_w / v_ref)`` with ``v_w = max_t`` of the running RMS of the
    (unweighted) velocity.

    Parameters
    ----------
    v : array_like, shape (..., n_t)
        Velocity in m/s.
    sampling_rate_hz : float
        Sampling rate in Hz.
    v_ref : float
        Reference velocity in m/s. Default: US FTA, 1 micro-inch/s = 2.54e-8 m/s.
    averaging_s : float
        RMS averaging time in s. Default 1 s (US FTA).
    averaging : {"exponential", "linear"}
        ``"exponential"``: running RMS of Eq. (9) with ``tau = averaging_s`` (the
        "slow" time weighting of sound level meters, IEC 61672-1); ``"linear"``: RMS
        over a sliding rectangular window of ``averaging_s`` ending at each sample,
        the signal taken as 0 before the record (as the exponential form). For a
        sinusoid the exponential form ripples at 2f, raising the maximum by
        ``10 log10(1 + 1/sqrt(1 + (4 pi f averaging_s)^2))`` dB (0.07 dB at 5 Hz).

    Returns
    -------
    float or ndarray, shape (...)
        Level in dB re ``v_ref``; ``-inf`` for an all-zero signal.
    """
    arr = _as_signal(v, min_samples=2)
    sampling_rate_hz = _check_positive(sampling_rate_hz, "sampling_rate_hz")
    v_ref = _check_positive(v_ref, "v_ref")
    t_avg = _check_positive(averaging_s, "averaging_s")
    if averaging == "exponential":
        rms = running_rms(arr, sampling_rate_hz, t_avg)
    elif averaging == "linear":
        n_win = max(1, int(round(t_avg * sampling_rate_hz)))
        csum = np.cumsum(arr * arr, axis=-1)
        shifted = np.zeros_like(csum)
        if n_win < arr.shape[-1]:
            shifted[..., n_win:] = csum[..., :-n_win]
        rms = np.sqrt(np.maximum(csum - shifted, 0.0) / n_win)
    else:
        raise ValueError(f"averaging must be 'exponential' or 'linear'; got {averaging!r}")
    with np.errstate(divide="ignore"):
        out = 20.0 * np.log10(np.max(rms, axis=-1) / v_ref)
    return float(out) if np.ndim(out) == 0 else out


# ---------------------------------------------------------------- 1/3 octaves
def _one_sided(bins: np.ndarray, n: int) -> np.ndarray:
    """``bins``, shape (..., n // 2 + 1), of the rfft of a real n-sample record, made one-sided:
    every bin doubled in place but DC and (n even) Nyquist, which have no mirror; returns it."""
    bins[..., 1:] *= 2.0
    if n % 2 == 0:
        bins[..., -1] /= 2.0
    return bins


def _nominal_label(f_exact: float) -> float:
    """IEC 61260-1 Annex E nominal label of an exact base-10 third-octave midband."""
    decade = np.floor(np.log10(f_exact) + 1e-9)
    mantissa = f_exact / 10.0 ** decade
    nominal = min(_NOMINAL_THIRD_OCTAVE_HZ, key=lambda m: abs(np.log10(m / mantissa)))
    return float(round(nominal * 10.0 ** decade, 10))


def third_octave_bands(f_min_hz: float = 1.0, f_max_hz: float = 80.0):
    """IEC 61260-1 base-10 one-third-octave bands whose nominal centres span [f_min_hz, f_max_hz].

    Returns
    -------
    nominal_hz : ndarray, shape (n_bands,)
        Nominal midband labels (1, 1.25, 1.6, 2, 2.5, 3.15, ...).
    center_hz : ndarray, shape (n_bands,)
        Exact midband frequencies ``1000 * 10^((n - 30)/10)`` Hz.
    edges_hz : ndarray, shape (n_bands, 2)
        Lower and upper band edges ``center * 10^(-+1/20)`` Hz.
    """
    f_min_hz = _check_positive(f_min_hz, "f_min_hz")
    f_max_hz = _check_positive(f_max_hz, "f_max_hz")
    if f_max_hz < f_min_hz:
        raise ValueError(f"f_max_hz must be >= f_min_hz; got f_min_hz={f_min_hz}, f_max_hz={f_max_hz}")
    # band index x relative to 1 kHz: f_m = 1000 G^(x/3); round to the nearest band
    x_lo = int(np.round(3.0 * np.log10(f_min_hz / 1000.0) / 0.3))
    x_hi = int(np.round(3.0 * np.log10(f_max_hz / 1000.0) / 0.3))
    x = np.arange(x_lo, x_hi + 1)
    center = 1000.0 * _G10 ** (x / 3.0)
    edges = np.stack([center * _G10 ** (-1.0 / 6.0), center * _G10 ** (1.0 / 6.0)], axis=-1)
    nominal = np.array([_nominal_label(c) for c in center])
    return nominal, center, edges


@dataclass(frozen=True)
class ThirdOctaveLevels:
    """One-third-octave band RMS levels of a record.

    Attributes
    ----------
    nominal_hz : ndarray, shape (n_bands,)
        Nominal band labels, Hz.
    center_hz : ndarray, shape (n_bands,)
        Exact IEC 61260-1 base-10 midband frequencies, Hz.
    edges_hz : ndarray, shape (n_bands, 2)
        Lower and upper band edges, Hz.
    rms_m_s : ndarray, shape (..., n_bands)
        Band RMS velocity over the record, m/s.
    level_db : ndarray, shape (..., n_bands)
        ``20 log10(rms / v_ref)`` in dB re ``v_ref`` (``-inf`` for an empty band).
    v_ref : float
        Reference velocity in m/s.
    """

    nominal_hz: np.ndarray
    center_hz: np.ndarray
    edges_hz: np.ndarray
    rms_m_s: np.ndarray
    level_db: np.ndarray
    v_ref: float


def third_octave_levels(v, sampling_rate_hz: float, f_min_hz: float = 1.0, f_max_hz: float = 80.0,
                        v_ref: float = FTA_V_REF_M_S) -> ThirdOctaveLevels:
    """One-third-octave band velocity levels (thesis Sec. 2.5, "VdB in 1/3-octave bands").

    Band RMS by FFT band integration over the whole record (module docstring): the
    mean-square velocity of a band is the sum of the one-sided power spectrum
    ``|V_k|^2 / n^2`` (doubled for ``0 < f_k < sampling_rate_hz/2``) over the bins with
    ``f_lower <= f_k < f_upper``. The sum over all bins equals the record's mean square
    (Parseval). For a running-maximum level per band, band-pass the signal first.

    Parameters
    ----------
    v : array_like, shape (..., n_t)
        Velocity in m/s.
    sampling_rate_hz : float
        Sampling rate in Hz; the top band edge must lie below ``sampling_rate_hz/2``.
    f_min_hz, f_max_hz : float
        Nominal centre of the lowest and highest band in Hz (default 1 to 80 Hz).
    v_ref : float
        Reference velocity in m/s (default US FTA 2.54e-8 m/s).

    Returns
    -------
    ThirdOctaveLevels

    Raises
    ------
    ValueError
        If ``sampling_rate_hz <= 0``, the top band reaches Nyquist, or the record is too short for
        the lowest band to contain an FFT bin.
    """
    sampling_rate_hz = _check_positive(sampling_rate_hz, "sampling_rate_hz")
    v_ref = _check_positive(v_ref, "v_ref")
    arr = _as_signal(v, min_samples=2)
    nominal, center, edges = third_octave_bands(f_min_hz, f_max_hz)
    if edges[-1, 1] >= sampling_rate_hz / 2.0:
        raise ValueError(f"sampling_rate_hz={sampling_rate_hz} Hz is too low: the {nominal[-1]:g} Hz band "
                         f"reaches {edges[-1, 1]:.4g} Hz >= sampling_rate_hz/2")
    n = arr.shape[-1]
    df = sampling_rate_hz / n
    width_lo = edges[0, 1] - edges[0, 0]
    if df > width_lo:
        n_need = int(np.ceil(sampling_rate_hz / width_lo))
        raise ValueError(f"v is too short for the {nominal[0]:g} Hz band: n_t={n} samples "
                         f"(resolution {df:.4g} Hz > band width {width_lo:.4g} Hz); "
                         f"need at least {n_need} samples ({n_need / sampling_rate_hz:.3g} s)")
    spec = np.fft.rfft(arr, axis=-1)
    power = _one_sided(np.abs(spec) ** 2 / n**2, n)
    freq = np.fft.rfftfreq(n, 1.0 / sampling_rate_hz)
    ms = np.stack([power[..., (freq >= lo) & (freq < hi)].sum(axis=-1) for lo, hi in edges],
                  axis=-1)
    rms = np.sqrt(ms)
    with np.errstate(divide="ignore"):
        level = 20.0 * np.log10(rms / v_ref)
    return ThirdOctaveLevels(nominal_hz=nominal, center_hz=center, edges_hz=edges,
                             rms_m_s=rms, level_db=level, v_ref=v_ref)


# ---------------------------------------------------------------- spectrum
def velocity_spectrum(v, sampling_rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum of a velocity record ("frequency content", Fig. 6-4).

    ``V(f_k) = c_k * dt * |sum_n v_n exp(-2 pi i k n / n_t)|`` with ``dt = 1/sampling_rate_hz`` and
    ``c_k = 2`` for ``0 < f_k < sampling_rate_hz/2`` (``1`` at DC and at Nyquist): the discrete
    approximation of ``2 |V(f)|``, ``V(f)`` the continuous Fourier transform, so it has
    the unit (m/s)/Hz and is independent of the sampling rate for a transient.

    Parameters
    ----------
    v : array_like, shape (..., n_t)
        Velocity in m/s.
    sampling_rate_hz : float
        Sampling rate in Hz.

    Returns
    -------
    freq_hz : ndarray, shape (n_t // 2 + 1,)
        Frequencies in Hz.
    amplitude : ndarray, shape (..., n_t // 2 + 1)
        Amplitude in m/s / Hz.
    """
    sampling_rate_hz = _check_positive(sampling_rate_hz, "sampling_rate_hz")
    arr = _as_signal(v, min_samples=2)
    n = arr.shape[-1]
    amp = _one_sided(np.abs(np.fft.rfft(arr, axis=-1)) / sampling_rate_hz, n)
    return np.fft.rfftfreq(n, 1.0 / sampling_rate_hz), amp
