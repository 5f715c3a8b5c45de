"""Tests of railvib.indicators (thesis Sec. 2.5; DIN 4150-2, FTA, IEC 61260-1)."""

import numpy as np
import pytest

from railvib import indicators as ind

FS = 2000.0


def _sine(amp, f_hz, dur_s=12.0, fs=FS, phase=0.0):
    t = np.arange(0.0, dur_s, 1.0 / fs)
    return amp * np.sin(2.0 * np.pi * f_hz * t + phase)


# ---------------------------------------------------------------- KB_F
@pytest.mark.parametrize("f_hz", [2.0, 4.0, 8.0, 16.0, 31.5, 40.0, 63.0, 80.0])
def test_kb_f_max_of_sinusoid_matches_exact_steady_state(f_hz):
    # steady-state maximum of the exponential RMS of a sinusoid (ripple at 2f):
    # a|H|/sqrt(2) * sqrt(1 + 1/sqrt(1 + (4 pi f tau)^2))
    a = 2.0e-3
    kb = ind.kb_f_max(_sine(a, f_hz), FS)
    base = a * ind.kb_weighting(f_hz) / np.sqrt(2.0)
    ripple = np.sqrt(1.0 + 1.0 / np.sqrt(1.0 + (4.0 * np.pi * f_hz * ind.KB_TAU_S) ** 2))
    assert kb == pytest.approx(base * ripple, rel=1e-3)


@pytest.mark.parametrize("f_hz", [40.0, 63.0, 80.0])
def test_kb_f_max_of_sinusoid_is_rms_of_weighted_sine(f_hz):
    # the check a|H(f)|/sqrt(2) within 1 % (docs/train_and_rail.md): holds where the 2f ripple of
    # the tau = 0.125 s running RMS is below 1 %, i.e. f > 32 Hz
    a = 1.0e-3
    kb = ind.kb_f_max(_sine(a, f_hz), FS)
    assert kb == pytest.approx(a * ind.kb_weighting(f_hz) / np.sqrt(2.0), rel=0.01)


def test_kb_f_max_low_frequency_exceeds_rms_by_the_ripple():
    # at 2 Hz the DIN fast RMS ripples by 14 %: the 1 % claim does not hold there
    a, f = 1.0e-3, 2.0
    kb = ind.kb_f_max(_sine(a, f), FS)
    base = a * ind.kb_weighting(f) / np.sqrt(2.0)
    assert 1.10 < kb / base < 1.16


def test_kb_f_mean_square_in_steady_state_is_weighted_power():
    a, f = 1.0e-3, 4.0
    v = _sine(a, f, dur_s=20.0)
    kbf = ind.kb_f(v, FS)
    steady = kbf[int(5.0 * FS):]
    # average of KB_F^2 over whole periods = a^2 |H|^2 / 2
    n_per = int(round(FS / f))
    n = (steady.size // n_per) * n_per
    assert np.mean(steady[:n] ** 2) == pytest.approx(a**2 * ind.kb_weighting(f) ** 2 / 2, rel=2e-3)


def test_kb_highpass_magnitude_matches_closed_form():
    f = np.geomspace(0.5, 100.0, 400)
    for fs in (500.0, 1000.0, 2000.0):
        h = np.abs(ind.kb_highpass_response(f, fs))
        closed = 1.0 / np.sqrt(1.0 + (5.6 / f) ** 2)
        assert np.max(np.abs(20.0 * np.log10(h / closed))) < (0.005 if fs >= 1000 else 0.05)
    # pre-warped: exact -3 dB at the corner
    assert abs(ind.kb_highpass_response(5.6, 250.0)) == pytest.approx(1.0 / np.sqrt(2.0), rel=1e-12)
    assert ind.kb_weighting(5.6) == pytest.approx(1.0 / np.sqrt(2.0))


def test_kb_weighted_sinusoid_amplitude_follows_filter():
    a, f = 1.0, 3.0
    kb = ind.kb_weighted(_sine(a, f, dur_s=10.0), FS)
    tail = kb[int(5 * FS):]
    assert np.max(np.abs(tail)) == pytest.approx(a * ind.kb_weighting(f), rel=2e-3)


def test_running_rms_exact_for_constant_and_starts_at_zero():
    fs, tau = 100.0, 0.125
    x = np.ones(200)
    y = ind.running_rms(x, fs, tau)
    t = np.arange(200) / fs
    assert y[0] == 0.0
    np.testing.assert_allclose(y[1:] ** 2, 1.0 - np.exp(-t[1:] / tau), rtol=1e-12, atol=1e-12)


def test_kb_f_handles_stacks():
    v = np.stack([_sine(1e-3, 10.0, 3.0), _sine(2e-3, 10.0, 3.0)])
    out = ind.kb_f_max(v, FS)
    assert out.shape == (2,)
    assert out[1] == pytest.approx(2.0 * out[0], rel=1e-12)


# ---------------------------------------------------------------- PPV, VdB
def test_ppv_of_known_signal():
    v = np.array([0.0, 1.0e-3, -3.5e-3, 2.0e-3, 0.0])
    assert ind.ppv(v) == pytest.approx(3.5e-3)
    np.testing.assert_allclose(ind.ppv(np.stack([v, -2 * v])), [3.5e-3, 7.0e-3])


@pytest.mark.parametrize("f_hz", [5.0, 16.0, 63.0])
@pytest.mark.parametrize("averaging", ["exponential", "linear"])
def test_vdb_of_sinusoid(f_hz, averaging):
    a = 1.0e-4
    level = ind.vdb(_sine(a, f_hz, dur_s=15.0), FS, averaging=averaging)
    expected = 20.0 * np.log10(a / np.sqrt(2.0) / 2.54e-8)
    if averaging == "exponential":  # 2f ripple of the tau = 1 s running RMS
        expected += 10.0 * np.log10(1.0 + 1.0 / np.sqrt(1.0 + (4.0 * np.pi * f_hz) ** 2))
    assert level == pytest.approx(expected, abs=0.005)
    # the plain FTA value within 0.1 dB for either averaging
    assert level == pytest.approx(20.0 * np.log10(a / np.sqrt(2.0) / 2.54e-8), abs=0.1)


def test_vdb_reference_is_explicit():
    a = 1.0e-4
    v = _sine(a, 20.0, dur_s=15.0)
    assert ind.vdb(v, FS, v_ref=1e-9) - ind.vdb(v, FS) == pytest.approx(20 * np.log10(2.54e-8 / 1e-9))


# ---------------------------------------------------------------- 1/3 octaves
NOMINAL = [1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8, 10, 12.5, 16, 20, 25, 31.5, 40, 50, 63, 80]


def test_third_octave_bands_follow_iec_61260():
    nominal, center, edges = ind.third_octave_bands(1.0, 80.0)
    np.testing.assert_allclose(nominal, NOMINAL)
    g = 10.0 ** (3.0 / 10.0)
    x = np.arange(-30, -10)  # band index relative to 1 kHz: f_m = 1000 G^(x/3)
    np.testing.assert_allclose(center, 1000.0 * g ** (x / 3.0), rtol=1e-13)
    n = x + 30  # ANSI/IEC band number (n = 0 is 1 Hz, n = 30 is 1 kHz)
    np.testing.assert_allclose(center, 1000.0 * 10.0 ** ((n - 30) / 10.0), rtol=1e-13)
    np.testing.assert_allclose(edges[:, 0], center * g ** (-1.0 / 6.0), rtol=1e-13)
    np.testing.assert_allclose(edges[:, 1], center * 10.0 ** (1.0 / 20.0), rtol=1e-13)
    np.testing.assert_allclose(edges[1:, 0], edges[:-1, 1], rtol=1e-13)  # contiguous
    assert center[0] == pytest.approx(1.0) and center[-1] == pytest.approx(79.4328, rel=1e-5)


@pytest.mark.parametrize("band", [0, 7, 15, 19])
def test_sinusoid_at_band_centre_puts_energy_in_that_band(band):
    _, center, _ = ind.third_octave_bands()
    a = 3.0e-4
    f = center[band]
    v = _sine(a, f, dur_s=np.ceil(20.0 * f) / f, fs=400.0)  # ~whole number of cycles
    res = ind.third_octave_levels(v, 400.0)
    ms = res.rms_m_s ** 2
    assert ms[band] == pytest.approx(a**2 / 2.0, rel=0.01)  # Parseval
    assert ms[band] / ms.sum() > 0.995
    assert res.level_db[band] == pytest.approx(20 * np.log10(a / np.sqrt(2) / 2.54e-8), abs=0.05)


def test_band_levels_parseval_for_broadband_signal():
    rng = np.random.default_rng(1)
    fs = 200.0
    v = rng.standard_normal(8000) * 1e-4
    res = ind.third_octave_levels(v, fs, 1.0, 80.0)
    freq, _ = ind.velocity_spectrum(v, fs)
    spec = np.abs(np.fft.rfft(v)) ** 2 / v.size**2
    spec[1:-1] *= 2.0
    inside = (freq >= res.edges_hz[0, 0]) & (freq < res.edges_hz[-1, 1])
    assert np.sum(res.rms_m_s**2) == pytest.approx(spec[inside].sum(), rel=1e-12)
    assert spec.sum() == pytest.approx(np.mean(v**2), rel=1e-12)


# ---------------------------------------------------------------- spectrum
def test_velocity_spectrum_of_gaussian_pulse():
    fs, sigma = 1000.0, 0.01
    t = np.arange(-1.0, 1.0, 1.0 / fs)
    v = 1e-3 * np.exp(-t**2 / (2 * sigma**2))
    f, amp = ind.velocity_spectrum(v, fs)
    exact = 2.0 * 1e-3 * sigma * np.sqrt(2 * np.pi) * np.exp(-2 * np.pi**2 * sigma**2 * f**2)
    sel = (f > 0) & (f < 60)
    np.testing.assert_allclose(amp[sel], exact[sel], rtol=1e-6)
    assert f[1] - f[0] == pytest.approx(fs / t.size)


# ---------------------------------------------------------------- validation
def test_bad_inputs_raise():
    v = _sine(1e-3, 10.0, 2.0)
    with pytest.raises(ValueError, match=r"sampling_rate_hz must be a positive finite number; got -1"):
        ind.kb_f(v, -1.0)
    with pytest.raises(ValueError, match=r"sampling_rate_hz must be a positive finite number; got 0"):
        ind.vdb(v, 0)
    with pytest.raises(ValueError, match=r"sampling_rate_hz must exceed twice .* got sampling_rate_hz=10"):
        ind.kb_f(v, 10.0)
    with pytest.raises(ValueError, match=r"v needs at least 2 samples .* shape \(1,\)"):
        ind.kb_f(np.array([1.0]), FS)
    with pytest.raises(ValueError, match=r"v must be an array"):
        ind.ppv(3.0)
    with pytest.raises(ValueError, match=r"v contains non-finite"):
        ind.ppv(np.array([0.0, np.nan]))
    with pytest.raises(ValueError, match=r"v is too short for the 1 Hz band: n_t=4000"):
        ind.third_octave_levels(v, FS)
    with pytest.raises(ValueError, match=r"sampling_rate_hz=150.0 Hz is too low: the 80 Hz band"):
        ind.third_octave_levels(np.zeros(3000), 150.0)
    with pytest.raises(ValueError, match=r"averaging must be 'exponential' or 'linear'; got 'box'"):
        ind.vdb(v, FS, averaging="box")
    with pytest.raises(ValueError, match=r"v_ref must be a positive finite number; got 0.0"):
        ind.vdb(v, FS, v_ref=0.0)
