"""Vehicle-contact integration of railvib.response.simulate against an independent one.

The reference is ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-9) of the assembled
equations of the same wheel-rail subsystem: the damped modes of a small discretely
supported track (rail beam on pads, sleepers, ballast; clamped ends) kept up to a cut-off,
the static residual flexibility of the rest, the 3-DOF vehicle chain of each axle and the
Hertz contact with loss of contact,

    eta' = lambda eta + W_N^T F,       u_rail = 2 Re N U eta + N R N^T F,
    M x'' + C x' + K x = e_wheel (W - F),
    F = k_H max(Delta_st + x_wheel - u_rail - r(y), 0)^1.5   (solved for F at every call),

with the wheel at ``y = y_0 + v t`` on the rail nodes' linear interpolation ``N`` and a
rigid rail off the model. ``simulate`` advances the modes exactly on the 0.5 ms step,
the vehicle and the contact in sub-steps; the reference knows nothing of either.

The track's modes and residual are built here from its FE matrices (state-space
eigenvectors), independently of railvib.modal.
"""

from __future__ import annotations

import bisect
import copy
import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import solve_ivp

import assembled as A
from railvib import config as rvconfig
from railvib import response, unevenness, vehicle
from railvib.system import ModalIRF

K_H = 1.153e11          # N/m^1.5, the config's Hertz constant
STEP_S = 5e-4           # the thesis' time step


def _track(n_bays=20, bay_m=0.6, el_per_bay=3, EI=6.4e6, rhoA=60.0, k_pad=1.5e8, c_pad=2.0e4, m_sleeper=150.0,
           k_ballast=5.0e7, c_ballast=5.0e4):
    """(K, M, C) of a half track: UIC 60-like rail (EI N m^2, rhoA kg/m) in beam elements of
    ``bay_m / el_per_bay`` m, on pads (N/m, N s/m) over half sleepers (kg) on ballast; rail
    ends clamped. Returns the matrices, the index of each rail node's vertical DOF in them
    (-1 at the clamped ends) and the rail node positions (m)."""
    n_el = n_bays * el_per_bay
    le = bay_m / el_per_bay
    K, M, *_ = A.beam(n_el, le, EI, rhoA)
    n_rail = K.shape[0]
    seats = np.arange(n_bays) * el_per_bay + el_per_bay // 2 + 1        # a sleeper under every bay
    n = n_rail + seats.size
    Kt, Mt, Ct = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    Kt[:n_rail, :n_rail], Mt[:n_rail, :n_rail] = K, M
    for i, node in enumerate(seats):
        w, s = 2 * node, n_rail + i
        for mat, val in ((Kt, k_pad), (Ct, c_pad)):
            mat[np.ix_([w, s], [w, s])] += val * np.array([[1.0, -1.0], [-1.0, 1.0]])
        Kt[s, s] += k_ballast
        Ct[s, s] += c_ballast
        Mt[s, s] += m_sleeper
    free = np.setdiff1d(np.arange(n), [0, 1, n_rail - 2, n_rail - 1])
    where = np.full(n, -1)
    where[free] = np.arange(free.size)
    rail_rows = where[2 * np.arange(n_el + 1)]
    sub = np.ix_(free, free)
    return Kt[sub], Mt[sub], Ct[sub], rail_rows, np.arange(n_el + 1) * le


def _track_irf(f_cut_hz: float) -> ModalIRF:
    """ModalIRF of the track's rail: damped modes below ``f_cut_hz`` and the static
    residual flexibility of the others, ``R = K^-1 - 2 Re sum_kept U U^T / -lambda``."""
    K, M, C, rows, y = _track()
    n = K.shape[0]
    Minv = np.linalg.inv(M)
    lam, V = sla.eig(np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]]))
    up = lam.imag > 0
    assert 2 * up.sum() == lam.size                      # no overdamped modes
    lam, u = lam[up], V[:n, up]
    u = u / np.sqrt(np.einsum("ir,ir->r", u, 2 * lam * (M @ u) + C @ u))     # u^T (2 lambda M + C) u = 1
    keep = np.abs(lam) <= 2 * np.pi * f_cut_hz
    on = rows >= 0
    U = np.zeros((y.size, keep.sum()), complex)
    U[on] = u[rows[on]][:, keep]
    static = np.zeros((y.size, y.size))
    static[np.ix_(on, on)] = np.linalg.inv(K)[np.ix_(rows[on], rows[on])]
    R = static - 2 * np.real((U / -lam[keep]) @ U.T)
    mid = y.size // 2
    return ModalIRF(eigenvalues=lam[keep], rail_u=U, rail_w=U, rail_y_m=y, receiver_u=U[[mid]][:, None, :].repeat(3, 1),
                    receiver_xy_m=np.array([[0.0, y[mid]]]), rail_residual=0.5 * (R + R.T))


@pytest.fixture(scope="module")
def track_irf():
    return _track_irf(120.0)


def _axles(name, which):
    """A train of some axles of ``name`` (indices ``which``), at their own spacings."""
    tr = vehicle.train(name)
    pos = tr.axle_positions_m[list(which)]
    return dataclasses.replace(tr, axle_positions_m=pos - pos[0], axle_loads_n=tr.axle_loads_n[list(which)],
                               axles=tuple(tr.axles[i] for i in which))


def _reference(irf: ModalIRF, train, speed_m_s, duration_s, run_in_m, r_raw):
    """Contact forces (n_axles, n_t) N on the 0.5 ms grid from solve_ivp of the assembled
    equations (module docstring). ``r_raw(y)`` (m, y a float in m) is the unevenness, faded
    in over the first half of the run-in as ``simulate`` documents. Plain floats where
    there are only one or two wheels (a few 10^4 right-hand sides)."""
    lam, U, y_n = irf.eigenvalues, irf.rail_u, irf.rail_y_m
    R = irf.rail_residual.tolist()
    nodes = y_n.tolist()
    n_m, n_ax = lam.size, train.n_axles
    y0 = (-run_in_m - train.axle_positions_m).tolist()
    W = train.wheel_loads_n
    d_st = ((W / K_H) ** (2.0 / 3.0)).tolist()
    A_x = np.zeros((6 * n_ax, 6 * n_ax))
    B_x = np.zeros((6 * n_ax, n_ax))
    for i, a in enumerate(train.axles):
        M, C, K = a.matrices()
        Mi = np.linalg.inv(M)
        A_x[6 * i:6 * i + 6, 6 * i:6 * i + 6] = np.block([[np.zeros((3, 3)), np.eye(3)], [-Mi @ K, -Mi @ C]])
        B_x[6 * i + 3:6 * i + 6, i] = Mi[:, 2]

    last = list(W)

    def contact(t, z):
        """Forces (n_ax,) and the wheels' rail-node interpolation at time t."""
        eta = z[:n_m] + 1j * z[n_m:2 * n_m]
        rows, c = [], []
        for a in range(n_ax):
            y = y0[a] + speed_m_s * t
            s = min(max((y + run_in_m) / (0.5 * run_in_m), 0.0), 1.0)
            r = r_raw(y) * (0.5 - 0.5 * math.cos(math.pi * s))
            u_modal = 0.0
            if nodes[0] < y < nodes[-1]:
                j = min(max(bisect.bisect_left(nodes, y) - 1, 0), len(nodes) - 2)
                w = (y - nodes[j]) / (nodes[j + 1] - nodes[j])
                nu = (1 - w) * U[j] + w * U[j + 1]
                rows.append((j, w, nu))
                u_modal = 2.0 * (nu @ eta).real
            else:
                rows.append(None)
            c.append(d_st[a] + z[2 * n_m + 6 * a + 2] - u_modal - r)
        Rn = [[0.0] * n_ax for _ in range(n_ax)]
        for a, ra in enumerate(rows):
            for b, rb in enumerate(rows):
                if ra is not None and rb is not None:
                    (ja, wa, _), (jb, wb, _) = ra, rb
                    Rn[a][b] = ((1 - wa) * ((1 - wb) * R[ja][jb] + wb * R[ja][jb + 1])
                                + wa * ((1 - wb) * R[ja + 1][jb] + wb * R[ja + 1][jb + 1]))
        F = list(last)                              # warm start: the previous call's forces
        for _ in range(100):                        # F = k_H (c - Rn F)_+^1.5, Newton
            d = [max(c[a] - sum(Rn[a][b] * F[b] for b in range(n_ax)), 0.0) for a in range(n_ax)]
            res = [F[a] - K_H * d[a] ** 1.5 for a in range(n_ax)]
            g = [1.5 * K_H * math.sqrt(d[a]) for a in range(n_ax)]
            if n_ax == 1:
                dF = [res[0] / (1.0 + g[0] * Rn[0][0])]
            else:                                   # two wheels: 2 x 2 Jacobian I + diag(g) Rn
                j11, j12 = 1.0 + g[0] * Rn[0][0], g[0] * Rn[0][1]
                j21, j22 = g[1] * Rn[1][0], 1.0 + g[1] * Rn[1][1]
                det = j11 * j22 - j12 * j21
                dF = [(j22 * res[0] - j12 * res[1]) / det, (j11 * res[1] - j21 * res[0]) / det]
            F = [max(F[a] - dF[a], 0.0) for a in range(n_ax)]
            if max(abs(v) for v in dF) < 1e-9:
                break
        last[:] = F
        return F, rows, eta

    def rhs(t, z):
        F, rows, eta = contact(t, z)
        d_eta = lam * eta
        for Fa, ra in zip(F, rows):
            if ra is not None:
                d_eta = d_eta + Fa * ra[2]          # rail_w = rail_u here
        dx = A_x @ z[2 * n_m:] + B_x @ (W - np.array(F))
        return np.concatenate([d_eta.real, d_eta.imag, dx])

    t = np.arange(int(round(duration_s / STEP_S)) + 1) * STEP_S
    sol = solve_ivp(rhs, (0.0, t[-1]), np.zeros(2 * n_m + 6 * n_ax), method="DOP853", t_eval=t, rtol=1e-9,
                    atol=1e-15)
    assert sol.success, sol.message
    return np.array([contact(tk, zk)[0] for tk, zk in zip(sol.t, sol.y.T)]).T


def _dips(*where, smooth=()):
    """Unevenness ``r(y)`` (m, positive down; y a float in m): raised-cosine dips (start m,
    length m, depth m) plus sines (amplitude m, wavelength m, phase rad)."""
    def r(y):
        out = sum(a * math.sin(2 * math.pi * y / lw + ph) for a, lw, ph in smooth)
        for y_0, length, depth in where:
            s = (y - y_0) / length
            if 0.0 < s < 1.0:
                out += 0.5 * depth * (1.0 - math.cos(2.0 * math.pi * s))
        return out
    return r


def _passage(irf, train, speed_m_s, run_in_m, r_raw, y_end_m=None, **kw):
    """simulate() until the last axle is at ``y_end_m`` (default: 1 m past the model)."""
    y_end_m = irf.rail_y_m[-1] + 1.0 if y_end_m is None else y_end_m
    duration = (y_end_m + run_in_m + train.axle_positions_m[-1]) / speed_m_s
    res = response.simulate(irf, train, speed_m_s=speed_m_s, step_s=STEP_S, duration_s=duration, k_h=K_H,
                            unevenness=np.vectorize(r_raw, otypes=[float]), run_in_m=run_in_m,
                            rail_residual=irf.rail_residual, **kw)
    return res, duration


def test_thalys_at_300_km_h_with_contact_loss_matches_solve_ivp(track_irf):
    """A Thalys wheel at 300 km/h leaves the rail in a 2 mm deep, 1 m long dip on the rigid
    rail before the model and in another on the model, and lands with an impact 22 x its
    static load. At the default resolution (3 sub-steps, omega h = 0.21) the force
    history agrees with solve_ivp within 1 % of the peak force at every sample and 2 % of
    the static load in rms, and the same samples are without contact; without sub-steps
    the error is 8 times larger.

    Measured max |F - F_ref| / W: 1 sub-step 0.60, 3: 0.071, 6: 0.0074 (1 sub-step with
    first-order-hold weights, the scheme of before: 1.34); rms 0.069, 0.0080, 0.0009;
    peak 22.25 W; 125 samples without contact in both."""
    train = _axles("thalys", [0])
    W = float(train.wheel_loads_n[0])
    r = _dips((-1.9, 1.0, 2e-3), (5.0, 1.0, 2e-3))
    res, duration = _passage(track_irf, train, 300 / 3.6, 4.0, r)
    F_ref = _reference(track_irf, train, 300 / 3.6, duration, 4.0, r)[0]
    F = res.contact_force_n[0]
    assert res.attrs["health"]["substeps"] == 3
    assert F_ref.max() > 15 * W and np.count_nonzero(F_ref == 0) > 100          # a real flight and impact
    err = np.abs(F - F_ref)
    assert err.max() < 0.01 * F_ref.max()
    assert np.sqrt(np.mean(err ** 2)) < 0.02 * W
    assert abs(np.count_nonzero(F == 0) - np.count_nonzero(F_ref == 0)) <= 2
    one, _ = _passage(track_irf, train, 300 / 3.6, 4.0, r, substeps=1)
    assert np.abs(one.contact_force_n[0] - F_ref).max() > 5 * err.max()


def test_tram_bogie_matches_solve_ivp_on_rigid_rail_and_track(track_irf):
    """The T2000 tram's front bogie (a 1025 kg motored wheelset and 1.8 m behind it the
    160 kg pair of trailer wheels, omega h = 1.79 at 0.5 ms on a rigid rail) at 100 km/h
    over a smooth profile with a 0.6 mm deep, 0.15 m long dip before the model and a
    shallow one on the model. Both wheels leave the rail in the first dip and land on the
    rigid rail (18 and 6.7 x their static loads); on the model they are coupled through
    the rail's modes and residual flexibility. At the default 8 sub-steps the forces
    agree with solve_ivp within 4 % of each wheel's peak force and 3 % of its static
    load in rms, with the same samples without contact (within 2); without sub-steps the
    trailer wheel's force explodes.

    Measured (max / peak, rms / W): motored wheel (0.001, 0.0016), trailer wheel (0.019,
    0.013); without sub-steps the trailer wheel lands at 106 x its load (6.7 in the
    reference) and 815 samples are without contact (69)."""
    train = _axles("tram", [0, 1])
    W = train.wheel_loads_n
    v = 100 / 3.6
    r = _dips((-1.2, 0.15, 6e-4), (6.0, 0.5, 5e-4), smooth=((2e-4, 3.1, 0.0), (1e-4, 1.3, 1.0)))
    res, duration = _passage(track_irf, train, v, 3.0, r, y_end_m=7.5)
    F_ref = _reference(track_irf, train, v, duration, 3.0, r)
    F = res.contact_force_n
    assert res.attrs["health"]["substeps"] == 8
    assert (np.count_nonzero(F_ref == 0, axis=1) > 50).all() and res.attrs["health"]["on_model_samples"] > 400
    for a in range(2):
        err = np.abs(F[a] - F_ref[a])
        assert err.max() < 0.04 * F_ref[a].max(), a
        assert np.sqrt(np.mean(err ** 2)) < 0.03 * W[a], a
        assert abs(np.count_nonzero(F[a] == 0) - np.count_nonzero(F_ref[a] == 0)) <= 2, a
    one, _ = _passage(track_irf, train, v, 3.0, r, y_end_m=7.5, substeps=1)
    assert one.contact_force_n[1].max() > 5 * F_ref[1].max()


def test_tram_trailer_wheel_on_class_6_is_sane(track_irf):
    """The tram's trailer wheel at 100 km/h on an FRA class-6 profile (wavelengths from
    speed / 35.6 Hz, the default preset's band, to 304.8 m), 10 m of rigid run-in and then
    the track: the peak contact force stays below 3 x the static load (measured 2.0; the
    wheel's 5.6 Hz bounce on its soft primary suspension unloads it to 0.04 x) and the
    passage passes the health gates; the step (omega h = 1.79) is resolved by 8
    sub-steps (omega h = 0.22, 0.25 at the peak force). Without sub-steps it fails the
    gate's step resolution (omega h = 2.0 at the peak force)."""
    train = _axles("tram", [1])
    v = 100 / 3.6
    prof = unevenness.profile_function(6, 2016, -12.0, 40.0, (v / 35.6, 304.8), 2000)
    kw = dict(speed_m_s=v, step_s=STEP_S, duration_s=1.0, k_h=K_H, unevenness=prof, run_in_m=10.0,
              rail_residual=track_irf.rail_residual)
    h = response.simulate(track_irf, train, **kw).attrs["health"]
    assert h["contact_omega_h_step"] == pytest.approx(1.79, abs=0.01) and h["substeps"] == 8
    assert h["peak_to_static"] < 3 and h["contact_loss_samples"] == 0
    assert response.check_health(h, LIMITS, case="tram trailer, class 6")["contact_loss_flag"] is False
    one = response.simulate(track_irf, train, substeps=1, **kw).attrs["health"]
    with pytest.raises(RuntimeError, match="tram trailer, class 6: the time step does not resolve"):
        response.check_health(one, LIMITS, case="tram trailer, class 6")


# ------------------------------------------------------------------ health gates
LIMITS = {"substep_omega_h": 0.25, "max_contact_omega_h": 0.5, "max_contact_loss_fraction": 0.001,
          "max_peak_to_static": 3.0, "max_confirm_change": 0.1}
CASE = "r0123456789 (vehicle_type/tram: tram at 100 km/h, unevenness class 3)"


def _health(**kw):
    h = {"substeps": 8, "substep_s": 6.25e-5, "contact_omega_h_peak": 0.3, "contact_loss_fraction": 0.0,
         "contact_loss_fraction_on_model": 0.0,
         "contact_loss_samples": 0, "wheel_samples": 108006, "peak_to_static": 1.5, "max_contact_force_n": 42e3,
         "receiver_ppv_z_mean_m_s": 2e-3}
    h.update(kw)
    return h


def test_gate_passes_a_healthy_passage():
    assert response.check_health(_health(), LIMITS, case=CASE) == {"contact_loss_flag": False, "health_flags": []}


def test_gate_fails_an_unresolved_contact():
    with pytest.raises(RuntimeError, match=r"response r0123456789 \(vehicle_type/tram.*does not resolve the "
                                           r"wheel-rail contact: omega h = 3.97.*max_contact_omega_h = 0.5; lower "
                                           r"response_health.substep_omega_h"):
        response.check_health(_health(contact_omega_h_peak=3.97, substeps=1, peak_to_static=3171.7,
                                      contact_loss_fraction=0.83), LIMITS, case=CASE)


def test_gate_fails_unconfirmed_or_unconverged_contact_loss():
    lossy = _health(contact_loss_fraction=0.556, contact_loss_samples=60050, peak_to_static=92.0,
                    contact_loss_fraction_on_model=0.335)
    with pytest.raises(RuntimeError, match=r"vehicle_type/tram.*contact lost in 55.6 % of the wheel samples.*"
                                           r"max_contact_loss_fraction = 0.1 %.*peak contact force 92 x the static "
                                           r"wheel load.*not confirmed"):
        response.check_health(lossy, LIMITS, case=CASE)
    drifting = _health(substeps=16, contact_loss_fraction=0.45, contact_loss_fraction_on_model=0.4,
                       receiver_ppv_z_mean_m_s=2.1e-3)
    with pytest.raises(RuntimeError, match=r"does not converge: at 16 instead of 8 sub-steps the contact-loss "
                                           r"fraction on the model changes by 16.2 %.*max_confirm_change = 10 %"):
        response.check_health(lossy, LIMITS, case=CASE, repeat_health=drifting)


def test_gate_flags_resolved_contact_loss(caplog):
    lossy = _health(contact_loss_fraction=0.556, contact_loss_samples=60050, peak_to_static=92.0,
                    contact_loss_fraction_on_model=0.335)
    again = _health(substeps=16, contact_loss_fraction=0.5559, contact_loss_fraction_on_model=0.334,
                    receiver_ppv_z_mean_m_s=2.01e-3, peak_to_static=95.8)
    with caplog.at_level("WARNING", logger="railvib.response"):
        flags = response.check_health(lossy, LIMITS, case=CASE, repeat_health=again)
    assert flags["contact_loss_flag"] is True and len(flags["health_flags"]) == 2
    assert flags["confirm_substeps"] == 16 and flags["confirm_change_ppv"] == pytest.approx(0.005 / 1.005)
    assert "Resolved contact loss" in caplog.text and "vehicle_type/tram" in caplog.text


def test_single_step_tram_passage_fails_the_gate(track_irf):
    """The tram's trailer wheel at the thesis' 0.5 ms step without sub-steps, after a 0.6 mm
    dip on the rigid rail: the gate names the step resolution."""
    train = _axles("tram", [1])
    res, _ = _passage(track_irf, train, 100 / 3.6, 4.0, _dips((-1.2, 0.15, 6e-4)), substeps=1)
    with pytest.raises(RuntimeError, match="does not resolve the wheel-rail contact"):
        response.check_health(res.attrs["health"], LIMITS, case=CASE)


def test_limits_are_validated_by_the_config():
    cfg = rvconfig.load_config("config/config.yaml")
    assert rvconfig.response_health(cfg) == LIMITS
    for key, value, message in (
            ("max_contact_loss_fraction", 1.5, r"response_health.max_contact_loss_fraction = 1.5: 1.5 is greater "
                                               r"than the maximum of 1.0"),
            ("max_peak_to_static", "3", r"response_health.max_peak_to_static = '3'.*quoted string"),
            ("max_contact_omega_h", 0.2, r"response_health.max_contact_omega_h = 0.2: allowed > "
                                         r"response_health.substep_omega_h = 0.25"),
            ("substep_omega_h", 0.0, r"response_health.substep_omega_h = 0.0")):
        bad = copy.deepcopy(cfg)
        bad["response_health"][key] = value
        with pytest.raises(rvconfig.ConfigError, match=message):
            rvconfig.validate_config(bad)
    with pytest.raises(ValueError, match="response_health.max_confirm_change must be a positive number"):
        response.check_health(_health(), {**LIMITS, "max_confirm_change": -1}, case=CASE)
