"""couple_damped_flexible: two truncated damped sets tied at every interface DOF through
their residual flexibility, against the directly assembled damped system.

The system: a 3-D truss lattice (tests/assembled.py) fixed at its base and split in two
at a plane; each part keeps its modes below a cut-off, Rayleigh damping and one
discrete damper (non-proportional). Independent answers: the assembled system's static
flexibility and its receptance ``(K - w^2 M + i w C)^-1``.
"""

import numpy as np
import pytest

import assembled as A
from railvib import irf, modal, statics
from railvib.flexcouple import couple_damped_flexible

BETA_S = 2e-4


def _system(f_cut_hz: float):
    parts = A.lattice_parts(4, 2, 2, 2, k=1.0e6, rho=1000.0)
    out = {}
    for name, (K, M, coords, comp, glob) in parts.items():
        keep = np.flatnonzero(coords[:, 2] > 0.5)          # base z = 0 fixed
        out[name] = (K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], coords[keep], comp[keep], glob[keep])
    Kw, Mw, _, _, gw = out["whole"]
    (Ka, Ma, ca, pa, ga), (Kb, Mb, cb, pb, gb) = out["a"], out["b"]
    shared = np.intersect1d(ga, gb)
    ia = np.searchsorted(ga, shared)
    ib = np.searchsorted(gb, shared)
    damper_b = 5                                           # a damper to ground on one DOF of b
    c_damper = 300.0

    def damped(K, M, coords, comp, damper):
        ms = A.modal_set(K, M, coords, comp, f_max=f_cut_hz)
        dms = modal.damp(ms, beta_s=BETA_S)
        if damper is None:
            return dms
        row = np.zeros((1, K.shape[0]))
        row[0, damper] = 1.0
        return modal.add_dampers(dms, row, [c_damper])

    a, b = damped(Ka, Ma, ca, pa, None), damped(Kb, Mb, cb, pb, damper_b)
    Cw = BETA_S * Kw
    jw = np.searchsorted(gw, gb[damper_b])
    Cw[jw, jw] += c_damper
    Ca = np.zeros((shared.size, a.ndof))
    Ca[np.arange(shared.size), ia] = 1.0
    Cb = np.zeros((shared.size, b.ndof))
    Cb[np.arange(shared.size), ib] = 1.0

    def residual(d, K):
        return np.linalg.inv(K) - statics.modal_static_flexibility(d.eigenvalues, d.shapes, d.left)

    Ra, Rb = residual(a, Ka), residual(b, Kb)
    out_b = np.flatnonzero((cb[:, 0] > 3.5) & (cb[:, 2] > 1.5))     # far top corner of b
    return dict(a=a, b=b, Ca=Ca, Cb=Cb, H=Ca @ Ra @ Ca.T + Cb @ Rb @ Cb.T, Rb=Rb, ib=ib, out_b=out_b,
                whole=(Kw, Mw, Cw), glob_out=np.searchsorted(gw, gb[out_b]), n_shared=shared.size)


def _flexible(s):
    cross = s["Rb"][np.ix_(s["out_b"], s["ib"])]
    return couple_damped_flexible(s["a"], s["b"], s["Ca"], s["Cb"], s["H"], 1e9, names=("a", "b"),
                                  b_cross=(s["out_b"], cross)), cross


def test_complete_static_flexibility_is_the_assembled_one():
    s = _system(f_cut_hz=20.0)
    assert s["a"].n_modes < s["a"].ndof and s["b"].n_modes < s["b"].ndof
    res, cross = _flexible(s)
    rows = s["a"].ndof + s["out_b"]
    modal_part = statics.modal_static_flexibility(res.eigenvalues, res.shapes[rows], res.left[rows])
    Rb_rr = s["Rb"][np.ix_(s["out_b"], s["out_b"])]
    direct = Rb_rr - cross @ np.linalg.solve(s["H"], cross.T)
    K_inv = np.linalg.inv(s["whole"][0])[np.ix_(s["glob_out"], s["glob_out"])]
    assert np.abs(modal_part + direct - K_inv).max() / np.abs(K_inv).max() < 1e-9
    assert res.attrs["health"]["n_unstable_dropped"] == 0


def test_every_point_tie_converges_and_beats_the_rigid_tie_of_the_same_truncated_sets():
    # the assembled system's lowest damped resonances: 4.42, 4.96, 5.15 Hz
    freq = np.array([1.0, 2.0, 3.0, 4.0])
    errs_flex, errs_rigid = [], []
    for f_cut in (12.0, 16.0, 20.0, 24.0):
        s = _system(f_cut_hz=f_cut)
        res, cross = _flexible(s)
        rows = s["a"].ndof + s["out_b"]
        Kw, Mw, Cw = s["whole"]
        ref = A.direct_receptance(Mw, Cw, Kw, freq, s["glob_out"], s["glob_out"])
        Rb_rr = s["Rb"][np.ix_(s["out_b"], s["out_b"])]
        direct = Rb_rr - cross @ np.linalg.solve(s["H"], cross.T)
        H_flex = irf.receptance(res, rows, rows, freq) + direct[:, :, None]
        errs_flex.append(float(np.abs(H_flex - ref).max() / np.abs(ref).max()))
        if f_cut in (16.0, 20.0):      # the rigid tie of 18 interface DOFs needs the modes to spare
            rigid = modal.couple_damped(s["a"], s["b"], s["Ca"], s["Cb"], 1e9)
            H_rigid = irf.receptance(rigid, rows, rows, freq)
            errs_rigid.append(float(np.abs(H_rigid - ref).max() / np.abs(ref).max()))
    # measured: flexible 0.027, 0.0053, 0.0020, 0.0008 (parts keeping 8/10 .. 41/47 of 54
    # modes); the rigid tie of the same sets at 16 and 20 Hz: 0.36, 0.12 (it locks)
    assert np.all(np.diff(errs_flex) < 0), errs_flex
    assert errs_flex[0] < 0.05 and errs_flex[-1] < 2e-3
    assert errs_flex[1] < 0.1 * errs_rigid[0] and errs_flex[2] < 0.1 * errs_rigid[1], (errs_flex, errs_rigid)


def test_bad_flexibility_is_refused():
    s = _system(f_cut_hz=20.0)
    with pytest.raises(ValueError, match="positive definite"):
        couple_damped_flexible(s["a"], s["b"], s["Ca"], s["Cb"], -s["H"], 1e9)
    with pytest.raises(ValueError, match=r"flexibility must be a finite \(\d+, \d+\) matrix"):
        couple_damped_flexible(s["a"], s["b"], s["Ca"], s["Cb"], s["H"][:-1], 1e9)
    with pytest.raises(ValueError, match="b_cross must be"):
        couple_damped_flexible(s["a"], s["b"], s["Ca"], s["Cb"], s["H"], 1e9, b_cross=([0], np.zeros((2, 2))))
