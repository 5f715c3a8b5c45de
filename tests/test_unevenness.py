"""Tests of railvib.unevenness (thesis Sec. 2.2; FRA classes of docs/train_and_rail.md)."""

import numpy as np
import pytest
from scipy.integrate import quad

from railvib import unevenness as U


def test_psd_is_fra_two_parameter_form():
    omega = np.geomspace(0.01, 30.0, 50)
    a_v = 0.6816e-4
    expected = 0.25 * a_v * 0.8245**2 / (omega**2 * (omega**2 + 0.8245**2))
    np.testing.assert_allclose(U.psd(3, omega), expected, rtol=1e-13)
    # thesis Eq. (1) with phi1 -> 0, phi2 = Omega_c, A = k A_v
    np.testing.assert_allclose(U.psd_three_parameter(omega, 0.25 * a_v, 0.0, 0.8245),
                               expected, rtol=1e-13)


def test_class_ordering_fra_class_6_is_best():
    omega = np.geomspace(0.02, 21.0, 30)
    s = np.array([U.psd(c, omega) for c in range(1, 7)])
    assert np.all(np.diff(s, axis=0) < 0.0)  # class 1 roughest ... class 6 smoothest
    assert U.FRA_A_V_M2_RAD_M[6] < U.FRA_A_V_M2_RAD_M[1]


@pytest.mark.parametrize("phi1", [0.0, 0.05])
def test_band_variance_closed_form_vs_quadrature(phi1):
    lo, hi = 2 * np.pi / 304.8, 2 * np.pi / 0.3
    if phi1 == 0.0:
        closed = U.band_variance(3, (lo, hi))
        f = lambda w: U.psd(3, w)  # noqa: E731
    else:  # exercise the general three-parameter antiderivative
        a, p2 = 1e-5, 0.8
        closed = U._psd_antiderivative(hi, a, phi1, p2) - U._psd_antiderivative(lo, a, phi1, p2)
        f = lambda w: U.psd_three_parameter(w, a, phi1, p2)  # noqa: E731
    edges = np.geomspace(lo, hi, 40)
    numeric = sum(quad(f, edges[i], edges[i + 1], epsrel=1e-12)[0] for i in range(39))
    assert closed == pytest.approx(numeric, rel=1e-9)


def test_profile_rms_matches_integral_of_psd():
    # ensemble over seeds of the spatial mean square (random phases: E[r^2] = sum a_n^2/2);
    # all classes share the PSD shape, so one class tests the synthesis
    track_class = 3
    band = (0.3, 304.8)
    target = np.sqrt(U.band_variance(track_class, (2 * np.pi / band[1], 2 * np.pi / band[0])))
    y = np.linspace(0.0, 3000.0, 1500)  # ten longest wavelengths
    ms = [np.mean(U.profile(track_class, y, seed, band, n_components=400) ** 2)
          for seed in range(40)]
    assert np.sqrt(np.mean(ms)) == pytest.approx(target, rel=0.05)


def test_profile_rms_over_short_band_tight():
    # a band where the record holds many wavelengths: each seed is already close
    band = (0.3, 3.0)
    target = np.sqrt(U.band_variance(3, (2 * np.pi / band[1], 2 * np.pi / band[0])))
    y = np.arange(0.0, 600.0, 0.05)
    rms = [np.sqrt(np.mean(U.profile(3, y, s, band, n_components=300) ** 2)) for s in range(5)]
    assert np.mean(rms) == pytest.approx(target, rel=0.02)


def test_seed_reproducibility():
    y = np.linspace(0.0, 50.05, 1002)
    a = U.profile(3, y, seed=7)
    b = U.profile(3, y, seed=7)
    c = U.profile(3, y, seed=8)
    np.testing.assert_array_equal(a, b)
    assert np.max(np.abs(a - c)) > 0.1 * np.std(a)
    # same seed, any sampling: the profile is a function of y
    np.testing.assert_allclose(U.profile(3, y[::10], seed=7), a[::10], rtol=0, atol=1e-15)
    # same phases across classes: profiles scale with sqrt(A_v) (same PSD shape)
    ratio = U.profile(1, y, seed=7) / a
    np.testing.assert_allclose(ratio, np.sqrt(U.FRA_A_V_M2_RAD_M[1] / U.FRA_A_V_M2_RAD_M[3]))


def test_bad_class_and_arguments_raise():
    with pytest.raises(ValueError, match=r"track_class must be one of \[1, 2, 3, 4, 5, 6\].*got 7"):
        U.psd(7, 1.0)
    with pytest.raises(ValueError, match=r"track_class .* got 'three'"):
        U.profile("three", [0.0], seed=1)
    with pytest.raises(ValueError, match=r"track_class .* got 2.5"):
        U.psd(2.5, 1.0)
    with pytest.raises(ValueError, match=r"seed must be an integer; got None"):
        U.profile(3, [0.0], seed=None)
    with pytest.raises(ValueError, match=r"wavelength_band_m must satisfy 0 < shortest < longest"):
        U.profile(3, [0.0], seed=1, wavelength_band_m=(10.0, 1.0))
    with pytest.raises(ValueError, match=r"n_components must be a positive integer; got 0"):
        U.profile(3, [0.0], seed=1, n_components=0)


def test_plot_profile_returns_figure(tmp_path):
    from matplotlib.figure import Figure

    fig = U.plot_profile((1, 3, 6), seed=3, n_components=200)
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert len(ax.lines) == 3
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["class 1", "class 3", "class 6"]
    out = tmp_path / "profiles.png"
    fig.savefig(out)
    assert out.stat().st_size > 1000
