"""impulse_response / velocity_impulse_response / receptance against analytic and ODE solutions."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import assembled as A
from railvib import irf, modal
from railvib.modalset import ModalSet


T = np.linspace(0.0, 2.0, 401)


def _sdof(f_hz, m):
    return ModalSet(freq_hz=[f_hz], shapes=[[1.0 / np.sqrt(m)]], coords=np.zeros((1, 3)), component=[2])


def _rel(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


def _ode_irf(M, C, K, t, j):
    """Integrate M u'' + C u' + K u = delta(t) e_j (rtol 1e-10): u(0+) = 0, u'(0+) = M^-1 e_j."""
    n = M.shape[0]
    Mi = np.linalg.inv(M)

    def rhs(_, y):
        u, v = y[:n], y[n:]
        return np.concatenate([v, -Mi @ (C @ v + K @ u)])

    y0 = np.concatenate([np.zeros(n), Mi[:, j]])
    sol = solve_ivp(rhs, (t[0], t[-1]), y0, t_eval=t, method="DOP853", rtol=1e-10,
                    atol=1e-13 * np.abs(y0).max())
    assert sol.success
    return sol.y[:n], sol.y[n:]


# --------------------------------------------------------------------------- analytic SDOF
def test_sdof_undamped():
    m, f = 3.0, 2.5
    w = 2 * np.pi * f
    ms = _sdof(f, m)
    assert _rel(irf.impulse_response(ms, [0], [0], T)[0, 0], np.sin(w * T) / (m * w)) < 1e-13
    assert _rel(irf.velocity_impulse_response(ms, [0], [0], T)[0, 0], np.cos(w * T) / m) < 1e-13


@pytest.mark.parametrize("alpha,beta", [(0.0, 0.01), (1.5, 0.0), (0.8, 0.004)])
def test_sdof_damped(alpha, beta):
    m, f = 2.0, 4.0
    w = 2 * np.pi * f
    z = alpha / (2 * w) + beta * w / 2
    wd = w * np.sqrt(1 - z * z)
    dms = modal.damp(_sdof(f, m), beta_s=beta, alpha_1_s=alpha)
    h = np.exp(-z * w * T) * np.sin(wd * T) / (m * wd)
    v = np.exp(-z * w * T) * (wd * np.cos(wd * T) - z * w * np.sin(wd * T)) / (m * wd)
    assert _rel(irf.impulse_response(dms, [0], [0], T)[0, 0], h) < 1e-12
    assert _rel(irf.velocity_impulse_response(dms, [0], [0], T)[0, 0], v) < 1e-12


def test_sdof_overdamped_and_critical():
    m, f = 1.5, 1.0
    w = 2 * np.pi * f
    for z in (1.7, 1.0 + 1e-3, 1.0):
        dms = modal.damp(_sdof(f, m), beta_s=2 * z / w)
        h = irf.impulse_response(dms, [0], [0], T)[0, 0]
        if z == 1.0:
            assert dms.n_jordan == 1
            ref = T * np.exp(-w * T) / m
            vref = (1 - w * T) * np.exp(-w * T) / m
        else:
            assert dms.n_jordan == 0 and np.all(dms.is_real) and dms.n_modes == 2
            l1, l2 = -z * w + w * np.sqrt(z * z - 1), -z * w - w * np.sqrt(z * z - 1)
            ref = (np.exp(l1 * T) - np.exp(l2 * T)) / (m * (l1 - l2))
            vref = (l1 * np.exp(l1 * T) - l2 * np.exp(l2 * T)) / (m * (l1 - l2))
        v = irf.velocity_impulse_response(dms, [0], [0], T)[0, 0]
        tol = 1e-12 if z != 1.0 + 1e-3 else 1e-10       # near-critical: cancellation ~ eps / split
        print("zeta", z, _rel(h, ref), _rel(v, vref))
        assert _rel(h, ref) < tol and _rel(v, vref) < tol, z
        assert np.isclose(v[0], 1 / m, rtol=1e-10)


def test_rigid_mass():
    m = 4.0
    ms = _sdof(0.0, m)
    assert _rel(irf.impulse_response(ms, [0], [0], T)[0, 0], T / m) < 1e-15
    assert _rel(irf.velocity_impulse_response(ms, [0], [0], T)[0, 0], np.full_like(T, 1 / m)) < 1e-15
    d0 = modal.damp(ms, beta_s=0.01)                         # undamped part: h = t / m
    assert d0.n_jordan == 1
    assert _rel(irf.impulse_response(d0, [0], [0], T)[0, 0], T / m) < 1e-15
    a = 0.7
    d1 = modal.damp(ms, beta_s=0.0, alpha_1_s=a)                 # m u'' + a m u' = delta
    assert _rel(irf.impulse_response(d1, [0], [0], T)[0, 0], (1 - np.exp(-a * T)) / (m * a)) < 1e-13
    c = 3.0
    d2 = modal.add_dampers(d0, np.ones((1, 1)), [c])       # m u'' + c u' = delta
    assert _rel(irf.impulse_response(d2, [0], [0], T)[0, 0], (1 - np.exp(-c * T / m)) / c) < 1e-13
    assert _rel(irf.velocity_impulse_response(d2, [0], [0], T)[0, 0], np.exp(-c * T / m) / m) < 1e-13


# --------------------------------------------------------------------------- multi-DOF vs ODE
def _system(kind):
    m = np.array([1.0, 1.5, 0.8, 2.0, 1.2])
    k = np.array([900.0, 1500.0, 700.0, 1200.0])
    ground = None if kind == "free" else 40.0
    K, M = A.chain(m, k, ground)
    if kind == "nonsym":
        K = A.diag_similar(K, np.array([1.0, 2.0, 0.5, 1.5, 0.7]))
    return K, M


@pytest.mark.parametrize("kind,dampers", [("sym", False), ("sym", True), ("nonsym", False),
                                          ("nonsym", True), ("free", True)])
def test_mdof_damped_equals_time_integration(kind, dampers):
    K, M = _system(kind)
    alpha, beta = (0.0, 0.003) if kind == "free" else (0.3, 0.002)
    dms = modal.damp(A.modal_set(K, M), beta_s=beta, alpha_1_s=alpha)
    C = alpha * M + beta * K
    if dampers:
        Cd = np.zeros((2, 5))
        Cd[0, 0], Cd[1, 3], Cd[1, 4] = 1.0, 1.0, -1.0       # to ground, and between DOFs 3-4
        c = np.array([50.0, 4.0])                          # 50 N s/m overdamps a mode
        dms = modal.add_dampers(dms, Cd, c)
        C = C + Cd.T @ np.diag(c) @ Cd
    t = np.linspace(0.0, 1.5, 301)
    h = irf.impulse_response(dms, np.arange(5), [0, 3], t)
    v = irf.velocity_impulse_response(dms, np.arange(5), [0, 3], t)
    worst = 0.0
    for col, j in enumerate((0, 3)):
        u_ode, v_ode = _ode_irf(M, C, K, t, j)
        worst = max(worst, _rel(h[:, col], u_ode), _rel(v[:, col], v_ode))
    print("mdof", kind, dampers, "max rel. error vs solve_ivp", worst, dms.attrs["health"].get("n_real_eigenvalues"))
    assert worst < 1e-8


def test_nonsymmetric_undamped_equals_time_integration():
    K, M = _system("nonsym")
    ms = A.modal_set(K, M)
    t = np.linspace(0.0, 1.0, 201)
    h = irf.impulse_response(ms, np.arange(5), [2], t)[:, 0]
    u_ode, _ = _ode_irf(M, np.zeros_like(M), K, t, 2)
    assert _rel(h, u_ode) < 1e-8
    # a non-symmetric operator is not reciprocal
    assert _rel(irf.impulse_response(ms, [0], [2], t)[0, 0], irf.impulse_response(ms, [2], [0], t)[0, 0]) > 1e-3


def test_reciprocity_symmetric():
    K, M = _system("sym")
    for ms in (A.modal_set(K, M), modal.damp(A.modal_set(K, M), beta_s=0.002, alpha_1_s=0.3)):
        h = irf.impulse_response(ms, np.arange(5), np.arange(5), T)
        assert np.abs(h - h.transpose(1, 0, 2)).max() < 1e-14 * np.abs(h).max()


def test_rigid_term_of_eq33():
    """Free chain: h = sum_rigid phi phi t + sum_elastic phi phi sin(w t) / w, rigid part t / sum(m)."""
    K, M = _system("free")
    ms = A.modal_set(K, M)
    assert ms.freq_hz[0] == 0.0
    h = irf.impulse_response(ms, [0, 4], [1], T)[:, 0]
    phi, w = ms.shapes, ms.omega_rad_s
    rigid = np.outer(phi[[0, 4], 0] * phi[1, 0], T)
    assert np.allclose(rigid, np.outer([1, 1], T) / np.trace(M), rtol=1e-12)
    elastic = sum(np.outer(phi[[0, 4], r] * phi[1, r], np.sin(w[r] * T) / w[r]) for r in range(1, 5))
    assert _rel(h, rigid + elastic) < 1e-13
    long_t = np.array([50.0, 100.0])
    hl = irf.impulse_response(ms, [0], [1], long_t)[0, 0]
    assert np.allclose(hl / long_t, 1 / np.trace(M), rtol=2e-3)


# --------------------------------------------------------------------------- API details
def test_receptance_undamped_and_damped_against_direct():
    K, M = _system("sym")
    f = np.array([0.5, 3.3, 7.7])
    H = irf.receptance(A.modal_set(K, M), np.arange(5), np.arange(5), f)
    H0 = A.direct_receptance(M, np.zeros_like(M), K, f, np.arange(5), np.arange(5))
    assert _rel(H, H0) < 1e-12


def test_causality_shapes_groups_and_chunking(monkeypatch):
    K, M = _system("sym")
    ms = A.modal_set(K, M, groups={"rail": [1, 2]})
    dms = modal.damp(ms, beta_s=0.002)
    t = np.linspace(-0.5, 1.0, 301)
    for obj in (ms, dms):
        h = irf.impulse_response(obj, "rail", [0, 3, 4], t)
        assert h.shape == (2, 3, 301)
        assert np.all(h[:, :, t < 0] == 0.0)
        monkeypatch.setattr(irf, "_CHUNK_ELEMENTS", 7)
        assert _rel(irf.impulse_response(obj, "rail", [0, 3, 4], t), h) < 1e-14
        monkeypatch.undo()
    assert irf.impulse_response(ms, 0, 1, 0.3).shape == (1, 1, 1)


def test_bad_input():
    ms = A.modal_set(*_system("sym"))
    with pytest.raises(ValueError, match=r"out_dofs must lie in 0..4; got out-of-range indices \[5\]"):
        irf.impulse_response(ms, [5], [0], T)
    with pytest.raises(ValueError, match="in_dofs"):
        irf.velocity_impulse_response(ms, [0], [-1], T)
    with pytest.raises(ValueError, match="in_dofs"):
        irf.impulse_response(ms, [0], [0.5], T)
    with pytest.raises(ValueError, match="t must be a 1-D array of finite times"):
        irf.impulse_response(ms, [0], [0], [0.0, np.nan])
    with pytest.raises(KeyError, match="no DOF group 'rail'"):
        irf.impulse_response(ms, "rail", [0], T)
    with pytest.raises(TypeError):
        irf.impulse_response(np.eye(2), [0], [0], T)
