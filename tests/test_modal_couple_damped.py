"""couple_damped: two damped subsystems coupled in modal state coordinates equal the
directly assembled damped system (eigenvalues and receptances), symmetric and not."""

import numpy as np
import pytest

import assembled as A
from railvib import irf, modal


def _parts(nonsym: bool):
    rng = np.random.default_rng(11)
    masses = rng.uniform(1.0, 3.0, 9)
    springs = rng.uniform(2e4, 6e4, 8)
    (Ka, Ma), (Kb, Mb), ga, gb = A.split_chain(masses, springs, 4, frac=0.4, ground=5e3)
    K, M = A.chain(masses, springs, 5e3)
    beta = 2e-3
    # a discrete damper inside each part and one damper to ground (non-proportional)
    da, db = (1, 2, 40.0), (3, None, 25.0)      # (dof i, dof j or ground, c in N s/m)
    if nonsym:   # a diagonal similarity keeps the real spectrum but breaks symmetry
        d = rng.uniform(0.6, 1.8, 9)
        d[4] = 1.0   # shared DOF: the same scaling on both sides
        Ka, Kb = A.diag_similar(Ka, d[ga]), A.diag_similar(Kb, d[gb])
        K = A.diag_similar(K, d)

    def damped(Kp, Mp, damper):
        ms = A.modal_set(Kp, Mp, groups={"all": np.arange(Kp.shape[0])})
        dms = modal.damp(ms, beta_s=beta)
        i, j, c = damper
        row = np.zeros((1, Kp.shape[0]))
        row[0, i] = 1.0
        if j is not None:
            row[0, j] = -1.0
        return modal.add_dampers(dms, row, [c])

    a, b = damped(Ka, Ma, da), damped(Kb, Mb, db)
    # assembled damping: beta K (symmetrised part's similarity is the same D) + dampers
    C = beta * K
    for (i, j, c), g in ((da, ga), (db, gb)):
        v = np.zeros(9)
        v[g[i]] = 1.0
        if j is not None:
            v[g[j]] = -1.0
        C = C + c * np.outer(v, v)
    return a, b, ga, gb, K, M, C


@pytest.mark.parametrize("nonsym", [False, True])
def test_coupled_damped_equals_assembled(nonsym):
    a, b, ga, gb, K, M, C = _parts(nonsym)
    Ca = np.zeros((1, a.ndof))
    Ca[0, -1] = 1.0
    Cb = np.zeros((1, b.ndof))
    Cb[0, 0] = 1.0
    res = modal.couple_damped(a, b, Ca, Cb, 1e6, names=("a", "b"))
    assert res.attrs["health"]["constraint_rank"] == 2      # displacement and velocity rows
    ref = A.upper(A.companion_eigenvalues(M, C, K))
    assert res.n_modes + np.count_nonzero(res.eigenvalues.imag == 0) * 0 == ref.size
    assert A.match_error(res.eigenvalues, ref) < 1e-9
    # receptance between DOFs of both parts: rows of a then b
    out_res = [0, 3, a.ndof + 2]
    glob = np.concatenate([ga, gb])
    freq = np.array([1.5, 7.0, 23.0])
    H = irf.receptance(res, out_res, [1, a.ndof + 3], freq)
    H_ref = A.direct_receptance(M, C, K, freq, glob[out_res], glob[[1, a.ndof + 3]])
    assert np.abs(H - H_ref).max() / np.abs(H_ref).max() < 1e-8
    assert res.group("b:all")[0] == a.ndof


def test_truncation_and_bad_input():
    a, b, *_ = _parts(False)
    Ca = np.zeros((1, a.ndof))
    Ca[0, -1] = 1.0
    Cb = np.zeros((1, b.ndof))
    Cb[0, 0] = 1.0
    full = modal.couple_damped(a, b, Ca, Cb, 1e6)
    f_cut = float(np.median(np.abs(full.eigenvalues))) / (2 * np.pi)
    cut = modal.couple_damped(a, b, Ca, Cb, f_cut)
    assert 0 < cut.n_modes < full.n_modes
    assert np.all(np.abs(cut.eigenvalues) <= 2 * np.pi * f_cut * (1 + 1e-12))
    with pytest.raises(ValueError, match="same number of rows"):
        modal.couple_damped(a, b, Ca, np.zeros((2, b.ndof)), 10.0)
    with pytest.raises(ValueError, match="f_max"):
        modal.couple_damped(a, b, Ca, Cb, -1.0)
    with pytest.raises(TypeError, match="DampedModalSet"):
        modal.couple_damped(a, None, Ca, Cb, 10.0)
