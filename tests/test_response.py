"""Train passage (railvib.response) and the coupled system's IRFs (railvib.system).

References: a direct convolution with the IRF integrated by Gauss quadrature (the
thesis' convolution, O(n^2)); scipy solve_ivp for the vehicle; the static deflection
of the same modal model for a slowly moving wheel; the static wheel load."""

import numpy as np
import pytest
from numpy.polynomial.legendre import leggauss
from scipy.integrate import solve_ivp

import assembled as A
from railvib import modal, response, results, vehicle
from railvib.system import ModalIRF


def _rail_irf(n_el=40, length=0.5, support=2.0e7, beta=2e-4, extra_damper=True):
    """Damped modes of a clamped Euler-Bernoulli rail (UIC60-like) on springs to ground.

    Rail nodes every ``length`` m; "receivers": three rail DOFs standing in for (x, y, z).
    """
    EI, rhoA = 6.4e6, 60.0
    K, M, coords, comp, _ = A.beam(n_el, length, EI, rhoA)
    nd = K.shape[0]
    w = np.flatnonzero(comp == 2)
    K[w, w] += support * length          # distributed support lumped at the nodes (N/m per node)
    free = np.setdiff1d(np.arange(nd), [0, 1, nd - 2, nd - 1])     # clamped ends
    K, M = K[np.ix_(free, free)], M[np.ix_(free, free)]
    ms = A.modal_set(K, M, coords[free], comp[free])
    dms = modal.damp(ms, beta_s=beta)
    if extra_damper:
        rows = np.zeros((len(w) - 2, ms.ndof))
        wi = np.flatnonzero(comp[free] == 2)
        rows[np.arange(wi.size), wi] = 1.0
        dms = modal.add_dampers(dms, rows, np.full(wi.size, 2.0e4))
    wi = np.flatnonzero(dms.component == 2)
    y = dms.coords[wi, 1]
    recv = wi[[len(wi) // 2 - 1, len(wi) // 2, len(wi) // 2 + 1]].reshape(1, 3)
    zero = np.zeros((1, dms.n_modes), complex)      # the clamped end nodes, as the track's rail group has them
    irf = ModalIRF(eigenvalues=dms.eigenvalues, rail_u=np.vstack([zero, dms.shapes[wi], zero]),
                   rail_w=np.vstack([zero, dms.left[wi], zero]), rail_y_m=np.r_[0.0, y, n_el * length],
                   receiver_u=dms.shapes[recv], receiver_xy_m=np.array([[0.0, y[len(y) // 2]]]))
    return irf, dms, K, M


def _quadrature_kernel(irf, step, n_t, rows):
    """Discrete first-order-hold kernel K_k = int h(k h - s) hat(s) ds, composite Gauss
    (8 sub-intervals x 16 points per half step: the beam's highest modes turn ~30 rad
    per step)."""
    x16, w16 = leggauss(16)
    xg = np.concatenate([(x16 + 2 * i + 1) / 8 - 1 for i in range(8)])
    wg = np.tile(w16, 8) / 8
    K = np.zeros((len(rows), irf.rail_y_m.size, n_t))
    for k in range(n_t):
        for lo, hi, hat in ((-step, 0.0, lambda s: 1 + s / step), (0.0, step, lambda s: 1 - s / step)):
            s = 0.5 * (hi - lo) * xg + 0.5 * (hi + lo)
            tau = k * step - s
            ok = tau >= 0
            if not ok.any():
                continue
            h = irf.rail_irf(tau[ok], rows, None)
            K[:, :, k] += 0.5 * (hi - lo) * (h * (wg[ok] * hat(s[ok]))).sum(axis=-1)
    return K


def test_modal_recursion_equals_direct_convolution():
    irf, *_ = _rail_irf(n_el=16)
    step, n_t = 5e-4, 240
    t = np.arange(n_t) * step
    rng = np.random.default_rng(3)
    f = np.zeros((irf.rail_y_m.size, n_t))
    for j in rng.choice(irf.rail_y_m.size, 4, replace=False):   # smooth, different per node
        f[j] = 1e4 * np.sin(2 * np.pi * rng.uniform(5, 60) * t + rng.uniform(0, 6)) * (t > 0.003 * j)
    u, _ = response.modal_convolve(irf, f, step)
    rows = [2, 7, 12]
    K = _quadrature_kernel(irf, step, n_t, rows)
    ref = response.direct_convolution(K, f)
    assert np.abs(u[rows] - ref).max() / np.abs(ref).max() < 1e-9


def test_thesis_impulse_convolution_converges_at_second_order():
    """The thesis' sum of sampled IRFs times F dt approaches the exact (first-order-hold)
    result at the observed order ~2 in the time step."""
    irf, *_ = _rail_irf(n_el=12)
    low = np.abs(irf.eigenvalues) < 2 * np.pi * 300.0        # resolved modes (asymptotic regime)
    irf = irf.replace(eigenvalues=irf.eigenvalues[low], rail_u=irf.rail_u[:, low], rail_w=irf.rail_w[:, low],
                      receiver_u=irf.receiver_u[:, :, low])
    T = 0.08
    errs, steps = [], [1e-3, 5e-4, 2.5e-4]
    for step in steps:
        n_t = int(round(T / step)) + 1
        t = np.arange(n_t) * step
        f = np.zeros((irf.rail_y_m.size, n_t))
        f[5] = 1e4 * np.sin(2 * np.pi * 20 * t) ** 2
        u, _ = response.modal_convolve(irf, f, step)
        h = irf.rail_irf(t, [5], [5])                      # (1, 1, n_t)
        thesis = response.direct_convolution(h * step, f[[5]])
        errs.append(np.abs(thesis[0] - u[5]).max() / np.abs(u[5]).max())
    order = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert 1.7 < order < 2.3, (errs, order)


def test_vehicle_foh_is_exact_for_a_linear_force():
    axle = vehicle.train("thalys").axles[0]
    M, C, K = axle.matrices()
    h = 5e-4
    Phi, G1, G2 = response.vehicle_foh(M, C, K, h)
    x0 = np.array([1e-3, -2e-3, 5e-4, 0.01, 0.0, -0.02])
    p0, p1 = 1e3, -4e3
    Mi = np.linalg.inv(M)

    def rhs(t, x):
        p = p0 + (p1 - p0) * t / h
        return np.concatenate([x[3:], Mi @ (np.array([0, 0, p]) - C @ x[3:] - K @ x[:3])])

    ref = solve_ivp(rhs, (0, h), x0, rtol=1e-12, atol=1e-16, method="DOP853").y[:, -1]
    got = Phi @ x0 + G1 * p0 + G2 * (p1 - p0)
    assert np.abs(got - ref).max() / np.abs(ref).max() < 1e-9
    # rigid mode: a constant force accelerates the whole chain (no spring to ground)
    Phi_s, G1_s, _ = response.vehicle_foh(M, C, K, 1.0)
    assert np.allclose((G1_s[:3]).sum() / 3, 0.5 / M.trace() * 1.0, rtol=0.2)


def test_substep_weights_are_the_sub_steps():
    """The modal update over a step with the force piecewise linear on m sub-steps
    (response.substep_weights, the states at every sub-point and at the step's end) equals
    m exact first-order-hold sub-steps, for slow, fast and overdamped modes."""
    rng = np.random.default_rng(7)
    lam = np.r_[-rng.uniform(1, 50, 5) + 1j * rng.uniform(10, 300, 5), -3e4 + 2e5j, -8e3 + 0j]
    h, m = 5e-4, 5
    g = rng.standard_normal((m + 1, lam.size)) + 1j * rng.standard_normal((m + 1, lam.size))
    eta0 = rng.standard_normal(lam.size) + 1j * rng.standard_normal(lam.size)
    E, c0, c1 = response.foh_coefficients(lam, h / m)
    decay, lag_a, lag_b, end = response.substep_weights(lam, h, m)
    eta = eta0.copy()
    for j in range(1, m + 1):
        eta = E * eta + c0 * g[j - 1] + c1 * g[j]
        w = [lag_a[j - 1]] + [lag_a[j - k - 1] + lag_b[j - k] for k in range(1, j)] + [lag_b[0]]
        got = decay[j] * eta0 + sum(wk * g[k] for k, wk in enumerate(w))
        assert np.abs(got - eta).max() <= 1e-12 * np.abs(eta).max()
    assert np.abs(decay[m] * eta0 + np.sum(end * g, axis=0) - eta).max() <= 1e-12 * np.abs(eta).max()
    assert np.allclose(decay[m], np.exp(lam * h), rtol=1e-13)


def test_contact_substeps_per_train():
    """Sub-steps for omega h <= 0.25 on a rigid rail at 0.5 ms: Thalys 3 (omega h = 0.62),
    freight 4 (0.76), tram 8 (its 160 kg trailer wheelset, 1.79)."""
    k_h = 1.153e11
    assert [response.contact_substeps(vehicle.train(t), k_h, 5e-4) for t in ("thalys", "freight", "tram")] == [3, 4, 8]
    tram = vehicle.train("tram")
    m_w = np.array([a.wheel_mass_kg for a in tram.axles])
    omega = response.contact_omega_rad_s(tram.wheel_loads_n, m_w, k_h)
    assert omega.max() * 5e-4 == pytest.approx(1.79, abs=0.005) and m_w[np.argmax(omega)] == 80.0
    assert response.contact_substeps(tram, k_h, 5e-4, substep_omega_h=0.01) == response.MAX_SUBSTEPS


def _one_axle_train(speed_scale=1.0):
    tr = vehicle.train("thalys")
    import dataclasses

    return dataclasses.replace(tr, axle_positions_m=np.array([0.0]), axle_loads_n=tr.axle_loads_n[:1],
                               axles=tr.axles[:1])


def test_slow_wheel_on_smooth_rail_is_quasi_static():
    """Mean contact force = static wheel load; rail deflection under a slowly moving
    wheel = the static deflection of the same modal model (2 Re sum U W / -lambda) x W."""
    irf, *_ = _rail_irf()
    tr = _one_axle_train()
    W = float(tr.wheel_loads_n[0])
    speed = 5.0
    L = irf.rail_y_m[-1]
    run_in = 1.0
    dur = (L + run_in + 1.0) / speed
    res = response.simulate(irf, tr, speed_m_s=speed, step_s=5e-4, duration_s=dur, k_h=1.153e11, run_in_m=run_in)
    y = res.axle_y_m[0]
    mid = (y > 0.3 * L) & (y < 0.7 * L)
    F = res.contact_force_n[0]
    assert abs(F[mid].mean() / W - 1) < 2e-3
    G = 2 * np.real((irf.rail_u / -irf.eigenvalues) @ irf.rail_w.T)      # static flexibility (m/N)
    j = np.clip(np.searchsorted(irf.rail_y_m, y[mid]) - 1, 0, irf.rail_y_m.size - 2)
    tt = (y[mid] - irf.rail_y_m[j]) / (irf.rail_y_m[j + 1] - irf.rail_y_m[j])
    gdiag = ((1 - tt) ** 2 * G[j, j] + (1 - tt) * tt * (G[j, j + 1] + G[j + 1, j]) + tt ** 2 * G[j + 1, j + 1])
    u_static = gdiag * W
    dev = np.abs(res.rail_displacement_m[0, mid] - u_static) / u_static.max()
    assert dev.mean() < 0.01 and dev.max() < 0.03     # measured 2.6 % max (ringing after entry), 0.4 % mean
    assert res.attrs["health"]["contact_loss_samples"] == 0


def test_node_passing_does_not_excite_the_rail():
    """Linear sharing between the two nearest nodes: at constant speed on a smooth rail
    the contact-force ripple is a few % at the default mesh's 0.2 m node spacing, and
    much smaller than with the thesis' nearest-node rule."""
    irf, *_ = _rail_irf(n_el=100, length=0.2)
    tr = _one_axle_train()
    W = float(tr.wheel_loads_n[0])
    ripple = {}
    for rule in ("linear", "nearest"):
        res = response.simulate(irf, tr, speed_m_s=27.8, step_s=5e-4, duration_s=(irf.rail_y_m[-1] + 6) / 27.8,
                                k_h=1.153e11, run_in_m=5.0, wheel_on_rail=rule)
        y = res.axle_y_m[0]
        mid = (y > 0.4 * irf.rail_y_m[-1]) & (y < 0.6 * irf.rail_y_m[-1])
        F = res.contact_force_n[0, mid]
        ripple[rule] = np.abs(F - F.mean()).max() / W
    # measured: linear 4.9 % of W (with the ringing after entry), nearest node 55 %
    assert ripple["linear"] < 0.06 and ripple["nearest"] > 5 * ripple["linear"], ripple


def test_uneven_rail_and_indicator_rows(tmp_path):
    irf, *_ = _rail_irf()
    tr = _one_axle_train()
    prof = lambda y: 1e-4 * np.sin(2 * np.pi * y / 0.9)  # noqa: E731
    res = response.simulate(irf, tr, speed_m_s=20.0, step_s=5e-4, duration_s=1.5, k_h=1.153e11,
                            unevenness=prof, run_in_m=4.0)
    assert res.unevenness_m[0, 0] == 0.0                     # faded in: starts static
    F = res.contact_force_n[0]
    assert F.std() > 100.0                                    # the unevenness excites
    res.save(tmp_path / "r.h5")
    back = response.Response.load(tmp_path / "r.h5")
    assert np.array_equal(back.contact_force_n, res.contact_force_n)
    settings = {"kb_f": {"highpass_f0_hz": 5.6, "tau_s": 0.125, "lowpass_order": 4, "lowpass_hz": 80.0},
                "vdb": {"v_ref_m_s": 2.54e-8, "averaging_s": 1.0}}
    rows = results.indicator_rows(res.receiver_velocity_m_s, res.sampling_rate_hz, [5.0], settings, case="c")
    assert [r["direction"] for r in rows] == ["x", "y", "z"]
    assert all(r["ppv_m_s"] >= r["kbfmax_m_s"] > 0 for r in rows)
    results.write_rows(rows, tmp_path / "t.csv")
    assert results.read_rows(tmp_path / "t.csv")[2]["ppv_m_s"] == pytest.approx(rows[2]["ppv_m_s"], rel=1e-5)
    # the study table repeats each case's response health (issue 20 item 3); an ungated file is refused
    with pytest.raises(ValueError, match="lacks the health figures.*contact_loss_flag"):
        results.study_rows(["c"], [tmp_path / "t.csv"], [tmp_path / "r.h5"])
    health = dict(res.attrs["health"], contact_loss_flag=True)
    res.replace(attrs={"health": health}).save(tmp_path / "flagged.h5")
    table = results.study_rows(["a", "b"], [tmp_path / "t.csv"] * 2, [tmp_path / "flagged.h5"] * 2)
    results.write_rows(table, tmp_path / "study.csv", columns=results.STUDY_COLUMNS)
    back_rows = results.read_rows(tmp_path / "study.csv")
    assert open(tmp_path / "study.csv").readline().strip().split(",") == list(results.STUDY_COLUMNS)
    assert [r["contact_loss_flag"] for r in back_rows] == [1] * 6
    assert back_rows[0]["peak_to_static"] == pytest.approx(health["peak_to_static"], rel=1e-5)
    with pytest.raises(ValueError, match="one indicator and one response file per case"):
        results.study_rows(["a", "b"], [tmp_path / "t.csv"], [tmp_path / "flagged.h5"])


def test_bad_input_named():
    irf, *_ = _rail_irf(n_el=8)
    tr = _one_axle_train()
    with pytest.raises(ValueError, match="speed_m_s must be a finite positive number in m/s; got -1"):
        response.simulate(irf, tr, speed_m_s=-1, step_s=5e-4, duration_s=1.0, k_h=1e11)
    with pytest.raises(ValueError, match=r"nodal_force_n must have shape \(n_rail"):
        response.modal_convolve(irf, np.zeros((3, 10)), 5e-4)
