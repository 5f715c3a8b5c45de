"""Tests of railvib.vehicle: train database (Tables 6-4, 7-4 to 7-8) and 3-DOF axles."""

from importlib import resources

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp

from railvib import vehicle as V

# Table 7-8: weight (kN), number of axles, average axle load (kN)
TABLE_7_8 = {
    "freight": (4638.0, 24, 193.3),
    "thalys": (4309.0, 26, 165.7),
    "eurostar": (7664.0, 48, 159.7),
    "ice": (4115.0, 32, 128.6),
    "tram": (271.0, 6, 45.1),
}


def test_known_trains():
    assert set(V.available_trains()) == set(TABLE_7_8)


@pytest.mark.parametrize("name", sorted(TABLE_7_8))
def test_reproduces_table_7_8(name):
    weight_kn, n_axles, axle_kn = TABLE_7_8[name]
    t = V.train(name)
    assert t.n_axles == n_axles
    assert t.weight_n / 1e3 == pytest.approx(weight_kn, rel=0.02)
    assert t.mean_axle_load_n / 1e3 == pytest.approx(axle_kn, rel=0.02)


@pytest.mark.parametrize("name", sorted(TABLE_7_8))
def test_weight_is_sum_of_table_masses(name):
    # independent of the axle sharing: sum over bodies and bogies of the table rows
    db = yaml.safe_load(resources.files("railvib").joinpath("data/trains.yaml").read_text())
    entry = db["trains"][name]
    rows = entry["car_types"]
    mass = sum(rows[b["type"]]["car_body_mass_kg"] for b in entry["bodies"])
    for g in entry["bogies"]:
        mass += rows[g["type"]]["bogie_mass_kg"]
        for at in g.get("axle_types", [g["type"]] * 2):
            mass += rows[at]["wheelset_mass_kg"]
    t = V.train(name)
    assert t.weight_n == pytest.approx(mass * V.G_M_S2, rel=1e-12)


@pytest.mark.parametrize("name", sorted(TABLE_7_8))
def test_half_model_carries_half_the_weight(name):
    t = V.train(name)
    assert t.wheel_loads_n.sum() == pytest.approx(t.weight_n / 2.0, rel=1e-12)
    np.testing.assert_allclose(t.wheel_loads_n, t.axle_loads_n / 2.0, rtol=1e-12)
    masses = sum(a.total_mass_kg for a in t.axles)
    assert masses * V.G_M_S2 == pytest.approx(t.weight_n / 2.0, rel=1e-12)


def test_thalys_axle_positions_of_numerics():
    expected = [0, 3, 14, 17, 21.22, 24.22]
    for k in range(7):
        c = 41.42 + 18.7 * k
        expected += [c - 1.5, c + 1.5]
    expected += [170.82, 173.82, 178.04, 181.04, 192.04, 195.04]
    t = V.train("thalys")
    np.testing.assert_allclose(t.axle_positions_m, expected, atol=1e-9)
    assert t.length_m == pytest.approx(200.19)
    assert t.axle_positions_m[0] == 0.0 and np.all(np.diff(t.axle_positions_m) > 0)


def test_jacobs_bogie_carries_two_half_bodies():
    t = V.train("thalys")
    # axle 6 sits under Jacobs bogie 1 (side car R1 / central car R2)
    half_axle = t.axles[6]
    assert half_axle.car_body_mass_kg == pytest.approx((34676 / 2 + 28500 / 2) / 2 / 2)
    assert half_axle.bogie_mass_kg == pytest.approx(1400 / 2 / 2)
    assert half_axle.wheel_mass_kg == pytest.approx(2050 / 2)
    assert half_axle.k1_n_m == pytest.approx(1.63e6 / 2)
    assert half_axle.k2_n_m == pytest.approx(0.93e6 / 2 / 2)
    # traction axle: a quarter body per axle, halved for one rail
    assert t.axles[0].car_body_mass_kg == pytest.approx(53442 / 4 / 2)
    table = t.axle_table()
    assert table["car_body_mass_kg"].shape == (26,)
    assert table["k2_n_m"][6] == half_axle.k2_n_m


def test_unknown_train_lists_known_ones():
    with pytest.raises(ValueError, match=r"unknown train 'tgv'; known trains: .*thalys.*eurostar"):
        V.train("tgv")
    assert V.train("THALYS") is V.train("thalys")


def test_matrices_of_eq_215():
    t = V.train("ice")
    m, c, k = t.matrices(0)
    a = t.axles[0]
    assert np.allclose(m, np.diag([a.car_body_mass_kg, a.bogie_mass_kg, a.wheel_mass_kg]))
    assert k[1, 1] == pytest.approx(a.k1_n_m + a.k2_n_m) and k[0, 1] == -a.k2_n_m
    assert c[2, 2] == a.c1_n_s_m and c[0, 0] == a.c2_n_s_m
    np.testing.assert_allclose(k @ np.ones(3), 0.0, atol=1e-6)
    np.testing.assert_allclose(c @ np.ones(3), 0.0, atol=1e-9)


@pytest.mark.parametrize("name", sorted(TABLE_7_8))
def test_rigid_mode_present(name):
    t = V.train(name)
    for i in (0, t.n_axles // 2):
        modes = t.modes(i)
        m, _, k = t.matrices(i)
        assert modes.freq_hz[0] == 0.0 and modes.n_rigid == 1
        assert np.all(modes.freq_hz[1:] > 0.1)
        rigid = modes.shapes[:, 0]
        np.testing.assert_allclose(rigid, rigid[0], rtol=1e-12)  # uniform shape
        phi = modes.shapes
        np.testing.assert_allclose(phi.T @ m @ phi, np.eye(3), atol=1e-9)
        np.testing.assert_allclose(phi.T @ k @ phi, np.diag((2 * np.pi * modes.freq_hz) ** 2),
                                   atol=1e-6 * np.max(np.diag(k)) / np.min(np.diag(m)))


def _ivp_wheel_irf(axle, t_eval):
    m, c, k = axle.matrices()
    minv = np.linalg.inv(m)
    a = np.block([[np.zeros((3, 3)), np.eye(3)], [-minv @ k, -minv @ c]])
    y0 = np.zeros(6)
    y0[3:] = minv @ np.array([0.0, 0.0, 1.0])  # unit impulse at the wheel
    sol = solve_ivp(lambda _t, y: a @ y, (0.0, t_eval[-1]), y0, method="DOP853",
                    t_eval=t_eval, rtol=1e-11, atol=1e-16)
    assert sol.success
    return sol.y[2]


@pytest.mark.parametrize("name,axle", [("thalys", 0), ("thalys", 6), ("ice", 5), ("freight", 0)])
def test_wheel_irf_vs_time_integration(name, axle):
    t = V.train(name)
    ts = np.linspace(0.0, 2.0, 2001)
    h = t.wheel_impulse_response(axle, ts)
    ref = _ivp_wheel_irf(t.axles[axle], ts)
    scale = np.max(np.abs(ref))
    np.testing.assert_allclose(h, ref, atol=1e-7 * scale)
    assert V.wheel_impulse_response(t.axles[axle], ts) == pytest.approx(h)


def test_wheel_irf_stiff_tram_axle():
    t = V.train("tram")
    ts = np.linspace(0.0, 0.3, 3001)
    h = t.wheel_impulse_response(0, ts)
    ref = _ivp_wheel_irf(t.axles[0], ts)
    np.testing.assert_allclose(h, ref, atol=1e-7 * np.max(np.abs(ref)))


def test_wheel_irf_rigid_mode_and_causality():
    a = V.train("thalys").axles[0]
    ts = np.array([-1.0, 0.0, 30.0])
    h = a.wheel_impulse_response(ts)
    assert h[0] == 0.0 and h[1] == pytest.approx(0.0, abs=1e-15)
    # long after the impulse the damped flexible part has died out: h -> t / m_total
    assert h[2] == pytest.approx(30.0 / a.total_mass_kg, rel=1e-9)


def test_undamped_irf_is_eq_33():
    a = V.train("thalys").axles[0]
    undamped = V.AxleModel(a.car_body_mass_kg, a.bogie_mass_kg, a.wheel_mass_kg,
                           a.k1_n_m, 0.0, a.k2_n_m, 0.0)
    ts = np.linspace(0.0, 1.0, 501)
    np.testing.assert_allclose(undamped.wheel_impulse_response(ts),
                               undamped.wheel_impulse_response(ts, damped=False),
                               atol=1e-12 * np.max(np.abs(undamped.wheel_impulse_response(ts))))
    # early-time slope of any IRF is 1/m_w (unit impulse on the wheel mass)
    dt = 1e-6
    assert a.wheel_impulse_response(dt) / dt == pytest.approx(1.0 / a.wheel_mass_kg, rel=1e-3)


def test_axle_model_validation():
    with pytest.raises(ValueError, match=r"wheel_mass_kg must be positive; got 0.0"):
        V.AxleModel(1.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0)
    with pytest.raises(IndexError, match=r"axle index 26 out of range for 'thalys'"):
        V.train("thalys").modes(26)
