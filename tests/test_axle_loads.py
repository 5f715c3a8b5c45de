"""Dynamic axle loads: the frequency-domain moving-irregularity model (railvib.axle_loads)
against its parts' closed forms and against the time-domain passage (railvib.response).

References: the directly assembled beam's dynamic stiffness ``(1 + i omega beta) K -
omega^2 M`` for the rail receptance; the mass limits of the wheel receptance; the
time-domain passage of one wheel of every train type over an uneven rail, whose
contact-force spectrum must match the moving-irregularity model's in every one-third
octave band from 5 to 31.5 Hz (issue 20 item 6; tolerance below; lower bands hold one
or two FFT bins of the 1.3 s window)."""

import dataclasses

import numpy as np
import pytest

import assembled as A
from railvib import axle_loads, modal, response, unevenness, vehicle
from railvib.system import ModalIRF

K_H = 1.153e11
TRAINS = ("thalys", "eurostar", "ice", "freight", "tram")
TOLERANCE_DB = 1.0
"""Largest band-level difference allowed between the time-domain passage and the
moving-irregularity model (one-third octave bands 4-31.5 Hz, linear range)."""


def _beam_track(n_el=100, length=0.5, support=2.0e7, beta=2.0e-4, f_max_hz=None):
    """A clamped UIC60-like rail on a distributed spring bed, Rayleigh-damped (beta K),
    in the modal form of the coupled system; and its assembled K, M and rail rows.

    ``f_max_hz``: keep the modes up to it and give the rail the static residual of the
    others (``rail_residual``), as the workflow's track does."""
    EI, rhoA = 6.4e6, 60.0
    K, M, coords, comp, _ = A.beam(n_el, length, EI, rhoA)
    nd = K.shape[0]
    w = np.flatnonzero(comp == 2)
    K[w, w] += support * length
    free = np.setdiff1d(np.arange(nd), [0, 1, nd - 2, nd - 1])
    K, M = K[np.ix_(free, free)], M[np.ix_(free, free)]
    dms = modal.damp(A.modal_set(K, M, coords[free], comp[free], f_max=f_max_hz), beta_s=beta)
    wi = np.flatnonzero(dms.component == 2)
    y = dms.coords[wi, 1]
    residual = None
    if f_max_hz is not None:
        p = dms.shapes[wi][:, None, :] * dms.left[wi][None, :, :]
        kept_static = -2.0 * np.real(p @ (1.0 / dms.eigenvalues))
        residual = np.zeros((wi.size + 2,) * 2)
        residual[1:-1, 1:-1] = np.linalg.inv(K)[np.ix_(wi, wi)] - kept_static
    zero = np.zeros((1, dms.n_modes), complex)
    irf = ModalIRF(eigenvalues=dms.eigenvalues, rail_u=np.vstack([zero, dms.shapes[wi], zero]),
                   rail_w=np.vstack([zero, dms.left[wi], zero]), rail_y_m=np.r_[0.0, y, n_el * length],
                   receiver_u=dms.shapes[wi[[len(wi) // 2]]][:, None, :].repeat(3, axis=1),
                   receiver_xy_m=np.array([[0.0, y[len(y) // 2]]]), rail_residual=residual)
    return irf, K, M, wi, y


def test_rail_receptance_equals_the_assembled_beam():
    irf, K, M, wi, y = _beam_track(n_el=40)
    beta = 2.0e-4
    f = np.array([2.0, 10.0, 31.5, 80.0, 200.0])
    i = len(wi) // 2
    direct = np.array([np.linalg.solve((1 + 2j * np.pi * fk * beta) * K - (2 * np.pi * fk) ** 2 * M,
                                       np.eye(K.shape[0])[wi[i]])[wi[i]] for fk in f])
    got = axle_loads.rail_receptance(irf, y[i], f)
    assert np.abs(got - direct).max() < 1e-6 * np.abs(direct).max()
    # between two nodes: the linear weights on both sides
    mid = 0.5 * (y[i] + y[i + 1])
    rows = np.zeros(K.shape[0])
    rows[wi[i]] = rows[wi[i + 1]] = 0.5
    d2 = np.array([rows @ np.linalg.solve((1 + 2j * np.pi * fk * beta) * K - (2 * np.pi * fk) ** 2 * M, rows)
                   for fk in f])
    assert np.abs(axle_loads.rail_receptance(irf, mid, f) - d2).max() < 1e-6 * np.abs(d2).max()
    with pytest.raises(ValueError, match="y_m = 99.0 must lie strictly inside the rail nodes"):
        axle_loads.rail_receptance(irf, 99.0, f)


def test_wheel_receptance_mass_limits():
    axle = vehicle.train("thalys").axles[0]
    # far above the suspension: the wheel mass alone; far below: the whole axle as one mass
    hi = axle_loads.wheel_receptance(axle, [2000.0])[0]
    lo = axle_loads.wheel_receptance(axle, [0.01])[0]
    assert hi.real * -(2 * np.pi * 2000.0) ** 2 * axle.wheel_mass_kg == pytest.approx(1.0, rel=1e-3)
    assert lo.real * -(2 * np.pi * 0.01) ** 2 * axle.total_mass_kg == pytest.approx(1.0, rel=1e-3)
    with pytest.raises(ValueError, match="freq_hz must be > 0 Hz"):
        axle_loads.wheel_receptance(axle, [0.0, 1.0])


def test_unevenness_psd_in_hz_holds_the_band_variance():
    v, band = 27.8, (0.78, 304.8)
    f = np.linspace(v / band[1], v / band[0], 200001)
    s = axle_loads.unevenness_psd_hz(3, v, f, band)
    var_hz = np.trapezoid(s, f)
    var_k = unevenness.band_variance(3, (2 * np.pi / band[1], 2 * np.pi / band[0]))
    assert var_hz == pytest.approx(var_k, rel=1e-4)
    assert axle_loads.unevenness_psd_hz(3, v, [v / 0.5], band)[0] == 0.0     # outside the band


def _one_axle(train_name):
    """The half-model axle of a train with the lightest wheel (the tram: its 160 kg
    trailer wheelset), as a one-axle train."""
    tr = vehicle.train(train_name)
    a = int(np.argmin([ax.wheel_mass_kg for ax in tr.axles]))
    return dataclasses.replace(tr, axle_positions_m=np.array([0.0]), axle_loads_n=tr.axle_loads_n[a:a + 1],
                               axles=tr.axles[a:a + 1])


@pytest.fixture(scope="module")
def long_track():
    return _beam_track(n_el=120, length=0.5, f_max_hz=300.0)[0]


def _passage_check(irf, train_name, track_class):
    """One wheel of ``train_name`` at 100 km/h over unevenness ``track_class``
    (wavelengths 0.78-30 m) on the 60 m rail: the dynamic part of the time-domain contact
    force (the rough run minus the smooth one) in the middle 36 m, against the
    moving-irregularity model of the unevenness that wheel saw (receptance at mid-rail)."""
    tr = _one_axle(train_name)
    v, h = 100 / 3.6, 5e-4
    y_end = float(irf.rail_y_m[-1])
    band = (0.78, 30.0)
    prof = unevenness.profile_function(track_class, 2016, -20.0, y_end + 20.0, band, 600)
    run = dict(speed_m_s=v, step_s=h, duration_s=(y_end + 12.0) / v, k_h=K_H, run_in_m=8.0)
    rough = response.simulate(irf, tr, unevenness=prof, **run)
    smooth = response.simulate(irf, tr, **run)
    F_td = rough.contact_force_n[0] - smooth.contact_force_n[0]
    y = rough.axle_y_m[0]
    win = (y > 12.0) & (y < y_end - 12.0)
    T = lambda f: axle_loads.axle_transfer(irf, tr.axles[0], 0.5 * y_end + 0.25, f, K_H)  # noqa: E731
    F_fd = axle_loads.dynamic_force(rough.unevenness_m[0], h, T)
    edges = axle_loads.third_octave_edges_hz(4.5, 32.0)                   # 5 ... 31.5 Hz
    cmp = axle_loads.compare_bands(F_td[win], F_fd[win], h, edges)
    f = np.linspace(0.5, 40.0, 4000)
    S_F = axle_loads.force_psd(T(f), axle_loads.unevenness_psd_hz(track_class, v, f, band))
    cmp["rms_expected_n"] = np.sqrt([np.trapezoid(np.where((f >= a) & (f < b), S_F, 0.0), f) for a, b in edges])
    cmp["health"] = rough.attrs["health"]
    cmp["wheel_load_n"] = float(tr.wheel_loads_n[0])
    cmp["peak_dynamic_n"] = float(np.abs(F_td[win]).max())
    return cmp


@pytest.mark.parametrize("train_name", TRAINS)
def test_time_domain_contact_force_spectrum_matches_moving_irregularity(long_track, train_name):
    """Class 6 (best track): every train's wheel stays in the linear range. Measured
    worst bands: tram 0.78 dB (5 Hz; its dynamic force peaks at 0.83 of the wheel
    load, the Hertz spring's nonlinearity shows), Eurostar 0.22 dB, ICE 0.16 dB, Thalys
    0.15 dB, freight 0.05 dB."""
    cmp = _passage_check(long_track, train_name, 6)
    assert cmp["health"]["contact_loss_samples"] == 0                    # the linear range
    assert cmp["peak_dynamic_n"] < 0.9 * cmp["wheel_load_n"]
    assert cmp["worst_db"] < TOLERANCE_DB, (train_name, np.round(20 * np.log10(cmp["ratio"]), 2))
    # the stochastic form: the force PSD from the unevenness PSD (one realisation over
    # 36 m scatters: within a factor 2.5 in every band)
    ratio = cmp["rms_time_domain_n"] / cmp["rms_expected_n"]
    assert np.all(np.abs(np.log(ratio)) < np.log(2.5)), (train_name, np.round(ratio, 2))


def test_the_check_sees_contact_loss(long_track):
    """Class 3 at 100 km/h: the tram's 160 kg trailer wheelset leaves the rail and the
    linear model no longer holds (measured: 1,530 samples without contact, up to 13.9 dB
    off)."""
    cmp = _passage_check(long_track, "tram", 3)
    assert cmp["health"]["contact_loss_samples"] > 0
    assert cmp["worst_db"] > 5.0
