"""Rail beam and rail/pad checks against closed forms (thesis Sec. 5.3, Tables 7-1, 7-2).

Run: pytest tests/test_track_beam.py -q
"""

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from railvib.track import beam
from railvib.track.assemble import rail_on_rigid_base
from railvib.track.spec import TrackSpec, default_track

EI = 210e9 * 3038.3e-8          # UIC 60, Table 7-1 / 7-9
RHO_A = 7900 * 76.70e-4
G = 210e9 / 2.5
KGA = 0.4 * G * 76.70e-4
RHO_I = 7900 * 3038.3e-8


def test_element_reduces_to_hermite_and_przemieniecki():
    L = 0.37
    k, m = beam.element_matrices(L, EI, RHO_A)
    kh = EI / L**3 * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L * L, -6 * L, 2 * L * L],
                               [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L * L, -6 * L, 4 * L * L]])
    mh = RHO_A * L / 420 * np.array([[156, 22 * L, 54, -13 * L], [22 * L, 4 * L * L, 13 * L, -3 * L * L],
                                     [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L * L, -22 * L, 4 * L * L]])
    assert np.allclose(k, kh, rtol=1e-12, atol=1e-9 * abs(kh).max())
    assert np.allclose(m, mh, rtol=1e-12, atol=1e-12 * abs(mh).max())
    g = EI / KGA
    phi = 12 * g / L**2
    kt, _ = beam.element_matrices(L, EI, RHO_A, g_m2=g)
    ref = EI / ((1 + phi) * L**3) * np.array(
        [[12, 6 * L, -12, 6 * L], [6 * L, (4 + phi) * L * L, -6 * L, (2 - phi) * L * L],
         [-12, -6 * L, 12, -6 * L], [6 * L, (2 - phi) * L * L, -6 * L, (4 + phi) * L * L]])
    assert np.allclose(kt, ref, rtol=1e-12, atol=1e-10 * abs(ref).max())


def _ss_frequencies(n_el, length, theory):
    y = np.linspace(0.0, length, n_el + 1)
    g, ri = (0.0, 0.0) if theory == "euler-bernoulli" else (EI / KGA, RHO_I)
    k, m = beam.beam_matrices(y, EI, RHO_A, g_m2=g, rho_i_kg_m=ri)
    free = np.setdiff1d(np.arange(k.shape[0]), [0, k.shape[0] - 2])   # w = 0 at both ends
    lam = sla.eigh(k[free][:, free].toarray(), m[free][:, free].toarray(), eigvals_only=True)
    return np.sqrt(lam[:5]) / (2 * np.pi)


@pytest.mark.parametrize("theory", ["euler-bernoulli", "timoshenko"])
def test_simply_supported_beam_modes(theory):
    length = 3.0
    kw = {} if theory == "euler-bernoulli" else dict(kappa_ga_n=KGA, rho_i_kg_m=RHO_I)
    exact = beam.simply_supported_frequencies_hz(5, length, EI, RHO_A, **kw)
    errs = [np.abs(_ss_frequencies(n, length, theory) / exact - 1).max() for n in (10, 20, 40)]
    order = np.log2(errs[1] / errs[2])
    print(f"{theory}: max rel error of 5 SS modes, 10/20/40 elements: {errs}, order {order:.2f}")
    if theory == "euler-bernoulli":
        # cubic Hermite, consistent mass: frequency error O(h^4)
        assert errs[-1] < 2e-5 and order > 3.5, (errs, order)
    else:
        # the IIE element has a constant shear strain per element: energy error O(h^2)
        # where shear matters (5th mode: 8 elements per half wave, 0.24 %); the track's
        # rail modes below 100 Hz have bending wavelengths above 3 m (> 30 elements)
        assert errs[-1] < 3e-3 and 1.8 < order < 2.3, (errs, order)


def test_timoshenko_closed_form_tends_to_euler_bernoulli():
    eb = beam.simply_supported_frequencies_hz(3, 20.0, EI, RHO_A)
    ti = beam.simply_supported_frequencies_hz(3, 20.0, EI, RHO_A, kappa_ga_n=KGA * 1e6, rho_i_kg_m=0.0)
    assert np.allclose(ti, eb, rtol=1e-6)


def _rail_spec(**kw):
    base = dict(rail_beam="euler-bernoulli", mesh_size_m=0.02)
    base.update(kw)
    return TrackSpec.from_config(default_track(**base))


@pytest.mark.parametrize("where", ["sleeper", "midspan"])
def test_static_point_load_vs_winkler(where):
    """Rail on discrete pads (rigid base) vs beam on elastic foundation k = k_pad / s."""
    spec = _rail_spec(length_m=0.65 * 101)
    K, _, y = rail_on_rigid_base(spec)
    kf = spec.pad_stiffness_n_m / spec.sleeper_spacing_m
    beta = (kf / (4 * spec.rail_bending_stiffness_n_m2)) ** 0.25
    load = 100e3
    yc = spec.sleeper_centres_m[50] + (0.0 if where == "sleeper" else 0.5 * spec.sleeper_spacing_m)
    j = int(np.argmin(np.abs(y - yc)))
    f = np.zeros(K.shape[0])
    f[2 * (j - 1)] = load
    u = spla.spsolve(K.tocsc(), f)
    w = np.concatenate([[0.0], u[0::2], [0.0]])
    w0 = load * beta / (2 * kf)
    # first zero of w(y) = w0 exp(-b y)(cos b y + sin b y): y = 3 pi / (4 beta)
    yr, wr = y[j:] - y[j], w[j:]
    i = np.flatnonzero(np.sign(wr[:-1]) != np.sign(wr[1:]))[0]
    y0 = yr[i] - wr[i] * (yr[i + 1] - yr[i]) / (wr[i + 1] - wr[i])
    print(f"{where}: w/w_winkler = {w[j] / w0:.4f}, first zero / 3pi/(4 beta) = {y0 * beta / (0.75 * np.pi):.4f}")
    assert abs(w[j] / w0 - 1) < 0.025
    assert abs(y0 * beta / (0.75 * np.pi) - 1) < 0.005


def _rail_band(spec, f_pp):
    """Lowest frequency and the modes around the expected pinned-pinned frequency (Hz)."""
    K, M, _ = rail_on_rigid_base(spec)
    low = spla.eigsh(K, k=1, M=M, sigma=-10.0, which="LM", return_eigenvectors=False)
    near = spla.eigsh(K, k=24, M=M, sigma=(2 * np.pi * 0.98 * f_pp) ** 2, which="LM", return_eigenvectors=False)
    return np.sqrt(low[0]) / (2 * np.pi), np.sort(np.sqrt(near) / (2 * np.pi))


@pytest.mark.parametrize("theory", ["euler-bernoulli", "timoshenko"])
@pytest.mark.parametrize("sleeper_length", [0.002, 0.24])
def test_pinned_pinned_and_rail_on_pad_resonance(theory, sleeper_length):
    """Top of the first pass band -> pinned-pinned frequency of one bay; bottom -> sqrt(k/(m s))."""
    n = 150
    spec = _rail_spec(length_m=0.65 * n, mesh_size_m=0.65 / 12, rail_beam=theory, sleeper_length_m=sleeper_length)
    kw = {} if theory == "euler-bernoulli" else dict(kappa_ga_n=KGA, rho_i_kg_m=RHO_I)
    f_pp = beam.simply_supported_frequencies_hz(1, spec.sleeper_spacing_m, EI, RHO_A, **kw)[0]
    f_low, f = _rail_band(spec, f_pp)
    top = f[np.argmax(np.diff(f))]        # the stop band above the pinned-pinned mode is the widest gap
    f_pad = np.sqrt(spec.pad_stiffness_n_m / spec.sleeper_spacing_m / RHO_A) / (2 * np.pi)
    print(f"{theory}, pad length {sleeper_length}: band top {top:.1f} Hz vs f_pp {f_pp:.1f} Hz "
          f"({top / f_pp - 1:+.4f}); lowest {f_low:.2f} Hz vs sqrt(k/ms)/2pi {f_pad:.2f} Hz ({f_low / f_pad - 1:+.4f})")
    # point supports: the finite (150-bay, clamped) track approaches the periodic band
    # edge from below; pads spread over 0.24 m stiffen it slightly
    tol_pp = 0.005 if sleeper_length < 0.01 else 0.01
    assert abs(top / f_pp - 1) < tol_pp
    # sqrt(k/(m s)) takes the rail rigid between supports; the (shear-)flexible rail
    # sags between point supports, lowering it by 0.3 % (EB) and 1.2 % (Timoshenko)
    assert -0.015 < f_low / f_pad - 1 < 0.0
